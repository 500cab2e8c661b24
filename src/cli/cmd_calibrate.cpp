// `hulltrack calibrate intrinsics | extrinsics | convert`: camera calibration from board
// videos or image folders, and conversion between calibration file formats.
#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/output.hpp"
#include "cli/progress.hpp"
#include "hulltrack/calibration.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/rig.hpp"

namespace hulltrack::cli {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// "CAM=VALUE" -> {CAM, VALUE}.
std::pair<std::string, std::string> splitAssignment(const std::string& text,
                                                    const std::string& option) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw Error(fmt::format("{} '{}': expected CAMERA=VALUE", option, text));
  return {text.substr(0, eq), text.substr(eq + 1)};
}

BoardOutline parseOutline(const std::string& camera, const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::logic_error&) {
      throw Error(fmt::format("--corners {}: '{}' is not a number", camera, item));
    }
  }
  if (v.size() != 8)
    throw Error(fmt::format("--corners {}: expected 8 numbers x1,y1,...,x4,y4 (pixels), got {}",
                            camera, v.size()));
  BoardOutline outline;
  for (int k = 0; k < 4; ++k) outline[k] = {v[2 * k], v[2 * k + 1]};
  return outline;
}

double tomlUnits(const std::string& units) {
  if (units == "m") return 1.0;
  if (units == "mm") return 1e-3;
  throw Error("--toml-units must be m or mm, got '" + units + "'");
}

void addIntrinsics(CLI::App& parent) {
  auto* cmd = parent.add_subcommand(
      "intrinsics", "Intrinsics and 5-coefficient distortion of one camera from board views");
  struct Args {
    std::string board, input, out, name = "camera";
    int step = 0, max_views = 40, min_views = 6;
    double max_rms = 1.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--board", a->board,
                  "chess:COLSxROWS:SQUARE_M (inner corners) or "
                  "charuco:COLSxROWS:SQUARE_M:MARKER_M[:DICT] (squares); sizes in metres")
      ->required();
  cmd->add_option("--input", a->input, "Video file, image folder or printf image pattern")
      ->required();
  cmd->add_option("--out", a->out, "Camera file to write (OpenCV calibration-sample layout)")
      ->required();
  cmd->add_option("--name", a->name, "Camera name")->capture_default_str();
  cmd->add_option("--step", a->step, "Examine every n-th frame (0: about 150 frames in all)")
      ->check(atLeast(0))
      ->capture_default_str();
  cmd->add_option("--max-views", a->max_views, "Most views given to the calibration")
      ->check(atLeast(1))
      ->capture_default_str();
  cmd->add_option("--min-views", a->min_views, "Fewest views accepted")
      ->check(atLeast(1))
      ->capture_default_str();
  cmd->add_option("--max-rms", a->max_rms, "Warn above this RMS reprojection error (px)")
      ->capture_default_str();
  cmd->callback([a] {
    const auto start = Clock::now();
    checkOutputFile(a->out, "--out");  // before the minutes of detection
    const BoardSpec board = BoardSpec::parse(a->board);
    auto source = FrameSource::open(a->input);
    IntrinsicsOptions options;
    options.frame_step = a->step;
    options.max_views = a->max_views;
    options.min_views = a->min_views;
    options.max_rms_px = a->max_rms;
    fmt::print("looking for a {} in {}\n", board.describe(), a->input);
    IntrinsicsResult result;
    {
      ProgressBar bar(true, "detecting");
      options.progress = [&](int done, int total, int found) {
        bar(done, total, fmt::format("board in {}", found));
      };
      result = calibrateIntrinsics(board, *source, a->name, options);
      bar.finish();
    }
    saveOpenCvCamera(result.camera, a->out, result.rms_px);
    const Camera& c = result.camera;
    fmt::print("board found in {} of {} frames examined; {} views used\n", result.views_found,
               result.frames_examined, result.views_used);
    fmt::print("RMS reprojection error {:.3f} px\n", result.rms_px);
    fmt::print(
        "fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f} px; k1 {:.4f} k2 {:.4f} p1 {:.5f} "
        "p2 {:.5f} k3 {:.4f}\n",
        c.fx, c.fy, c.cx, c.cy, c.distortion[0], c.distortion[1], c.distortion[2], c.distortion[3],
        c.distortion[4]);
    for (const std::string& w : result.warnings) fmt::print("warning: {}\n", w);
    fmt::print("wrote {} ({:.1f} s)\n", a->out, secondsSince(start));
  });
}

void addExtrinsics(CLI::App& parent) {
  auto* cmd = parent.add_subcommand(
      "extrinsics", "Every camera's pose from one board on the floor seen by all of them");
  struct Args {
    std::string board, rig, out, rig_format = "auto", out_format = "auto", toml_units = "m";
    std::vector<std::string> inputs, corners, intrinsics;
    bool z_up = false;
    int average = 10;
    double max_rms = 1.0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--board", a->board, "Board spec, as for `calibrate intrinsics`")->required();
  cmd->add_option("--rig", a->rig,
                  "Rig with the cameras' intrinsics (any format of `calibrate convert`); its "
                  "poses, when it has them, fix a symmetric board's orientation");
  cmd->add_option("--intrinsics", a->intrinsics,
                  "CAM=FILE: a camera's intrinsics from an OpenCV camera file (adds or "
                  "replaces that camera of --rig)");
  cmd->add_option("--input", a->inputs, "CAM=VIDEO_OR_DIR: the board as that camera sees it")
      ->required();
  cmd->add_option("--corners", a->corners,
                  "CAM=x1,y1,x2,y2,x3,y3,x4,y4: the board's four outer inner corners in "
                  "pixels, in the order (0,0), (COLS-1,0), (COLS-1,ROWS-1), (0,ROWS-1), for "
                  "a camera whose detector fails");
  cmd->add_option("--out", a->out, "Rig file to write")->required();
  cmd->add_option("--out-format", a->out_format, "auto, rig, easymocap, toml")
      ->capture_default_str();
  cmd->add_option("--rig-format", a->rig_format, "Format of --rig")->capture_default_str();
  cmd->add_option("--toml-units", a->toml_units, "Translation unit of calibration.toml: m, mm")
      ->capture_default_str();
  cmd->add_flag("--z-up", a->z_up,
                "Write a Z-up world on the floor (the board frame itself has Z down)");
  cmd->add_option("--average", a->average,
                  "Average this many frames of each (static) board video before refining")
      ->check(atLeast(1))
      ->capture_default_str();
  cmd->add_option("--max-rms", a->max_rms, "Warn above this RMS reprojection error (px)")
      ->capture_default_str();
  cmd->callback([a] {
    const auto start = Clock::now();
    // Before the work (an EasyMocap folder that exists takes intri.yml and extri.yml).
    if (!std::filesystem::is_directory(a->out)) checkOutputFile(a->out, "--out");
    const BoardSpec board = BoardSpec::parse(a->board);
    const double units = tomlUnits(a->toml_units);
    Rig rig;
    std::vector<std::string> warnings;
    if (!a->rig.empty())
      rig = loadCalibration(a->rig, parseCalibrationFormat(a->rig_format), units, &warnings);
    for (const std::string& item : a->intrinsics) {
      const auto [name, file] = splitAssignment(item, "--intrinsics");
      const Camera cam = loadOpenCvCamera(file, name);
      bool replaced = false;
      for (Camera& c : rig.cameras)
        if (c.name == name) c = cam, replaced = true;
      if (!replaced) rig.cameras.push_back(cam);
    }
    if (rig.cameras.empty()) throw Error("give the intrinsics with --rig or --intrinsics");
    std::map<std::string, BoardOutline> outlines;
    for (const std::string& item : a->corners) {
      const auto [name, text] = splitAssignment(item, "--corners");
      rig.indexOf(name);  // the camera must exist
      outlines[name] = parseOutline(name, text);
    }
    std::vector<ExtrinsicsView> views;
    for (const std::string& item : a->inputs) {
      const auto [name, path] = splitAssignment(item, "--input");
      rig.indexOf(name);
      auto source = FrameSource::open(path);
      ExtrinsicsView view;
      view.camera = name;
      view.image = meanFrame(*source, a->average);
      if (auto it = outlines.find(name); it != outlines.end()) view.outline = it->second;
      views.push_back(std::move(view));
    }
    ExtrinsicsOptions options;
    options.max_rms_px = a->max_rms;
    ExtrinsicsResult result = calibrateExtrinsics(board, rig, views, options);
    Rig out = a->z_up ? boardFrameToZUp(result.rig) : result.rig;
    saveCalibration(out, a->out, parseCalibrationFormat(a->out_format), units);
    fmt::print("board: {}; world: {}\n", board.describe(),
               a->z_up ? "on the floor, origin at the first inner corner, Z up"
                       : "the board frame (origin at the first inner corner, Z down)");
    fmt::print("{:<10} {:>7} {:>9} {:>11} {:>12}  {}\n", "camera", "corners", "RMS px",
               "RMS mm@board", "input rig px", "corners from");
    for (const CameraExtrinsics& c : result.cameras)
      fmt::print(
          "{:<10} {:>7} {:>9.3f} {:>11.2f} {:>12}  {}\n", c.pose.camera.name, c.pose.corners,
          c.pose.rms_px, c.pose.rms_mm_at_board,
          std::isnan(c.prior_rms_px) ? std::string("-") : fmt::format("{:.2f}", c.prior_rms_px),
          c.method);
    for (const std::string& w : warnings) fmt::print("warning: {}\n", w);
    for (const std::string& w : result.warnings) fmt::print("warning: {}\n", w);
    fmt::print("wrote {} ({:.2f} s)\n", a->out, secondsSince(start));
  });
}

void addConvert(CLI::App& parent) {
  auto* cmd = parent.add_subcommand(
      "convert",
      "Convert between calibration formats: rig file, OpenCV camera file, EasyMocap "
      "intri.yml/extri.yml, Anipose/Pose2Sim calibration.toml");
  struct Args {
    std::string from, to, from_format = "auto", to_format = "auto", toml_units = "m";
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--from", a->from, "Input (EasyMocap: the folder or its intri.yml)")->required();
  cmd->add_option("--to", a->to, "Output (EasyMocap: the folder or intri.yml)")->required();
  cmd->add_option("--from-format", a->from_format, "auto, rig, opencv, easymocap, toml")
      ->capture_default_str();
  cmd->add_option("--to-format", a->to_format, "auto, rig, opencv, easymocap, toml")
      ->capture_default_str();
  cmd->add_option("--toml-units", a->toml_units,
                  "Translation unit of calibration.toml: m (Pose2Sim) or mm (Anipose with a "
                  "board in mm)")
      ->capture_default_str();
  cmd->callback([a] {
    const double units = tomlUnits(a->toml_units);
    if (!std::filesystem::is_directory(a->to)) checkOutputFile(a->to, "--to");
    std::vector<std::string> warnings;
    const Rig rig =
        loadCalibration(a->from, parseCalibrationFormat(a->from_format), units, &warnings);
    saveCalibration(rig, a->to, parseCalibrationFormat(a->to_format), units);
    for (const std::string& w : warnings) fmt::print("warning: {}\n", w);
    fmt::print("converted {} cameras: {} -> {}\n", rig.size(), a->from, a->to);
  });
}

}  // namespace

void addCalibrateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("calibrate", "Camera calibration and calibration formats");
  cmd->require_subcommand(1);
  addIntrinsics(*cmd);
  addExtrinsics(*cmd);
  addConvert(*cmd);
}

}  // namespace hulltrack::cli
