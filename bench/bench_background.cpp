// The background stage and silhouette cleanup, per frame of the standard bench rig's
// 4 cameras at 640x480 (DESIGN.md): GPU stage alone, GPU with upload and readback, the
// CPU twin, and cleanup of one 640x480 mask.
#include <benchmark/benchmark.h>

#include <cstring>
#include <opencv2/imgproc.hpp>

#include "gpu/sequence.hpp"
#include "hulltrack/background.hpp"
#include "hulltrack/gpu.hpp"
#include "sensor/background_gpu.hpp"

namespace hulltrack {
namespace {

constexpr int kCameras = 4;
const cv::Size kSize(640, 480);

// A textured room with camera noise (sigma 3 levels), and for frame >= 0 a person-sized
// ellipse whose colour partly matches the wall (so the mask has holes) and a scatter of
// noise specks.
cv::Mat benchFrame(int frame, cv::RNG& rng) {
  cv::Mat f(kSize, CV_8UC3);
  for (int y = 0; y < kSize.height; ++y)
    for (int x = 0; x < kSize.width; ++x) {
      cv::Vec3b& p = f.at<cv::Vec3b>(y, x);
      p[0] = cv::saturate_cast<uint8_t>(80 + 60 * ((x / 40 + y / 40) % 2) + rng.gaussian(3));
      p[1] = cv::saturate_cast<uint8_t>(110 + x / 8 + rng.gaussian(3));
      p[2] = cv::saturate_cast<uint8_t>(150 - y / 8 + rng.gaussian(3));
    }
  if (frame >= 0) {
    const cv::Point centre(320 + (frame % 20) * 4, 250);
    cv::ellipse(f, centre, {60, 180}, 0, 0, 360, cv::Scalar(40, 60, 200), cv::FILLED);
    for (int i = 0; i < 40; ++i) {  // patches of wall colour inside the person: holes
      const cv::Point p(centre.x + rng.uniform(-50, 50), centre.y + rng.uniform(-160, 160));
      cv::circle(f, p, rng.uniform(1, 4), cv::Scalar(80, 140, 140), cv::FILLED);
    }
    for (int i = 0; i < 200; ++i) {  // specks
      const cv::Point p(rng.uniform(0, kSize.width), rng.uniform(0, kSize.height));
      f.at<cv::Vec3b>(p) = cv::Vec3b(255, 255, 255);
    }
  }
  return f;
}

struct Scene {
  std::vector<std::vector<cv::Mat>> empty;   // per camera
  std::vector<std::vector<cv::Mat>> frames;  // per frame, per camera
  Scene() {
    cv::RNG rng(1);
    empty.resize(kCameras);
    for (auto& cam : empty)
      for (int k = 0; k < 20; ++k) cam.push_back(benchFrame(-1, rng));
    for (int i = 0; i < 8; ++i) {
      frames.emplace_back();
      for (int c = 0; c < kCameras; ++c) frames.back().push_back(benchFrame(i, rng));
    }
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

std::shared_ptr<GpuContext> context() {
  static auto ctx = GpuContext::create();
  return ctx;
}

std::unique_ptr<detail::GpuBackgroundStage> learntStage() {
  auto stage = std::make_unique<detail::GpuBackgroundStage>(
      *context(), std::vector<cv::Size>(kCameras, kSize), BackgroundOptions{});
  for (int c = 0; c < kCameras; ++c) stage->learn(c, scene().empty[c]);
  return stage;
}

// The GPU stage alone: frames already in a device buffer, masks left there.
void BM_BackgroundGpuStage(benchmark::State& state) {
  auto stage = learntStage();
  gpu::Buffer upload(*context(), stage->frameBytes(), gpu::MemoryUse::Upload);
  gpu::Buffer frames(*context(), stage->frameBytes(), gpu::MemoryUse::DeviceOnly);
  gpu::Buffer masks(*context(), stage->maskBytes(), gpu::MemoryUse::DeviceOnly);
  for (int c = 0; c < kCameras; ++c)
    std::memcpy(upload.as<uint8_t>() + stage->frameOffset(c), scene().frames[0][c].data,
                kSize.area() * 3);
  gpu::Sequence copy(*context());
  copy.begin();
  copy.copy(upload, frames, stage->frameBytes());
  copy.barrier();
  copy.end();
  copy.run();
  gpu::Sequence seq(*context());
  seq.begin();
  stage->record(seq, frames, masks);
  seq.end();
  for (auto _ : state) seq.run();
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// classify(): host frames -> upload -> stage -> readback -> host masks.
void BM_BackgroundGpuWithTransfers(benchmark::State& state) {
  auto stage = learntStage();
  std::size_t i = 0;
  for (auto _ : state) {
    auto masks = stage->classify(scene().frames[i++ % scene().frames.size()]);
    benchmark::DoNotOptimize(masks.data());
  }
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_BackgroundCpu(benchmark::State& state) {
  std::vector<BackgroundModel> models(kCameras);
  for (int c = 0; c < kCameras; ++c) models[c].learn(scene().empty[c]);
  cv::Mat mask;
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& frames = scene().frames[i++ % scene().frames.size()];
    for (int c = 0; c < kCameras; ++c) models[c].classify(frames[c], mask);
    benchmark::DoNotOptimize(mask.data);
  }
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

// Cleanup of ONE 640x480 mask as the background stage produces it (specks and holes).
void BM_Cleanup640x480(benchmark::State& state) {
  BackgroundModel model;
  model.learn(scene().empty[0]);
  cv::Mat raw;
  model.classify(scene().frames[0][0], raw);
  cv::Mat mask;
  for (auto _ : state) {
    state.PauseTiming();
    raw.copyTo(mask);
    state.ResumeTiming();
    cleanupSilhouette(mask, {});
    benchmark::DoNotOptimize(mask.data);
  }
  state.counters["raw_fg_px"] = double(cv::countNonZero(raw));
  state.counters["clean_fg_px"] = double(cv::countNonZero(mask));
}

BENCHMARK(BM_BackgroundGpuStage)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BackgroundGpuWithTransfers)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_BackgroundCpu)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Cleanup640x480)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace hulltrack

BENCHMARK_MAIN();
