#include "gpu/kernel.hpp"

#include <algorithm>

#include "gpu/context_impl.hpp"
#include "gpu/vk_check.hpp"

namespace hulltrack::gpu {

namespace {

VkDescriptorType descriptorType(Binding::Kind kind) {
  switch (kind) {
    case Binding::StorageBuffer:
      return VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    case Binding::UniformBuffer:
      return VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    case Binding::StorageTexels:
      return VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER;
  }
  throw Error("gpu::Kernel: unknown binding kind");
}

std::string kindName(Binding::Kind kind) {
  switch (kind) {
    case Binding::StorageBuffer:
      return "storage buffers";
    case Binding::UniformBuffer:
      return "uniform buffers";
    case Binding::StorageTexels:
      return "storage texel buffers";
  }
  return "bindings";
}

// Bytes per texel of the formats a texel binding may take.
std::size_t texelBytes(VkFormat format) {
  switch (format) {
    case VK_FORMAT_R32_UINT:
      return 4;
    case VK_FORMAT_R32G32B32A32_UINT:
      return 16;
    default:
      throw Error("gpu::Kernel: texel format " + std::to_string(int(format)) +
                  " is not one of R32_UINT, R32G32B32A32_UINT");
  }
}

}  // namespace

Kernel::Kernel(GpuContext& context, std::span<const uint32_t> spirv, std::vector<Binding> bindings,
               uint32_t push_constant_bytes, std::span<const uint32_t> specialization)
    : ctx_(context.impl()), bindings_(std::move(bindings)), push_bytes_(push_constant_bytes) {
  if (push_constant_bytes > ctx_.properties.limits.maxPushConstantsSize)
    throw Error("gpu::Kernel: push constants of " + std::to_string(push_constant_bytes) +
                " bytes exceed the device limit");
  // The device's per-stage limits on each kind (storage texel buffers count as storage
  // images); Vulkan guarantees only 4 storage images, 4 storage and 12 uniform buffers.
  const VkPhysicalDeviceLimits& limits = ctx_.properties.limits;
  const std::pair<Binding::Kind, uint32_t> allowed[] = {
      {Binding::StorageBuffer, limits.maxPerStageDescriptorStorageBuffers},
      {Binding::UniformBuffer, limits.maxPerStageDescriptorUniformBuffers},
      {Binding::StorageTexels, limits.maxPerStageDescriptorStorageImages}};
  for (const auto& [kind, limit] : allowed) {
    const auto n = std::count_if(bindings_.begin(), bindings_.end(),
                                 [kind = kind](const Binding& b) { return b.kind == kind; });
    if (uint32_t(n) > limit)
      throw Error("gpu::Kernel: the shader binds " + std::to_string(n) + " " + kindName(kind) +
                  ", the device allows " + std::to_string(limit) + " per shader stage");
  }
  for (const Binding& b : bindings_) {
    if (b.kind != Binding::StorageTexels) continue;
    texelBytes(b.format);  // one of the formats Bindings knows
    VkFormatProperties props;
    vkGetPhysicalDeviceFormatProperties(ctx_.physical, b.format, &props);
    if (!(props.bufferFeatures & VK_FORMAT_FEATURE_STORAGE_TEXEL_BUFFER_BIT))
      throw Error("gpu::Kernel: the device does not support format " +
                  std::to_string(int(b.format)) + " for storage texel buffers");
  }
  // Built step by step; on a throw the destructor is not run, so clean up here.
  try {
    VkShaderModuleCreateInfo module{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    module.codeSize = spirv.size_bytes();
    module.pCode = spirv.data();
    HT_VK(vkCreateShaderModule(ctx_.device, &module, nullptr, &module_));

    std::vector<VkDescriptorSetLayoutBinding> layout_bindings(bindings_.size());
    for (uint32_t i = 0; i < layout_bindings.size(); ++i)
      layout_bindings[i] = {i, descriptorType(bindings_[i].kind), 1, VK_SHADER_STAGE_COMPUTE_BIT,
                            nullptr};
    VkDescriptorSetLayoutCreateInfo set{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    set.bindingCount = uint32_t(layout_bindings.size());
    set.pBindings = layout_bindings.data();
    HT_VK(vkCreateDescriptorSetLayout(ctx_.device, &set, nullptr, &set_layout_));

    VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, push_constant_bytes};
    VkPipelineLayoutCreateInfo layout{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layout.setLayoutCount = 1;
    layout.pSetLayouts = &set_layout_;
    layout.pushConstantRangeCount = push_constant_bytes ? 1 : 0;
    layout.pPushConstantRanges = &range;
    HT_VK(vkCreatePipelineLayout(ctx_.device, &layout, nullptr, &layout_));

    VkComputePipelineCreateInfo pipeline{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    pipeline.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    pipeline.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    pipeline.stage.module = module_;
    pipeline.stage.pName = "main";
    std::vector<VkSpecializationMapEntry> entries;
    for (uint32_t i = 0; i < specialization.size(); ++i)
      entries.push_back({i, uint32_t(i * sizeof(uint32_t)), sizeof(uint32_t)});
    const VkSpecializationInfo constants{uint32_t(entries.size()), entries.data(),
                                         specialization.size_bytes(), specialization.data()};
    if (!specialization.empty()) pipeline.stage.pSpecializationInfo = &constants;
    pipeline.layout = layout_;
    HT_VK(vkCreateComputePipelines(ctx_.device, VK_NULL_HANDLE, 1, &pipeline, nullptr, &pipeline_));
  } catch (...) {
    release();
    throw;
  }
}

Kernel::~Kernel() { release(); }

void Kernel::release() {
  if (pipeline_) vkDestroyPipeline(ctx_.device, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(ctx_.device, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(ctx_.device, set_layout_, nullptr);
  if (module_) vkDestroyShaderModule(ctx_.device, module_, nullptr);
  pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  module_ = VK_NULL_HANDLE;
}

namespace {
std::vector<BufferRange> wholeBuffers(const std::vector<const Buffer*>& buffers) {
  std::vector<BufferRange> ranges;
  for (const Buffer* b : buffers) ranges.push_back({b, 0, 0});
  return ranges;
}
}  // namespace

Bindings::Bindings(const Kernel& kernel, const std::vector<const Buffer*>& buffers)
    : Bindings(kernel, wholeBuffers(buffers)) {}

Bindings::Bindings(const Kernel& kernel, const std::vector<BufferRange>& ranges)
    : ctx_(kernel.context()) {
  if (ranges.size() != kernel.bindingCount())
    throw Error("gpu::Bindings: kernel takes " + std::to_string(kernel.bindingCount()) +
                " buffers, got " + std::to_string(ranges.size()));
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (!ranges[i].buffer) throw Error("gpu::Bindings: buffer " + std::to_string(i) + " is null");
    if (ranges[i].offset + ranges[i].bytes > ranges[i].buffer->size() ||
        ranges[i].offset >= ranges[i].buffer->size())
      throw Error("gpu::Bindings: range of binding " + std::to_string(i) + " outside its buffer");
  }
  const std::vector<Binding>& kinds = kernel.bindings();
  const VkPhysicalDeviceLimits& limits = ctx_.properties.limits;
  // Per texel binding its view's bytes: the range, or a whole buffer's whole texels up to
  // its end (VK_WHOLE_SIZE would need the buffer's size to be whole texels).
  std::vector<VkDeviceSize> view_bytes(ranges.size(), 0);
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    if (kinds[i].kind != Binding::StorageTexels) continue;
    const std::size_t bytes =
        ranges[i].bytes ? ranges[i].bytes : ranges[i].buffer->size() - ranges[i].offset;
    const std::size_t texel = texelBytes(kinds[i].format);
    if ((ranges[i].bytes && bytes % texel != 0) ||
        ranges[i].offset % limits.minTexelBufferOffsetAlignment != 0)
      throw Error("gpu::Bindings: texel binding " + std::to_string(i) + "'s range (offset " +
                  std::to_string(ranges[i].offset) + ", " + std::to_string(bytes) +
                  " bytes) is not whole texels from an aligned offset");
    if (bytes < texel)
      throw Error("gpu::Bindings: texel binding " + std::to_string(i) + "'s range of " +
                  std::to_string(bytes) + " bytes holds no whole texel of " +
                  std::to_string(texel) + " bytes");
    if (bytes / texel > limits.maxTexelBufferElements)
      throw Error("gpu::Bindings: texel binding " + std::to_string(i) + " needs " +
                  std::to_string(bytes / texel) + " texels, the device's limit is " +
                  std::to_string(limits.maxTexelBufferElements));
    view_bytes[i] = bytes / texel * texel;
  }
  std::vector<VkDescriptorPoolSize> sizes;
  for (const Binding& b : kinds) {
    const VkDescriptorType type = descriptorType(b.kind);
    auto same = [&](const VkDescriptorPoolSize& s) { return s.type == type; };
    if (auto it = std::find_if(sizes.begin(), sizes.end(), same); it != sizes.end())
      ++it->descriptorCount;
    else
      sizes.push_back({type, 1});
  }
  VkDescriptorPoolCreateInfo pool{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pool.maxSets = 1;
  pool.poolSizeCount = uint32_t(sizes.size());
  pool.pPoolSizes = sizes.data();
  HT_VK(vkCreateDescriptorPool(ctx_.device, &pool, nullptr, &pool_));
  try {
    VkDescriptorSetLayout layout = kernel.setLayout();
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = pool_;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &layout;
    HT_VK(vkAllocateDescriptorSets(ctx_.device, &alloc, &set_));
    std::vector<VkDescriptorBufferInfo> infos(ranges.size());
    // One slot per binding, so the writes can point at them; VK_NULL_HANDLE where the
    // binding is a buffer (destroying a null view is a no-op).
    views_.assign(ranges.size(), VK_NULL_HANDLE);
    std::vector<VkWriteDescriptorSet> writes(ranges.size());
    for (std::size_t i = 0; i < ranges.size(); ++i) {
      writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
      writes[i].dstSet = set_;
      writes[i].dstBinding = uint32_t(i);
      writes[i].descriptorCount = 1;
      writes[i].descriptorType = descriptorType(kinds[i].kind);
      if (kinds[i].kind == Binding::StorageTexels) {
        VkBufferViewCreateInfo view{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
        view.buffer = ranges[i].buffer->handle();
        view.format = kinds[i].format;
        view.offset = ranges[i].offset;
        view.range = view_bytes[i];
        HT_VK(vkCreateBufferView(ctx_.device, &view, nullptr, &views_[i]));
        writes[i].pTexelBufferView = &views_[i];
      } else {
        infos[i] = {ranges[i].buffer->handle(), ranges[i].offset,
                    ranges[i].bytes ? VkDeviceSize(ranges[i].bytes) : VK_WHOLE_SIZE};
        writes[i].pBufferInfo = &infos[i];
      }
    }
    vkUpdateDescriptorSets(ctx_.device, uint32_t(writes.size()), writes.data(), 0, nullptr);
  } catch (...) {
    for (VkBufferView v : views_) vkDestroyBufferView(ctx_.device, v, nullptr);
    vkDestroyDescriptorPool(ctx_.device, pool_, nullptr);
    throw;
  }
}

Bindings::~Bindings() {
  for (VkBufferView v : views_) vkDestroyBufferView(ctx_.device, v, nullptr);
  vkDestroyDescriptorPool(ctx_.device, pool_, nullptr);
}

}  // namespace hulltrack::gpu
