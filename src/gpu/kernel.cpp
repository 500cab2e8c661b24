#include "gpu/kernel.hpp"

#include "gpu/context_impl.hpp"
#include "gpu/vk_check.hpp"

namespace hulltrack::gpu {

Kernel::Kernel(GpuContext& context, std::span<const uint32_t> spirv, uint32_t storage_buffer_count,
               uint32_t push_constant_bytes, uint32_t uniform_buffer_count,
               std::span<const uint32_t> specialization)
    : ctx_(context.impl()),
      storage_count_(storage_buffer_count),
      push_bytes_(push_constant_bytes),
      uniform_count_(uniform_buffer_count) {
  if (push_constant_bytes > ctx_.properties.limits.maxPushConstantsSize)
    throw Error("gpu::Kernel: push constants of " + std::to_string(push_constant_bytes) +
                " bytes exceed the device limit");
  // Built step by step; on a throw the destructor is not run, so clean up here.
  try {
    VkShaderModuleCreateInfo module{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    module.codeSize = spirv.size_bytes();
    module.pCode = spirv.data();
    HT_VK(vkCreateShaderModule(ctx_.device, &module, nullptr, &module_));

    std::vector<VkDescriptorSetLayoutBinding> bindings(storage_buffer_count + uniform_buffer_count);
    for (uint32_t i = 0; i < bindings.size(); ++i)
      bindings[i] = {i,
                     i < storage_buffer_count ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER
                                              : VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER,
                     1, VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    VkDescriptorSetLayoutCreateInfo set{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    set.bindingCount = uint32_t(bindings.size());
    set.pBindings = bindings.data();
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
    HT_VK(vkCreateComputePipelines(ctx_.device, VK_NULL_HANDLE, 1, &pipeline, nullptr,
                                   &pipeline_));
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
  const uint32_t storage = kernel.storageBufferCount();
  const uint32_t uniform = uint32_t(ranges.size()) - storage;
  VkDescriptorPoolSize sizes[2];
  uint32_t size_count = 0;
  if (storage) sizes[size_count++] = {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, storage};
  if (uniform) sizes[size_count++] = {VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, uniform};
  VkDescriptorPoolCreateInfo pool{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pool.maxSets = 1;
  pool.poolSizeCount = size_count;
  pool.pPoolSizes = sizes;
  HT_VK(vkCreateDescriptorPool(ctx_.device, &pool, nullptr, &pool_));
  try {
    VkDescriptorSetLayout layout = kernel.setLayout();
    VkDescriptorSetAllocateInfo alloc{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    alloc.descriptorPool = pool_;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &layout;
    HT_VK(vkAllocateDescriptorSets(ctx_.device, &alloc, &set_));
  } catch (...) {
    vkDestroyDescriptorPool(ctx_.device, pool_, nullptr);
    throw;
  }
  std::vector<VkDescriptorBufferInfo> infos(ranges.size());
  std::vector<VkWriteDescriptorSet> writes(ranges.size());
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    infos[i] = {ranges[i].buffer->handle(), ranges[i].offset,
                ranges[i].bytes ? VkDeviceSize(ranges[i].bytes) : VK_WHOLE_SIZE};
    writes[i] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    writes[i].dstSet = set_;
    writes[i].dstBinding = uint32_t(i);
    writes[i].descriptorCount = 1;
    writes[i].descriptorType =
        i < storage ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    writes[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(ctx_.device, uint32_t(writes.size()), writes.data(), 0, nullptr);
}

Bindings::~Bindings() { vkDestroyDescriptorPool(ctx_.device, pool_, nullptr); }

}  // namespace hulltrack::gpu
