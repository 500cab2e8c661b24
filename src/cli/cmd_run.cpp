// `hulltrack run [DATASET]`: the whole system end to end (sensor, acquisition, tracking)
// on a dataset, or with no dataset on the built-in standard scene, evaluated against its
// truth. Writes joints, BVH, report.json, overlays and voxel clouds (see addRunCommand).
#include <fmt/core.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/output.hpp"
#include "cli/progress.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/pipeline.hpp"
#include "hulltrack/ply.hpp"

namespace hulltrack::cli {
namespace {

namespace fs = std::filesystem;

// Exit codes besides 0 (success) and 1 (bad input, main.cpp).
constexpr int kExitNoInitialisationPose = 2;
constexpr int kExitStoppedEarly = 3;

struct RunArgs {
  std::string dataset, voxel = "two-inch", frames, out, device, overlays, ply, bvh_units = "m";
  std::string facing, motion, background = "grey", solver = "force", box, image_scale = "auto";
  double noise = 0;
  int background_frames = 0;
  int min_cameras = 0;  // --min-cameras, when given (min_cameras_given)
  bool min_cameras_given = false;
  bool cpu = false, quick = false, quiet = false, shadows = false, rigid_torso = false;
  bool force = false;
  PipelineFlags pipeline;
  MotionFlags motion_flags;  // --bvh-scale, --bvh-up of --motion
};

// "all", or a comma-separated list of frame numbers and A:B ranges (B exclusive).
std::set<int> parseFrameList(const std::string& text, int count) {
  std::set<int> frames;
  if (text.empty()) return frames;
  if (text == "all") {
    for (int i = 0; i < std::max(count, 0); ++i) frames.insert(i);
    return frames;
  }
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    const auto [a, b] = parseFrameRange(item, count);
    for (int i = a; i < b; ++i) frames.insert(i);
  }
  return frames;
}

// Every tracker flag with its name in report.json.
constexpr std::pair<unsigned, const char*> kFlagNames[] = {
    {kTrackNoVoxels, "no_voxels"},
    {kTrackSegmentWithoutVoxels, "segment_without_voxels"},
    {kTrackJointLimit, "joint_limit"},
    {kTrackVelocityLimit, "velocity_limit"},
    {kTrackSelfCollision, "self_collision"},
    {kTrackNotConverged, "not_converged"},
    {kTrackNonFiniteStep, "non_finite_step"},
    {kTrackBadVoxelSize, "bad_voxel_size"},
    {kTrackNonFiniteVoxels, "non_finite_voxels"},
    {kTrackVoxelsTooSpread, "voxels_too_spread"},
    {kTrackImplausibleHull, "implausible_hull"}};

std::string flagNames(unsigned flags) {
  std::string out;
  for (const auto& [bit, name] : kFlagNames)
    if (flags & bit) out += (out.empty() ? "" : ",") + std::string(name);
  return out;
}

// Flags that say the pose of a frame may be wrong (limits and slow convergence are part
// of normal tracking and are counted, not listed).
constexpr unsigned kSuspectFlags = kTrackNoVoxels | kTrackSegmentWithoutVoxels |
                                   kTrackNonFiniteStep | kTrackBadVoxelSize |
                                   kTrackNonFiniteVoxels | kTrackVoxelsTooSpread |
                                   kTrackImplausibleHull;

nlohmann::json reportJson(const PipelineResult& r, const std::string& source, const RunArgs& a) {
  nlohmann::json j;
  j["hulltrack_run"] = 1;
  j["source"] = source;
  j["device"] = r.device;
  j["voxel_size_m"] = r.voxel_size;
  j["voxel_size"] = voxelSizeName(r.voxel_size);
  j["solver"] = a.solver;
  j["rigid_torso"] = a.rigid_torso;
  j["silhouette_coverage"] = r.silhouette_coverage;
  j["grid"] = {r.grid.nx, r.grid.ny, r.grid.nz};
  // The scale the sensors ran at (what auto chose); the acquisition's is null without one.
  j["image_scale"] = r.image_scale;
  // The silhouettes followed between the model's update frames (0: off), every how many
  // frames those come, and the share of the volume's image classified per frame over the
  // steady state.
  recordPipelineFlags(a.pipeline, j);
  j["classified_share"] = r.classifiedShare();
  j["acquisition_image_scale"] =
      r.acquisition_image_scale > 0 ? nlohmann::json(r.acquisition_image_scale) : nlohmann::json();
  j["frames"] = {{"first", r.first_frame},
                 {"end", r.end_frame},
                 {"processed", r.frames.size()},
                 {"tracked", std::count_if(r.frames.begin(), r.frames.end(),
                                           [](const PipelineFrame& f) { return f.tracked; })}};
  j["acquisition"] = {{"acquired", r.acquired()},
                      {"frame", r.acquisition_frame},
                      {"report", r.acquisitionReport()}};
  if (r.acquired()) j["acquisition"]["stature_m"] = r.model->stature();
  std::vector<int> voxels;
  for (const PipelineFrame& f : r.frames) voxels.push_back(f.voxels);
  j["voxels_per_frame"] = voxels;
  j["fps"] = {{"pipeline", r.pipelineFps()},
              {"wall", r.wall_seconds > 0 ? double(r.frames.size()) / r.wall_seconds : 0.0},
              {"steady_frames", r.steadyFrameCount()},
              {"acquisition_frame_ms", r.acquisitionMs()},
              {"overlap_tracking", r.overlap_tracking}};
  j["stage_ms_per_frame"] = stageJson(r.meanTimes());
  nlohmann::json flagged = nlohmann::json::array();
  std::map<std::string, int> flag_counts;
  for (const PipelineFrame& f : r.frames) {
    if (!f.tracked || f.acquisition) continue;
    for (const auto& [bit, name] : kFlagNames)
      if (f.track.flags & bit) ++flag_counts[name];
    if (f.track.flags & kSuspectFlags)
      flagged.push_back({{"frame", f.index},
                         {"flags", flagNames(f.track.flags)},
                         {"residual_m", f.track.residual}});
  }
  j["flagged_frames"] = flagged;
  j["flag_counts"] = flag_counts;
  // Cameras that dropped out: the frames carved and tracked without some camera (which
  // ones), and when each camera dropped out and came back.
  j["min_cameras"] = r.min_cameras;
  j["frames"]["missing_cameras"] = r.framesMissingCameras();
  nlohmann::json missing = nlohmann::json::array();
  for (const PipelineFrame& f : r.frames) {
    if (f.missing_cameras.empty()) continue;
    nlohmann::json names = nlohmann::json::array();
    for (std::size_t c : f.missing_cameras) names.push_back(r.cameras.at(c));
    missing.push_back({{"frame", f.index}, {"cameras", names}});
  }
  j["frames_missing_cameras"] = missing;
  nlohmann::json events = nlohmann::json::array();
  for (const CameraEvent& e : r.camera_events) {
    nlohmann::json event = {{"frame", e.frame},
                            {"camera", r.cameras.at(e.camera)},
                            {"event", e.back ? "back" : "dropped_out"}};
    if (!e.back) event["reason"] = e.reason;
    events.push_back(std::move(event));
  }
  j["camera_events"] = events;
  j["error"] = r.error;
  return j;
}

// Evaluation against a truth; only tracked frames count as results, so frames before
// the acquisition are "missing", not errors.
Evaluation evaluate(const PipelineResult& r, const JointTrack& truth) {
  JointTrack result = r.jointTrack();
  std::erase_if(result.frames, [](const JointFrame& f) { return !f.joints[0]; });
  return evaluateJoints(result, truth);
}

void writeOutputs(const PipelineResult& r, const RunArgs& a, const fs::path& dir,
                  const std::string& source, const std::optional<Evaluation>& evaluation) {
  const JointTrack track = r.jointTrack();
  writeJointFile(track, dir / "joints.json");
  writeJointFile(track, dir / "joints.csv");
  if (r.acquired()) {
    const double units = a.bvh_units == "cm" ? 100.0 : 1.0;
    writeBvh(resultBvh(r, units), dir / "motion.bvh");
  }
  nlohmann::json report = reportJson(r, source, a);
  if (evaluation) {
    writeEvaluationJson(*evaluation, dir / "eval.json");
    report["evaluation"] = {{"mean_m", evaluation->mean_m},
                            {"frames", evaluation->frames},
                            {"lost_frames", evaluation->lost_frames},
                            {"missing_frames", evaluation->missing_frames}};
  }
  std::ofstream(dir / "report.json") << report.dump(2) << "\n";
}

void printSummary(const PipelineResult& r) {
  const StageTimes s = r.meanTimes();
  // The device and the image scales were named when the run started.
  fmt::print("voxels: {} ({} carvable cells)\n", voxelSizeName(r.voxel_size), r.grid.count());
  fmt::print(
      "ms per frame after the acquisition: upload {:.2f}, background {:.2f}, cleanup {:.2f}, "
      "carve {:.2f}, readback {:.2f}, tracking {:.2f}; latency {:.2f} (frames in memory to "
      "pose out)\n",
      s.upload_ms, s.background_ms, s.cleanup_ms, s.carve_ms, s.readback_ms, s.tracking_ms,
      s.total_ms);
  if (r.acquired())
    fmt::print(
        "acquisition frame: {:.1f} ms (a second, full-resolution carve and the body's "
        "measurement; left out of the figures per frame)\n",
        r.acquisitionMs());
  fmt::print(
      "throughput: {:.1f} frames/s end to end ({:.2f} ms of wall time per frame); {:.1f} "
      "frames/s with reading ({} frames in {:.2f} s)\n",
      r.pipelineFps(), s.interval_ms,
      r.wall_seconds > 0 ? double(r.frames.size()) / r.wall_seconds : 0.0, r.frames.size(),
      r.wall_seconds);
}

// "x,y,z" in world coordinates.
Eigen::Vector3d parseDirection(const std::string& text) {
  double v[3];
  char tail;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &v[0], &v[1], &v[2], &tail) != 3)
    throw Error("--facing '" + text + "': expected x,y,z");
  const Eigen::Vector3d d(v[0], v[1], v[2]);
  if (!d.allFinite() || d.head<2>().norm() < 1e-6)
    throw Error("--facing '" + text + "': needs a horizontal component");
  return d;
}

int runCommand(const RunArgs& a) {
  if (a.bvh_units != "m" && a.bvh_units != "cm")
    throw Error("--bvh-units '" + a.bvh_units + "': expected m or cm");
  const bool builtin = a.dataset.empty();
  if (!builtin && !fs::exists(a.dataset)) throw Error("dataset " + a.dataset + ": does not exist");
  // The output directory, checked before any work; written whole or not at all.
  const bool write = !builtin || !a.out.empty();
  std::optional<OutputDir> output;
  if (write) output.emplace(a.out.empty() ? "hulltrack_run" : a.out, a.force, "run");
  PipelineOptions options;
  options.voxel_size = parseVoxelSize(a.voxel);
  options.background_frames = a.background_frames;
  options.sensor.image_scale = parseImageScale(a.image_scale);

  // The frames: a dataset, or the built-in standard scene rendered in memory.
  std::optional<Dataset> dataset;
  std::unique_ptr<SyntheticScene> scene;
  std::unique_ptr<PipelineSource> source;
  std::optional<JointTrack> truth;
  std::string source_name;
  if (builtin) {
    RenderOptions render;
    render.noise_sigma = a.noise;
    render.shadows = a.shadows;
    std::optional<Bvh> motion;
    if (!a.motion.empty()) {
      JointRoles roles;
      motion = readMotion(a.motion, a.motion_flags, "", roles);
    }
    scene = makeStandardScene(a.quick, render, motion ? &*motion : nullptr,
                              [&](SynthOptions& synth, const Rig& rig) {
                                applySceneBackground(a.background, rig, synth);
                              });
    source = makeSceneSource(*scene);
    truth = sceneTruth(*scene);
    options.acquisition.facing = sceneFacing(*scene);
    if (!a.quick) {
      // The 4 s walk runs 2.3 m along the diagonal, and the T-pose at its start reaches
      // out of the 2 m bench box: the built-in scene carves a 3.2 m box (quick stays inside
      // the bench box).
      options.volume_min = Eigen::Vector3d(-1.6, -1.6, 0);
      options.volume_max = Eigen::Vector3d(1.6, 1.6, 2);
    }
    source_name = a.motion.empty() ? "built-in standard scene (bench rig, CMU 131_01 walking)"
                                   : "standard scene with " + a.motion;
    if (a.quick) source_name += ", quick";
    fmt::print("{}: {} frames at {:g} fps\n{}\n", source_name, scene->frameCount(), scene->fps(),
               kStandardMotionAttribution);
  } else {
    dataset = loadDataset(a.dataset);
    if (dataset->volume_min) {
      options.volume_min = *dataset->volume_min;
      options.volume_max = *dataset->volume_max;
    } else {
      fmt::print("note: the dataset gives no volume; using the bench box [-1,1]x[-1,1]x[0,2] m\n");
    }
    source = makeDatasetSource(*dataset);
    if (dataset->truth) truth = readJointFile(*dataset->truth);
    source_name = a.dataset;
  }
  if (!a.box.empty()) std::tie(options.volume_min, options.volume_max) = parseBox(a.box);
  if (!a.facing.empty()) options.acquisition.facing = parseDirection(a.facing);
  options.acquisition.rigidTorso = a.rigid_torso;
  applyPipelineFlags(a.pipeline, options);
  if (a.min_cameras_given) {
    const int cameras = int(source->rig().size());
    const int least = std::min(2, cameras);
    if (a.min_cameras < least || a.min_cameras > cameras)
      throw Error(fmt::format("--min-cameras {}: must be between {} and {} (the rig's cameras)",
                              a.min_cameras, least, cameras));
    options.min_cameras = a.min_cameras;
  }
  options.tracker.solver = parseSolver(a.solver);
  const int count = source->frameCount();
  if (!a.frames.empty()) {
    std::tie(options.first_frame, options.end_frame) = parseFrameRange(a.frames, count);
  } else if (a.quick && !builtin) {
    options.end_frame = count < 0 ? 30 : std::min(count, 30);
  }

  std::shared_ptr<GpuContext> gpu;
  if (!a.cpu) gpu = GpuContext::create({a.device, false});
  Pipeline pipeline(source->rig(), options, gpu);
  fmt::print("device: {}\n", pipeline.sensor().deviceName());
  {
    const Rig& sensed = pipeline.sensor().rig();
    fmt::print("image scale: {} ({}x{} per camera; --image-scale {})",
               pipeline.sensor().imageScale(), sensed.cameras[0].width, sensed.cameras[0].height,
               a.image_scale);
    if (const Sensor* acquisition = pipeline.acquisitionSensor())
      fmt::print("; acquisition at {}: {}", voxelSizeName(acquisition->lut().grid().voxel_size),
                 acquisition->imageScale());
    fmt::print("\n");
  }
  pipeline.learnBackground(*source);

  const fs::path out = output ? output->dir() : fs::path();
  const std::set<int> overlays = parseFrameList(a.overlays, count);
  const std::set<int> ply = parseFrameList(a.ply, count);
  if ((!overlays.empty() || !ply.empty()) && !write)
    throw Error("--overlays and --ply need --out with the built-in scene");
  if (!overlays.empty()) fs::create_directories(out / "overlays");

  ProgressBar progress(!a.quiet, "run");
  PipelineCallbacks callbacks;
  callbacks.progress = std::ref(progress);
  // A camera dropping out or coming back is said as it happens, progress bar or not.
  int cameras_missing = 0;
  callbacks.camera = [&](const CameraEvent& e) {
    cameras_missing += e.back ? -1 : 1;
    const int with = int(source->rig().size()) - cameras_missing;
    progress.finish();
    if (e.back)
      fmt::print(stderr, "frame {}: camera '{}' is back; carving from {} cameras\n", e.frame,
                 source->rig().cameras[e.camera].name, with);
    else
      fmt::print(stderr, "frame {}: camera '{}' dropped out ({}); carving from {} cameras\n",
                 e.frame, source->rig().cameras[e.camera].name, e.reason, with);
  };
  // The cameras of the masks: the source's at the sensor's image scale.
  const Rig& rig = pipeline.sensor().rig();
  // The last frame's voxel centres, for voxels.ply (copied into the same storage each
  // frame; the grid indices are not needed).
  std::vector<Eigen::Vector3f> last_voxels;
  int last_voxels_frame = -1;
  std::vector<fs::path> written;
  callbacks.frame = [&](const PipelineFrame& f, const SensorFrame& sensed) {
    if (ply.count(f.index)) {
      written.push_back(out / fmt::format("voxels_{:06d}.ply", f.index));
      writePly(written.back(), sensed.voxels.positions);
    }
    if (overlays.count(f.index)) {
      for (std::size_t c = 0; c < rig.size(); ++c) {
        cv::Mat image;
        if (f.tracked && pipeline.model()) {
          image = drawModelOverlay(sensed.masks[c], rig.cameras[c], *pipeline.model(), f.pose);
        } else {
          cv::cvtColor(sensed.masks[c], image, cv::COLOR_GRAY2BGR);
        }
        written.push_back(out / "overlays" /
                          fmt::format("{}_{:06d}.png", rig.cameras[c].name, f.index));
        if (!cv::imwrite(written.back().string(), image))
          throw Error(written.back().string() + ": cannot be written");
      }
    }
    if (write) {
      last_voxels.assign(sensed.voxels.positions.begin(), sensed.voxels.positions.end());
      last_voxels_frame = f.index;
    }
  };
  const PipelineResult result = pipeline.run(*source, callbacks);
  progress.finish();
  // Stopped at its first frame: nothing to keep, and the input is at fault (a frame the
  // sensor refuses); no outputs are written.
  if (!result.error.empty() && result.frames.empty())
    throw Error("stopped at the first frame, " + result.error);

  std::optional<Evaluation> evaluation;
  if (truth && result.acquired()) evaluation = evaluate(result, *truth);
  if (write) {
    writeOutputs(result, a, out, source_name, evaluation);
    // The last frame's hull always: the voxel output a run without a body still has.
    if (last_voxels_frame >= 0) writePly(out / "voxels.ply", last_voxels);
    // The built-in scene's truth, so that `hulltrack eval` can compare it again later.
    if (builtin) writeJointFile(*truth, out / "truth.json");
    output->commit();
  }
  printSummary(result);
  if (const int n = result.framesMissingCameras(); n > 0)
    fmt::print(
        "{} of {} frames were carved without some camera (report.json: "
        "frames_missing_cameras)\n",
        n, result.frames.size());
  fmt::print("{}\n", result.acquisitionReport());
  if (evaluation) {
    fmt::print("\n{}", formatEvaluationTable(*evaluation));
    fmt::print("mean joint error {:.2f} cm over {} frames, {} lost (> {:.0f} cm)\n",
               100 * evaluation->mean_m, evaluation->frames, evaluation->lost_frames,
               100 * evaluation->lost_threshold_m);
  }
  if (write)
    fmt::print("wrote joints.json, joints.csv{}, report.json{}{}{}{} to {}\n",
               result.acquired() ? ", motion.bvh" : "", evaluation ? ", eval.json" : "",
               builtin ? ", truth.json" : "",
               last_voxels_frame >= 0 ? fmt::format(", voxels.ply (frame {})", last_voxels_frame)
                                      : std::string(),
               written.empty() ? "" : fmt::format(" and {} overlay/PLY files", written.size()),
               output->name());
  if (!result.error.empty()) {
    fmt::print(stderr, "error: stopped early at {}; the outputs hold the {} frames before it\n",
               result.error, result.frames.size());
    return kExitStoppedEarly;
  }
  if (!result.acquired()) {
    fmt::print(stderr,
               "no initialisation pose found: {}; the voxel outputs were written, no skeleton\n",
               result.acquisitionReport());
    return kExitNoInitialisationPose;
  }
  return 0;
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "run",
      "Track a person end to end: silhouettes, visual hull, acquisition from the T-pose, "
      "tracking. Without DATASET: the built-in standard scene, evaluated against its truth.\n"
      "Writes into --out: joints.json and joints.csv (the format hulltrack eval reads), "
      "motion.bvh, report.json, voxels.ply (last frame), voxels_N.ply (--ply), "
      "overlays/CAM_N.png (--overlays), eval.json (when the dataset has a truth), truth.json (the "
      "built-in scene's truth).\n"
      "Exit codes: 0 tracked; 1 bad input; 2 no initialisation pose in the frames (voxel "
      "outputs written, no skeleton); 3 stopped early (fewer than --min-cameras cameras had a "
      "frame; the frames before are written).");
  auto a = std::make_shared<RunArgs>();
  // (Checked in the callback, after CLI11 has refused unknown flags: its checks of a
  // positional come first, and `--vox two-inch` would be "two-inch: File does not exist".)
  cmd->add_option("dataset", a->dataset,
                  "Dataset directory or its manifest (JSON); none = the built-in scene");
  cmd->add_option("--voxel", a->voxel, "Voxel size: two-inch, one-inch, half-inch or metres")
      ->capture_default_str();
  cmd->add_option("--frames", a->frames, "Frames A:B to process (B exclusive; default all)");
  cmd->add_option("--image-scale", a->image_scale,
                  "Track from silhouettes at 1/N of the cameras' resolution: 1, 2, 4, or "
                  "auto (the coarsest at which a pixel is no wider than a voxel nor 2.5 cm: "
                  "2 at two-inch and one-inch on the bench rig, 1 at half-inch); acquisition "
                  "always uses the full resolution")
      ->capture_default_str();
  cmd->add_option("--out", a->out,
                  "Output directory, new or empty (default hulltrack_run for a dataset; the "
                  "built-in scene writes nothing without it)");
  cmd->add_flag("--force", a->force,
                "Replace the outputs of an earlier hulltrack command in a non-empty --out "
                "(refused when it holds anything else)");
  cmd->add_option("--device", a->device, "Vulkan device: name substring or index");
  cmd->add_flag("--cpu", a->cpu, "Run the sensor's CPU twins instead of the GPU shaders");
  cmd->add_flag("--quick", a->quick,
                "Short run for tests and CI: 1.6 s of the built-in scene, or the first 30 "
                "frames of a dataset");
  cmd->add_option("--overlays", a->overlays,
                  "Frames to draw the model over each camera's silhouette (at the sensor's image "
                  "scale): N, A:B, lists, all");
  cmd->add_option("--ply", a->ply, "Frames whose voxels to write as voxels_N.ply: N, A:B, lists");
  cmd->add_option("--bvh-units", a->bvh_units, "Units of motion.bvh: m or cm")
      ->capture_default_str();
  cmd->add_option("--facing", a->facing,
                  "x,y,z: a hint of the direction the person faces in the initialisation pose, "
                  "used where the feet do not show it (the built-in scene gives its own)");
  cmd->add_option("--background-frames", a->background_frames,
                  "Empty-scene frames to learn the background from (0 = all)")
      ->check(atLeast(0))
      ->capture_default_str();
  auto* min_cameras = cmd->add_option(
      "--min-cameras", a->min_cameras,
      "Cameras that must have a frame for it to be carved and tracked (default: all but one, "
      "at least 2); a camera that drops out (a missing or unreadable frame, a video that "
      "ends early) is left out of those frames, and a frame with fewer ends the run (exit 3)");
  cmd->add_option("--motion", a->motion, "Built-in scene: a BVH instead of the excerpt")
      ->check(CLI::ExistingFile);
  addMotionFlags(*cmd, a->motion_flags);
  cmd->add_option("--noise", a->noise, "Built-in scene: sensor noise sigma, grey levels")
      ->check(between(0, 100))
      ->capture_default_str();
  cmd->add_flag("--shadows", a->shadows, "Built-in scene: cast the body's shadow on the floor");
  cmd->add_option("--background", a->background,
                  "Built-in scene: grey, black, white, R,G,B (0-255), or a frame source path "
                  "with {camera} (real empty-scene frames per camera)")
      ->capture_default_str();
  cmd->add_option("--solver", a->solver,
                  "Tracker solver: force (the paper's force dynamics over the whole body, the "
                  "torso a floating base, with step control), lm (Levenberg-Marquardt on the "
                  "same residuals) or paper (the paper's force dynamics as written: torso, limbs "
                  "and head apart)")
      ->capture_default_str();
  cmd->add_flag("--rigid-torso", a->rigid_torso,
                "The paper's one-piece torso (25 DOF) instead of a chest that turns on it "
                "about the spine (26 DOF)");
  cmd->add_option("--box", a->box,
                  "Capture volume x0,y0,z0,x1,y1,z1 in metres (default: the dataset's, or the "
                  "bench box [-1,1]x[-1,1]x[0,2])");
  addPipelineFlags(*cmd, a->pipeline);
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  cmd->callback([a, min_cameras] {
    a->min_cameras_given = min_cameras->count() > 0;
    const int code = runCommand(*a);
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace hulltrack::cli
