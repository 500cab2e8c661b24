// Ground-truth comparison: per-joint error statistics (the paper's Table 1), eval.json.
#include "hulltrack/evaluation.hpp"

#include <fmt/core.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "hulltrack/error.hpp"

namespace hulltrack {

Evaluation evaluateJoints(const JointTrack& result, const JointTrack& truth,
                          const EvaluationOptions& options) {
  if (!(options.lost_threshold_m > 0)) throw Error("eval: the lost threshold must be positive");
  if (result.fps_known && truth.fps_known &&
      !(std::abs(result.fps - truth.fps) <= 1e-3 * std::max(result.fps, truth.fps)))
    throw Error(fmt::format(
        "eval: the result is at {:g} fps and the truth at {:g} fps; frames are matched by "
        "index, so both must be at one rate",
        result.fps, truth.fps));
  Evaluation e;
  e.lost_threshold_m = options.lost_threshold_m;
  std::map<int, const JointFrame*> by_index;
  for (const JointFrame& f : result.frames) by_index[f.index] = &f;

  // Sums for mean and standard deviation (population, as over all frames of a sequence).
  std::array<double, kJointCount> sum{}, sum_sq{};
  for (const JointFrame& t : truth.frames) {
    if (options.motion_only && !t.phase.empty() && t.phase != "motion") continue;
    const auto found = by_index.find(t.index);
    if (found == by_index.end()) {
      ++e.missing_frames;
      continue;
    }
    const JointFrame& r = *found->second;
    std::array<double, kJointCount> errors;
    double frame_sum = 0;
    int frame_count = 0;
    for (int j = 0; j < kJointCount; ++j) {
      errors[j] = std::numeric_limits<double>::quiet_NaN();
      if (!t.joints[j] || !r.joints[j]) continue;
      const double d = (*r.joints[j] - *t.joints[j]).norm();
      errors[j] = d;
      JointErrorStats& s = e.joints[j];
      ++s.frames;
      sum[j] += d;
      sum_sq[j] += d * d;
      s.max_m = std::max(s.max_m, d);
      if (j < kTableOneJointCount) frame_sum += d, ++frame_count;
    }
    const double frame_mean =
        frame_count ? frame_sum / frame_count : std::numeric_limits<double>::quiet_NaN();
    // A frame whose result lacks every Table-1 joint is lost as well.
    if (!(frame_mean <= e.lost_threshold_m)) ++e.lost_frames;
    ++e.frames;
    e.frame_index.push_back(t.index);
    e.frame_time.push_back(t.time);
    e.frame_mean_m.push_back(frame_mean);
    e.frame_joint_m.push_back(errors);
  }
  double mean_sum = 0;
  int mean_count = 0;
  for (int j = 0; j < kJointCount; ++j) {
    JointErrorStats& s = e.joints[j];
    if (s.frames == 0) continue;
    s.mean_m = sum[j] / s.frames;
    s.std_m = std::sqrt(std::max(0.0, sum_sq[j] / s.frames - s.mean_m * s.mean_m));
    if (j < kTableOneJointCount) mean_sum += s.mean_m, ++mean_count;
  }
  if (e.frames == 0)
    throw Error(
        fmt::format("eval: no frame of the result matches a truth frame ({} result "
                    "frames, {} truth frames; frames are matched by \"index\")",
                    result.frames.size(), truth.frames.size()));
  e.mean_m = mean_count ? mean_sum / mean_count : std::numeric_limits<double>::quiet_NaN();
  return e;
}

std::string formatEvaluationTable(const Evaluation& e) {
  std::string out = fmt::format("{:<16}{:>10}{:>10}{:>10}{:>8}\n", "joint", "mean (m)", "std (m)",
                                "max (m)", "frames");
  auto row = [&](int j) {
    const JointErrorStats& s = e.joints[j];
    if (s.frames == 0)
      return fmt::format("{:<16}{:>10}{:>10}{:>10}{:>8}\n", kJointLabels[j], "-", "-", "-", 0);
    return fmt::format("{:<16}{:>10.4f}{:>10.4f}{:>10.4f}{:>8}\n", kJointLabels[j], s.mean_m,
                       s.std_m, s.max_m, s.frames);
  };
  for (int j = 0; j < kTableOneJointCount; ++j) out += row(j);
  out += fmt::format("{:<16}{:>10.4f}\n", "Mean (Table 1)", e.mean_m);
  out += "-- not in the paper's table:\n";
  for (int j = kTableOneJointCount; j < kJointCount; ++j) out += row(j);
  out += fmt::format("frames {}, lost {} (mean error > {:.2f} m), without a result {}\n", e.frames,
                     e.lost_frames, e.lost_threshold_m, e.missing_frames);
  return out;
}

void writeEvaluationJson(const Evaluation& e, const std::filesystem::path& path) {
  using nlohmann::json;
  auto number = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j;
  j["units"] = "metres";
  j["mean_m"] = number(e.mean_m);
  j["frames"] = e.frames;
  j["lost_frames"] = e.lost_frames;
  j["lost_threshold_m"] = e.lost_threshold_m;
  j["missing_frames"] = e.missing_frames;
  j["mean_over"] = json::array();
  for (int k = 0; k < kTableOneJointCount; ++k)
    j["mean_over"].push_back(std::string(kJointNames[k]));
  for (int k = 0; k < kJointCount; ++k) {
    const JointErrorStats& s = e.joints[k];
    j["joints"][std::string(kJointNames[k])] = {{"mean_m", number(s.frames ? s.mean_m : NAN)},
                                                {"std_m", number(s.frames ? s.std_m : NAN)},
                                                {"max_m", number(s.frames ? s.max_m : NAN)},
                                                {"frames", s.frames}};
  }
  json per_frame = json::array();
  for (std::size_t f = 0; f < e.frame_index.size(); ++f)
    per_frame.push_back({{"index", e.frame_index[f]}, {"mean_m", number(e.frame_mean_m[f])}});
  j["per_frame"] = per_frame;
  if (!path.parent_path().empty()) std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path);
  if (!out) throw Error(path.string() + ": cannot be written");
  out << j.dump(2) << "\n";
}

}  // namespace hulltrack
