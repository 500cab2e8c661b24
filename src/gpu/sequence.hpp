#pragma once
// GPU work recorded once as explicit operations (copy, dispatch, barrier, timestamp) and
// replayed every frame with run(); host<->device copies are operations of their own, so
// the per-stage cost is visible (Kompute's model).
#include <vulkan/vulkan.h>

#include <string>
#include <vector>

#include "gpu/buffer.hpp"
#include "gpu/kernel.hpp"

namespace hulltrack::gpu {

class Sequence {
 public:
  explicit Sequence(GpuContext& context);
  ~Sequence();
  Sequence(const Sequence&) = delete;
  Sequence& operator=(const Sequence&) = delete;

  void begin();  // starts (re-)recording; previous recording is discarded
  void copy(const Buffer& src, const Buffer& dst, std::size_t bytes, std::size_t src_offset = 0,
            std::size_t dst_offset = 0);
  // `value` into `bytes` bytes of `dst` from `offset` (multiples of 4; 0 bytes: to the end).
  void fill(const Buffer& dst, uint32_t value, std::size_t bytes = 0, std::size_t offset = 0);
  void dispatch(const Kernel& kernel, const Bindings& bindings, const void* push,
                std::size_t push_bytes, uint32_t groups_x, uint32_t groups_y = 1,
                uint32_t groups_z = 1);
  // The same with the group counts read when the work runs: three 32-bit words (x, y, z)
  // at `offset` of `groups`, which the host may rewrite between runs.
  void dispatchIndirect(const Kernel& kernel, const Bindings& bindings, const void* push,
                        std::size_t push_bytes, const Buffer& groups, std::size_t offset = 0);
  // Makes every earlier transfer/compute write visible to every later transfer/compute
  // access and to the host.
  void barrier();
  // Records a GPU timestamp with a label; after run(), timings() gives the milliseconds
  // between consecutive timestamps ("label" = time from the previous mark to this one).
  void timestamp(const std::string& label);
  void end();
  void run();  // submit and wait for completion

  struct Timing {
    std::string label;
    double ms;
  };
  std::vector<Timing> timings() const;

 private:
  void bindForDispatch(const Kernel& kernel, const Bindings& bindings, const void* push,
                       std::size_t push_bytes);
  GpuContext::Impl& ctx_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer commands_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  std::vector<std::string> labels_;
  bool recording_ = false;
  bool recorded_ = false;
  static constexpr uint32_t kMaxTimestamps = 32;
};

}  // namespace hulltrack::gpu
