// The accuracy suite: the design, staging and running of each scene, and the aggregates.
#include "accuracy/suite.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>

#include "accuracy/faults.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack::accuracy {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

// The factors, in the order of a design row.
enum Factor { kMotion, kHeading, kPosition, kStature, kImagery, kVoxels, kRig, kFactorCount };
const char* const kFactorNames[kFactorCount] = {"motion",  "heading", "position", "stature",
                                                "imagery", "voxels",  "rig"};
const double kHeadings[] = {0, 30, 45, 60, 90, 135, 180, 270};
// Centre, and 0.4 m towards +x, +y, -x, -y (walls of the bench ring, between its cameras).
const Eigen::Vector2d kPositions[] = {{0, 0}, {0.4, 0}, {0, 0.4}, {-0.4, 0}, {0, -0.4}};
const double kStatures[] = {1.5, 1.65, 1.8, 1.95};
const double kVoxelSizes[] = {kTwoInch, kOneInch};
const int kRigCameras[] = {4, 8};

// The capture volume of every scene: room for a 2.5 m walk and arms raised over a tall
// head.
const Eigen::Vector3d kVolumeMin(-1.6, -1.6, 0), kVolumeMax(1.6, 1.6, 2.5);

std::string positionName(const Eigen::Vector2d& p) {
  return fmt::format("{:g},{:g}", p.x(), p.y());
}

// The world heading (radians from +x) a motion faces at BVH frame `frame` once placed by
// bvhToWorld: from its hips, facing = left x up.
double motionHeading(const SuiteMotion& m, int frame) {
  const std::vector<Eigen::Vector3d> p = forwardKinematics(m.bvh, framePose(m.bvh, frame));
  const std::array<Eigen::Vector3d, kJointCount> j = m.roles.positions(p);
  Eigen::Vector3d left = bvhToWorld() * (j[int(Joint::LeftHip)] - j[int(Joint::RightHip)]);
  left.z() = 0;
  const Eigen::Vector3d facing = left.normalized().cross(Eigen::Vector3d::UnitZ());
  return std::atan2(facing.y(), facing.x());
}

SceneOutcome runScene(const SuiteMotion& motion, const SceneSpec& spec,
                      const AccuracyOptions& options, const fs::path& background_root) {
  const auto start = Clock::now();
  SceneOutcome out;
  out.spec = spec;
  out.first_bvh_frame = motion.first_frame;
  out.end_bvh_frame = motion.end_frame;
  SynthOptions synth;
  synth.fps = kSceneFps;
  synth.first_bvh_frame = motion.first_frame;
  synth.end_bvh_frame = motion.end_frame;
  synth.hold_seconds = kSceneHoldSeconds;
  synth.blend_seconds = kSceneBlendSeconds;
  synth.floor_motion = true;
  synth.stature = spec.stature_m;
  // The turn that makes the first frame (and so the T-pose) face the heading.
  double yaw = spec.heading_deg * M_PI / 180 - motionHeading(motion, motion.first_frame);
  yaw = std::remainder(yaw, 2 * M_PI);
  synth.yaw = yaw;
  out.yaw_deg = yaw * 180 / M_PI;
  const Rig rig = makeBenchRig(spec.cameras);
  if (spec.realistic) {
    synth.render.noise_sigma = 4;
    synth.render.shadows = true;
    // utrecht4's four empty-room videos, camera k of the ring over video k mod 4.
    if (!background_root.empty())
      for (std::size_t c = 0; c < rig.size(); ++c)
        synth.background_paths.push_back(
            (background_root / fmt::format("cam{}", c % 4 + 1) / "background.avi").string());
  }
  synth.render.seed = 1 + static_cast<std::uint64_t>(spec.index);
  // The position is the spec's unless the body would then leave the capture volume and
  // half of it, or the focus, keeps it inside (a walk's T-pose stands half its path from
  // the middle): so that a scene is a capture a user could make where one can be made.
  auto leaves = [](const std::vector<std::string>& warnings) {
    return std::any_of(warnings.begin(), warnings.end(), [](const std::string& w) {
      return w.find("leaves the capture volume") != std::string::npos;
    });
  };
  std::unique_ptr<SyntheticScene> staged;
  std::vector<std::string> staged_warnings;
  for (const double share : {1.0, 0.5, 0.0}) {
    SynthOptions tried = synth;
    tried.offset = share * spec.position;
    auto scene = std::make_unique<SyntheticScene>(motion.bvh, motion.roles, rig, tried);
    std::vector<std::string> warnings = stagingWarnings(*scene, kVolumeMin, kVolumeMax);
    const bool inside = !leaves(warnings);
    if (!staged || inside) {  // the spec's position stands unless a nearer one is inside
      staged = std::move(scene);
      staged_warnings = std::move(warnings);
      synth.offset = tried.offset;
    }
    if (inside) break;
  }
  out.staging = std::move(staged_warnings);
  out.position_used = synth.offset;
  const SyntheticScene& scene = *staged;
  out.frames = scene.frameCount();
  out.facing = sceneFacing(scene);

  PipelineOptions p = options.pipeline;
  p.voxel_size = spec.voxel_size;
  p.volume_min = kVolumeMin;
  p.volume_max = kVolumeMax;
  // No facing hint: a user gives none, so the acquisition must tell front from back itself.
  p.acquisition.facing.reset();
  std::unique_ptr<PipelineSource> source = makeSceneSource(scene);
  std::unique_ptr<PipelineSource> clean;
  if (options.faults) {
    const int motion_start = int(std::lround(kSceneHoldSeconds * kSceneFps)) +
                             int(std::lround(kSceneBlendSeconds * kSceneFps));
    std::map<int, Fault> faults;
    const Fault kinds[3] = {Fault::Blank, Fault::Noise, Fault::StaleCamera};
    for (int k = 0; k < 3; ++k) {
      const int frame = motion_start + kFaultFrames[k];
      if (frame >= out.frames) continue;
      faults[frame] = kinds[k];
      out.faults.emplace_back(frame, faultName(kinds[k]));
    }
    clean = std::move(source);
    source = makeFaultySource(*clean, std::move(faults), kFaultLag);
  }
  Pipeline pipeline(rig, p, options.gpu);
  pipeline.learnBackground(*source);
  const PipelineResult r = pipeline.run(*source);
  out.error = r.error;
  for (const PipelineFrame& f : r.frames) out.render_seconds += f.times.read_ms / 1000;
  out.acquired = r.acquired();
  out.acquisition_frame = r.acquisition_frame;
  if (r.acquired()) {
    out.model_stature_m = r.model->stature();
    JointTrack result = r.jointTrack();
    std::erase_if(result.frames, [](const JointFrame& f) { return !f.joints[0]; });
    EvaluationOptions eval;
    eval.motion_only = true;
    out.evaluation = evaluateJoints(result, sceneTruth(scene), eval);
  } else {
    out.refusal = r.acquisition_refusal.empty() ? r.acquisitionReport() : r.commonestRefusal();
  }
  out.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

}  // namespace

std::vector<std::vector<int>> coverDesign(const std::vector<int>& levels, int count,
                                          std::uint64_t seed) {
  const int factors = int(levels.size());
  for (int l : levels)
    if (l < 1) throw Error("cover design: a factor needs at least one level");
  // Level counts, and pair counts pair[f][g][a * levels[g] + b] for f < g.
  std::vector<std::vector<int>> seen(factors);
  for (int f = 0; f < factors; ++f) seen[f].assign(levels[f], 0);
  std::vector<std::vector<std::vector<int>>> pairs(factors, std::vector<std::vector<int>>(factors));
  for (int f = 0; f < factors; ++f)
    for (int g = f + 1; g < factors; ++g) pairs[f][g].assign(levels[f] * levels[g], 0);
  std::uint64_t state = seed * 6364136223846793005ull + 1442695040888963407ull;
  auto next = [&] {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return state >> 33;
  };
  std::vector<std::vector<int>> rows;
  for (int r = 0; r < count; ++r) {
    std::vector<int> row(factors, -1);
    for (int f = 0; f < factors; ++f) {
      int best = -1;
      std::tuple<int, int, std::uint64_t> best_key;
      for (int a = 0; a < levels[f]; ++a) {
        int pair_sum = 0;
        for (int g = 0; g < f; ++g) pair_sum += pairs[g][f][row[g] * levels[f] + a];
        const std::tuple<int, int, std::uint64_t> key{seen[f][a], pair_sum, next()};
        if (best < 0 || key < best_key) best = a, best_key = key;
      }
      row[f] = best;
      ++seen[f][best];
      for (int g = 0; g < f; ++g) ++pairs[g][f][row[g] * levels[f] + best];
    }
    rows.push_back(row);
  }
  return rows;
}

Aggregate aggregate(const std::vector<const SceneOutcome*>& scenes) {
  Aggregate a;
  a.scenes = int(scenes.size());
  std::vector<double> means;
  for (const SceneOutcome* s : scenes) {
    if (!s->acquired || s->evaluation.frames == 0) continue;
    ++a.acquired;
    means.push_back(s->evaluation.mean_m);
    if (s->evaluation.mean_m > a.worst_m || a.worst_scene < 0)
      a.worst_m = s->evaluation.mean_m, a.worst_scene = s->spec.index;
    for (int j = 0; j < kJointCount; ++j) a.joint_mean_m[j] += s->evaluation.joints[j].mean_m;
    a.frames += s->evaluation.frames;
    a.lost_frames += s->evaluation.lost_frames;
  }
  if (!means.empty()) {
    a.mean_m = std::accumulate(means.begin(), means.end(), 0.0) / double(means.size());
    std::sort(means.begin(), means.end());
    const std::size_t n = means.size();
    a.median_m = n % 2 ? means[n / 2] : 0.5 * (means[n / 2 - 1] + means[n / 2]);
    for (double& m : a.joint_mean_m) m /= double(n);
  }
  return a;
}

AccuracyReport runAccuracySuite(const AccuracyOptions& options) {
  const auto start = Clock::now();
  auto log = [&](const std::string& line) {
    if (options.log) options.log(line);
  };
  AccuracyReport report;
  report.quick = options.quick;
  report.faults = options.faults;
  report.volume_min = kVolumeMin;
  report.volume_max = kVolumeMax;
  report.solver =
      options.pipeline.tracker.solver == TrackerOptions::Solver::ForceDynamics ? "force" : "lm";

  // Motions: the recorded ones when the data is there, the built-in walk otherwise; then
  // the composed ones.
  std::vector<SuiteMotion> motions;
  const fs::path mocap = options.data / "mocap", utrecht = options.data / "utrecht4";
  const bool have_mocap = !options.data.empty() && fs::is_directory(mocap);
  const bool have_rooms = !options.data.empty() && fs::exists(utrecht / "cam1" / "background.avi");
  if (have_mocap) motions = recordedMotions(mocap, options.clip_seconds);
  if (motions.empty()) {
    SuiteMotion walk;
    walk.name = "builtin_walk";
    walk.source = "built-in CMU 131_01 excerpt";
    walk.bvh = standardMotion();
    walk.roles = recogniseJointRoles(walk.bvh);
    walk.end_frame = std::min(walk.bvh.frameCount(),
                              int(std::lround(options.clip_seconds / walk.bvh.frame_time)));
    motions.push_back(std::move(walk));
  }
  for (SuiteMotion& m : composedMotions()) motions.push_back(std::move(m));
  report.data_found = have_mocap && have_rooms && motions.size() > 6;
  if (!have_mocap || !have_rooms)
    report.data_note = fmt::format(
        "{}: {}; the suite runs with {}{}",
        options.data.empty() ? std::string("no data directory") : options.data.string(),
        !have_mocap && !have_rooms ? "no mocap/ (recorded motions) nor utrecht4/ (real rooms)"
        : !have_mocap              ? "no mocap/ (recorded motions)"
                                   : "no utrecht4/ (real rooms)",
        have_mocap ? "the recorded motions" : "the built-in walk and the composed motions",
        have_rooms ? "" : ", and realistic imagery over a uniform grey room");
  if (!report.data_note.empty()) log("note: " + report.data_note);
  if (!options.motions.empty()) {
    std::vector<SuiteMotion> chosen;
    for (const std::string& name : options.motions) {
      auto it = std::find_if(motions.begin(), motions.end(),
                             [&](const SuiteMotion& m) { return m.name == name; });
      if (it == motions.end()) {
        std::string known;
        for (const SuiteMotion& m : motions) known += (known.empty() ? "" : ", ") + m.name;
        throw Error("motion '" + name + "' is not one of the suite's: " + known);
      }
      chosen.push_back(*it);
    }
    motions = std::move(chosen);
  }
  for (const SuiteMotion& m : motions) report.motion_sources.push_back(m.name + ": " + m.source);

  const int count = options.scenes > 0 ? options.scenes : options.quick ? 12 : 112;
  const std::vector<int> levels = {int(motions.size()),
                                   int(std::size(kHeadings)),
                                   int(std::size(kPositions)),
                                   int(std::size(kStatures)),
                                   2,
                                   int(std::size(kVoxelSizes)),
                                   int(std::size(kRigCameras))};
  const std::vector<std::vector<int>> design = coverDesign(levels, count);
  for (const int i : options.only)
    if (i < 0 || i >= count)
      throw Error(fmt::format("scene {} is not in the design's {} scenes (0 to {})", i, count,
                              count - 1));
  std::shared_ptr<GpuContext> gpu = options.gpu;
  for (int i = 0; i < count; ++i) {
    if (!options.only.empty() &&
        std::find(options.only.begin(), options.only.end(), i) == options.only.end())
      continue;
    const std::vector<int>& row = design[i];
    SceneSpec spec;
    spec.index = i;
    spec.motion = motions[row[kMotion]].name;
    spec.heading_deg = kHeadings[row[kHeading]];
    spec.position = kPositions[row[kPosition]];
    spec.stature_m = kStatures[row[kStature]];
    spec.realistic = row[kImagery] == 1;
    spec.voxel_size = kVoxelSizes[row[kVoxels]];
    spec.cameras = kRigCameras[row[kRig]];
    log(fmt::format("scene {}/{}: {}, heading {:g}, at {} m, {:.2f} m tall, {}, {}, {} cameras",
                    i + 1, count, spec.motion, spec.heading_deg, positionName(spec.position),
                    spec.stature_m, spec.realistic ? "realistic" : "perfect",
                    spec.voxel_size == kTwoInch ? "two-inch" : "one-inch", spec.cameras));
    SceneOutcome outcome;
    try {
      outcome = runScene(motions[row[kMotion]], spec, options,
                         spec.realistic && have_rooms ? utrecht : fs::path());
    } catch (const std::exception& e) {
      // A scene that cannot be made or run is part of the measurement, not the end of it.
      outcome.spec = spec;
      outcome.error = e.what();
    }
    if (!outcome.acquired)
      log(fmt::format("  not acquired: {}",
                      outcome.error.empty() ? outcome.refusal : outcome.error));
    report.scenes.push_back(std::move(outcome));
  }
  if (gpu)
    report.device = gpu->device().name;
  else
    report.device = "CPU twins";

  std::vector<const SceneOutcome*> all;
  for (const SceneOutcome& s : report.scenes) all.push_back(&s);
  report.summary = aggregate(all);
  auto by = [&](const char* name, auto level_of) {
    std::map<std::string, std::vector<const SceneOutcome*>> groups;
    std::vector<std::string> order;
    for (const SceneOutcome& s : report.scenes) {
      const std::string level = level_of(s.spec);
      if (!groups.count(level)) order.push_back(level);
      groups[level].push_back(&s);
    }
    std::vector<std::pair<std::string, Aggregate>> levels_out;
    for (const std::string& level : order) levels_out.push_back({level, aggregate(groups[level])});
    report.factors.push_back({name, std::move(levels_out)});
  };
  by(kFactorNames[kMotion], [](const SceneSpec& s) { return s.motion; });
  by(kFactorNames[kHeading], [](const SceneSpec& s) { return fmt::format("{:g}", s.heading_deg); });
  by(kFactorNames[kPosition], [](const SceneSpec& s) { return positionName(s.position); });
  by(kFactorNames[kStature], [](const SceneSpec& s) { return fmt::format("{:.2f}", s.stature_m); });
  by(kFactorNames[kImagery],
     [](const SceneSpec& s) { return std::string(s.realistic ? "realistic" : "perfect"); });
  by(kFactorNames[kVoxels], [](const SceneSpec& s) {
    return std::string(s.voxel_size == kTwoInch ? "two-inch" : "one-inch");
  });
  by(kFactorNames[kRig], [](const SceneSpec& s) { return fmt::format("{} cameras", s.cameras); });
  // Levels in a stable order (headings and statures numerically, as they sort as text
  // only by luck).
  for (auto& [name, levels_out] : report.factors)
    std::stable_sort(levels_out.begin(), levels_out.end(), [&](const auto& a, const auto& b) {
      if (name == "heading" || name == "stature") return std::stod(a.first) < std::stod(b.first);
      return false;
    });
  report.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

}  // namespace hulltrack::accuracy
