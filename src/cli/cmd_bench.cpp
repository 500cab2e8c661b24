// `hulltrack bench`: end-to-end throughput, frames in host memory to pose out, on the
// standard bench rig at two-inch, one-inch and half-inch voxels, GPU pipeline and CPU twins
// in the same run, with the per-stage breakdown. Where the image scale (auto by default)
// is not 1, the same voxel size also runs at full resolution, so the gain shows; the rows'
// passes are interleaved so that a change in the machine's load hits all rows alike.
// `hulltrack bench --accuracy` runs the accuracy suite instead (bench_accuracy.cpp).
#include <fmt/core.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cli/bench_accuracy.hpp"
#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/output.hpp"
#include "cli/progress.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/pipeline.hpp"

namespace hulltrack::cli {
namespace {

struct BenchArgs {
  std::string json, device, voxels = "two-inch,one-inch,half-inch", image_scale = "auto";
  bool quick = false, no_cpu = false, quiet = false, no_full_resolution = false;
  int passes = 0;  // 0: 1 with --quick, else 4
  PipelineFlags pipeline;
};

// The machine's CPU time in clock ticks since boot, all CPUs (Linux's /proc/stat): in
// all, and the part the hypervisor ran other machines on ("steal"). On a shared virtual
// machine a run with much steal reads low whatever the code does. `valid` is false where
// there is no /proc/stat.
struct MachineTicks {
  uint64_t total = 0, steal = 0;
  bool valid = false;
  MachineTicks& operator+=(const MachineTicks& o) {
    total += o.total;
    steal += o.steal;
    valid = valid || o.valid;
    return *this;
  }
  double stealPercent() const { return total > 0 ? 100.0 * double(steal) / double(total) : 0; }
};

MachineTicks readMachineTicks() {
  std::ifstream in("/proc/stat");
  std::string cpu;
  // user nice system idle iowait irq softirq steal (then guest time, already in user)
  uint64_t v[8] = {};
  MachineTicks t;
  if (!(in >> cpu) || cpu != "cpu") return t;
  for (uint64_t& x : v)
    if (!(in >> x)) return t;
  for (uint64_t x : v) t.total += x;
  t.steal = v[7];
  t.valid = true;
  return t;
}

MachineTicks ticksSince(const MachineTicks& start) {
  const MachineTicks now = readMachineTicks();
  MachineTicks d;
  if (!start.valid || !now.valid) return d;
  d.total = now.total - start.total;
  d.steal = now.steal - start.steal;
  d.valid = true;
  return d;
}

struct BenchRow {
  std::string pipeline;  // "gpu" or "cpu"
  double voxel_size = 0;
  std::unique_ptr<Pipeline> runner;
  int image_scale = 1;      // what the row's sensor runs at
  bool comparison = false;  // a full-resolution row beside a reduced one
  PipelineResult result;
  MachineTicks ticks;  // over the row's runs
};

// The paper's figures with 4 cameras (Luck et al. 2002): 20 fps at two-inch, 9 Hz at
// one-inch voxels; it gives none for half-inch.
std::string paperFps(double voxel_size) {
  if (std::abs(voxel_size - kTwoInch) < 1e-9) return "20";
  if (std::abs(voxel_size - kOneInch) < 1e-9) return "9";
  return "-";
}

// This project's throughput targets on lavapipe on a 2-core machine (0: none).
double targetFps(double voxel_size) {
  if (std::abs(voxel_size - kTwoInch) < 1e-9) return 500;
  if (std::abs(voxel_size - kOneInch) < 1e-9) return 200;
  if (std::abs(voxel_size - kHalfInch) < 1e-9) return 50;
  return 0;
}

// The stage that takes the largest share of a frame, and its milliseconds per frame.
std::pair<std::string, double> largestStage(const StageTimes& s) {
  const std::pair<const char*, double> stages[] = {
      {"upload", s.upload_ms},     {"background subtraction", s.background_ms},
      {"cleanup", s.cleanup_ms},   {"carving", s.carve_ms},
      {"readback", s.readback_ms}, {"tracking", s.tracking_ms}};
  std::pair<std::string, double> largest{"", -1};
  for (const auto& [name, ms] : stages)
    if (ms > largest.second) largest = {name, ms};
  return largest;
}

void runBench(const BenchArgs& a) {
  std::optional<OutputFile> json;  // checked before any work
  if (!a.json.empty()) json.emplace(a.json, "--json");
  // Frames rendered up front so that the timed loop starts from frames in host memory. The
  // short standard scene: its walker stays inside the bench box from the T-pose on (the
  // full 4 s walk starts with an arm outside it, where nothing is acquired); the full
  // bench replays it several times.
  const std::unique_ptr<SyntheticScene> scene = makeStandardScene(/*quick=*/true);
  const int passes = a.passes > 0 ? a.passes : a.quick ? 1 : 4;
  const Rig& rig = scene->rig();
  std::vector<std::vector<cv::Mat>> frames(scene->frameCount()), empty(rig.size());
  {
    ProgressBar progress(!a.quiet, "rendering");
    std::vector<cv::Mat> images;
    for (int i = 0; i < scene->emptySceneFrameCount(); ++i) {
      scene->renderEmptyScene(i, images);
      for (std::size_t c = 0; c < rig.size(); ++c) empty[c].push_back(images[c].clone());
    }
    for (int f = 0; f < scene->frameCount(); ++f) {
      scene->render(f, frames[f]);
      progress(f + 1, scene->frameCount());
    }
  }
  const std::unique_ptr<PipelineSource> source =
      makeMemorySource(rig, std::move(frames), std::move(empty), scene->fps());
  std::shared_ptr<GpuContext> gpu = GpuContext::create({a.device, false});

  std::vector<double> sizes;
  {
    std::stringstream items(a.voxels);
    std::string item;
    while (std::getline(items, item, ',')) sizes.push_back(parseVoxelSize(item));
  }
  if (sizes.empty()) throw Error("--voxels: no voxel size given");
  const int asked_scale = parseImageScale(a.image_scale);
  std::vector<BenchRow> rows;
  auto addRow = [&](double size, bool use_gpu, int scale, bool comparison) {
    PipelineOptions options;
    options.voxel_size = size;
    options.sensor.image_scale = scale;
    options.acquisition.facing = sceneFacing(*scene);
    applyPipelineFlags(a.pipeline, options);
    BenchRow row{use_gpu ? "gpu" : "cpu", size, nullptr, 1, comparison, {}};
    row.runner = std::make_unique<Pipeline>(rig, options, use_gpu ? gpu : nullptr);
    row.runner->learnBackground(*source);
    row.image_scale = row.runner->sensor().imageScale();
    rows.push_back(std::move(row));
    return rows.back().image_scale;
  };
  for (const double size : sizes) {
    const int scale = addRow(size, true, asked_scale, false);
    if (!a.no_cpu) addRow(size, false, asked_scale, false);
    // The full resolution beside a reduced one, so that the gain shows.
    if (scale != 1 && !a.no_full_resolution) {
      addRow(size, true, 1, true);
      if (!a.no_cpu) addRow(size, false, 1, true);
    }
  }
  {
    ProgressBar progress(!a.quiet, "bench");
    const int frames_per_pass = source->frameCount();
    const int total = passes * int(rows.size()) * frames_per_pass;
    int done_before = 0;
    PipelineCallbacks callbacks;
    callbacks.progress = [&](int done, int) { progress(done_before + done, total); };
    for (int pass = 0; pass < passes; ++pass) {
      for (BenchRow& row : rows) {
        const MachineTicks before = readMachineTicks();
        PipelineResult r = row.runner->run(*source, callbacks);
        row.ticks += ticksSince(before);
        done_before += frames_per_pass;
        if (!r.error.empty()) throw Error("bench: " + r.error);
        // Timed as tracking only when there is a body to track.
        if (!r.acquired()) throw Error("bench: " + r.acquisitionReport());
        if (pass == 0) {
          row.result = std::move(r);
        } else {
          row.result.frames.insert(row.result.frames.end(), r.frames.begin(), r.frames.end());
          row.result.steady_cpu_seconds += r.steady_cpu_seconds;
          row.result.steady_wall_seconds += r.steady_wall_seconds;
        }
      }
    }
    progress.finish();
  }

  fmt::print(
      "\nEnd to end, frames in host memory to pose out: {} cameras {}x{}, {} x {} frames "
      "of the short standard scene, passes interleaved over the rows\ndevice: {}; "
      "--image-scale {}; silhouette coverage {}\n\n",
      rig.size(), rig.cameras[0].width, rig.cameras[0].height, passes, scene->frameCount(),
      gpu->device().name, a.image_scale, a.pipeline.no_coverage ? "off (--no-coverage)" : "on");
  fmt::print(
      "{:<10} {:<5} {:>5} {:>7} {:>8} {:>5} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>8} "
      "{:>6} {:>6}\n",
      "voxels", "path", "scale", "overlap", "fps", "cores", "upload", "bgnd", "clean", "carve",
      "rdback", "track", "latency", "voxels", "target", "paper");
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::vector<std::string> shortfalls;
  nlohmann::json report;
  report["hulltrack_bench"] = 1;
  report["device"] = gpu->device().name;
  report["cameras"] = rig.size();
  report["image_size"] = {rig.cameras[0].width, rig.cameras[0].height};
  report["frames"] = passes * scene->frameCount();
  report["quick"] = a.quick;
  report["passes"] = passes;
  report["image_scale_option"] = a.image_scale;
  recordPipelineFlags(a.pipeline, report);
  for (const BenchRow& row : rows) {
    const PipelineResult& r = row.result;
    const StageTimes s = r.meanTimes();
    double voxels = 0;
    for (const PipelineFrame& f : r.frames) voxels += f.voxels;
    if (!r.frames.empty()) voxels /= double(r.frames.size());
    const bool gpu_row = row.pipeline == "gpu";
    const bool comparison = row.comparison;
    const double target = gpu_row ? targetFps(row.voxel_size) : 0;
    const auto [stage, stage_ms] = largestStage(s);
    fmt::print(
        "{:<10} {:<5} {:>5} {:>7} {:>8.1f} {:>5.2f} {:>7.2f} {:>7.2f} {:>7.2f} {:>7.2f} {:>7.2f} "
        "{:>7.2f} {:>7.2f} {:>8.0f} {:>6} {:>6}\n",
        voxelSizeName(row.voxel_size), row.pipeline, row.image_scale,
        r.overlap_tracking ? "on" : "off", r.pipelineFps(), r.coresBusy(), s.upload_ms,
        s.background_ms, s.cleanup_ms, s.carve_ms, s.readback_ms, s.tracking_ms, s.total_ms, voxels,
        target > 0 ? fmt::format("{:.0f}", target) : "", gpu_row ? paperFps(row.voxel_size) : "");
    if (target > 0 && r.pipelineFps() < target)
      shortfalls.push_back(fmt::format(
          "{} on the GPU at image scale {}: {:.0f} fps, below the target of {:.0f}; {} "
          "takes {:.2f} of {:.2f} ms per frame ({:.0f}%); the cores were busy {:.2f} of "
          "{} ({:.1f} CPU ms a frame){}",
          voxelSizeName(row.voxel_size), row.image_scale, r.pipelineFps(), target, stage, stage_ms,
          s.total_ms, 100 * stage_ms / std::max(s.total_ms, 1e-9), r.coresBusy(), cores,
          r.cpuMsPerFrame(),
          row.ticks.valid ? fmt::format("; steal {:.0f} %", row.ticks.stealPercent())
                          : std::string()));
    report["results"].push_back(
        {{"voxel_size", voxelSizeName(row.voxel_size)},
         {"voxel_size_m", row.voxel_size},
         {"pipeline", row.pipeline},
         {"image_scale", row.image_scale},
         {"full_resolution_comparison", comparison},
         {"device", r.device},
         {"frames", r.frames.size()},
         {"acquired", r.acquired()},
         {"fps", r.pipelineFps()},
         {"cores_busy", r.coresBusy()},
         {"classified_share", r.classifiedShare()},
         {"cpu_ms_per_frame", r.cpuMsPerFrame()},
         {"steal_percent",
          row.ticks.valid ? nlohmann::json(row.ticks.stealPercent()) : nlohmann::json()},
         {"steady_frames", r.steadyFrameCount()},
         {"acquisition_frame_ms", r.acquisitionMs()},
         {"overlap_tracking", r.overlap_tracking},
         {"silhouette_coverage", r.silhouette_coverage},
         {"target_fps", target > 0 ? nlohmann::json(target) : nlohmann::json()},
         {"largest_stage", stage},
         {"voxels_per_frame", voxels},
         {"stage_ms_per_frame", stageJson(s)}});
  }
  fmt::print(
      "(milliseconds per frame per stage, over the frames tracked after each pass's acquisition "
      "frame; fps = those frames per second of wall time; cores = the process's CPU time over "
      "their wall time, every thread's (near the core count: the frame rate is bound by the "
      "cores' total work, not by one stage); overlap on = each frame tracked "
      "beside the next frame's sensor, off with --no-overlap; latency = a frame's stages one after "
      "another; paper: Luck et al. 2002, 4 cameras; target: this project's, on lavapipe on 2 "
      "cores)\n");
  for (const std::string& line : shortfalls) fmt::print("{}\n", line);
  MachineTicks all;
  for (const BenchRow& row : rows) all += row.ticks;
  if (all.valid) {
    report["steal_percent"] = all.stealPercent();
    fmt::print(
        "steal: the hypervisor ran other machines on {:.1f} % of this machine's CPU time over "
        "the timed rows{}\n",
        all.stealPercent(),
        all.stealPercent() >= 5 ? " (the figures read low: the machine was starved)" : "");
  }
  if (json) {
    std::ofstream out(json->path());
    out << report.dump(2) << "\n";
    out.close();
    if (!out) throw Error("--json " + a.json + ": cannot be written");
    json->commit();
    fmt::print("wrote {}\n", a.json);
  }
}

}  // namespace

void addBenchCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "bench",
      "End-to-end throughput (frames in host memory to pose out) on the standard bench rig "
      "at two-inch, one-inch and half-inch voxels: GPU pipeline and CPU twins, per stage");
  auto a = std::make_shared<BenchArgs>();
  auto acc = std::make_shared<AccuracyArgs>();
  CLI::Option* accuracy = addAccuracyFlags(*cmd, *acc);
  cmd->add_flag("--quick", a->quick,
                "One pass over the short standard scene instead of four (CI); with "
                "--accuracy, the first 12 scenes of the suite's design instead of 112");
  auto throughputOnly = [&](CLI::Option* o) { o->excludes(accuracy); };
  throughputOnly(
      cmd->add_option("--passes", a->passes,
                      "Passes over the short standard scene (default 4, 1 with --quick): more "
                      "passes give steadier figures on a busy machine, and a longer steady state "
                      "to profile")
          ->check(between(1, 1000)));
  cmd->add_option("--json", a->json, "Also write the results as JSON to this file");
  throughputOnly(cmd->add_option("--voxels", a->voxels, "Comma-separated voxel sizes to time")
                     ->capture_default_str());
  throughputOnly(cmd->add_option("--image-scale", a->image_scale,
                                 "Classify at 1/N of the cameras' resolution: 1, 2, 4 or auto "
                                 "(per voxel size; a reduced scale also gets full-resolution "
                                 "rows)")
                     ->capture_default_str());
  cmd->add_option("--device", a->device, "Vulkan device: name substring or index");
  throughputOnly(cmd->add_flag("--no-cpu", a->no_cpu, "Leave out the CPU-twin pipeline"));
  throughputOnly(cmd->add_flag("--no-full-resolution", a->no_full_resolution,
                               "Leave out the full-resolution rows beside a reduced image scale"));
  addPipelineFlags(*cmd, a->pipeline);
  cmd->add_flag("--quiet", a->quiet, "No progress bars (with --accuracy: no progress lines)");
  cmd->callback([a, acc] {
    if (!acc->run) return runBench(*a);
    acc->quick = a->quick;
    acc->quiet = a->quiet;
    acc->json = a->json;
    acc->device = a->device;
    acc->pipeline = a->pipeline;
    runAccuracyBench(*acc);
  });
}

}  // namespace hulltrack::cli
