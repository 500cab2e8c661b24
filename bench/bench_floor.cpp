// What the device allows the background stage: the real shader (shaders/background.comp,
// 4 pixels per invocation) against the least a shader must do per frame, reading the
// BGR8 frames and writing the masks and nothing else (4 or 16 pixels per invocation; read
// through texel views and written as storage buffers, as the real shader does),
// and against the real shader's memory traffic without its arithmetic, over the same
// pixels in one dispatch; and the real shader's classify-only pipeline, which the frames
// between model updates run (BackgroundOptions::update_interval). `pixels` is 4 x 640 x 480 (whole images) or 552,960 (45 %, what the sensor
// classifies on the bench rig). Synthetic data: on lavapipe every branch runs masked, so
// the cost hardly depends on the pixel values.
#include <benchmark/benchmark.h>

#include <numeric>
#include <random>

#include "background_spv.h"
#include "floor_model_io_spv.h"
#include "floor_read_write16_spv.h"
#include "floor_read_write_spv.h"
#include "gpu/buffer.hpp"
#include "gpu/kernel.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/background.hpp"
#include "sensor/background_gpu.hpp"

namespace hulltrack {
namespace {

std::shared_ptr<GpuContext> gpu() {
  static auto ctx = GpuContext::create();
  return ctx;
}

// Push constants of shaders/background.comp.
struct BackgroundParams {
  uint32_t detect_shadows, shadow_lo_q10, shadow_hi_q10, shadow_chroma_q10, rate_q12;
  uint32_t group_count, shadow_noise_q6, certain_q2;
};

struct Buffers {
  explicit Buffers(uint32_t pixels)
      : frames(*gpu(), pixels * 3, gpu::MemoryUse::Upload),
        masks(*gpu(), pixels, gpu::MemoryUse::Readback),
        means(*gpu(), std::size_t(pixels) * 8, gpu::MemoryUse::Upload),
        whitening(*gpu(), std::size_t(pixels) * 12, gpu::MemoryUse::Upload),
        groups(*gpu(), pixels, gpu::MemoryUse::Upload) {
    std::mt19937 rng(1);
    for (std::size_t i = 0; i < pixels * 3 / 4; ++i) frames.as<uint32_t>()[i] = rng();
    for (std::size_t i = 0; i < std::size_t(pixels) * 2; ++i)
      means.as<uint32_t>()[i] = 0x80008000u;
    for (std::size_t i = 0; i < std::size_t(pixels) * 3; ++i)
      whitening.as<uint32_t>()[i] = 0x00400040u;
    std::iota(groups.as<uint32_t>(), groups.as<uint32_t>() + pixels / 4, 0u);
  }
  // The list entries of shaders/background.comp: group | (4 pixels - 1) << 30.
  void fullGroups() {
    for (std::size_t i = 0; i < frames.size() / 12; ++i) groups.as<uint32_t>()[i] |= 3u << 30;
  }
  gpu::Buffer frames, masks, means, whitening, groups;
};

// Background4ClassifyOnly: the real shader's pipeline of the frames between model
// updates (its specialization constant kUpdateModel false: no update, no write-back).
enum class Shader { Floor4, Floor16, ModelIo, Background4, Background4ClassifyOnly };

void BM_Background(benchmark::State& state, Shader shader) {
  const uint32_t pixels = uint32_t(state.range(0));
  GpuContext& ctx = *gpu();
  Buffers b(pixels);
  const bool floor = shader == Shader::Floor4 || shader == Shader::Floor16;
  const uint32_t per = shader == Shader::Floor16 ? 16 : 4;
  const uint32_t group_count = pixels / per;
  std::span<const uint32_t> spirv = shader == Shader::Floor4    ? std::span<const uint32_t>(floor_read_write_spv)
                                    : shader == Shader::Floor16 ? std::span<const uint32_t>(floor_read_write16_spv)
                                    : shader == Shader::ModelIo ? std::span<const uint32_t>(floor_model_io_spv)
                                                                : std::span<const uint32_t>(background_spv);
  const BackgroundFixedPoint fp = toFixedPoint(BackgroundOptions{});
  const BackgroundParams params{fp.detect_shadows,    fp.shadow_lo_q10, fp.shadow_hi_q10,
                                fp.shadow_chroma_q10, fp.rate_q12,      group_count,
                                fp.shadow_noise_q6,   fp.certain_q2};
  const bool background = shader == Shader::Background4 || shader == Shader::Background4ClassifyOnly;
  if (background) b.fullGroups();
  const void* push = floor ? static_cast<const void*>(&group_count) : static_cast<const void*>(&params);
  const std::size_t push_bytes = floor ? 4 : sizeof params;
  const uint32_t classify_only[] = {0};  // kUpdateModel = false
  // The floors read the frames as the real shader does, through a texel view, and
  // write the masks as a storage buffer; the model shaders bind what it binds.
  const std::vector<gpu::Binding> kinds =
      floor ? std::vector<gpu::Binding>{per == 16 ? gpu::kTexelQuads : gpu::kTexelWords,
                                        gpu::kStorageBuffer}
            : detail::backgroundShaderBindings();
  gpu::Kernel kernel(ctx, spirv, kinds, uint32_t(push_bytes),
                     shader == Shader::Background4ClassifyOnly ? std::span<const uint32_t>(classify_only)
                                                               : std::span<const uint32_t>());
  const std::vector<const gpu::Buffer*> buffers =
      floor ? std::vector<const gpu::Buffer*>{&b.frames, &b.masks}
            : std::vector<const gpu::Buffer*>{&b.frames, &b.masks,  &b.means,
                                              &b.whitening, &b.groups, &b.means};
  gpu::Bindings bindings(kernel, buffers);
  gpu::Sequence seq(ctx);
  seq.begin();
  seq.dispatch(kernel, bindings, push, push_bytes, (group_count + 255) / 256);
  seq.barrier();
  seq.end();
  seq.run();
  for (auto _ : state) seq.run();
  state.counters["Mpx"] = pixels / 1e6;
}

double minimum(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }

#define HT_FLOOR(name, shader)                                                     \
  BENCHMARK_CAPTURE(BM_Background, name, shader)                                   \
      ->Arg(4 * 640 * 480)                                                         \
      ->Arg(552960)                                                                \
      ->Unit(benchmark::kMillisecond)                                              \
      ->UseRealTime()                                                              \
      ->ComputeStatistics("min", minimum)
HT_FLOOR(floor_read_frames_write_masks, Shader::Floor4);
HT_FLOOR(floor_16px_per_invocation, Shader::Floor16);
HT_FLOOR(model_io_no_arithmetic, Shader::ModelIo);
HT_FLOOR(background_4px, Shader::Background4);
HT_FLOOR(background_4px_classify_only, Shader::Background4ClassifyOnly);
// Tried and dropped (README, sensor section): the background shader at 16 pixels per
// invocation, with 16-byte frame and mask accesses and a quarter of the list entries,
// was slower than background_4px in every A/B run; its copy of the shader is gone.

}  // namespace
}  // namespace hulltrack

BENCHMARK_MAIN();
