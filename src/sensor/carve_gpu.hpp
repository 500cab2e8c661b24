#pragma once
// The GPU carving stage: the voxel LUT lives on the device; each frame the host
// summarises the masks into foreground tiles (summariseMasks), then the recorded
// cull -> carve -> scan -> compact runs over the mask buffer, and the compacted list (grid
// indices and world centres, in grid order) lands in host-visible memory. The CPU twin is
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
  // The cull pass runs from this many candidates on. It pays where a run of 32 is short
  // against the person's image: on lavapipe (bench rig, one run) carving took 31 -> 21 ms
  // with it at half-inch (3.9 M candidates), but 4.2 -> 5.3 ms at one-inch (0.5 M), where
  // half the runs touch the person's image in every camera anyway and the fills, the cull
  // pass and the host's summary cost more than they save.
  static constexpr std::size_t kCullFromCandidates = 1'000'000;

  GpuCarveStage(GpuContext& context, const VoxelLut& lut);

  // The masks to carve from: camera c's mask (1 byte per pixel, non-zero = foreground,
  // rows contiguous) starts at byte mask_offsets[c] of `masks`. Offsets must be multiples
  // of 4. Call again when the mask buffer changes.
  void bindMasks(const gpu::Buffer& masks, const std::vector<std::size_t>& mask_offsets);
  // Records (cull,) carve, scan and compact, with barriers, into `seq`.
  void record(gpu::Sequence& seq) const;
  // Before each run of the recorded work, with the masks it will carve (host views of
  // the same pixels, CV_8U of each camera's size): which 8x8-pixel tiles hold any
  // foreground, as a summed-area table the cull pass uses to skip runs of voxels that
  // some camera sees only in empty tiles. A tenth of a millisecond for 4 cameras; nothing
  // on grids too small for the cull pass to pay.
  void summariseMasks(const std::vector<cv::Mat>& masks);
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
  // Builds the cull pass's tile tables and run rectangles (only when culling_).
  void setUpCulling(const VoxelLut& lut);

  // Whether the cull pass runs (grids of many candidates); without it every run is kept.
  bool culling_;
  // With culling: tiles of 2^tile_shift_ pixels a side; camera c's table of
  // (tiles_x_[c] + 1) x (tiles_y_[c] + 1) sums starts at entry sum_first_[c] of sums_.
  uint32_t tile_shift_ = 3;
  std::vector<uint32_t> tiles_x_, tiles_y_, sum_first_;
  std::vector<uint8_t> row_tiles_;  // summariseMasks()'s scratch row
  std::unique_ptr<gpu::Buffer> lut_, candidates_, kept_, rects_, sums_, cameras_;
  gpu::Buffer occupancy_, counts_, offsets_, total_, out_indices_, out_positions_;
  gpu::Kernel cull_, carve_, scan_, compact_;
  std::unique_ptr<gpu::Bindings> cull_bindings_, carve_bindings_;
  gpu::Bindings scan_bindings_, compact_bindings_;
  // For carve(): an upload buffer of the masks and a sequence recorded on first use.
  std::unique_ptr<gpu::Buffer> own_masks_;
  std::unique_ptr<gpu::Sequence> own_sequence_;
};

}  // namespace hulltrack::detail
