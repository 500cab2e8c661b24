// The sensor on the standard bench rig (DESIGN.md): 4 cameras, 640x480, the [-1,1]^2 x
// [0,2] m box, the person of the standard scene (real motion capture, CMU 131_01, placed
// in the volume as `hulltrack run` places it) over a uniform background with sensor noise. Per
// 4-camera frame: upload, background subtraction, cleanup, carving + compaction, readback and the
// whole sensor, on the Vulkan device (lavapipe on CI) and on the CPU twins in the same run, plus
// OpenCV's MOG2 on the same four frames as the peer a user would otherwise pick. The sensor runs at
// the image scale the pipeline picks (auto: s = 2 at two-inch and one-inch on this rig, 1 at
// half-inch); the *_full rows run two-inch and one-inch at full resolution (s = 1) beside it,
// the *_update_every_frame rows update the background model on every frame instead of every
// 8th (BackgroundOptions::update_interval), BM_CarvePasses times the GPU carving's
// dispatches alone and BM_EmptySubmission what a submission costs with no work in it.
// Compare them within one run with
// --benchmark_enable_random_interleaving --benchmark_repetitions=N.
//
// Stage times are reported as counters (milliseconds per frame, averaged over the run);
// the benchmark's own time is the whole sensor.
#include <benchmark/benchmark.h>

#include <atomic>
#include <map>
#include <opencv2/video/background_segm.hpp>
#include <thread>

#include "gpu/sequence.hpp"
#include "hulltrack/pipeline.hpp"
#include "hulltrack/sensor.hpp"
#include "hulltrack/synth.hpp"
#include "sensor/carve_gpu.hpp"
#include "sensor/reduce_blocks.hpp"

namespace hulltrack {
namespace {

struct BenchScene {
  Rig rig = makeBenchRig(4);
  std::vector<std::vector<cv::Mat>> empty;  // per camera
  std::vector<cv::Mat> frame;               // one synchronised frame set
};

const BenchScene& scene() {
  static const BenchScene s = [] {
    BenchScene s;
    RenderOptions render;
    render.noise_sigma = 2.0;
    const auto synth = makeStandardScene(false, render);
    s.rig = synth->rig();
    s.empty.resize(s.rig.size());
    std::vector<cv::Mat> images;
    for (int i = 0; i < 20; ++i) {
      synth->renderEmptyScene(i, images);
      for (std::size_t c = 0; c < s.rig.size(); ++c) s.empty[c].push_back(images[c].clone());
    }
    // The middle of the walk, where the person crosses the middle of the capture volume.
    synth->render(synth->frameCount() / 2, s.frame);
    return s;
  }();
  return s;
}

std::shared_ptr<GpuContext> gpu() {
  static auto ctx = GpuContext::create();
  return ctx;
}

// `update_interval`: BackgroundOptions' (the *_update_every_frame rows set 1 against the
// default's 4, to time what the update cadence saves).
void BM_Sensor(benchmark::State& state, bool use_gpu, double voxel_size, int image_scale,
               int update_interval = BackgroundOptions{}.update_interval) {
  const BenchScene& s = scene();
  std::shared_ptr<GpuContext> ctx = use_gpu ? gpu() : nullptr;
  SensorOptions options;
  options.image_scale = image_scale;
  options.background.update_interval = update_interval;
  Sensor sensor(s.rig, VoxelGrid::benchVolume(voxel_size), options, ctx);
  for (std::size_t c = 0; c < s.rig.size(); ++c) sensor.learnBackground(c, s.empty[c]);
  sensor.process(s.frame);  // warm-up: first submission, page faults
  SensorTimings sum;
  std::size_t voxels = 0;
  for (auto _ : state) {
    const SensorFrame& f = sensor.process(s.frame);
    sum.upload_ms += f.timings.upload_ms;
    sum.background_ms += f.timings.background_ms;
    sum.cleanup_ms += f.timings.cleanup_ms;
    sum.carve_ms += f.timings.carve_ms;
    sum.readback_ms += f.timings.readback_ms;
    voxels = f.voxels.size();
  }
  const double n = double(state.iterations());
  state.counters["upload_ms"] = sum.upload_ms / n;
  state.counters["background_ms"] = sum.background_ms / n;
  state.counters["cleanup_ms"] = sum.cleanup_ms / n;
  state.counters["carve_ms"] = sum.carve_ms / n;
  state.counters["readback_ms"] = sum.readback_ms / n;
  state.counters["voxels"] = double(voxels);
  state.counters["fps"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["image_scale"] = sensor.imageScale();
  double classified = 0;  // pixels the background stage classifies per frame
  for (const cv::Mat& r : sensor.regions()) classified += cv::countNonZero(r);
  state.counters["classified_px"] = classified;
  state.SetLabel(sensor.deviceName() + ", image scale " + std::to_string(sensor.imageScale()));
}

// The GPU carving stage alone on the sensor's masks of the bench frame, its dispatches
// (carving and listing the voxels) timed by GPU timestamps (counter carve_ms; the
// benchmark's own time includes the submission and the host's wait).
void BM_CarvePasses(benchmark::State& state, double voxel_size) {
  const BenchScene& s = scene();
  SensorOptions options;
  options.image_scale = kAutoImageScale;
  Sensor sensor(s.rig, VoxelGrid::benchVolume(voxel_size), options, nullptr);
  for (std::size_t c = 0; c < s.rig.size(); ++c) sensor.learnBackground(c, s.empty[c]);
  const SensorFrame& frame = sensor.process(s.frame);
  std::vector<cv::Mat> masks;
  for (const cv::Mat& m : frame.masks) masks.push_back(m.clone());
  detail::GpuCarveStage carve(*gpu(), sensor.lut());
  carve.setMasks(masks);
  gpu::Sequence seq(*gpu());
  seq.begin();
  seq.timestamp("start");
  carve.record(seq, true);
  seq.end();
  seq.run();  // warm-up
  std::map<std::string, double> ms;
  for (auto _ : state) {
    seq.run();
    for (const gpu::Sequence::Timing& t : seq.timings()) ms[t.label] += t.ms;
  }
  state.counters["carve_ms"] = ms["carve"] / double(state.iterations());
  state.counters["voxels"] = double(frame.voxels.size());
  state.SetLabel(gpu()->device().name + ", image scale " + std::to_string(sensor.imageScale()));
}

// What a submission costs with nothing in it: an empty recorded sequence submitted and
// waited for (gpu::Sequence::run, as every stage's). Alone (0), the host's thread sleeps
// on the fence and lavapipe's threads wake one another; beside a thread that keeps the
// other core busy (1), nobody sleeps on an idle core. On a virtual machine an idle core's
// wake-up is the dearer part: 47.6-47.7 us against 12.5 us on the development machine
// (two runs), which is why spinning on the fence made an empty submission faster but the
// pipeline slower (README, End to end: the spinner takes a core from lavapipe's threads).
void BM_EmptySubmission(benchmark::State& state) {
  gpu::Sequence seq(*gpu());
  seq.begin();
  seq.end();
  seq.run();  // warm-up
  std::atomic<bool> stop{false};
  std::thread spinner;
  if (state.range(0) != 0)
    spinner = std::thread([&] {
      while (!stop.load(std::memory_order_relaxed)) {
      }
    });
  for (auto _ : state) seq.run();
  stop = true;
  if (spinner.joinable()) spinner.join();
  state.SetLabel(gpu()->device().name + (state.range(0) ? ", a core kept busy beside" : ""));
}

// The sensor's reduction (detail::reduceSpans at s = 2) of one camera's followed frame:
// 160 rows of 75 reduced pixels, from 192 frames (48 frames of 4 cameras, 177 MB) taken in
// turn, so that each comes from memory as in `hulltrack bench`; without prefetching the
// spans ahead (0) and with the sensor's default.
void BM_ReduceSpansOfColdFrames(benchmark::State& state) {
  const std::size_t ahead = std::size_t(state.range(0));
  std::vector<cv::Mat> frames(192);
  cv::RNG rng(1);
  for (cv::Mat& f : frames) {
    f.create(480, 640, CV_8UC3);
    rng.fill(f, cv::RNG::UNIFORM, 0, 256);
  }
  std::vector<detail::RowSpan> spans;
  for (int y = 40; y < 200; ++y) spans.push_back({y, 100 + y % 7, 175 + y % 7});
  cv::Mat out(240, 320, CV_8UC3);
  std::size_t k = 0;
  for (auto _ : state) {
    detail::reduceSpans(frames[k], spans, 2, out, ahead);
    benchmark::DoNotOptimize(out.data);
    k = (k + 1) % frames.size();
  }
}
BENCHMARK(BM_ReduceSpansOfColdFrames)
    ->Arg(0)
    ->Arg(detail::kPrefetchSpans)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

void BM_Mog2FourCameras(benchmark::State& state) {
  const BenchScene& s = scene();
  std::vector<cv::Ptr<cv::BackgroundSubtractorMOG2>> mog;
  for (std::size_t c = 0; c < s.rig.size(); ++c) {
    mog.push_back(cv::createBackgroundSubtractorMOG2(500, 16, true));
    cv::Mat m;
    for (const cv::Mat& e : s.empty[c]) mog[c]->apply(e, m);
  }
  std::vector<cv::Mat> masks(s.rig.size());
  for (auto _ : state)
    for (std::size_t c = 0; c < s.rig.size(); ++c) mog[c]->apply(s.frame[c], masks[c], 0.0);
  state.counters["fps"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel("opencv mog2, cpu");
}

// One sensor case: GPU or CPU twins, voxel size, image scale (auto, or 1 for the
// full-resolution comparison at two-inch).
#define HULLTRACK_SENSOR_CASE(name, gpu, voxel, scale)  \
  BENCHMARK_CAPTURE(BM_Sensor, name, gpu, voxel, scale) \
      ->Unit(benchmark::kMillisecond)                   \
      ->UseRealTime()
HULLTRACK_SENSOR_CASE(gpu_two_inch, true, kTwoInch, kAutoImageScale);
HULLTRACK_SENSOR_CASE(gpu_two_inch_full, true, kTwoInch, 1);
HULLTRACK_SENSOR_CASE(gpu_one_inch, true, kOneInch, kAutoImageScale);
HULLTRACK_SENSOR_CASE(gpu_one_inch_full, true, kOneInch, 1);
HULLTRACK_SENSOR_CASE(gpu_half_inch, true, kHalfInch, kAutoImageScale);
HULLTRACK_SENSOR_CASE(cpu_two_inch, false, kTwoInch, kAutoImageScale);
HULLTRACK_SENSOR_CASE(cpu_two_inch_full, false, kTwoInch, 1);
HULLTRACK_SENSOR_CASE(cpu_one_inch, false, kOneInch, kAutoImageScale);
HULLTRACK_SENSOR_CASE(cpu_one_inch_full, false, kOneInch, 1);
HULLTRACK_SENSOR_CASE(cpu_half_inch, false, kHalfInch, kAutoImageScale);
BENCHMARK_CAPTURE(BM_Sensor, gpu_two_inch_update_every_frame, true, kTwoInch, kAutoImageScale, 1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Sensor, cpu_two_inch_update_every_frame, false, kTwoInch, kAutoImageScale, 1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_CarvePasses, two_inch, kTwoInch)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CarvePasses, one_inch, kOneInch)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_CarvePasses, half_inch, kHalfInch)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmptySubmission)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_Mog2FourCameras)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace hulltrack

BENCHMARK_MAIN();
