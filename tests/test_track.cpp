// The trackers (coupled force dynamics, Levenberg-Marquardt, the paper's force dynamics as
// written) on voxel sets sampled from the model itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "hulltrack/error.hpp"
#include "hulltrack/tracker.hpp"
#include "test_track_voxels.hpp"
#include "track/constraints.hpp"
#include "track/containment.hpp"
#include "track/solvers.hpp"

namespace hulltrack {
namespace {

using test::kOneInch;

// Up to 10 cm of torso translation and 20 degrees about a random axis at every joint.
// (Walk phases with the legs apart: where the legs touch, a 20 degree hip error can put
// one thigh into the other's voxels, a capture no nearest-surface association undoes.)
Pose perturbed(const BodyModel& model, const Pose& truth, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  auto randomVector = [&](double max_norm) -> Eigen::Vector3d {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    do v = Eigen::Vector3d(u(rng), u(rng), u(rng));
    while (v.norm() > 1);  // uniform in the ball
    return v * max_norm;
  };
  PoseTangent dq = PoseTangent::Zero();
  const double deg20 = 20 * M_PI / 180;
  dq.segment<3>(0) = randomVector(0.10);
  for (int s = 0; s < kSegmentCount; ++s) {
    const SegmentDescription& d = model.segment(s);
    if (d.dofCount == 3) dq.segment<3>(d.dofOffset + (s == 0 ? 3 : 0)) = randomVector(deg20);
    if (d.dofCount == 1) dq[d.dofOffset] = deg20 * u(rng);
  }
  Pose out = integrate(model, truth, dq);
  clampToLimits(model, &out);
  return out;
}

double trackToConvergence(const BodyModel& model, const Pose& truth, const Pose& start,
                          const std::vector<Eigen::Vector3f>& voxels, TrackerOptions options,
                          int frames) {
  Tracker tracker(model, start, options);
  for (int f = 0; f < frames; ++f) tracker.track(voxels, kOneInch);
  return test::meanJointError(model, tracker.pose(), truth);
}

TEST(TrackOptions, InvalidOptionsAreRefusedOnce) {
  TrackerOptions options;
  std::string why;
  EXPECT_TRUE(options.isValid(&why)) << why;
  options.stepGain = 2.5;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_NE(why.find("stepGain"), std::string::npos);
  EXPECT_THROW(Tracker(defaultBodyModel(), Pose(), options), Error);
  options = TrackerOptions();
  options.maxAssociationDistance = 0;
  EXPECT_THROW(Tracker(defaultBodyModel(), Pose(), options), Error);
  options = TrackerOptions();
  options.hiddenElbowRelaxation = 1.5;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_NE(why.find("hiddenElbowRelaxation"), std::string::npos);
  options = TrackerOptions();
  options.stepGainGrowth = 0.5;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_NE(why.find("stepGainGrowth"), std::string::npos);
  options = TrackerOptions();
  options.maxStepGain = options.stepGain / 2;
  EXPECT_FALSE(options.isValid(&why));
  EXPECT_NE(why.find("maxStepGain"), std::string::npos);
}

// Six walking poses of the default body, each tracked to convergence from a perturbed
// start on voxels sampled from its surface with `options`: the start's and the result's
// mean joint errors (m), one pair per trial.
struct PerturbationTrial {
  double before = 0, after = 0;
};
std::vector<PerturbationTrial> perturbationTrials(const TrackerOptions& options) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(1);
  std::vector<PerturbationTrial> trials;
  for (int trial = 0; trial < 6; ++trial) {
    const Pose truth = test::walkingPose(model, 0.45 + 0.9 * trial);
    const auto voxels = test::sampledVoxels(model, truth, rng);
    const Pose start = perturbed(model, truth, rng);
    trials.push_back({test::meanJointError(model, start, truth),
                      trackToConvergence(model, truth, start, voxels, options, 4)});
  }
  return trials;
}
double meanAfter(const std::vector<PerturbationTrial>& trials) {
  double total = 0;
  for (const PerturbationTrial& t : trials) total += t.after / trials.size();
  return total;
}
double worstAfter(const std::vector<PerturbationTrial>& trials) {
  double worst = 0;
  for (const PerturbationTrial& t : trials) worst = std::max(worst, t.after);
  return worst;
}

TEST(TrackForceDynamics, ReturnsFromPerturbationToUnderOneCentimetre) {
  TrackerOptions options;
  options.solver = TrackerOptions::Solver::ForceDynamics;
  // The degradation drops voxels inside the body too, holes no carved hull has, which the
  // hull containment reads as an arm outside its hull.
  options.hullContainmentWeight = 0;
  const auto trials = perturbationTrials(options);
  for (const PerturbationTrial& t : trials) EXPECT_GT(t.before, 3 * t.after);
  EXPECT_LT(meanAfter(trials), 0.01);
  EXPECT_LT(worstAfter(trials), 0.015);
  RecordProperty("mean_error_mm", int(1000 * meanAfter(trials)));
  std::printf("force dynamics: mean %.2f mm, worst %.2f mm\n", 1e3 * meanAfter(trials),
              1e3 * worstAfter(trials));
}

TEST(TrackGaussNewton, ReturnsFromPerturbationToUnderOneCentimetre) {
  TrackerOptions options;
  options.solver = TrackerOptions::Solver::GaussNewton;
  const auto trials = perturbationTrials(options);
  EXPECT_LT(meanAfter(trials), 0.01);
  std::printf("gauss-newton: mean %.2f mm, worst %.2f mm\n", 1e3 * meanAfter(trials),
              1e3 * worstAfter(trials));
}

// The paper's scheme as written (each part on its own, no priors) on the same data.
TEST(TrackPaperForceDynamics, ReturnsFromPerturbation) {
  TrackerOptions options;
  options.solver = TrackerOptions::Solver::PaperForceDynamics;
  const auto trials = perturbationTrials(options);
  for (const PerturbationTrial& t : trials) EXPECT_GT(t.before, 2 * t.after);
  EXPECT_LT(meanAfter(trials), 0.015);
  std::printf("paper force dynamics: mean %.2f mm\n", 1e3 * meanAfter(trials));
}

// The coupled dynamics over the whole body: a pull on the right forearm alone (every
// segment weighs its voxels, none but the forearm is pulled) moves the torso too, and the
// body's momentum after the step is the pull's impulse, sum_s m_s v_s = F (tau = M theta''
// with the torso a floating base: the translation rows of M theta'' are the momentum, those
// of tau = J^T F the force). The paper's scheme as written moves only the arm.
TEST(TrackForceDynamics, ALimbsPullMovesTheTorso) {
  const BodyModel model = defaultBodyModel(1.75);
  const Pose pose = test::walkingPose(model, 0.5);
  BodyData data;
  forwardKinematics(model, pose, data);
  detail::AllSegmentJacobians jacobians;
  detail::AllSegmentSums sums;
  for (int s = 0; s < kSegmentCount; ++s) {
    segmentJacobian(model, data, s, jacobians[s]);
    sums[s].count = 100;
    sums[s].pointSum = 100 * model.segment(s).shape.coreCentre;
  }
  const int forearm = int(Segment::RightForearm);
  const Eigen::Vector3d pull(3.0, -1.0, 0.5);  // world, at the forearm's centroid
  const Eigen::Vector3d local_pull = data.rotation[forearm].transpose() * pull;
  sums[forearm].force = local_pull;
  sums[forearm].moment = model.segment(forearm).shape.coreCentre.cross(local_pull);
  const std::array<double, kSegmentCount> no_hold{};
  const PoseTangent dq = detail::coupledForceStep(model, data, sums, jacobians, 20, no_hold,
                                                  PoseTangent::Zero(), nullptr, nullptr);
  ASSERT_TRUE(dq.allFinite());
  // The torso moves (it recoils as the arm swings about the shoulder: the body's centre of
  // mass, not the torso, goes the pull's way).
  EXPECT_GT(dq.head<3>().norm(), 1e-4);
  Eigen::Vector3d momentum = Eigen::Vector3d::Zero();
  for (int s = 0; s < kSegmentCount; ++s) {
    const Eigen::Matrix<double, 6, 1> twist = jacobians[s] * dq;
    const Eigen::Vector3d lever = data.rotation[s] * model.segment(s).shape.coreCentre;
    momentum += 100 * (twist.head<3>() + twist.tail<3>().cross(lever));
  }
  EXPECT_LT((momentum - pull).norm(), 1e-3 * pull.norm()) << momentum.transpose();
  const PoseTangent paper = detail::forceDynamicsStep(model, data, sums, jacobians, 1.0, 20);
  EXPECT_LT(paper.head<6>().norm(), 1e-12);
  EXPECT_GT(paper.segment<4>(model.segment(Segment::RightUpperArm).dofOffset).norm(), 0.0);
}

// The step control: one frame tracked with 1, 2, ... iterations from the same start; the
// energy at the last pose it accepted never rises from one to the next, even with a gain
// that grows far past where steps overshoot (they are then undone and halved).
TEST(TrackForceDynamics, TheStepNeverRaisesTheEnergy) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(21);
  int rejected = 0;
  for (int trial = 0; trial < 4; ++trial) {
    const Pose truth = test::walkingPose(model, 0.3 + 1.1 * trial);
    const auto voxels = test::sampledVoxels(model, truth, rng);
    const Pose start = perturbed(model, truth, rng);
    TrackerOptions options;
    options.solver = TrackerOptions::Solver::ForceDynamics;
    options.initialAssociationDistance = options.maxAssociationDistance;  // one energy
    options.convergenceDistance = 0;
    options.stepGain = 1.9;
    options.stepGainGrowth = 2;
    options.maxStepGain = 8;
    double previous = 0, first = 0;
    for (int iterations = 1; iterations <= 12; ++iterations) {
      options.maxIterations = iterations;
      Tracker tracker(model, start, options);
      const TrackSummary summary = tracker.track(voxels, kOneInch);
      ASSERT_GT(summary.energy, 0.0);
      if (iterations > 1) EXPECT_LE(summary.energy, previous) << trial << " " << iterations;
      if (iterations == 1) first = summary.energy;  // the frame's start
      if (iterations == 12) {
        rejected += summary.rejectedSteps;
        EXPECT_LT(summary.energy, 0.5 * first) << trial;
      }
      previous = summary.energy;
    }
  }
  EXPECT_GT(rejected, 0);  // the growing gain did overshoot, and was caught
}

// Exact voxelizations of random poses (the walk's with every joint turned up to 20
// degrees), tracked from a further perturbation: the coupled force dynamics converges as
// Levenberg-Marquardt does, within the same joint limits.
TEST(TrackForceDynamics, ConvergesOnExactVoxelizationsLikeLevenbergMarquardt) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(22);
  double force_total = 0, lm_total = 0;
  const int trials = 8;
  for (int trial = 0; trial < trials; ++trial) {
    const Pose truth = perturbed(model, test::walkingPose(model, 0.7 * trial), rng);
    const auto voxels = test::sampledVoxels(model, truth, rng, {0, 0, false});
    const Pose start = perturbed(model, truth, rng);
    TrackerOptions options;
    options.solver = TrackerOptions::Solver::ForceDynamics;
    Tracker force(model, start, options);
    options.solver = TrackerOptions::Solver::GaussNewton;
    Tracker lm(model, start, options);
    for (int f = 0; f < 6; ++f) {
      force.track(voxels, kOneInch);
      lm.track(voxels, kOneInch);
      EXPECT_TRUE(withinLimits(model, force.pose(), 1e-9));
    }
    force_total += test::meanJointError(model, force.pose(), truth);
    lm_total += test::meanJointError(model, lm.pose(), truth);
  }
  EXPECT_LT(force_total / trials, 0.01);
  EXPECT_LT(force_total, 1.25 * lm_total + 0.002 * trials);
  std::printf("exact random poses: force dynamics %.2f mm, Levenberg-Marquardt %.2f mm\n",
              1e3 * force_total / trials, 1e3 * lm_total / trials);
}

// The tracker's result does not depend on the order of the voxel list (the sensor lists
// block by block, a caller may list any way): the same voxels shuffled track to the same
// pose, bit for bit, with both solvers.
TEST(Track, ResultDoesNotDependOnTheVoxelOrder) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(5);
  for (const auto solver :
       {TrackerOptions::Solver::GaussNewton, TrackerOptions::Solver::ForceDynamics}) {
    TrackerOptions options;
    options.solver = solver;
    const Pose truth = test::walkingPose(model, 0.6);
    const auto voxels = test::sampledVoxels(model, truth, rng);
    auto shuffled = voxels;
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    const Pose start = perturbed(model, truth, rng);
    Tracker a(model, start, options), b(model, start, options);
    a.track(voxels, kOneInch);
    b.track(shuffled, kOneInch);
    BodyData da, db;
    forwardKinematics(model, a.pose(), da);
    forwardKinematics(model, b.pose(), db);
    ASSERT_GT(test::meanJointError(model, a.pose(), start), 0.005);  // it did move
    for (std::size_t j = 0; j < da.jointCentre.size(); ++j)
      ASSERT_EQ(da.jointCentre[j], db.jointCentre[j]) << "joint " << j;
  }
}

// A gait cycle at 30 frames per second, tracked frame to frame from the first pose.
// A trunk turned at the waist (the walk's counter-rotation of the shoulders): both solvers
// turn the chest towards it; with the chest locked (the paper's rigid torso) it stays 0.
TEST(TrackGaussNewton, FindsTheChestsTwistAndALockedChestStays) {
  std::array<SegmentDescription, kSegmentCount> segments = defaultBodyModel().segments();
  const BodyModel model(segments);
  segments[int(Segment::Chest)].lower.setZero();
  segments[int(Segment::Chest)].upper.setZero();
  const BodyModel rigid(segments);
  std::mt19937 rng(12);
  Pose truth = test::walkingPose(model, 0.9);
  truth.hingeAngle[int(Segment::Chest)] = 0.25;
  const auto voxels = test::sampledVoxels(model, truth, rng);
  Pose start = truth;
  start.hingeAngle[int(Segment::Chest)] = 0;
  for (auto solver : {TrackerOptions::Solver::GaussNewton, TrackerOptions::Solver::ForceDynamics}) {
    TrackerOptions options;
    options.solver = solver;
    Tracker tracker(model, start, options);
    for (int f = 0; f < 10; ++f) tracker.track(voxels, kOneInch);
    // Force dynamics turns the chest with the inertia of both arms and the head on it,
    // and gets there more slowly.
    const bool lm = solver == TrackerOptions::Solver::GaussNewton;
    EXPECT_NEAR(tracker.pose().hingeAngle[int(Segment::Chest)], 0.25, lm ? 0.03 : 0.09) << lm;
    Tracker locked(rigid, start, options);
    for (int f = 0; f < 5; ++f) locked.track(voxels, kOneInch);
    EXPECT_EQ(locked.pose().hingeAngle[int(Segment::Chest)], 0.0) << lm;
  }
}

// The hull-containment term: a body inside its hull gets none; a forearm bent off the
// body into empty space gets pulls whose Gauss-Newton step brings the wrist back towards
// where the hull has it; the legs get none (see track/containment.hpp).
TEST(TrackGaussNewton, HullContainmentPullsABentAwayForearmBack) {
  const BodyModel model = defaultBodyModel(1.75);
  const Pose truth = test::walkingPose(model, 0.5);
  detail::VoxelFrame frame;
  frame.reserve(1);
  frame.prepare(voxelizeBody(model, truth, kOneInch), kOneInch);
  BodyData data;
  detail::PosePullTerm term;
  forwardKinematics(model, truth, data);
  term.clear();
  detail::addContainment(model, data, frame, 10, term);
  EXPECT_EQ(term.pulls, 0);

  const int forearm = int(Segment::LeftForearm);
  Pose bent = truth;
  bent.hingeAngle[forearm] += 1.0;
  bent.jointRotation[int(Segment::RightThigh)] =
      bent.jointRotation[int(Segment::RightThigh)] *
      Eigen::Quaterniond(Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitY()));
  forwardKinematics(model, bent, data);
  term.clear();
  detail::addContainment(model, data, frame, 10, term);
  EXPECT_GT(term.pulls, 2);
  // Only the bent forearm's own joints (its elbow and the upper arm it hangs on) pull.
  const int first_leg = model.segment(Segment::RightThigh).dofOffset;
  EXPECT_EQ(term.gradient.tail(kPoseDof - first_leg).norm(), 0.0);
  EXPECT_GT(std::abs(term.gradient[model.segment(Segment::LeftForearm).dofOffset]), 0.0);
  // A few damped steps on the left arm's four DOF (in the tracker the torso's own voxels
  // hold the rest).
  const int arm = model.segment(Segment::LeftUpperArm).dofOffset;
  const double before = test::jointError(model, bent, truth, Joint::LeftWrist);
  Pose pose = bent;
  for (int step = 0; step < 5; ++step) {
    forwardKinematics(model, pose, data);
    term.clear();
    detail::addContainment(model, data, frame, 10, term);
    Eigen::Matrix4d h = term.hessian.block<4, 4>(arm, arm);
    h.diagonal().array() *= 2;  // Levenberg-Marquardt damping, as the solver's
    h.diagonal().array() += 1e-9;
    PoseTangent dq = PoseTangent::Zero();
    dq.segment<4>(arm) = h.ldlt().solve(term.gradient.segment<4>(arm));
    pose = integrate(model, pose, dq);
  }
  const double after = test::jointError(model, pose, truth, Joint::LeftWrist);
  EXPECT_LT(after, 0.5 * before) << before << " -> " << after;
  std::printf("hull containment: left wrist %.1f -> %.1f mm\n", 1e3 * before, 1e3 * after);
}

TEST(TrackForceDynamics, FollowsAWalkFrameToFrame) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(2);
  const double dt = 2 * M_PI / 30;
  Tracker tracker(model, test::walkingPose(model, 0));
  double total = 0, worst = 0;
  const int frames = 30;
  for (int f = 1; f <= frames; ++f) {
    const Pose truth = test::walkingPose(model, f * dt);
    const TrackSummary summary = tracker.track(test::sampledVoxels(model, truth, rng), kOneInch);
    EXPECT_EQ(summary.flags & (kTrackNoVoxels | kTrackNonFiniteStep), 0u);
    const double error = test::meanJointError(model, tracker.pose(), truth);
    total += error;
    worst = std::max(worst, error);
  }
  EXPECT_LT(total / frames, 0.008);
  EXPECT_LT(worst, 0.015);
  std::printf("walk: mean %.2f mm, worst frame %.2f mm\n", 1e3 * total / frames, 1e3 * worst);
}

// Data from a body whose knee and elbow bend the wrong way: the tracker follows as far
// as the limits allow and never beyond.
TEST(TrackForceDynamics, JointLimitsHold) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(3);
  Pose truth = test::walkingPose(model, 0.3);
  Tracker tracker(model, truth);
  truth.hingeAngle[int(Segment::RightShin)] = -0.5;    // knee bent forwards
  truth.hingeAngle[int(Segment::LeftForearm)] = -0.6;  // elbow bent backwards
  truth.jointRotation[int(Segment::Head)] =
      Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d::UnitZ()));  // owl turn
  ASSERT_FALSE(withinLimits(model, truth));
  const auto voxels = test::sampledVoxels(model, truth, rng);
  unsigned flags = 0;
  for (int f = 0; f < 5; ++f) {
    flags |= tracker.track(voxels, kOneInch).flags;
    EXPECT_TRUE(withinLimits(model, tracker.pose(), 1e-9));
  }
  EXPECT_NE(flags & kTrackJointLimit, 0u);
  EXPECT_NEAR(tracker.pose().hingeAngle[int(Segment::RightShin)],
              model.segment(Segment::RightShin).lower.x(), 0.05);
}

// The right forearm vanishes from the data for 10 frames of a walk (occluded in every
// view): the rest of the body carries it. A forearm absent from the hull contradicts the
// hull containment's premise (the body lies inside its hull: it would pull the forearm into
// whatever voxels are nearest), and the hidden elbow's relaxation towards rest is a guess
// this walk's elbow does not follow, so both are off for the solvers that have them.
TEST(TrackForceDynamics, ForearmWithoutVoxelsIsCarriedByItsNeighbours) {
  const BodyModel model = defaultBodyModel(1.75);
  const double dt = 2 * M_PI / 30;
  const int forearm = int(Segment::RightForearm);
  for (auto solver : {TrackerOptions::Solver::ForceDynamics, TrackerOptions::Solver::GaussNewton,
                      TrackerOptions::Solver::PaperForceDynamics}) {
    std::mt19937 rng(4);
    TrackerOptions options;
    options.solver = solver;
    options.hullContainmentWeight = 0;
    options.hiddenElbowRelaxation = 0;
    Tracker tracker(model, test::walkingPose(model, 0), options);
    double worst = 0;
    for (int f = 1; f <= 20; ++f) {
      const Pose truth = test::walkingPose(model, f * dt);
      std::vector<Eigen::Vector3f> voxels = test::sampledVoxels(model, truth, rng);
      // Around the elbow's extreme of the gait (its angle changes little, the shoulder
      // swings): what the forearm does there is carried by the upper arm alone.
      const bool occluded = f >= 3 && f <= 12;
      if (occluded) test::eraseSegmentVoxels(model, truth, forearm, 0.01, voxels);
      const TrackSummary summary = tracker.track(voxels, kOneInch);
      ASSERT_TRUE(tracker.pose().torsoPosition.allFinite());
      ASSERT_TRUE(std::isfinite(tracker.pose().hingeAngle[forearm]));
      if (occluded) {
        EXPECT_LT(summary.voxelsPerSegment[forearm], 15);
        for (Joint j : {Joint::RightElbow, Joint::RightWrist})
          worst = std::max(worst, test::jointError(model, tracker.pose(), truth, j));
      }
    }
    EXPECT_LT(worst, 0.05) << int(solver);
    std::printf("occluded forearm, solver %d: worst elbow/wrist error %.1f mm\n", int(solver),
                1e3 * worst);
  }
}

// The left forearm is hidden (as against the torso, where the hull swallows it): its
// voxels are gone but for a few strays where a forearm bent further would be (the
// hull's phantom wedges beside an arm). Six voxels out of the hundred and more a forearm
// shows are weak evidence to swing it by; the missing voxels hold it back.
TEST(TrackGaussNewton, HiddenForearmIsNotFoldedByStrayVoxels) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(6);
  const Pose truth = test::walkingPose(model, 0.5);
  test::Degradation clean;
  clean.spurious = 0;
  clean.ghostBlob = false;
  std::vector<Eigen::Vector3f> voxels = test::sampledVoxels(model, truth, rng, clean);
  const int forearm = int(Segment::LeftForearm);
  BodyData data;
  forwardKinematics(model, truth, data);
  auto inside = [&](const BodyData& d, int s, const Eigen::Vector3f& v) {
    const Eigen::Vector3d local = d.rotation[s].transpose() * (v.cast<double>() - d.origin[s]);
    return signedDistance(model.segment(s).shape, local) < 0.01;
  };
  test::eraseSegmentVoxels(model, truth, forearm, 0.01, voxels);
  // Strays: the six voxels nearest the hand of the forearm bent to 1.0 rad (truth
  // about 0.5) that no part of the true body holds, within 5 cm of the true forearm
  // (farther ones are beyond the association's reach).
  Pose bent = truth;
  bent.hingeAngle[forearm] = 1.0;
  BodyData bent_data;
  forwardKinematics(model, bent, bent_data);
  const Eigen::Vector3d elbow = bent_data.origin[forearm];
  std::vector<Eigen::Vector3f> candidates;
  for (const Eigen::Vector3f& v : voxelizeBody(model, bent, kOneInch)) {
    bool in_body = false;
    for (int s = 0; s < kSegmentCount; ++s) in_body = in_body || inside(data, s, v);
    const Eigen::Vector3d local =
        data.rotation[forearm].transpose() * (v.cast<double>() - data.origin[forearm]);
    if (inside(bent_data, forearm, v) && !in_body &&
        signedDistance(model.segment(forearm).shape, local) < 0.05)
      candidates.push_back(v);
  }
  ASSERT_GE(candidates.size(), 6u);
  std::sort(candidates.begin(), candidates.end(), [&](const auto& a, const auto& b) {
    return (a.template cast<double>() - elbow).norm() > (b.template cast<double>() - elbow).norm();
  });
  voxels.insert(voxels.end(), candidates.begin(), candidates.begin() + 6);
  auto wristError = [&](double hidden_fraction) {
    TrackerOptions options;
    options.solver = TrackerOptions::Solver::GaussNewton;
    options.hiddenSegmentFraction = hidden_fraction;
    Tracker tracker(model, truth, options);
    for (int f = 0; f < 5; ++f) tracker.track(voxels, kOneInch);
    return test::jointError(model, tracker.pose(), truth, Joint::LeftWrist);
  };
  const double held = wristError(TrackerOptions().hiddenSegmentFraction);
  const double unheld = wristError(0);
  // Each frame the hold gives way by the strays' share (about a tenth here), so five
  // frames of the same strays move a held forearm about half as far.
  EXPECT_LT(held, 0.7 * unheld);
  std::printf("hidden forearm: wrist error %.1f mm held, %.1f mm without the hold\n", 1e3 * held,
              1e3 * unheld);
}

// A forearm swallowed by the hull keeps no evidence of its own; the hold gives way, a
// fraction per frame, towards a relaxed elbow (hiddenElbowRelaxation), and with the
// relaxation off it keeps the angle it had.
TEST(TrackGaussNewton, HiddenElbowRelaxesTowardsTheRestAngle) {
  const BodyModel model = defaultBodyModel(1.75);
  std::mt19937 rng(7);
  Pose bent = test::walkingPose(model, 0.5);
  const int forearm = int(Segment::LeftForearm);
  bent.hingeAngle[forearm] = 1.3;
  test::Degradation clean;
  clean.spurious = 0;
  clean.ghostBlob = false;
  std::vector<Eigen::Vector3f> voxels = test::sampledVoxels(model, bent, rng, clean);
  test::eraseSegmentVoxels(model, bent, forearm, 0.02, voxels);
  auto elbowAfter = [&](double relaxation, int frames) {
    TrackerOptions options;
    options.solver = TrackerOptions::Solver::GaussNewton;
    options.hiddenElbowRelaxation = relaxation;
    options.hullContainmentWeight = 0;  // the forearm's space is empty: no hull to stay in
    Tracker tracker(model, bent, options);
    for (int f = 0; f < frames; ++f) tracker.track(voxels, kOneInch);
    return tracker.pose().hingeAngle[forearm];
  };
  const double rest = TrackerOptions().hiddenElbowRestAngle;
  const double held = elbowAfter(0, 20), relaxed = elbowAfter(0.1, 20);
  EXPECT_NEAR(held, 1.3, 0.1);
  // 20 frames at a tenth per frame close 1 - 0.9^20 = 88 % of the gap; the hold is a
  // pull, not a constraint, so allow some lag.
  EXPECT_LT(relaxed, rest + 0.3 * (1.3 - rest));
  EXPECT_GT(relaxed, rest - 0.1);
  std::printf("hidden elbow after 20 frames: %.2f rad held, %.2f relaxed (rest %.2f)\n", held,
              relaxed, rest);
}

TEST(TrackForceDynamics, EmptyFrameLeavesThePoseAndSaysSo) {
  const BodyModel model = defaultBodyModel();
  const Pose start = test::walkingPose(model, 1.0);
  Tracker tracker(model, start);
  const TrackSummary summary = tracker.track({}, kOneInch);
  EXPECT_NE(summary.flags & kTrackNoVoxels, 0u);
  EXPECT_EQ(summary.iterations, 0);
  EXPECT_EQ(tracker.pose().torsoPosition, start.torsoPosition);
  EXPECT_EQ(difference(model, start, tracker.pose()).norm(), 0.0);
  EXPECT_NE(tracker.track({Eigen::Vector3f(0, 0, 1)}, 0.0).flags & kTrackBadVoxelSize, 0u);
}

// Garbage in (a random cloud, a lone voxel, a far-away blob): finite poses out.
TEST(TrackForceDynamics, NeverProducesNaN) {
  const BodyModel model = defaultBodyModel();
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> cell(-40, 40);
  for (auto solver : {TrackerOptions::Solver::ForceDynamics, TrackerOptions::Solver::GaussNewton}) {
    TrackerOptions options;
    options.solver = solver;
    Tracker tracker(model, test::walkingPose(model, 0.2), options);
    std::vector<Eigen::Vector3f> cloud;
    for (int i = 0; i < 3000; ++i)
      cloud.push_back(kOneInch * Eigen::Vector3f(cell(rng), cell(rng), cell(rng) + 40));
    const std::vector<std::vector<Eigen::Vector3f>> frames = {
        cloud, {Eigen::Vector3f(0, 0, 1)}, {Eigen::Vector3f(5, 5, 5)}, cloud};
    for (const auto& frame : frames) {
      tracker.track(frame, kOneInch);
      const Pose& p = tracker.pose();
      ASSERT_TRUE(p.torsoPosition.allFinite() && p.torsoRotation.coeffs().allFinite());
      for (int s = 0; s < kSegmentCount; ++s) {
        ASSERT_TRUE(p.jointRotation[s].coeffs().allFinite());
        ASSERT_TRUE(std::isfinite(p.hingeAngle[s]));
      }
      EXPECT_TRUE(withinLimits(model, p, 1e-9));
    }
  }
}

// A torso offset far beyond one frame's motion: the step is limited, and catching up
// takes several frames.
TEST(TrackForceDynamics, VelocityLimitsBoundTheChangePerFrame) {
  const BodyModel model = defaultBodyModel();
  std::mt19937 rng(10);
  Pose truth = test::walkingPose(model, 0.5);
  Pose start = truth;
  start.torsoPosition.x() -= 0.11;
  TrackerOptions options;
  options.maxTorsoTranslationPerFrame = 0.04;
  options.maxAssociationDistance = 0.2;
  options.initialAssociationDistance = 0.2;
  Tracker tracker(model, start, options);
  const auto voxels = test::sampledVoxels(model, truth, rng);
  Pose previous = start;
  const TrackSummary first = tracker.track(voxels, kOneInch);
  EXPECT_NE(first.flags & kTrackVelocityLimit, 0u);
  EXPECT_LE((tracker.pose().torsoPosition - previous.torsoPosition).norm(), 0.04 + 1e-9);
  for (int f = 0; f < 6; ++f) {
    previous = tracker.pose();
    tracker.track(voxels, kOneInch);
    EXPECT_LE((tracker.pose().torsoPosition - previous.torsoPosition).norm(), 0.04 + 1e-9);
  }
  EXPECT_LT(test::meanJointError(model, tracker.pose(), truth), 0.01);
}

// Data that would drag the right forearm through the torso (a forearm's voxels inside
// the chest): with self-collision on it stays out; with it off it goes in.
TEST(TrackForceDynamics, ForearmDoesNotPassThroughTheTorso) {
  const BodyModel model = defaultBodyModel();
  std::mt19937 rng(11);
  Pose start;
  start.torsoPosition = {0, 0, 0.93};
  const auto ry = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()));
  };
  const auto rz = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()));
  };
  // Upper arm forward and turned inwards, forearm bent across in front of the chest;
  // the data has the arm drawn back so that the forearm lies 11 cm deep in the chest.
  start.jointRotation[int(Segment::RightUpperArm)] = ry(-0.6) * rz(1.2);
  start.hingeAngle[int(Segment::RightForearm)] = 1.5;
  Pose inside = start;
  inside.jointRotation[int(Segment::RightUpperArm)] = ry(0.1) * rz(1.2);
  BodyData data;
  forwardKinematics(model, start, data);
  ASSERT_LT(detail::selfPenetration(model, data), 0.0);  // no pair in contact
  forwardKinematics(model, inside, data);
  ASSERT_GT(detail::selfPenetration(model, data), 0.06);
  const auto voxels = test::sampledVoxels(model, inside, rng, {0, 0, false});
  for (bool guard : {true, false}) {
    TrackerOptions options;
    options.selfCollision = guard;
    // The guard's mechanism at a tolerance the data's pose exceeds by centimetres (the
    // default, 0.08 m, is as deep as the free fit ends here, 7 cm).
    options.collisionTolerance = 0.05;
    Tracker tracker(model, start, options);
    unsigned flags = 0;
    for (int f = 0; f < 8; ++f) flags |= tracker.track(voxels, kOneInch).flags;
    forwardKinematics(model, tracker.pose(), data);
    const double overlap = detail::selfPenetration(model, data);
    if (guard) {
      EXPECT_LE(overlap, options.collisionTolerance + 1e-9);
      EXPECT_NE(flags & kTrackSelfCollision, 0u);
    } else {
      EXPECT_GT(overlap, options.collisionTolerance + 0.01);
    }
  }
}

}  // namespace
}  // namespace hulltrack
