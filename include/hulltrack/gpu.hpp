#pragma once
// The Vulkan context hulltrack runs its compute stages on.
//
// Either hulltrack creates its own instance and device (create()), picking the best
// device (discrete > integrated > virtual > CPU such as Mesa lavapipe) or the one it is
// told (GpuOptions::device, else the HULLTRACK_DEVICE environment variable: a name
// substring or an index from listGpuDevices()); or it ADOPTS the handles of a host
// application (adopt()), then it destroys none of them — only the objects it created
// itself on that device (buffers, pipelines, command pools).
//
// No <vulkan/vulkan.h> is needed to use this header: the handle types are declared here
// exactly as Vulkan declares them.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

typedef struct VkInstance_T* VkInstance;
typedef struct VkPhysicalDevice_T* VkPhysicalDevice;
typedef struct VkDevice_T* VkDevice;
typedef struct VkQueue_T* VkQueue;

namespace hulltrack {

struct GpuOptions {
  // Device to use: "" = best available (or HULLTRACK_DEVICE when set), else a
  // case-insensitive substring of the device name, or its index in listGpuDevices().
  std::string device;
  // Enable the Khronos validation layer (also enabled by HULLTRACK_VALIDATION=1).
  // Every validation message goes to the validation handler (setValidationHandler).
  bool validation = false;
};

struct GpuDeviceInfo {
  uint32_t index = 0;      // position in listGpuDevices()
  std::string name;        // e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string type;        // "discrete", "integrated", "virtual", "cpu", "other"
  std::string api_version; // e.g. "1.3.230"
};

// The host application's handles, for GpuContext::adopt(). The queue must belong to
// `queue_family_index`, which must support compute. hulltrack submits to that queue from
// the calling thread only; the host must not use the queue concurrently.
struct HostVulkanDevice {
  VkInstance instance = nullptr;
  VkPhysicalDevice physical_device = nullptr;
  VkDevice device = nullptr;
  VkQueue queue = nullptr;
  uint32_t queue_family_index = 0;
};

// Receives each validation-layer message of contexts hulltrack created. The default
// prints to stderr; the test suite installs one that fails the running test.
void setValidationHandler(std::function<void(const std::string& message)> handler);

// Lists the Vulkan physical devices. Throws hulltrack::Error when Vulkan itself is
// missing or reports no device ("install mesa-vulkan-drivers").
std::vector<GpuDeviceInfo> listGpuDevices();

class GpuContext {
 public:
  // Creates an instance and device. Throws hulltrack::Error (with the VkResult) on
  // failure, naming the available devices when the requested one is absent.
  static std::shared_ptr<GpuContext> create(const GpuOptions& options = {});
  // Uses a host application's instance, device and queue without owning them.
  static std::shared_ptr<GpuContext> adopt(const HostVulkanDevice& host);

  ~GpuContext();
  GpuContext(const GpuContext&) = delete;
  GpuContext& operator=(const GpuContext&) = delete;

  const GpuDeviceInfo& device() const;
  bool ownsDevice() const;  // false for an adopted device
  // Number of validation messages received by this context (own contexts only).
  std::size_t validationMessages() const;
  // Blocks until the device has finished all work hulltrack submitted.
  void waitIdle() const;

  struct Impl;  // defined in src/gpu/context_impl.hpp
  Impl& impl() { return *impl_; }
  const Impl& impl() const { return *impl_; }

 private:
  explicit GpuContext(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hulltrack
