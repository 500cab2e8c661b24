#pragma once
// VkResult checking, in release builds too: every Vulkan call that returns a VkResult
// goes through vkCheck(), which throws GpuError carrying the result and the call.
#include <vulkan/vulkan.h>

#include <string>

#include "hulltrack/error.hpp"

namespace hulltrack::gpu {

class GpuError : public Error {
 public:
  GpuError(VkResult result, const std::string& what);
  VkResult result() const { return result_; }

 private:
  VkResult result_;
};

const char* resultName(VkResult result);

inline void vkCheck(VkResult result, const char* call) {
  if (result != VK_SUCCESS) throw GpuError(result, call);
}

}  // namespace hulltrack::gpu

#define HT_VK(call) ::hulltrack::gpu::vkCheck((call), #call)
