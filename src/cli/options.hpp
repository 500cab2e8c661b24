#pragma once
// Option parsing shared by several subcommands.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

namespace hulltrack {
struct Rig;
struct StageTimes;
struct SynthOptions;
struct TrackerOptions;
}  // namespace hulltrack

namespace hulltrack::cli {

// The help of --no-overlap (hulltrack run and bench: PipelineOptions::overlap_tracking).
inline constexpr const char* kNoOverlapHelp =
    "Track each frame before sensing the next (default: tracking runs on a second thread "
    "beside the next frame's sensor; the results are the same)";

// The help of --no-coverage (hulltrack run and bench: TrackerOptions' silhouette coverage).
inline constexpr const char* kNoCoverageHelp =
    "Track on the voxels alone, without asking the model to cover each camera's image of the "
    "hull (faster; an arm may bend in the wrong plane)";

// The help of --follow-margin (hulltrack run and bench: SensorOptions::follow_margin).
inline constexpr const char* kFollowMarginHelp =
    "Between the background model's update frames, classify only the pixels within reach "
    "of the last frame's silhouettes, for a person moving up to this many metres a frame "
    "(0.15 m is 4.5 m/s at 30 fps, a walking foot's swing: raise it for fast motion; 0: every "
    "frame classifies the whole image of the volume)";

// The help of --update-interval (hulltrack run and bench: BackgroundOptions::
// update_interval, which also sets how soon the sensor looks beyond the followed
// silhouettes).
inline constexpr const char* kUpdateIntervalHelp =
    "Update the background model on every N-th frame only, by N times the learning rate, and "
    "classify the whole image of the volume there, so that a person walking in is found "
    "within N frames (between them the sensor follows the silhouettes; 1 updates every frame)";

// What --no-coverage does: the tracker's silhouette coverage weights set to 0.
void turnOffCoverage(TrackerOptions& tracker);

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

}  // namespace hulltrack::cli
