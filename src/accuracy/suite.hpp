#pragma once
// The accuracy suite (`hulltrack bench --accuracy`): the yardstick for tracker and
// acquisition changes. A designed cover of synthetic scenes, each a combination of
//   motion    the recorded motions under <data>/mocap (clipped to their walking part) and
//             motions composed on the built-in skeleton (arms raised, crouch, turn in
//             place, kick, jump); without the data, the built-in walk instead
//   heading   the world direction the person faces in the initialisation pose, degrees
//             from +x counter-clockwise (the bench ring's cameras sit at 45 + k 90)
//   position  the middle of the root's path, metres from the rig's focus
//   stature   the standing height the skeleton is scaled to
//   imagery   perfect (uniform grey, no noise) or realistic (noise 4, shadows, real empty
//             room frames of utrecht4 behind the person; grey without the data)
//   voxels    two-inch or one-inch
//   rig       the bench ring (4 cameras) or an 8-camera ring
// is staged with SynthOptions (stature, yaw, floor, offset), rendered in memory, run
// through the Pipeline and compared with its truth over the motion frames (the T-pose hold
// and the blend out of it are not scored). A scene whose body is not acquired counts as
// not acquired, with the refusal, and has no error figures; the suite goes on.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hulltrack/bvh.hpp"
#include "hulltrack/evaluation.hpp"
#include "hulltrack/gpu.hpp"
#include "hulltrack/pipeline.hpp"

namespace hulltrack::accuracy {

// A motion the suite stages: metres, its joint roles, the BVH frames [first, end) used.
struct SuiteMotion {
  std::string name;    // "cmu_131_01", "xia_angry", "crouch", ...
  std::string source;  // the file, or what was composed
  Bvh bvh;
  JointRoles roles;
  int first_frame = 0, end_frame = -1;  // -1: to the end
};

// Motions composed from key poses on the built-in CMU 131 skeleton (standardMotion()),
// 60 Hz, standing in place, 2.5-3 s each: arms_raised, crouch, turn_in_place, kick, jump.
std::vector<SuiteMotion> composedMotions();
// The recorded motions under `mocap` (cmu_131_01_metres.bvh in metres; cmu_131_02.bvh and
// xia/*.bvh in CMU units), each clipped to the `clip_seconds` in which its root travels
// farthest (the whole file when shorter). Files that are absent are left out.
std::vector<SuiteMotion> recordedMotions(const std::filesystem::path& mocap, double clip_seconds);

// A cover of a factorial design: `count` rows, row[f] the level of factor f (0 to
// levels[f] - 1). Built greedily, row by row and factor by factor: each factor takes the
// level seen least so far, ties broken by the fewest pairs with the levels the row already
// has, then by a seeded shuffle. So every level appears count / levels times (give or
// take one) and the pairs of any two factors are as even as that allows. Deterministic,
// and a row does not depend on `count`: a shorter design is a prefix of a longer one.
std::vector<std::vector<int>> coverDesign(const std::vector<int>& levels, int count,
                                          std::uint64_t seed = 1);

// One scene as staged.
struct SceneSpec {
  int index = 0;
  std::string motion;                                  // SuiteMotion::name
  double heading_deg = 0;                              // facing in the initialisation pose
  // m from the rig's focus; nearer it where the body would leave the capture volume
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double stature_m = 0;
  bool realistic = false;
  double voxel_size = kTwoInch;
  int cameras = 4;
};

// How every scene is rendered besides its spec (frame rate, seconds of T-pose hold and of the
// blend into the motion), the same for all so that scenes differ only in their factors; the
// body stands on the floor and the noise seed follows the scene's index.
inline constexpr double kSceneFps = 30, kSceneHoldSeconds = 0.5, kSceneBlendSeconds = 0.3;
// With AccuracyOptions::faults: the motion frames (after the hold and blend) that get a
// blank frame, a frame of noise and a stale camera 0, and how stale it is.
inline constexpr int kFaultFrames[3] = {10, 20, 30};
inline constexpr int kFaultLag = 10;

struct SceneOutcome {
  SceneSpec spec;
  double yaw_deg = 0;  // the turn that gave the heading (SynthOptions::yaw)
  int first_bvh_frame = 0, end_bvh_frame = -1;        // the motion's clip
  Eigen::Vector3d facing = Eigen::Vector3d::UnitX();  // the truth's, reported (no hint given)
  std::vector<std::string> staging;                   // stagingWarnings against the capture volume
  // Where the motion was staged: the spec's position, or nearer the focus where the body
  // would otherwise leave the capture volume (runScene).
  Eigen::Vector2d position_used = Eigen::Vector2d::Zero();
  std::vector<std::pair<int, std::string>> faults;    // frame and fault injected (--faults)
  int frames = 0;                                     // rendered
  bool acquired = false;
  int acquisition_frame = -1;
  std::string refusal;  // the acquisition's commonest refusal when not acquired
  std::string error;    // what stopped the run early ("" when nothing did)
  double model_stature_m = 0;
  Evaluation evaluation;      // motion frames; frames = 0 when not acquired
  double seconds = 0;         // all of it: staging, rendering, background, pipeline
  double render_seconds = 0;  // of which rendering the frames (the pipeline's reading)
};

struct AccuracyOptions {
  bool quick = false;
  int scenes = 0;  // 0: 12 with quick, else 112
  // Only these motions (names), or all when empty; an unknown name is an error.
  std::vector<std::string> motions;
  // Only these scenes of the design (the table's # column), or all when empty; a number
  // past the design's end is an error.
  std::vector<int> only;
  std::filesystem::path data;       // ../shared/data: mocap/ and utrecht4/; may be absent
  double clip_seconds = 2.0;        // of recorded motion after the T-pose hold and blend
  // Inject faults into every scene (kFaultFrames): a blank frame, a frame of noise, camera
  // 0's frame from kFaultLag frames before; the figures then say how tracking survives.
  bool faults = false;
  PipelineOptions pipeline;         // solver and flags; voxel size, volume and facing per scene
  std::shared_ptr<GpuContext> gpu;  // null: the CPU twins
  // Called before each scene ("scene 3/12: crouch ...") and with notes (data absent).
  std::function<void(const std::string&)> log;
};

// What the summary and each factor level report, over a set of scenes.
struct Aggregate {
  int scenes = 0, acquired = 0;
  double mean_m = 0, median_m = 0, worst_m = 0;  // of the acquired scenes' mean errors
  int worst_scene = -1;
  std::array<double, kJointCount> joint_mean_m{};  // per joint, mean over acquired scenes
  int frames = 0, lost_frames = 0;                 // scored frames, frames with mean > 10 cm
};
Aggregate aggregate(const std::vector<const SceneOutcome*>& scenes);

struct AccuracyReport {
  bool quick = false;
  bool faults = false;      // AccuracyOptions::faults
  bool data_found = false;  // recorded motions and real backgrounds were used
  std::string data_note;    // what was missing, when not
  std::string solver;       // "lm" or "force"
  std::string device;
  std::vector<std::string> motion_sources;  // "name: source"
  Eigen::Vector3d volume_min, volume_max;
  std::vector<SceneOutcome> scenes;
  Aggregate summary;
  // Per factor ("motion", "heading", ...) and level (its name): the aggregate.
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, Aggregate>>>> factors;
  double wall_seconds = 0;
};

// Runs the suite. Throws hulltrack::Error for bad options (an unknown motion name); a
// scene that fails is recorded and the suite goes on.
AccuracyReport runAccuracySuite(const AccuracyOptions& options);

// Outputs: the printed table (per scene, summary, per factor level), JSON (everything),
// Markdown (the summary, factor and scene tables) and the error distribution plot (PNG:
// the cumulative share of scored frames and of scenes under each mean joint error).
std::string formatAccuracyTable(const AccuracyReport& report);
nlohmann::json accuracyJson(const AccuracyReport& report);
std::string accuracyMarkdown(const AccuracyReport& report);
void writeAccuracyPlot(const AccuracyReport& report, const std::filesystem::path& png);

}  // namespace hulltrack::accuracy
