#pragma once
// A compute pipeline built from embedded SPIR-V, and the descriptor sets that bind
// buffers to it. All bindings are in set 0, numbered in the order given: storage buffers,
// uniform buffers, or storage texel buffers (a buffer seen through a view of one format,
// GLSL's imageBuffer); the entry point is "main"; parameters travel as push constants,
// and variants of one shader as specialization constants.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <vector>

#include "gpu/buffer.hpp"

namespace hulltrack::gpu {

// What a kernel binds at one binding number.
struct Binding {
  enum Kind { StorageBuffer, UniformBuffer, StorageTexels };
  Kind kind = StorageBuffer;
  // StorageTexels: the view's format, which the shader's format qualifier names
  // (r32ui = VK_FORMAT_R32_UINT, rgba32ui = VK_FORMAT_R32G32B32A32_UINT: both formats
  // every Vulkan device supports for storage texel buffers).
  VkFormat format = VK_FORMAT_UNDEFINED;
};
inline Binding storageTexels(VkFormat format) { return {Binding::StorageTexels, format}; }
// The bindings the shaders use: tables read through views of 32-bit words (GLSL r32ui) or
// 16-byte texels (rgba32ui), and what they write as storage buffers.
inline const Binding kTexelWords = storageTexels(VK_FORMAT_R32_UINT);
inline const Binding kTexelQuads = storageTexels(VK_FORMAT_R32G32B32A32_UINT);
inline const Binding kStorageBuffer{Binding::StorageBuffer};
inline const Binding kUniformBuffer{Binding::UniformBuffer};

class Kernel {
 public:
  // `specialization[i]` is the value of the shader's specialization constant with
  // constant_id i (32 bits each; a bool is 0 or 1); without it the shader's defaults.
  // `bindings[i]` is what binding i takes. Throws hulltrack::Error when the shader binds
  // more of a kind than the device allows one stage, or a texel binding's format is not
  // one the device (or Bindings) supports for storage texel buffers.
  Kernel(GpuContext& context, std::span<const uint32_t> spirv, std::vector<Binding> bindings,
         uint32_t push_constant_bytes, std::span<const uint32_t> specialization = {});
  ~Kernel();
  Kernel(const Kernel&) = delete;
  Kernel& operator=(const Kernel&) = delete;

  VkPipeline pipeline() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  VkDescriptorSetLayout setLayout() const { return set_layout_; }
  uint32_t bindingCount() const { return uint32_t(bindings_.size()); }
  const std::vector<Binding>& bindings() const { return bindings_; }
  uint32_t pushConstantBytes() const { return push_bytes_; }
  GpuContext::Impl& context() const { return ctx_; }

 private:
  void release();  // destroys what was created so far (also on a failed construction)
  GpuContext::Impl& ctx_;
  std::vector<Binding> bindings_;
  uint32_t push_bytes_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
};

// A range of a buffer to bind; bytes = 0 means up to the buffer's end.
struct BufferRange {
  const Buffer* buffer = nullptr;
  std::size_t offset = 0, bytes = 0;
};

// One descriptor set binding `buffers[i]` to binding i of `kernel` (whole buffers, or
// ranges: a uniform buffer's range may be at most the device's maxUniformBufferRange; a
// texel binding's, at most maxTexelBufferElements texels, from an offset that is a
// multiple of minTexelBufferOffsetAlignment). Owns the views of its texel bindings.
class Bindings {
 public:
  Bindings(const Kernel& kernel, const std::vector<const Buffer*>& buffers);
  Bindings(const Kernel& kernel, const std::vector<BufferRange>& ranges);
  ~Bindings();
  Bindings(const Bindings&) = delete;
  Bindings& operator=(const Bindings&) = delete;

  VkDescriptorSet set() const { return set_; }

 private:
  GpuContext::Impl& ctx_;
  VkDescriptorPool pool_ = VK_NULL_HANDLE;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
  std::vector<VkBufferView> views_;  // per binding; VK_NULL_HANDLE for a buffer binding
};

}  // namespace hulltrack::gpu
