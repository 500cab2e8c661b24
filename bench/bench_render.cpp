// The synthetic renderer: one frame of the standard bench rig (4 cameras, 640x480,
// DESIGN.md) with the CMU walk, as the synth command and the in-memory end-to-end
// pipeline render it. items_per_second = frames per second (all 4 cameras).
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>

#include "hulltrack/bvh.hpp"
#include "hulltrack/synth.hpp"

namespace hulltrack {
namespace {

const Bvh& walk() {
  static const Bvh bvh = readBvh(std::string(HULLTRACK_DATA_DIR) + "/mocap/cmu_131_01_metres.bvh");
  return bvh;
}

// Args: noise sigma, shadows (0/1).
void BM_RenderBenchRigFrame(benchmark::State& state) {
  SynthOptions options;
  options.render.noise_sigma = static_cast<double>(state.range(0));
  options.render.shadows = state.range(1) != 0;
  options.empty_scene_frames = 1;
  const SyntheticScene scene(walk(), recogniseJointRoles(walk()), makeBenchRig(4), options);
  std::vector<cv::Mat> images;
  int frame = 0;
  for (auto _ : state) {
    scene.render(frame, images);
    benchmark::DoNotOptimize(images[3].data);
    frame = (frame + 1) % scene.frameCount();  // T-pose, blend and walk alike
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["threads"] = cv::getNumThreads();
}
BENCHMARK(BM_RenderBenchRigFrame)
    ->Args({0, 0})
    ->Args({3, 0})
    ->Args({3, 1})
    ->ArgNames({"noise", "shadows"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Ray tables (one undistortion per pixel) are built once per rig.
void BM_RendererSetupBenchRig(benchmark::State& state) {
  const Rig rig = makeBenchRig(4);
  for (auto _ : state) {
    BodyRenderer renderer(rig, RenderOptions{});
    benchmark::DoNotOptimize(&renderer);
  }
}
BENCHMARK(BM_RendererSetupBenchRig)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace hulltrack

BENCHMARK_MAIN();
