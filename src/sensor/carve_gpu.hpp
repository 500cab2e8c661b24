#pragma once
// The GPU carving stage: the voxel LUT lives on the device; each frame records
// carve -> scan -> compact over a mask buffer, and the compacted list (grid indices and
// world centres, in grid order) lands in host-visible memory. The CPU twin is
// carveHull() in hull.hpp; both give the same list on the same masks.
#include <memory>
#include <vector>

#include "gpu/buffer.hpp"
#include "gpu/kernel.hpp"
#include "gpu/sequence.hpp"
#include "hulltrack/hull.hpp"

namespace hulltrack::detail {

class GpuCarveStage {
 public:
  GpuCarveStage(GpuContext& context, const VoxelLut& lut);

  // The masks to carve from: camera c's mask (1 byte per pixel, non-zero = foreground,
  // rows contiguous) starts at byte mask_offsets[c] of `masks`. Offsets must be multiples
  // of 4. Call again when the mask buffer changes.
  void bindMasks(const gpu::Buffer& masks, const std::vector<std::size_t>& mask_offsets);
  // Records carve, scan and compact, with barriers, into `seq`.
  void record(gpu::Sequence& seq) const;
  // After the recorded work has run: the occupied voxels.
  std::size_t occupiedCount() const;
  void read(VoxelList& out) const;

  // Uploads the masks of a frame, runs the whole stage and reads the list back: for
  // tests and one-off use (the Sensor records into its own frame sequence instead).
  void carve(const std::vector<cv::Mat>& masks, VoxelList& out);

 private:
  GpuContext& context_;
  const VoxelGrid grid_;
  const uint32_t candidate_count_, camera_count_, word_count_;
  std::vector<cv::Size> sizes_;
  std::unique_ptr<gpu::Buffer> lut_, candidates_, mask_offsets_;
  gpu::Buffer occupancy_, counts_, offsets_, total_, out_indices_, out_positions_;
  gpu::Kernel carve_, scan_, compact_;
  std::unique_ptr<gpu::Bindings> carve_bindings_;
  gpu::Bindings scan_bindings_, compact_bindings_;
  // For carve(): an upload buffer of the masks and a sequence recorded on first use.
  std::unique_ptr<gpu::Buffer> own_masks_;
  std::unique_ptr<gpu::Sequence> own_sequence_;
};

}  // namespace hulltrack::detail
