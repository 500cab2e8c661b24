#pragma once
// Joint files (ground truth and tracking results share one format) and their comparison
// in the manner of the paper's Table 1 and Figures 6-8.
//
// Joint file, JSON (README "Joint files"):
//   {
//     "hulltrack_joints": 1,
//     "units": "metres", "frame": "world", "fps": 30,
//     "joints": ["right_shoulder", ..., "head"],       // joints.hpp names, this order
//     "extra_joints": ["Hips", "LHipJoint", ...],       // optional (truth: every BVH joint)
//     "frames": [
//       {"index": 0, "time": 0.0, "phase": "tpose",     // phase optional
//        "joints": [[x, y, z], ...],                    // one per name; null = not tracked
//        "extra_joints": [[x, y, z], ...]},             // optional
//       ...]
//   }
// Joint file, CSV: a header line, one line per frame:
//   frame,time,right_shoulder_x,right_shoulder_y,right_shoulder_z,...,head_z[,<extra>_x,...]
// Empty or "nan" fields mark a joint not tracked in that frame. Readers find the columns by
// name, so columns may come in any order. Every joint above must be in a file (JSON:
// once in "joints"; CSV: its _x, _y and _z); a name that is no joint, a joint listed
// twice, a CSV column that is not frame, time, phase or one of an (extra) joint's three
// coordinates, is refused, naming it.
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hulltrack/joints.hpp"

namespace hulltrack {

struct JointFrame {
  int index = 0;      // output frame number (matches a dataset's image numbers)
  double time = 0;    // seconds
  std::string phase;  // "tpose", "blend", "motion" in a truth file; may be empty
  std::array<std::optional<Eigen::Vector3d>, kJointCount> joints;  // world metres
  std::vector<Eigen::Vector3d> extra_joints;  // one per JointTrack::extra_joint_names
  // The cameras that had no frame (a run's frame tracked without them; JSON only, as
  // "missing_cameras"); empty when every camera had it.
  std::vector<std::string> missing_cameras;
};

struct JointTrack {
  double fps = 30;
  // False when a file did not say its rate (JSON without "fps", CSV without two "time"s):
  // `fps` is then the default, and evaluateJoints does not compare it.
  bool fps_known = true;
  std::vector<std::string> extra_joint_names;
  std::vector<JointFrame> frames;  // increasing index
};

// Reads a joint file, .json or .csv by extension. Errors name the file and the place.
JointTrack readJointFile(const std::filesystem::path& path);
// Writes a joint file, .json or .csv by extension.
void writeJointFile(const JointTrack& track, const std::filesystem::path& path);
// The truth of a dataset: `path` is a joint file, a manifest, or a dataset directory
// holding manifest.json; the manifest's "truth" names the joint file.
JointTrack readTruth(const std::filesystem::path& path);

// Error statistics of one joint over frames: Euclidean distance to the truth, metres.
struct JointErrorStats {
  int frames = 0;  // frames where both result and truth have the joint
  double mean_m = 0, std_m = 0, max_m = 0;
};

struct Evaluation {
  std::array<JointErrorStats, kJointCount> joints;
  // Mean over the twelve Table-1 joints of their mean errors (the paper's "average").
  double mean_m = 0;
  int frames = 0;          // truth frames compared (those with a result frame)
  int missing_frames = 0;  // truth frames without a result frame
  int lost_frames = 0;     // frames whose mean Table-1 joint error exceeds lost_threshold_m
  double lost_threshold_m = 0.10;
  // Per compared frame: index, time and the mean error over its Table-1 joints.
  std::vector<int> frame_index;
  std::vector<double> frame_time;
  std::vector<double> frame_mean_m;
  // Per compared frame and joint (joints.hpp order): error, NaN where not tracked.
  std::vector<std::array<double, kJointCount>> frame_joint_m;
};

struct EvaluationOptions {
  double lost_threshold_m = 0.10;
  // Frames before this truth phase are not compared (the initialisation pose is part of
  // the truth so that a tracker may report it, but it is not part of the motion).
  bool motion_only = false;
};

// Compares a result with the truth, frame by frame by index. Throws hulltrack::Error when
// both give their frame rate and the rates differ (index k would be another moment), or
// when no frame matches.
Evaluation evaluateJoints(const JointTrack& result, const JointTrack& truth,
                          const EvaluationOptions& options = {});
// The table of the paper's Table 1 style, as printable text.
std::string formatEvaluationTable(const Evaluation& evaluation);
// eval.json (per joint mean_m, std_m, max_m, frames; overall mean_m, frames, lost_frames, ...).
void writeEvaluationJson(const Evaluation& evaluation, const std::filesystem::path& path);

// Plots (PNG, OpenCV drawing) in `directory`:
//   error_per_joint.png  error over time of every Table-1 joint (paper Figure 8 style)
//   error_mean.png       error averaged over the Table-1 joints (paper Figure 7)
//   coordinate_<joint>_<axis>.png  one coordinate of one joint, result against truth
//                                  (paper Figure 6)
// Returns the files written.
std::vector<std::filesystem::path> writeEvaluationPlots(const Evaluation& evaluation,
                                                        const JointTrack& result,
                                                        const JointTrack& truth, Joint joint,
                                                        int axis,
                                                        const std::filesystem::path& directory);

// The distribution of errors as cumulative curves (PNG): for each named sample set, the
// share (%) of its values at or below each error (cm), with the lost threshold marked.
// Sets without values are left out of the plot. Throws when the file cannot be written.
void writeErrorDistributionPlot(
    const std::vector<std::pair<std::string, std::vector<double>>>& samples_m,
    const std::string& title, double lost_threshold_m, const std::filesystem::path& file);

}  // namespace hulltrack
