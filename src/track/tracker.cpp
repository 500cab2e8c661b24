// The tracking loop (paper 3.2): per frame, iterations of association, one solver step,
// then joint limits, velocity limits and self-collision.
#include "hulltrack/tracker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "hulltrack/error.hpp"
#include "track/association.hpp"
#include "track/constraints.hpp"
#include "track/containment.hpp"
#include "track/coverage.hpp"
#include "track/solvers.hpp"
#include "track/voxel_frame.hpp"

namespace hulltrack {

bool TrackerOptions::isValid(std::string* why) const {
  auto fail = [&](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (maxIterations < 1 || maxIterations > 1000) return fail("maxIterations must be in [1, 1000]");
  if (!(convergenceDistance >= 0)) return fail("convergenceDistance must be >= 0");
  if (!(maxAssociationDistance > 0 && maxAssociationDistance < 2))
    return fail("maxAssociationDistance must be in (0, 2) m");
  if (!(initialAssociationDistance >= maxAssociationDistance && initialAssociationDistance < 2))
    return fail("initialAssociationDistance must be in [maxAssociationDistance, 2) m");
  if (!(minimumSegmentMass >= 0)) return fail("minimumSegmentMass must be >= 0");
  if (!(stepGain > 0 && stepGain < 2)) return fail("stepGain must be in (0, 2)");
  if (!(stepGainGrowth >= 1 && stepGainGrowth <= 10))
    return fail("stepGainGrowth must be in [1, 10]");
  if (!(maxStepGain >= stepGain && maxStepGain <= 10))
    return fail("maxStepGain must be in [stepGain, 10]");
  if (!(damping >= 0 && damping < 1e6)) return fail("damping must be >= 0");
  if (!(maxTorsoTranslationPerFrame > 0) || !(maxTorsoRotationPerFrame > 0) ||
      !(maxJointRotationPerFrame > 0))
    return fail("velocity limits must be positive");
  if (!(collisionTolerance >= 0)) return fail("collisionTolerance must be >= 0");
  if (!(hiddenSegmentFraction >= 0 && hiddenSegmentFraction <= 1))
    return fail("hiddenSegmentFraction must be in [0, 1]");
  if (!(hiddenElbowRelaxation >= 0 && hiddenElbowRelaxation <= 1))
    return fail("hiddenElbowRelaxation must be in [0, 1]");
  if (!(hiddenElbowRestAngle >= 0 && hiddenElbowRestAngle <= 2.5))
    return fail("hiddenElbowRestAngle must be in [0, 2.5] rad");
  if (!(hullContainmentWeight >= 0 && hullContainmentWeight < 1e6))
    return fail("hullContainmentWeight must be >= 0");
  if (!(silhouetteCoverageWeight >= 0 && silhouetteCoverageWeight < 1e6) ||
      !(silhouetteCoverageLegWeight >= 0 && silhouetteCoverageLegWeight < 1e6))
    return fail("silhouette coverage weights must be >= 0");
  if (!(coverageTolerance >= 0 && coverageTolerance < 100))
    return fail("coverageTolerance must be in [0, 100) voxels");
  if (!(coverageMinCell >= 0 && coverageMinCell < 1))
    return fail("coverageMinCell must be in [0, 1) m");
  if (expectedVoxelCount < 1) return fail("expectedVoxelCount must be positive");
  if (!(implausibleVoxelRatio == 0 || (implausibleVoxelRatio >= 1.5 && implausibleVoxelRatio < 1e6)))
    return fail("implausibleVoxelRatio must be 0 (off) or at least 1.5");
  if (maxImplausibleFrames < 1) return fail("maxImplausibleFrames must be at least 1");
  return true;
}

std::string TrackSummary::report() const {
  char line[256];
  std::snprintf(line, sizeof line,
                "iterations %d%s, residual %.2f mm, %d voxels (%d on the surface), flags 0x%x",
                iterations, converged ? " (converged)" : "", residual * 1e3, voxelsInput,
                surfaceVoxels, flags);
  return line;
}

struct Tracker::Impl {
  Impl(const BodyModel& m, const Pose& p, const TrackerOptions& o) : model(m), options(o), pose(p) {
    frame.reserve(options.expectedVoxelCount);
    associator.reserve(options.expectedVoxelCount);
    for (int seg = kFirstLimbSegment; seg < kSegmentCount; ++seg)
      cover_weight[seg] = isArmSegment(seg) ? options.silhouetteCoverageWeight
                                            : options.silhouetteCoverageLegWeight;
  }
  BodyModel model;
  TrackerOptions options;
  Pose pose;
  BodyData data, before_data, scratch;
  detail::VoxelFrame frame;
  detail::Associator associator;
  detail::AllSegmentSums sums;
  detail::AllSegmentJacobians jacobians;
  detail::PosePullTerm pulls;
  detail::CoverageTerm coverage;
  std::array<double, kSegmentCount> cover_weight{};  // per segment; the trunk and head none
  std::vector<Eigen::Vector3f> finite;               // a frame's finite voxels, where some are not
  // The voxel counts of the last frames tracked (the implausible-hull test): a ring of the
  // last kCountHistory, `counts_seen` of them filled (the oldest overwritten first), and how
  // many frames in a row the test has refused. Fixed storage: the test runs every frame.
  static constexpr int kCountHistory = 15;
  std::array<int, kCountHistory> recent_counts{};
  int counts_seen = 0;
  int implausible_run = 0;
  // Frames since the last one tracked (no voxels, an implausible hull), at most 4: the body
  // moved for that long, so the next frame's velocity limits allow that much more.
  int untracked_frames = 0;
  // The torso's translation over the last frame tracked after another tracked one (m per
  // frame): after untracked frames the torso starts that much further per frame missed,
  // so that a body in fast motion (a jump) is not left behind by the gap.
  Eigen::Vector3d torso_velocity = Eigen::Vector3d::Zero();
  // True when `count` voxels are not the body by the counts before (and then the frame is
  // refused); records the count of a frame that is tracked.
  bool implausibleHull(int count) {
    const double ratio = options.implausibleVoxelRatio;
    const int filled = std::min(counts_seen, kCountHistory);
    if (ratio > 0 && filled >= 3 && implausible_run < options.maxImplausibleFrames) {
      std::array<int, kCountHistory> sorted = recent_counts;
      std::nth_element(sorted.begin(), sorted.begin() + filled / 2, sorted.begin() + filled);
      const double median = sorted[filled / 2];
      if (count > ratio * median || count * ratio < median) {
        ++implausible_run;
        return true;
      }
    }
    if (implausible_run > 0) counts_seen = 0;  // the body changed: a new reference
    implausible_run = 0;
    recent_counts[counts_seen % kCountHistory] = count;
    ++counts_seen;
    if (counts_seen == 2 * kCountHistory) counts_seen = kCountHistory;  // stays in range
    return false;
  }
};

Tracker::Tracker(const BodyModel& model, const Pose& initial, const TrackerOptions& options) {
  std::string why;
  if (!options.isValid(&why)) throw Error("TrackerOptions: " + why);
  impl_ = std::make_unique<Impl>(model, initial, options);
}
Tracker::~Tracker() = default;

const Pose& Tracker::pose() const { return impl_->pose; }
void Tracker::setPose(const Pose& pose) { impl_->pose = pose; }
void Tracker::setCameras(const std::vector<Camera>& cameras) {
  impl_->coverage.setCameras(cameras);
}
void Tracker::setMissingCameras(const std::vector<std::size_t>& missing) {
  impl_->coverage.setMissing(missing);
}
const BodyModel& Tracker::model() const { return impl_->model; }
const TrackerOptions& Tracker::options() const { return impl_->options; }

TrackSummary Tracker::track(const std::vector<Eigen::Vector3f>& voxels, double voxel_size) {
  Impl& s = *impl_;
  const TrackerOptions& opt = s.options;
  TrackSummary summary;
  summary.voxelsInput = int(voxels.size());
  // Counted as untracked until the frame is (the early returns below leave it so).
  const int untracked_before = s.untracked_frames;
  s.untracked_frames = std::min(s.untracked_frames + 1, 4);
  if (voxels.empty()) {
    summary.flags |= kTrackNoVoxels;
    return summary;
  }
  if (!(voxel_size > 0)) {
    summary.flags |= kTrackBadVoxelSize;
    return summary;
  }
  // A voxel with a NaN or infinite coordinate says nothing about the body; the frame is
  // tracked on the others.
  const std::vector<Eigen::Vector3f>& input = finiteVoxels(voxels, s.finite);
  if (input.size() < voxels.size()) {
    summary.flags |= kTrackNonFiniteVoxels;
    if (input.empty()) {
      summary.flags |= kTrackNoVoxels;
      return summary;
    }
  }
  if (s.implausibleHull(int(input.size()))) {
    summary.flags |= kTrackImplausibleHull;
    return summary;
  }
  summary.surfaceVoxels = s.frame.prepare(input, voxel_size);
  if (summary.surfaceVoxels < 0) {
    summary.surfaceVoxels = 0;
    summary.flags |= kTrackVoxelsTooSpread;
    return summary;
  }
  using Solver = TrackerOptions::Solver;
  const bool second_order = opt.solver == Solver::GaussNewton;
  const bool coupled = opt.solver == Solver::ForceDynamics;
  const bool priors = opt.solver != Solver::PaperForceDynamics;
  const bool cover = opt.usesSilhouetteCoverage() && !s.coverage.empty();
  if (cover) s.coverage.prepare(s.frame, opt.coverageMinCell);
  const Eigen::Vector3d last_position = s.pose.torsoPosition;
  if (untracked_before > 0) s.pose.torsoPosition += untracked_before * s.torso_velocity;
  const Pose frame_start = s.pose;
  // Where a hidden arm segment is held (hiddenSegmentFraction): the frame's start,
  // relative to its parent, with a forearm's elbow a step towards the rest angle.
  Pose hold_target = frame_start;
  for (int seg = 0; seg < kSegmentCount; ++seg)
    if (isArmSegment(seg) && s.model.segment(seg).joint == JointType::Hinge)
      hold_target.hingeAngle[seg] +=
          opt.hiddenElbowRelaxation * (opt.hiddenElbowRestAngle - frame_start.hingeAngle[seg]);
  // The converged reach is the model's misfit tolerance plus half a voxel, the spread of
  // boundary voxel centres about the surface moved in by half a voxel (see below). A frame
  // starts at the initial reach, shrunk linearly to the converged one over three iterations.
  const double final_reach = opt.maxAssociationDistance + 0.5 * voxel_size;
  const double initial_reach = std::max(opt.initialAssociationDistance, final_reach);
  auto reachAt = [&](int iteration) {
    const double blend = std::max(0.0, 1.0 - iteration / 3.0);
    return final_reach + blend * (initial_reach - final_reach);
  };
  // A segment in full view shows its surface area over a voxel face's in boundary
  // voxels (the hidden-arm hold below).
  std::array<double, kSegmentCount> fully_seen{};
  for (int seg = 0; seg < kSegmentCount; ++seg)
    if (isArmSegment(seg))
      fully_seen[seg] = detail::surfaceArea(s.model.segment(seg).shape) / (voxel_size * voxel_size);
  // The coupled force dynamics' step control (see TrackerOptions::Solver::ForceDynamics):
  // the last pose whose energy did not rise, the step taken from it, and its energy at the
  // reach of the iteration after it (the reach only shrinks, so a step checked later, after
  // a rejection in the first three iterations, is compared at a reach no shorter than its
  // own: a lenient check there, an exact one from then on).
  Pose accepted = s.pose;
  PoseTangent accepted_step = PoseTangent::Zero();
  double accepted_energy = 0;
  bool have_step = false;
  double gain = opt.stepGain;
  for (int iteration = 0; iteration < opt.maxIterations; ++iteration) {
    forwardKinematics(s.model, s.pose, s.data);
    // Boundary voxel centres lie between 0 and one voxel inside the true surface, half a
    // voxel on average; measuring to the surface moved in by that removes the bias.
    const double reach = reachAt(iteration);
    s.associator.run(s.model, s.data, s.frame, float(reach), float(0.5 * voxel_size), second_order,
                     s.sums);
    for (int seg = 0; seg < kSegmentCount; ++seg)
      segmentJacobian(s.model, s.data, seg, s.jacobians[seg]);
    // An arm segment with far fewer voxels than its surface shows is hidden (see
    // TrackerOptions::hiddenSegmentFraction); its missing voxels hold it. Not the legs:
    // they pass each other at every step, where a shin half hidden behind the other leg
    // still swings fast and a hold makes it lag.
    PoseTangent dq;
    Pose base = s.pose;  // the pose the step starts from
    if (priors) {
      std::array<double, kSegmentCount> hidden_mass{};
      for (int seg = 0; seg < kSegmentCount; ++seg)
        if (isArmSegment(seg))
          hidden_mass[seg] =
              std::max(0.0, opt.hiddenSegmentFraction * fully_seen[seg] - s.sums[seg].count);
      s.pulls.clear();
      if (opt.hullContainmentWeight > 0)
        detail::addContainment(s.model, s.data, s.frame, opt.hullContainmentWeight, s.pulls);
      double cover_energy = 0;
      if (cover)
        summary.bareCells = s.coverage.accumulate(
            s.model, s.data, s.frame, s.associator, s.cover_weight,
            opt.coverageTolerance * voxel_size, s.sums, coupled ? &cover_energy : nullptr);
      const PoseTangent to_hold = difference(s.model, s.pose, hold_target);
      if (second_order) {
        dq = detail::gaussNewtonStep(s.model, s.data, s.sums, s.jacobians, opt.damping,
                                     opt.minimumSegmentMass, hidden_mass, to_hold, &s.pulls);
      } else {
        double prior_energy = 0;
        dq = detail::coupledForceStep(s.model, s.data, s.sums, s.jacobians, opt.minimumSegmentMass,
                                      hidden_mass, to_hold, &s.pulls, &prior_energy);
        const float* distance = s.associator.distance();
        const double springs = detail::springEnergy(distance, s.frame.size(), reach);
        const double energy = springs + prior_energy + cover_energy;
        if (have_step && energy > accepted_energy) {
          // The last step raised the energy: back to where it started, half as far.
          ++summary.rejectedSteps;
          base = accepted;
          accepted_step *= 0.5;
          gain *= 0.5;
          dq = accepted_step;
        } else {
          if (have_step) gain = std::min(gain * opt.stepGainGrowth, opt.maxStepGain);
          dq *= gain;
          accepted = s.pose;
          accepted_step = dq;
          const double next_reach = reachAt(iteration + 1);
          accepted_energy =
              (next_reach == reach ? springs
                                   : detail::springEnergy(distance, s.frame.size(), next_reach)) +
              prior_energy + cover_energy;
          have_step = true;
          summary.energy = energy;
        }
      }
    } else {
      dq = detail::forceDynamicsStep(s.model, s.data, s.sums, s.jacobians, opt.stepGain,
                                     opt.minimumSegmentMass);
    }
    summary.iterations = iteration + 1;
    if (!dq.allFinite()) {
      summary.flags |= kTrackNonFiniteStep;
      s.pose = base;
      break;
    }
    Pose next = integrate(s.model, base, dq);
    if (clampToLimits(s.model, &next)) summary.flags |= kTrackJointLimit;
    if (detail::limitVelocity(s.model, frame_start, opt, &next, 1.0 + untracked_before))
      summary.flags |= kTrackVelocityLimit;
    if (opt.selfCollision &&
        detail::preventSelfCollision(s.model, base, opt, &next, s.before_data, s.scratch))
      summary.flags |= kTrackSelfCollision;
    const double moved = detail::motionBound(s.model, s.jacobians, difference(s.model, base, next));
    s.pose = next;
    if (moved < opt.convergenceDistance) {
      // A step too small to matter: the coupled dynamics keeps the last pose it checked.
      if (coupled) s.pose = base;
      summary.converged = true;
      break;
    }
  }
  if (!summary.converged) summary.flags |= kTrackNotConverged;
  int pulling = 0;
  double squared = 0;
  for (int seg = 0; seg < kSegmentCount; ++seg) {
    summary.voxelsPerSegment[seg] = s.sums[seg].count;
    pulling += s.sums[seg].count;
    squared += s.sums[seg].squaredDistance;
    if (s.sums[seg].count == 0) summary.flags |= kTrackSegmentWithoutVoxels;
  }
  summary.residual = pulling > 0 ? std::sqrt(squared / pulling) : 0.0;
  s.torso_velocity = untracked_before == 0 ? Eigen::Vector3d(s.pose.torsoPosition - last_position)
                                           : Eigen::Vector3d::Zero();
  s.untracked_frames = 0;
  return summary;
}

}  // namespace hulltrack
