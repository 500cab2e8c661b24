#include "gpu/sequence.hpp"

#include "gpu/context_impl.hpp"
#include "gpu/vk_check.hpp"

namespace hulltrack::gpu {

Sequence::Sequence(GpuContext& context) : ctx_(context.impl()) {
  VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pool.queueFamilyIndex = ctx_.queue_family;
  HT_VK(vkCreateCommandPool(ctx_.device, &pool, nullptr, &pool_));
  try {
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = pool_;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    HT_VK(vkAllocateCommandBuffers(ctx_.device, &alloc, &commands_));
    VkFenceCreateInfo fence{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    HT_VK(vkCreateFence(ctx_.device, &fence, nullptr, &fence_));
    // Timestamps are optional: without support (timestampComputeAndGraphics) the
    // timings are simply empty.
    if (ctx_.properties.limits.timestampComputeAndGraphics) {
      VkQueryPoolCreateInfo q{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
      q.queryType = VK_QUERY_TYPE_TIMESTAMP;
      q.queryCount = kMaxTimestamps;
      HT_VK(vkCreateQueryPool(ctx_.device, &q, nullptr, &queries_));
    }
  } catch (...) {
    if (fence_) vkDestroyFence(ctx_.device, fence_, nullptr);
    vkDestroyCommandPool(ctx_.device, pool_, nullptr);
    throw;
  }
}

Sequence::~Sequence() {
  if (queries_) vkDestroyQueryPool(ctx_.device, queries_, nullptr);
  vkDestroyFence(ctx_.device, fence_, nullptr);
  vkDestroyCommandPool(ctx_.device, pool_, nullptr);
}

void Sequence::begin() {
  HT_VK(vkResetCommandBuffer(commands_, 0));
  VkCommandBufferBeginInfo info{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  HT_VK(vkBeginCommandBuffer(commands_, &info));
  labels_.clear();
  if (queries_) vkCmdResetQueryPool(commands_, queries_, 0, kMaxTimestamps);
  recording_ = true;
  recorded_ = false;
}

void Sequence::copy(const Buffer& src, const Buffer& dst, std::size_t bytes,
                    std::size_t src_offset, std::size_t dst_offset) {
  if (src_offset + bytes > src.size() || dst_offset + bytes > dst.size())
    throw Error("gpu::Sequence::copy: range outside a buffer");
  VkBufferCopy region{src_offset, dst_offset, bytes};
  vkCmdCopyBuffer(commands_, src.handle(), dst.handle(), 1, &region);
}

void Sequence::fill(const Buffer& dst, uint32_t value, std::size_t bytes, std::size_t offset) {
  if (offset % 4 != 0 || bytes % 4 != 0 || offset + bytes > dst.size() || offset >= dst.size())
    throw Error("gpu::Sequence::fill: range outside the buffer or not whole words");
  vkCmdFillBuffer(commands_, dst.handle(), offset, bytes == 0 ? VK_WHOLE_SIZE : bytes, value);
}

void Sequence::bindForDispatch(const Kernel& kernel, const Bindings& bindings, const void* push,
                               std::size_t push_bytes) {
  if (push_bytes != kernel.pushConstantBytes())
    throw Error("gpu::Sequence::dispatch: kernel takes " +
                std::to_string(kernel.pushConstantBytes()) + " bytes of push constants, got " +
                std::to_string(push_bytes));
  vkCmdBindPipeline(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.pipeline());
  VkDescriptorSet set = bindings.set();
  vkCmdBindDescriptorSets(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.layout(), 0, 1, &set,
                          0, nullptr);
  if (push_bytes)
    vkCmdPushConstants(commands_, kernel.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0,
                       uint32_t(push_bytes), push);
}

void Sequence::dispatch(const Kernel& kernel, const Bindings& bindings, const void* push,
                        std::size_t push_bytes, uint32_t gx, uint32_t gy, uint32_t gz) {
  bindForDispatch(kernel, bindings, push, push_bytes);
  if (gx && gy && gz) vkCmdDispatch(commands_, gx, gy, gz);
}

void Sequence::dispatchIndirect(const Kernel& kernel, const Bindings& bindings, const void* push,
                                std::size_t push_bytes, const Buffer& groups, std::size_t offset) {
  if (offset % 4 != 0 || offset + 12 > groups.size())
    throw Error("gpu::Sequence::dispatchIndirect: the group counts lie outside the buffer");
  bindForDispatch(kernel, bindings, push, push_bytes);
  vkCmdDispatchIndirect(commands_, groups.handle(), offset);
}

void Sequence::barrier() {
  VkMemoryBarrier b{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  b.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                    VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT |
                    VK_ACCESS_HOST_READ_BIT;
  const VkPipelineStageFlags stages =
      VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  vkCmdPipelineBarrier(commands_, stages, stages | VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &b, 0,
                       nullptr, 0, nullptr);
}

void Sequence::timestamp(const std::string& label) {
  if (!queries_ || labels_.size() >= kMaxTimestamps) return;
  vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_,
                      uint32_t(labels_.size()));
  labels_.push_back(label);
}

void Sequence::end() {
  HT_VK(vkEndCommandBuffer(commands_));
  recording_ = false;
  recorded_ = true;
}

void Sequence::run() {
  if (!recorded_) throw Error("gpu::Sequence::run: nothing recorded (call begin() ... end())");
  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &commands_;
  HT_VK(vkQueueSubmit(ctx_.queue, 1, &submit, fence_));
  HT_VK(vkWaitForFences(ctx_.device, 1, &fence_, VK_TRUE, UINT64_MAX));
  HT_VK(vkResetFences(ctx_.device, 1, &fence_));
}

std::vector<Sequence::Timing> Sequence::timings() const {
  std::vector<Timing> out;
  if (!queries_ || labels_.size() < 2) return out;
  std::vector<uint64_t> ticks(labels_.size());
  HT_VK(vkGetQueryPoolResults(ctx_.device, queries_, 0, uint32_t(ticks.size()),
                              ticks.size() * sizeof(uint64_t), ticks.data(), sizeof(uint64_t),
                              VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  const double ns_per_tick = ctx_.properties.limits.timestampPeriod;
  for (std::size_t i = 1; i < ticks.size(); ++i)
    out.push_back({labels_[i], double(ticks[i] - ticks[i - 1]) * ns_per_tick * 1e-6});
  return out;
}

}  // namespace hulltrack::gpu
