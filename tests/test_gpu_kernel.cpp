// gpu::Kernel and gpu::Bindings with storage texel buffers: the views see the right
// words at the right offsets, and what a device cannot bind is a clear error.
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "gpu/buffer.hpp"
#include "gpu/context_impl.hpp"
#include "gpu/kernel.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/error.hpp"
#include "texel_widen_spv.h"

namespace hulltrack {
namespace {

std::vector<gpu::Binding> widenBindings() { return {gpu::kTexelWords, gpu::kTexelQuads}; }

std::string messageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(GpuKernel, TexelViewsReadAndWriteTheirRanges) {
  auto ctx = GpuContext::create({"", true});
  const gpu::Kernel kernel(*ctx, texel_widen_spv, widenBindings(), sizeof(uint32_t));
  // The words from byte 64 on (a range, at an offset every device aligns to), the quads
  // into a whole buffer.
  constexpr uint32_t kCount = 100, kSkip = 16;
  gpu::Buffer words(*ctx, (kSkip + kCount) * 4, gpu::MemoryUse::Upload);
  gpu::Buffer quads(*ctx, kCount * 16 + 8, gpu::MemoryUse::Readback);  // not whole texels
  for (uint32_t i = 0; i < kSkip + kCount; ++i) words.as<uint32_t>()[i] = i < kSkip ? 7u : 3 * i;
  words.flushHostWrites();
  const std::size_t offset = ctx->impl().properties.limits.minTexelBufferOffsetAlignment;
  ASSERT_LE(offset, kSkip * 4);
  const gpu::Bindings bindings(kernel, {{&words, kSkip * 4, kCount * 4}, {&quads}});
  gpu::Sequence seq(*ctx);
  seq.begin();
  seq.dispatch(kernel, bindings, &kCount, sizeof kCount, (kCount + 63) / 64);
  seq.barrier();
  seq.end();
  seq.run();
  quads.invalidateForHostReads();
  for (uint32_t i = 0; i < kCount; ++i) {
    const uint32_t w = 3 * (kSkip + i);
    const uint32_t* q = quads.as<uint32_t>() + 4 * i;
    ASSERT_EQ(q[0], w) << i;
    ASSERT_EQ(q[1], w + 1) << i;
    ASSERT_EQ(q[2], 2 * w) << i;
    ASSERT_EQ(q[3], ~w) << i;
  }
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

TEST(GpuKernel, TexelRangesAndLimitsTheDeviceCannotTakeAreClearErrors) {
  auto ctx = GpuContext::create({"", true});
  const gpu::Kernel kernel(*ctx, texel_widen_spv, widenBindings(), sizeof(uint32_t));
  gpu::Buffer a(*ctx, 4096, gpu::MemoryUse::Upload), b(*ctx, 4096, gpu::MemoryUse::Readback);
  const std::size_t align = ctx->impl().properties.limits.minTexelBufferOffsetAlignment;
  // A range of 16-byte texels that is not whole texels.
  std::string msg = messageOf([&] { gpu::Bindings(kernel, {{&a}, {&b, 0, 24}}); });
  EXPECT_NE(msg.find("texel binding 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("whole texels"), std::string::npos) << msg;
  // A whole buffer smaller than one 16-byte texel.
  gpu::Buffer tiny(*ctx, 8, gpu::MemoryUse::Readback);
  msg = messageOf([&] { gpu::Bindings(kernel, std::vector<gpu::BufferRange>{{&a}, {&tiny}}); });
  EXPECT_NE(msg.find("holds no whole texel"), std::string::npos) << msg;
  // An offset the device does not align views to.
  if (align > 4) {
    msg = messageOf([&] { gpu::Bindings(kernel, {{&a, 4, 64}, {&b}}); });
    EXPECT_NE(msg.find("texel binding 0"), std::string::npos) << msg;
  }
  // A format no texel binding knows.
  msg = messageOf(
      [&] { gpu::Kernel(*ctx, texel_widen_spv, {gpu::storageTexels(VK_FORMAT_R8_UINT)}, 4); });
  EXPECT_NE(msg.find("is not one of"), std::string::npos) << msg;
  // More storage texel buffers than the device allows one shader stage (checked before
  // the shader is looked at).
  const uint32_t limit = ctx->impl().properties.limits.maxPerStageDescriptorStorageImages;
  if (limit < 4096) {
    msg = messageOf([&] {
      gpu::Kernel(*ctx, texel_widen_spv, std::vector<gpu::Binding>(limit + 1, gpu::kTexelWords), 4);
    });
    EXPECT_NE(msg.find("storage texel buffers, the device allows " + std::to_string(limit)),
              std::string::npos)
        << msg;
  }
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

}  // namespace
}  // namespace hulltrack
