// `hulltrack synth`: renders a BVH motion into a rig and writes a dataset with ground truth.
#include <fmt/core.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/output.hpp"
#include "cli/progress.hpp"
#include "hulltrack/bvh.hpp"
#include "hulltrack/dataset.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/rig.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack::cli {
namespace {

// "A:B" (B exclusive; either may be empty) -> [A, B).
std::pair<int, int> parseFrameRange(const std::string& text) {
  const auto colon = text.find(':');
  if (colon == std::string::npos)
    throw Error("--frames '" + text + "': expected A:B (B exclusive)");
  auto number = [&](const std::string& s, int fallback) {
    if (s.empty()) return fallback;
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || v < 0)
      throw Error("--frames '" + text + "': '" + s + "' is not a frame number");
    return v;
  };
  return {number(text.substr(0, colon), 0), number(text.substr(colon + 1), -1)};
}

// "X,Y" in metres.
Eigen::Vector2d parseOffset(const std::string& text) {
  double x, y;
  char tail;
  if (std::sscanf(text.c_str(), "%lf,%lf%c", &x, &y, &tail) != 2 || !std::isfinite(x) ||
      !std::isfinite(y))
    throw Error("--offset '" + text + "': expected X,Y in metres (e.g. 0.5,-0.3)");
  if (std::hypot(x, y) > 20)
    throw Error("--offset '" + text + "': more than 20 m from the rig's focus");
  return {x, y};
}

}  // namespace

void addSynthCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "synth", "Render a BVH motion into calibrated cameras: a dataset with ground truth");
  struct Args {
    std::string motion, joint_map, rig, frames, background = "grey", camouflage, out, offset;
    MotionFlags motion_flags;
    double fps = 30, noise = 0, hold = 1.0, blend = 0.5, yaw = 0, stature = 0;
    int cameras = 4, empty_frames = 30;
    std::uint64_t seed = 1;
    bool shadows = false, no_centre = false, keep_height = false, quiet = false, force = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("--motion", a->motion, "BVH motion file")->required()->check(CLI::ExistingFile);
  addMotionFlags(*cmd, a->motion_flags);
  cmd->add_option("--joint-map", a->joint_map,
                  "Joint role mapping file for skeletons with other joint names")
      ->check(CLI::ExistingFile);
  auto* rig_option =
      cmd->add_option("--rig", a->rig, "Rig file, or a dataset manifest whose rig to use")
          ->check(CLI::ExistingFile);
  cmd->add_option("--cameras", a->cameras, "Cameras on the standard bench ring (without --rig)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64))
      ->excludes(rig_option);
  cmd->add_option("--frames", a->frames, "BVH frames A:B to use (B exclusive; default all)");
  cmd->add_option("--fps", a->fps, "Output frame rate; the mocap is resampled")
      ->capture_default_str();
  cmd->add_option("--noise", a->noise, "Gaussian sensor noise sigma, grey levels")
      ->capture_default_str();
  cmd->add_flag("--shadows", a->shadows, "Cast the body's shadow on the floor");
  cmd->add_option("--background", a->background,
                  "grey | black | white | R,G,B | a frame source path with {camera} "
                  "(real empty-scene video per camera)")
      ->capture_default_str();
  cmd->add_option("--camouflage", a->camouflage,
                  "Colour this body part close to the background (e.g. left_forearm)");
  cmd->add_option("--seed", a->seed, "Noise seed (same seed, same images)")->capture_default_str();
  cmd->add_option("--hold", a->hold, "Seconds the initialisation T-pose is held")
      ->capture_default_str();
  cmd->add_option("--blend", a->blend, "Seconds of blending from the T-pose into the motion")
      ->capture_default_str();
  cmd->add_option("--empty-frames", a->empty_frames, "Empty-scene frames per camera")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  cmd->add_flag("--no-centre", a->no_centre,
                "Keep the BVH's own horizontal position instead of centring it on the rig");
  cmd->add_flag("--keep-height", a->keep_height,
                "Keep the BVH's own height (default: the lowest point of the body over the "
                "clip is put on the floor)");
  cmd->add_option("--yaw", a->yaw,
                  "Turn the motion by this many degrees about the vertical, counter-clockwise "
                  "seen from above (-360 to 360)")
      ->capture_default_str();
  cmd->add_option("--offset", a->offset,
                  "X,Y: put the middle of the root's path this many metres from the rig's "
                  "focus (world axes; default 0,0)");
  cmd->add_option("--stature", a->stature,
                  "Scale the skeleton so that the body stands this many metres tall (0.5 to "
                  "3; default: the file's size)");
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  cmd->add_option("--out", a->out, "Dataset directory to write, new or empty")->required();
  cmd->add_flag("--force", a->force,
                "Replace the dataset an earlier hulltrack command wrote in a non-empty --out");
  cmd->callback([a] {
    if (!std::isfinite(a->yaw) || std::abs(a->yaw) > 360)
      throw Error(fmt::format("--yaw {}: expected degrees from -360 to 360", a->yaw));
    if (a->stature != 0 && !(a->stature > 0.5 && a->stature <= 3.0))
      throw Error(
          fmt::format("--stature {}: expected a standing height in metres, 0.5 to 3", a->stature));
    const Eigen::Vector2d offset =
        a->offset.empty() ? Eigen::Vector2d::Zero() : parseOffset(a->offset);
    if (a->no_centre && !offset.isZero())
      throw Error("--offset is measured from the rig's focus and needs centring: drop --no-centre");
    JointRoles roles;
    const Bvh bvh = readMotion(a->motion, a->motion_flags, a->joint_map, roles);
    Rig rig;
    bool bench = false;
    if (!a->rig.empty()) {
      std::ifstream probe(a->rig);
      const bool manifest =
          a->rig.size() > 5 && a->rig.substr(a->rig.size() - 5) == ".json" &&
          nlohmann::json::parse(probe, nullptr, false).contains("hulltrack_dataset");
      rig = manifest ? loadDataset(a->rig).rig : loadRig(a->rig);
    } else {
      rig = makeBenchRig(a->cameras);
      bench = true;
    }
    SynthOptions options;
    options.fps = a->fps;
    if (!a->frames.empty())
      std::tie(options.first_bvh_frame, options.end_bvh_frame) = parseFrameRange(a->frames);
    options.hold_seconds = a->hold;
    options.blend_seconds = a->blend;
    options.centre_motion = !a->no_centre;
    options.offset = offset;
    options.floor_motion = !a->keep_height;
    options.yaw = a->yaw * M_PI / 180;
    options.stature = a->stature;
    options.empty_scene_frames = a->empty_frames;
    options.render.noise_sigma = a->noise;
    options.render.shadows = a->shadows;
    options.render.seed = a->seed;
    if (!a->camouflage.empty()) options.render.camouflaged_part = bodyPartFromName(a->camouflage);
    applySceneBackground(a->background, rig, options);

    const SyntheticScene scene(bvh, roles, rig, options);
    OutputDir output(a->out, a->force, "synth");  // checked before the rendering
    DatasetWriteOptions write;
    // The capture volume: the bench box [-1,1] x [-1,1] x [0,2] (2 m up from the floor),
    // about the rig's focus, where the motion is centred.
    const Eigen::Vector3d focus = bench ? Eigen::Vector3d::Zero() : rigFocus(rig);
    const bool z_down = rigUp(rig).z() < 0;
    write.volume_min = Eigen::Vector3d(focus.x() - 1, focus.y() - 1, z_down ? -2 : 0);
    write.volume_max = Eigen::Vector3d(focus.x() + 1, focus.y() + 1, z_down ? 0 : 2);
    for (const std::string& line : stagingWarnings(scene, *write.volume_min, *write.volume_max))
      fmt::print(stderr, "warning: {}\n", line);
    ProgressBar progress(!a->quiet, "rendering");
    const auto start = std::chrono::steady_clock::now();
    writeSyntheticDataset(scene, output.dir(), write, std::ref(progress));
    progress.finish();
    output.commit();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print(
        "wrote {} frames x {} cameras ({} empty-scene frames each) and the ground truth to "
        "{} in {:.1f} s\n",
        scene.frameCount(), rig.size(), scene.emptySceneFrameCount(), a->out, seconds);
  });
}

}  // namespace hulltrack::cli
