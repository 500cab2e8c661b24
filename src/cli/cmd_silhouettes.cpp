// `hulltrack silhouettes --background SRC --input SRC --out DIR [--frames A:B]`: learns
// the background from empty-scene frames, then writes one cleaned-up silhouette mask
// per input frame (PNG, 255 = foreground, named by frame number: 000247.png). The
// background stage runs on the GPU (shaders/background.comp) unless --cpu is given;
// cleanup runs on the CPU.
#include <fmt/core.h>

#include <chrono>
#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/imgcodecs.hpp>

#include "cli/commands.hpp"
#include "cli/options.hpp"
#include "cli/output.hpp"
#include "hulltrack/background.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/frame_source.hpp"
#include "hulltrack/gpu.hpp"
#include "sensor/background_gpu.hpp"

namespace hulltrack::cli {
namespace {

struct SilhouetteArgs {
  std::string background, input, out, frames = "0:", background_frames = "0:", device;
  bool cpu = false, no_cleanup = false, force = false;
  BackgroundOptions background_options;
  CleanupOptions cleanup;
};

std::string sizeText(cv::Size s) { return fmt::format("{}x{}", s.width, s.height); }

// parseFrameRange for a source that may not know its length (count -1): an open range
// then runs to the end of the source.
std::pair<int, int> frameRange(const std::string& text, const FrameSource& source) {
  const int count = source.count();
  return parseFrameRange(text, count >= 0 ? count : std::numeric_limits<int>::max());
}

void runSilhouettes(const SilhouetteArgs& a) {
  std::string why;
  if (!a.background_options.isValid(&why)) throw Error(why);
  if (!a.cleanup.isValid(&why)) throw Error(why);
  OutputDir output(a.out, a.force, "silhouettes");  // checked before any work

  auto background = FrameSource::open(a.background);
  auto input = FrameSource::open(a.input);
  if (background->size() != input->size())
    throw Error(fmt::format("the background ({}) is {} but the input ({}) is {}", a.background,
                            sizeText(background->size()), a.input, sizeText(input->size())));
  const auto [bg_first, bg_end] = frameRange(a.background_frames, *background);
  const auto [first, end] = frameRange(a.frames, *input);

  std::vector<cv::Mat> empty;
  for (int i = bg_first; i < bg_end; ++i) {
    cv::Mat f;
    if (!background->read(i, f)) break;  // a video of unknown length ended
    empty.push_back(f);
  }
  if (empty.empty())
    throw Error(
        fmt::format("{}: no background frame in range {}", a.background, a.background_frames));

  // Either twin; both give identical masks (tests/test_background_gpu.cpp).
  std::shared_ptr<GpuContext> gpu;
  std::unique_ptr<detail::GpuBackgroundStage> gpu_stage;
  std::unique_ptr<BackgroundModel> cpu_model;
  if (a.cpu) {
    cpu_model = std::make_unique<BackgroundModel>(a.background_options);
    cpu_model->learn(empty);
    fmt::print("background stage: CPU\n");
  } else {
    gpu = GpuContext::create({a.device, false});
    gpu_stage = std::make_unique<detail::GpuBackgroundStage>(
        *gpu, std::vector<cv::Size>{input->size()}, a.background_options);
    gpu_stage->learn(0, empty);
    fmt::print("background stage: GPU, {}\n", gpu->device().name);
  }
  fmt::print("learnt the background from {} frames ({} .. {}) of {}, {}\n", empty.size(), bg_first,
             bg_first + int(empty.size()) - 1, a.background, sizeText(background->size()));
  empty.clear();

  const std::filesystem::path& out = output.dir();
  using Clock = std::chrono::steady_clock;
  double stage_ms = 0, cleanup_ms = 0;
  int written = 0;
  const int total = end == std::numeric_limits<int>::max() ? -1 : end - first;
  cv::Mat frame, mask;
  for (int i = first; i < end; ++i) {
    if (!input->read(i, frame)) {
      if (total < 0 && written > 0) break;  // the end of a video of unknown length
      throw Error(fmt::format("{}: frame {} cannot be read", a.input, i));
    }
    const auto t0 = Clock::now();
    if (cpu_model)
      cpu_model->classify(frame, mask);
    else
      mask = gpu_stage->classify({frame})[0];
    const auto t1 = Clock::now();
    if (!a.no_cleanup) cleanupSilhouette(mask, a.cleanup);
    const auto t2 = Clock::now();
    stage_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
    cleanup_ms += std::chrono::duration<double, std::milli>(t2 - t1).count();
    const auto path = out / fmt::format("{:06d}.png", i);
    if (!cv::imwrite(path.string(), mask)) throw Error(path.string() + ": cannot be written");
    ++written;
    if (written == 1 || written % 25 == 0 || i + 1 == end)
      fmt::print("frame {} ({}{}): {} foreground pixels\n", i, written,
                 total > 0 ? fmt::format("/{}", total) : std::string(), cv::countNonZero(mask));
  }
  output.commit();
  fmt::print("wrote {} masks to {} ({:.2f} ms background + {:.2f} ms cleanup per frame)\n", written,
             a.out, stage_ms / written, cleanup_ms / written);
}

}  // namespace

void addSilhouettesCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "silhouettes", "Learn a background, then write one silhouette mask (PNG) per frame");
  auto a = std::make_shared<SilhouetteArgs>();
  cmd->add_option("--background", a->background,
                  "Empty-scene frames: video, image folder or printf pattern")
      ->required();
  cmd->add_option("--input", a->input, "Frames to segment: video, image folder or printf pattern")
      ->required();
  cmd->add_option("--out", a->out, "Folder for the masks (000000.png, ...), new or empty")
      ->required();
  cmd->add_flag("--force", a->force,
                "Replace the outputs of an earlier hulltrack command in a non-empty --out");
  cmd->add_option("--frames", a->frames, "Input frames A:B (B exclusive; A: = to the end)")
      ->capture_default_str();
  cmd->add_option("--background-frames", a->background_frames,
                  "Background frames A:B to learn from (B exclusive)")
      ->capture_default_str();
  cmd->add_option("--device", a->device, "Vulkan device: name substring or index")
      ->excludes(cmd->add_flag("--cpu", a->cpu, "Run the background stage on the CPU twin"));
  auto& bo = a->background_options;
  // The ranges BackgroundOptions and CleanupOptions accept, checked here to name the flag.
  cmd->add_option("--sigma", bo.sigma_factor, "Mahalanobis distance that counts as changed")
      ->check(aboveUpTo(0, 100))
      ->capture_default_str();
  cmd->add_option("--min-threshold", bo.min_threshold,
                  "Changes within this many 8-bit levels are never foreground")
      ->check(between(1, 255))
      ->capture_default_str();
  cmd->add_option("--learning-rate", bo.learning_rate,
                  "Adaptive update: fraction of the difference learnt per frame")
      ->check(between(0, 1))
      ->capture_default_str();
  cmd->add_option("--update-interval", bo.update_interval,
                  "Adaptive update on every N-th frame only, by N times the learning rate")
      ->check(between(1, 1000))
      ->capture_default_str();
  cmd->add_flag("--no-shadows{false}", bo.detect_shadows,
                "Do not treat darker, same-chromaticity pixels as background");
  cmd->add_option("--min-blob", a->cleanup.min_blob_area,
                  "Cleanup: remove foreground regions smaller than this (pixels)")
      ->check(atLeast(0))
      ->capture_default_str();
  cmd->add_option("--max-hole", a->cleanup.max_hole_area,
                  "Cleanup: fill enclosed holes smaller than this (pixels)")
      ->check(atLeast(0))
      ->capture_default_str();
  cmd->add_flag("--no-cleanup", a->no_cleanup, "Write the background stage's raw masks");
  cmd->callback([a] { runSilhouettes(*a); });
}

}  // namespace hulltrack::cli
