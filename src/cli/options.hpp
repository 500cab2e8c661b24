#pragma once
// Option parsing shared by several subcommands.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

#include "hulltrack/tracker.hpp"

namespace CLI {
class App;
}
namespace hulltrack {
struct Bvh;
struct JointRoles;
struct PipelineOptions;
struct Rig;
struct StageTimes;
struct SynthOptions;
}  // namespace hulltrack

namespace hulltrack::cli {

// The pipeline's options that hulltrack run and bench both take, as parsed.
struct PipelineFlags {
  bool no_overlap = false;   // --no-overlap: PipelineOptions::overlap_tracking off
  bool no_coverage = false;  // --no-coverage: the silhouette coverage weights at 0
  double follow_margin;      // --follow-margin: SensorOptions::follow_margin
  int update_interval;       // --update-interval: BackgroundOptions::update_interval
  double implausible_ratio;  // --implausible-ratio: TrackerOptions::implausibleVoxelRatio
  PipelineFlags();           // the library's defaults
};
// Adds --no-overlap, --no-coverage, --follow-margin, --update-interval and
// --implausible-ratio to `cmd`.
void addPipelineFlags(CLI::App& cmd, PipelineFlags& flags);
// The flags into `options`.
void applyPipelineFlags(const PipelineFlags& flags, PipelineOptions& options);
// The flags that report.json and the bench JSON record (follow_margin_m, update_interval,
// implausible_ratio).
void recordPipelineFlags(const PipelineFlags& flags, nlohmann::json& report);

// --solver of run and bench --accuracy: "force" (force dynamics over the whole body, the
// default), "lm" (Levenberg-Marquardt) or "paper" (the paper's force dynamics as written).
TrackerOptions::Solver parseSolver(const std::string& text);
// Checks of a numeric option's text for CLI11 (->check), whose message CLI11 prefixes with
// the flag: a finite number in the range, else "must be >= 0, got -1" (never the type's
// limits). For an integer option CLI11's conversion then refuses a fraction.
CLI::Validator atLeast(double lo);               // [lo, inf)
CLI::Validator above(double lo);                 // (lo, inf)
CLI::Validator between(double lo, double hi);    // [lo, hi]
CLI::Validator aboveUpTo(double lo, double hi);  // (lo, hi]

// "two-inch" | "2in" | "one-inch" | "1in" | "half-inch" | "0.5in" | metres ("0.03").
double parseVoxelSize(const std::string& text);
// "x0,y0,z0,x1,y1,z1" in metres.
std::pair<Eigen::Vector3d, Eigen::Vector3d> parseBox(const std::string& text);
// "A:B" (B exclusive; either side may be empty: ":B", "A:") or a single frame "N".
std::pair<int, int> parseFrameRange(const std::string& text, int count);
// --image-scale of run and bench: "auto" (kAutoImageScale), "1", "2" or "4".
int parseImageScale(const std::string& text);

// "auto" or the number, for reports of what was asked.
std::string imageScaleName(int scale);
// Name of a voxel size for reports: "two-inch", "one-inch", "half-inch" or "0.030 m".
std::string voxelSizeName(double metres);
// A synthetic scene's background, --background SPEC of synth and run: "grey", "black",
// "white", "R,G,B" (0-255), or a frame source path with "{camera}" standing for each
// camera's name (real empty-scene frames).
void applySceneBackground(const std::string& spec, const Rig& rig, SynthOptions& options);
// Milliseconds per frame per stage as report.json and the bench JSON write them.
nlohmann::json stageJson(const StageTimes& per_frame);

// How to read a BVH motion given on the command line (synth --motion, run --motion).
struct MotionFlags {
  double bvh_scale = 0;      // --bvh-scale: metres per file unit; 0 = guess (guessBvhUnits)
  std::string bvh_up = "y";  // --bvh-up: the file's up axis, y or z
};
// Adds --bvh-scale and --bvh-up to `cmd`.
void addMotionFlags(CLI::App& cmd, MotionFlags& flags);
// Reads the BVH at `path` into metres and Y-up axes, and its joint roles: from the mapping
// file `joint_map` when not empty, else recognised by name. Prints the units it read the
// file in and why ("units: centimetres (guessed from ...); --bvh-scale overrides").
// Throws hulltrack::Error for a bad file or flag.
Bvh readMotion(const std::string& path, const MotionFlags& flags, const std::string& joint_map,
               JointRoles& roles);

}  // namespace hulltrack::cli
