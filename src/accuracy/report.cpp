// The accuracy suite's outputs: printed tables, JSON, Markdown and the distribution plot.
#include <fmt/core.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "accuracy/suite.hpp"

namespace hulltrack::accuracy {
namespace {

std::string cm(double m) { return fmt::format("{:.2f}", 100 * m); }

std::string voxelName(double v) { return v == kTwoInch ? "2in" : v == kOneInch ? "1in" : "?"; }

// The largest frame mean of a scene's evaluation, metres (0 without frames).
double worstFrame(const Evaluation& e) {
  double w = 0;
  for (double m : e.frame_mean_m) w = std::max(w, m);
  return w;
}

// The scene's note: the refusal or error when not acquired, else the staging warnings in
// short.
std::string note(const SceneOutcome& s) {
  if (!s.error.empty()) return "error: " + s.error;
  const std::string moved =
      s.position_used == s.spec.position
          ? std::string()
          : fmt::format("staged at {:g},{:g} to stay in the volume", s.position_used.x() + 0.0,
                        s.position_used.y() + 0.0);
  if (!s.acquired) return (moved.empty() ? "" : moved + "; ") + "refused: " + s.refusal;
  if (s.staging.empty()) return moved;
  bool volume = false;
  int views = 0;
  for (const std::string& w : s.staging) {
    if (w.find("capture volume") != std::string::npos) {
      volume = true;
    } else {
      ++views;
    }
  }
  std::string out = moved.empty() ? "" : moved;
  if (volume) out += (out.empty() ? "" : "; ") + std::string("leaves the volume");
  if (views > 0)
    out += fmt::format("{}leaves {} camera view{}", out.empty() ? "" : "; ", views,
                       views > 1 ? "s" : "");
  return out;
}

std::string acquiredText(const Aggregate& a) { return fmt::format("{}/{}", a.acquired, a.scenes); }

nlohmann::json aggregateJson(const Aggregate& a) {
  nlohmann::json joints;
  for (int j = 0; j < kJointCount; ++j) joints[std::string(kJointNames[j])] = a.joint_mean_m[j];
  return {{"scenes", a.scenes},
          {"acquired", a.acquired},
          {"acquired_share", a.scenes > 0 ? double(a.acquired) / a.scenes : 0.0},
          {"mean_m", a.acquired ? nlohmann::json(a.mean_m) : nlohmann::json()},
          {"median_m", a.acquired ? nlohmann::json(a.median_m) : nlohmann::json()},
          {"worst_m", a.acquired ? nlohmann::json(a.worst_m) : nlohmann::json()},
          {"worst_scene", a.worst_scene >= 0 ? nlohmann::json(a.worst_scene) : nlohmann::json()},
          {"joint_mean_m", a.acquired ? joints : nlohmann::json()},
          {"frames", a.frames},
          {"lost_frames", a.lost_frames}};
}

}  // namespace

std::string formatAccuracyTable(const AccuracyReport& r) {
  std::string out;
  out += fmt::format(
      "Accuracy suite{}: {} scenes, solver {}, device {}; capture volume "
      "[{:g},{:g}]x[{:g},{:g}]x[{:g},{:g}] m; errors over the motion frames, Table-1 joints, cm\n",
      r.quick ? " (quick)" : "", r.scenes.size(), r.solver, r.device, r.volume_min.x(),
      r.volume_max.x(), r.volume_min.y(), r.volume_max.y(), r.volume_min.z(), r.volume_max.z());
  if (!r.data_note.empty()) out += "note: " + r.data_note + "\n";
  if (r.faults)
    out += fmt::format(
        "faults injected at motion frames {}, {} and {}: a blank frame, a frame of noise, "
        "camera 0's frame from {} frames before\n",
        kFaultFrames[0], kFaultFrames[1], kFaultFrames[2], kFaultLag);
  out +=
      fmt::format("{:>3} {:<14} {:>5} {:>9} {:>5} {:<9} {:>3} {:>4} {:>5} {:>6} {:>6} {:>7} {}\n",
                  "#", "motion", "head", "position", "tall", "imagery", "vox", "cams", "acq",
                  "mean", "worst", "lost", "note");
  for (const SceneOutcome& s : r.scenes) {
    const SceneSpec& p = s.spec;
    const bool scored = s.acquired && s.evaluation.frames > 0;
    out += fmt::format(
        "{:>3} {:<14} {:>5g} {:>9} {:>5.2f} {:<9} {:>3} {:>4} {:>5} {:>6} {:>6} {:>7} {}\n",
        p.index, p.motion, p.heading_deg, fmt::format("{:g},{:g}", p.position.x(), p.position.y()),
        p.stature_m, p.realistic ? "realistic" : "perfect", voxelName(p.voxel_size), p.cameras,
        s.acquired ? fmt::format("{}", s.acquisition_frame) : std::string("no"),
        scored ? cm(s.evaluation.mean_m) : "-", scored ? cm(worstFrame(s.evaluation)) : "-",
        scored ? fmt::format("{}/{}", s.evaluation.lost_frames, s.evaluation.frames) : "-",
        note(s));
  }
  const Aggregate& a = r.summary;
  out += fmt::format("\nacquired: {} of {} scenes ({:.0f} %)\n", a.acquired, a.scenes,
                     a.scenes ? 100.0 * a.acquired / a.scenes : 0.0);
  if (a.acquired > 0) {
    out += fmt::format(
        "scene mean joint error over the acquired scenes: mean {} cm, median {} cm, worst {} cm "
        "(scene {})\n",
        cm(a.mean_m), cm(a.median_m), cm(a.worst_m), a.worst_scene);
    out += "per joint, mean over the acquired scenes (cm):";
    for (int j = 0; j < kJointCount; ++j)
      out +=
          fmt::format("{} {} {}", j % 5 == 0 ? "\n " : ",", kJointLabels[j], cm(a.joint_mean_m[j]));
    out += fmt::format("\nlost frames (frame mean > 10 cm): {} of {}\n", a.lost_frames, a.frames);
  }
  out += fmt::format("\n{:<10} {:<16} {:>7} {:>6} {:>6} {:>6} {:>9}\n", "factor", "level", "acq",
                     "mean", "median", "worst", "lost");
  for (const auto& [factor, levels] : r.factors)
    for (const auto& [level, g] : levels)
      out += fmt::format("{:<10} {:<16} {:>7} {:>6} {:>6} {:>6} {:>9}\n", factor, level,
                         acquiredText(g), g.acquired ? cm(g.mean_m) : "-",
                         g.acquired ? cm(g.median_m) : "-", g.acquired ? cm(g.worst_m) : "-",
                         fmt::format("{}/{}", g.lost_frames, g.frames));
  out += fmt::format("wall time {:.0f} s\n", r.wall_seconds);
  return out;
}

nlohmann::json accuracyJson(const AccuracyReport& r) {
  nlohmann::json j;
  j["hulltrack_accuracy"] = 1;
  j["quick"] = r.quick;
  j["faults"] = r.faults;
  j["solver"] = r.solver;
  j["device"] = r.device;
  j["data_found"] = r.data_found;
  j["data_note"] = r.data_note;
  j["motions"] = r.motion_sources;
  j["volume_min"] = {r.volume_min.x(), r.volume_min.y(), r.volume_min.z()};
  j["volume_max"] = {r.volume_max.x(), r.volume_max.y(), r.volume_max.z()};
  j["lost_threshold_m"] = 0.10;
  j["wall_seconds"] = r.wall_seconds;
  j["summary"] = aggregateJson(r.summary);
  for (const auto& [factor, levels] : r.factors)
    for (const auto& [level, g] : levels) {
      nlohmann::json row = aggregateJson(g);
      row["level"] = level;
      j["factors"][factor].push_back(row);
    }
  for (const SceneOutcome& s : r.scenes) {
    const SceneSpec& p = s.spec;
    nlohmann::json scene = {{"index", p.index},
                            {"motion", p.motion},
                            {"heading_deg", p.heading_deg},
                            {"position_m", {p.position.x(), p.position.y()}},
                            {"stature_m", p.stature_m},
                            {"imagery", p.realistic ? "realistic" : "perfect"},
                            {"voxel_size_m", p.voxel_size},
                            {"cameras", p.cameras},
                            {"yaw_deg", s.yaw_deg},
                            {"seed", 1 + p.index},
                            {"bvh_frames", {s.first_bvh_frame, s.end_bvh_frame}},
                            {"facing", {s.facing.x(), s.facing.y(), s.facing.z()}},
                            {"frames", s.frames},
                            {"staging_warnings", s.staging},
                            {"position_used_m", {s.position_used.x(), s.position_used.y()}},
                            {"faults", s.faults},
                            {"acquired", s.acquired},
                            {"acquisition_frame", s.acquisition_frame},
                            {"refusal", s.refusal},
                            {"error", s.error},
                            {"seconds", s.seconds},
                            {"render_seconds", s.render_seconds}};
    if (s.acquired) {
      const Evaluation& e = s.evaluation;
      scene["model_stature_m"] = s.model_stature_m;
      nlohmann::json joints;
      for (int k = 0; k < kJointCount; ++k)
        joints[std::string(kJointNames[k])] = {{"mean_m", e.joints[k].mean_m},
                                               {"std_m", e.joints[k].std_m},
                                               {"max_m", e.joints[k].max_m},
                                               {"frames", e.joints[k].frames}};
      scene["evaluation"] = {{"mean_m", e.mean_m},           {"worst_frame_m", worstFrame(e)},
                             {"frames", e.frames},           {"missing_frames", e.missing_frames},
                             {"lost_frames", e.lost_frames}, {"joints", joints},
                             {"frame_index", e.frame_index}, {"frame_mean_m", e.frame_mean_m}};
    }
    j["scenes"].push_back(scene);
  }
  return j;
}

std::string accuracyMarkdown(const AccuracyReport& r) {
  std::string out;
  const Aggregate& a = r.summary;
  out += fmt::format(
      "{} scenes{}, solver `{}`, {}; wall time {:.0f} s. Errors: Table-1 joints over the "
      "motion frames (the T-pose hold and blend not scored), cm.\n\n",
      r.scenes.size(), r.quick ? " (`--quick`)" : "", r.solver, r.device, r.wall_seconds);
  if (!r.data_note.empty()) out += "Note: " + r.data_note + "\n\n";
  out += "| acquired | mean | median | worst | lost frames (> 10 cm) |\n|---|---|---|---|---|\n";
  out += fmt::format("| {}/{} ({:.0f} %) | {} | {} | {} (scene {}) | {}/{} |\n\n", a.acquired,
                     a.scenes, a.scenes ? 100.0 * a.acquired / a.scenes : 0.0,
                     a.acquired ? cm(a.mean_m) : "-", a.acquired ? cm(a.median_m) : "-",
                     a.acquired ? cm(a.worst_m) : "-", a.worst_scene, a.lost_frames, a.frames);
  out += "| joint |";
  std::string rule = "|---|", values = "| mean (cm) |";
  for (int j = 0; j < kTableOneJointCount; ++j) {
    out += fmt::format(" {} |", kJointLabels[j]);
    rule += "---|";
    values += fmt::format(" {} |", a.acquired ? cm(a.joint_mean_m[j]) : "-");
  }
  out += "\n" + rule + "\n" + values + "\n\n";
  out +=
      "| factor | level | acquired | mean | median | worst | lost "
      "|\n|---|---|---|---|---|---|---|\n";
  for (const auto& [factor, levels] : r.factors)
    for (const auto& [level, g] : levels)
      out +=
          fmt::format("| {} | {} | {} | {} | {} | {} | {}/{} |\n", factor, level, acquiredText(g),
                      g.acquired ? cm(g.mean_m) : "-", g.acquired ? cm(g.median_m) : "-",
                      g.acquired ? cm(g.worst_m) : "-", g.lost_frames, g.frames);
  out += "\n<details><summary>Scenes</summary>\n\n";
  out +=
      "| # | motion | heading | position (m) | stature (m) | imagery | voxels | cameras | "
      "acquired at | mean | worst frame | lost | note |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const SceneOutcome& s : r.scenes) {
    const SceneSpec& p = s.spec;
    const bool scored = s.acquired && s.evaluation.frames > 0;
    std::string n = note(s);
    std::replace(n.begin(), n.end(), '|', '/');
    out += fmt::format(
        "| {} | {} | {:g} | {:g},{:g} | {:.2f} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
        p.index, p.motion, p.heading_deg, p.position.x(), p.position.y(), p.stature_m,
        p.realistic ? "realistic" : "perfect", voxelName(p.voxel_size), p.cameras,
        s.acquired ? fmt::format("{}", s.acquisition_frame) : "no",
        scored ? cm(s.evaluation.mean_m) : "-", scored ? cm(worstFrame(s.evaluation)) : "-",
        scored ? fmt::format("{}/{}", s.evaluation.lost_frames, s.evaluation.frames) : "-", n);
  }
  out += "\n</details>\n";
  return out;
}

void writeAccuracyPlot(const AccuracyReport& r, const std::filesystem::path& png) {
  std::vector<double> frames, scenes;
  for (const SceneOutcome& s : r.scenes) {
    if (!s.acquired || s.evaluation.frames == 0) continue;
    scenes.push_back(s.evaluation.mean_m);
    frames.insert(frames.end(), s.evaluation.frame_mean_m.begin(), s.evaluation.frame_mean_m.end());
  }
  writeErrorDistributionPlot({{"frames", frames}, {"scene means", scenes}},
                             fmt::format("Accuracy suite, solver {}: {} of {} scenes acquired",
                                         r.solver, r.summary.acquired, r.summary.scenes),
                             0.10, png);
}

}  // namespace hulltrack::accuracy
