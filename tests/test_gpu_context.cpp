#include <gtest/gtest.h>
#include <vulkan/vulkan.h>

#include <cstdlib>

#include "gpu/buffer.hpp"
#include "gpu/context_impl.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/error.hpp"
#include "hulltrack/gpu.hpp"

namespace hulltrack {
namespace {

TEST(GpuContext, ListsAtLeastOneDevice) {
  const auto devices = listGpuDevices();
  ASSERT_FALSE(devices.empty());
  for (const auto& d : devices) EXPECT_FALSE(d.name.empty());
}

TEST(GpuContext, CreatesWithValidationAndSaysWhichDevice) {
  auto ctx = GpuContext::create({"", true});
  EXPECT_TRUE(ctx->ownsDevice());
  EXPECT_FALSE(ctx->device().name.empty());
  EXPECT_FALSE(ctx->device().type.empty());
  EXPECT_EQ(ctx->validationMessages(), 0u);
}

TEST(GpuContext, PicksByIndexAndByName) {
  const auto devices = listGpuDevices();
  auto by_index = GpuContext::create({std::to_string(devices.size() - 1), true});
  EXPECT_EQ(by_index->device().index, devices.size() - 1);
  const std::string part = devices[0].name.substr(0, 4);
  auto by_name = GpuContext::create({part, true});
  EXPECT_NE(by_name->device().name.find(part), std::string::npos);
}

TEST(GpuContext, UnknownDeviceIsAClearError) {
  try {
    GpuContext::create({"no-such-gpu-xyz", true});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("no-such-gpu-xyz"), std::string::npos) << msg;
    EXPECT_NE(msg.find("available"), std::string::npos) << msg;
  }
  EXPECT_THROW(GpuContext::create({"999", true}), Error);
}

TEST(GpuContext, BufferCopyRoundTrip) {
  auto ctx = GpuContext::create({"", true});
  gpu::Buffer up(*ctx, 1024, gpu::MemoryUse::Upload);
  gpu::Buffer mid(*ctx, 1024, gpu::MemoryUse::DeviceOnly);
  gpu::Buffer down(*ctx, 1024, gpu::MemoryUse::Readback);
  for (int i = 0; i < 256; ++i) up.as<uint32_t>()[i] = uint32_t(i * 7 + 1);
  up.flushHostWrites();
  gpu::Sequence seq(*ctx);
  seq.begin();
  seq.timestamp("start");
  seq.copy(up, mid, 1024);
  seq.barrier();
  seq.copy(mid, down, 1024);
  seq.barrier();
  seq.timestamp("copies");
  seq.end();
  seq.run();
  down.invalidateForHostReads();
  for (int i = 0; i < 256; ++i) ASSERT_EQ(down.as<uint32_t>()[i], uint32_t(i * 7 + 1));
  const auto t = seq.timings();
  if (!t.empty()) {
    EXPECT_EQ(t[0].label, "copies");
    EXPECT_GE(t[0].ms, 0.0);
  }
}

}  // namespace
}  // namespace hulltrack

namespace hulltrack {
namespace {

// The suite's own safety net must work: a deliberate misuse reaches the handler.
TEST(GpuContext, ValidationMessagesReachTheHandler) {
  std::vector<std::string> seen;
  setValidationHandler([&](const std::string& m) { seen.push_back(m); });
  {
    auto ctx = GpuContext::create({"", true});
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = 0;  // invalid: VUID-VkBufferCreateInfo-size-00912
    info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    VkBuffer buffer = VK_NULL_HANDLE;
    if (vkCreateBuffer(ctx->impl().device, &info, nullptr, &buffer) == VK_SUCCESS && buffer)
      vkDestroyBuffer(ctx->impl().device, buffer, nullptr);
    EXPECT_GE(ctx->validationMessages(), 1u);
  }
  setValidationHandler([](const std::string& message) {
    ADD_FAILURE() << "Vulkan validation message: " << message;
  });
  ASSERT_FALSE(seen.empty());
  EXPECT_NE(seen[0].find("size"), std::string::npos) << seen[0];
}

}  // namespace
}  // namespace hulltrack
