#include "gpu/buffer.hpp"

#include "gpu/context_impl.hpp"
#include "gpu/vk_check.hpp"

namespace hulltrack::gpu {

Buffer::Buffer(GpuContext& context, std::size_t bytes, MemoryUse use)
    : ctx_(context.impl()), bytes_(bytes), use_(use) {
  if (bytes == 0) throw Error("gpu::Buffer: a buffer needs at least one byte");
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = bytes;
  info.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT |
               VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
               VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  HT_VK(vkCreateBuffer(ctx_.device, &info, nullptr, &buffer_));
  try {
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(ctx_.device, buffer_, &req);
    VkMemoryPropertyFlags required = 0, preferred = 0;
    switch (use) {
      case MemoryUse::DeviceOnly:
        preferred = VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
        break;
      case MemoryUse::Upload:
        required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
        preferred = VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
        break;
      case MemoryUse::Readback:
        required = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
        preferred = VK_MEMORY_PROPERTY_HOST_CACHED_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
        break;
    }
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = req.size;
    alloc.memoryTypeIndex = ctx_.memoryType(req.memoryTypeBits, required, preferred);
    coherent_ = ctx_.memory.memoryTypes[alloc.memoryTypeIndex].propertyFlags &
                VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    device_local_ = ctx_.memory.memoryTypes[alloc.memoryTypeIndex].propertyFlags &
                    VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
    HT_VK(vkAllocateMemory(ctx_.device, &alloc, nullptr, &memory_));
    HT_VK(vkBindBufferMemory(ctx_.device, buffer_, memory_, 0));
    if (use != MemoryUse::DeviceOnly)
      HT_VK(vkMapMemory(ctx_.device, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
  } catch (...) {
    if (memory_) vkFreeMemory(ctx_.device, memory_, nullptr);
    vkDestroyBuffer(ctx_.device, buffer_, nullptr);
    throw;
  }
}

Buffer::~Buffer() {
  if (mapped_) vkUnmapMemory(ctx_.device, memory_);
  vkDestroyBuffer(ctx_.device, buffer_, nullptr);
  vkFreeMemory(ctx_.device, memory_, nullptr);
}

void Buffer::flushHostWrites() const {
  if (coherent_ || !mapped_) return;
  VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0,
                            VK_WHOLE_SIZE};
  HT_VK(vkFlushMappedMemoryRanges(ctx_.device, 1, &range));
}

void Buffer::invalidateForHostReads() const {
  if (coherent_ || !mapped_) return;
  VkMappedMemoryRange range{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, memory_, 0,
                            VK_WHOLE_SIZE};
  HT_VK(vkInvalidateMappedMemoryRanges(ctx_.device, 1, &range));
}

}  // namespace hulltrack::gpu
