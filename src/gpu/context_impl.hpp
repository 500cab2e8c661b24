#pragma once
// The Vulkan handles behind GpuContext. Internal to the library.
#include <vulkan/vulkan.h>

#include <atomic>

#include "hulltrack/gpu.hpp"

namespace hulltrack {

struct GpuContext::Impl {
  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
  bool owns = false;  // true: instance and device were created here and are destroyed here
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties{};
  VkPhysicalDeviceMemoryProperties memory{};
  GpuDeviceInfo info;
  std::atomic<std::size_t> validation_messages{0};

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl();

  // Index of a memory type allowed by `type_bits` having all `required` flags,
  // preferring one that also has `preferred`. Throws when none fits.
  uint32_t memoryType(uint32_t type_bits, VkMemoryPropertyFlags required,
                      VkMemoryPropertyFlags preferred) const;
};

}  // namespace hulltrack
