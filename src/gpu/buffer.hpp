#pragma once
// A storage (or uniform) buffer with its own memory. Upload and Readback buffers stay mapped for
// their whole life; DeviceOnly buffers are reached through Sequence::copy().
#include <vulkan/vulkan.h>

#include <cstddef>
#include <memory>

#include "hulltrack/gpu.hpp"

namespace hulltrack::gpu {

enum class MemoryUse {
  DeviceOnly,  // device-local; fastest for the GPU, not host visible
  Upload,      // host-visible, written by the host, read by the GPU
  Readback,    // host-visible (cached when possible), written by the GPU, read by the host
};

class Buffer {
 public:
  Buffer(GpuContext& context, std::size_t bytes, MemoryUse use);
  ~Buffer();
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  std::size_t size() const { return bytes_; }
  MemoryUse use() const { return use_; }
  // True when the memory is device-local too (always on lavapipe and integrated GPUs):
  // then shaders may read an Upload buffer directly with no copy.
  bool deviceLocal() const { return device_local_; }
  // Host pointer of an Upload or Readback buffer (nullptr for DeviceOnly).
  void* mapped() const { return mapped_; }
  template <typename T>
  T* as() const { return static_cast<T*>(mapped_); }
  // Make host writes visible to the device / device writes visible to the host; no-ops on
  // coherent memory (always the case on lavapipe).
  void flushHostWrites() const;
  void invalidateForHostReads() const;

 private:
  GpuContext::Impl& ctx_;
  std::size_t bytes_;
  MemoryUse use_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  void* mapped_ = nullptr;
  bool coherent_ = true;
  bool device_local_ = false;
};

}  // namespace hulltrack::gpu

namespace hulltrack::gpu {

// A DeviceOnly buffer holding a copy of `bytes` bytes at `data` (through a staging
// buffer and one submitted copy). For tables uploaded once, such as the voxel LUT.
std::unique_ptr<Buffer> makeDeviceBuffer(GpuContext& context, const void* data, std::size_t bytes);

}  // namespace hulltrack::gpu
