#include "cli/options.hpp"

#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "hulltrack/bvh.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/hull.hpp"
#include "hulltrack/image_scale.hpp"
#include "hulltrack/pipeline.hpp"
#include "hulltrack/rig.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack::cli {
namespace {

// The check of a finite number v with `inside(v)`; `range` says the range in words.
CLI::Validator numberCheck(const std::string& range, std::function<bool(double)> inside) {
  return CLI::Validator(
      [range, inside](std::string& text) -> std::string {
        double v = 0;
        std::size_t used = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size()) return "'" + text + "' is not a number";
        if (!std::isfinite(v) || !inside(v)) return "must be " + range + ", got " + text;
        return std::string();
      },
      range);
}

}  // namespace

CLI::Validator atLeast(double lo) {
  return numberCheck(fmt::format(">= {:g}", lo), [lo](double v) { return v >= lo; });
}
CLI::Validator above(double lo) {
  return numberCheck(fmt::format("> {:g}", lo), [lo](double v) { return v > lo; });
}
CLI::Validator between(double lo, double hi) {
  return numberCheck(fmt::format("in [{:g}, {:g}]", lo, hi),
                     [lo, hi](double v) { return v >= lo && v <= hi; });
}
CLI::Validator aboveUpTo(double lo, double hi) {
  return numberCheck(fmt::format("in ({:g}, {:g}]", lo, hi),
                     [lo, hi](double v) { return v > lo && v <= hi; });
}

double parseVoxelSize(const std::string& text) {
  if (text == "two-inch" || text == "2in") return kTwoInch;
  if (text == "one-inch" || text == "1in") return kOneInch;
  if (text == "half-inch" || text == "0.5in") return kHalfInch;
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && v > 0.001 && v < 1.0) return v;
  } catch (const std::exception&) {
  }
  throw Error("voxel size '" + text +
              "' is not two-inch, one-inch, half-inch or a size in metres between 0.001 and 1");
}

TrackerOptions::Solver parseSolver(const std::string& text) {
  if (text == "lm") return TrackerOptions::Solver::GaussNewton;
  if (text == "force") return TrackerOptions::Solver::ForceDynamics;
  if (text == "paper") return TrackerOptions::Solver::PaperForceDynamics;
  throw Error("--solver '" + text + "': expected force, lm or paper");
}

int parseImageScale(const std::string& text) {
  if (text == "auto") return kAutoImageScale;
  for (const int s : kImageScales)
    if (text == std::to_string(s)) return s;
  throw Error("image scale '" + text + "' is not auto, 1, 2 or 4");
}

std::string imageScaleName(int scale) {
  return scale == kAutoImageScale ? std::string("auto") : std::to_string(scale);
}

std::pair<Eigen::Vector3d, Eigen::Vector3d> parseBox(const std::string& text) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    try {
      v.push_back(std::stod(item));
    } catch (const std::exception&) {
      throw Error("box '" + text + "': '" + item + "' is not a number");
    }
  }
  if (v.size() != 6) throw Error("box '" + text + "' must be x0,y0,z0,x1,y1,z1 (metres)");
  return {{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
}

std::pair<int, int> parseFrameRange(const std::string& text, int count) {
  auto number = [&](const std::string& s, int fallback) {
    if (s.empty()) return fallback;
    try {
      std::size_t used = 0;
      const int v = std::stoi(s, &used);
      if (used == s.size() && v >= 0) return v;
    } catch (const std::exception&) {
    }
    throw Error("frame range '" + text + "': '" + s + "' is not a frame number");
  };
  const auto colon = text.find(':');
  int a, b;
  if (colon == std::string::npos) {
    a = number(text, 0);
    b = a + 1;
  } else {
    a = number(text.substr(0, colon), 0);
    b = number(text.substr(colon + 1), count < 0 ? a + 1 : count);
  }
  if (b <= a) throw Error("frame range '" + text + "' is empty");
  if (count >= 0 && a >= count)
    throw Error(
        fmt::format("frame range '{}' starts past the last frame ({} frames)", text, count));
  if (count >= 0 && b > count) b = count;
  return {a, b};
}

std::string voxelSizeName(double m) {
  if (std::abs(m - kTwoInch) < 1e-9) return "two-inch";
  if (std::abs(m - kOneInch) < 1e-9) return "one-inch";
  if (std::abs(m - kHalfInch) < 1e-9) return "half-inch";
  return fmt::format("{:.4f} m", m);
}

PipelineFlags::PipelineFlags()
    : follow_margin(SensorOptions{}.follow_margin),
      update_interval(BackgroundOptions{}.update_interval),
      implausible_ratio(TrackerOptions{}.implausibleVoxelRatio) {}

void addPipelineFlags(CLI::App& cmd, PipelineFlags& flags) {
  cmd.add_flag("--no-overlap", flags.no_overlap,
               "Track each frame before sensing the next (default: tracking runs on a second "
               "thread beside the next frame's sensor; the results are the same)");
  cmd.add_flag("--no-coverage", flags.no_coverage,
               "Track on the voxels alone, without asking the model to cover each camera's "
               "image of the hull (faster; an arm may bend in the wrong plane)");
  cmd.add_option("--follow-margin", flags.follow_margin,
                 "Between the background model's update frames, classify only the pixels "
                 "within reach of the last frame's silhouettes, for a person moving up to this "
                 "many metres a frame (0.15 m is 4.5 m/s at 30 fps, a walking foot's swing: "
                 "raise it for fast motion; 0: every frame classifies the whole image of the "
                 "volume)")
      ->check(atLeast(0))
      ->capture_default_str();
  // The interval also sets how soon the sensor looks beyond the followed silhouettes.
  cmd.add_option("--update-interval", flags.update_interval,
                 "Update the background model on every N-th frame only, by N times the "
                 "learning rate, and classify the whole image of the volume there, so that a "
                 "person walking in is found within N frames (between them the sensor follows "
                 "the silhouettes; 1 updates every frame)")
      ->check(between(1, 1000))
      ->capture_default_str();
  cmd.add_option("--implausible-ratio", flags.implausible_ratio,
                 "Hold the pose on a frame whose voxel count is more than this many times, or "
                 "less than its inverse, the recent frames' (a frame of noise, a light switched "
                 "on; the flag implausible_hull in report.json); 0 tracks every frame")
      ->check(numberCheck("0 (off) or >= 1.5", [](double v) { return v == 0 || v >= 1.5; }))
      ->capture_default_str();
}

void applyPipelineFlags(const PipelineFlags& flags, PipelineOptions& options) {
  options.sensor.follow_margin = flags.follow_margin;
  options.sensor.background.update_interval = flags.update_interval;
  options.overlap_tracking = !flags.no_overlap;
  options.tracker.implausibleVoxelRatio = flags.implausible_ratio;
  // --no-coverage: the tracker's silhouette coverage weights at 0.
  if (flags.no_coverage)
    options.tracker.silhouetteCoverageWeight = options.tracker.silhouetteCoverageLegWeight = 0;
}

void recordPipelineFlags(const PipelineFlags& flags, nlohmann::json& report) {
  report["follow_margin_m"] = flags.follow_margin;
  report["update_interval"] = flags.update_interval;
  report["implausible_ratio"] = flags.implausible_ratio;
}

nlohmann::json stageJson(const StageTimes& s) {
  return {{"read", s.read_ms},         {"upload", s.upload_ms}, {"background", s.background_ms},
          {"cleanup", s.cleanup_ms},   {"carve", s.carve_ms},   {"readback", s.readback_ms},
          {"tracking", s.tracking_ms}, {"total", s.total_ms},   {"interval", s.interval_ms}};
}

// Background SPEC: "grey", "black", "white", "R,G,B" (0-255), or a FrameSource path with
// "{camera}" standing for each camera's name (real empty-scene frames).
void applySceneBackground(const std::string& spec, const Rig& rig, SynthOptions& options) {
  if (spec == "grey" || spec == "gray") {
    options.background_colour = cv::Scalar(128, 128, 128);
  } else if (spec == "black") {
    options.background_colour = cv::Scalar(0, 0, 0);
  } else if (spec == "white") {
    options.background_colour = cv::Scalar(255, 255, 255);
  } else if (spec.find("{camera}") != std::string::npos) {
    for (const Camera& cam : rig.cameras) {
      std::string path = spec;
      path.replace(path.find("{camera}"), 8, cam.name);
      options.background_paths.push_back(path);
    }
  } else {
    int r, g, b;
    char tail;
    if (std::sscanf(spec.c_str(), "%d,%d,%d%c", &r, &g, &b, &tail) != 3 || r < 0 || g < 0 ||
        b < 0 || r > 255 || g > 255 || b > 255)
      throw Error("--background '" + spec +
                  "': expected grey, black, white, R,G,B (0-255) or a path with {camera}");
    options.background_colour = cv::Scalar(b, g, r);
  }
}

void addMotionFlags(CLI::App& cmd, MotionFlags& flags) {
  cmd.add_option("--bvh-scale", flags.bvh_scale,
                 "Metres per BVH length unit (default: guessed from the skeleton's legs; CMU "
                 "units: 0.05644, inches: 0.0254, centimetres: 0.01)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--bvh-up", flags.bvh_up, "The BVH's up axis: y (the BVH convention) or z")
      ->capture_default_str()
      ->check(CLI::IsMember({"y", "z", "Y", "Z"}));
}

Bvh readMotion(const std::string& path, const MotionFlags& flags, const std::string& joint_map,
               JointRoles& roles) {
  BvhUp up = BvhUp::Y;
  if (flags.bvh_up == "z" || flags.bvh_up == "Z") {
    up = BvhUp::Z;
  } else if (flags.bvh_up != "y" && flags.bvh_up != "Y") {
    throw Error("--bvh-up '" + flags.bvh_up + "': expected y or z");
  }
  Bvh bvh = readBvh(path, 1.0, up);
  roles = joint_map.empty() ? recogniseJointRoles(bvh) : loadJointRoles(joint_map, bvh);
  // A skeleton whose rest pose reaches farther along the file's other vertical candidate
  // than along its up axis was probably written with that one up.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const Eigen::Vector3d& p : forwardKinematics(bvh, restPose(bvh)))
    lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  if (hi.z() - lo.z() > hi.y() - lo.y())
    fmt::print(
        "{}: note: the skeleton stands along the file's {} axis, not its {}: a {}-up file? "
        "(--bvh-up {})\n",
        path, up == BvhUp::Y ? "Z" : "Y", up == BvhUp::Y ? "Y" : "Z", up == BvhUp::Y ? "Z" : "Y",
        up == BvhUp::Y ? "z" : "y");
  if (flags.bvh_scale > 0) {
    fmt::print("{}: units: {:g} m per unit (--bvh-scale)\n", path, flags.bvh_scale);
    scaleBvh(bvh, flags.bvh_scale);
    return bvh;
  }
  const BvhUnitGuess guess = guessBvhUnits(bvh, roles);
  fmt::print(
      "{}: units: {}, guessed from its legs: {:.3g} units, {:.2f} m; --bvh-scale overrides\n", path,
      guess.name, guess.leg_length, guess.leg_length * guess.metres_per_unit);
  scaleBvh(bvh, guess.metres_per_unit);
  return bvh;
}

}  // namespace hulltrack::cli
