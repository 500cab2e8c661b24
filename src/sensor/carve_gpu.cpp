#include "sensor/carve_gpu.hpp"

#include <algorithm>
#include <cstring>

#include "carve_spv.h"
#include "compact_spv.h"
#include "hulltrack/error.hpp"
#include "scan_spv.h"

namespace hulltrack::detail {
namespace {

struct CarveParams {
  uint32_t candidate_count, camera_count, word_count;
};
struct ScanParams {
  uint32_t word_count;
};
struct CompactParams {
  uint32_t word_count, nx, ny;
  float voxel_size, origin_x, origin_y, origin_z;
};

constexpr uint32_t kCarveGroup = 64, kCompactGroup = 64;

uint32_t groups(uint32_t n, uint32_t size) { return (n + size - 1) / size; }

// The LUT with each camera's entries padded to whole runs of 32 candidates (the padding
// is never read as a voxel), for the carve pass's 16-byte loads of 4 pixels.
std::vector<uint32_t> paddedLut(const VoxelLut& lut, std::size_t stride) {
  const std::size_t k = lut.candidates().size();
  std::vector<uint32_t> padded(lut.cameraCount() * stride, VoxelLut::kNotSeen);
  for (std::size_t c = 0; c < lut.cameraCount(); ++c)
    std::copy_n(lut.pixels().data() + c * k, k, padded.data() + c * stride);
  return padded;
}

}  // namespace

GpuCarveStage::GpuCarveStage(GpuContext& context, const VoxelLut& lut)
    : context_(context),
      grid_(lut.grid()),
      candidate_count_(uint32_t(lut.candidates().size())),
      camera_count_(uint32_t(lut.cameraCount())),
      word_count_((candidate_count_ + 31) / 32),
      sizes_(lut.imageSizes()),
      lut_([&] {
        const auto padded = paddedLut(lut, std::size_t(word_count_) * 32);
        return gpu::makeDeviceBuffer(context, padded.data(), padded.size() * 4);
      }()),
      candidates_(gpu::makeDeviceBuffer(context, lut.candidates().data(), candidate_count_ * 4)),
      occupancy_(context, word_count_ * 4, gpu::MemoryUse::DeviceOnly),
      counts_(context, word_count_ * 4, gpu::MemoryUse::DeviceOnly),
      offsets_(context, word_count_ * 4, gpu::MemoryUse::DeviceOnly),
      total_(context, 4, gpu::MemoryUse::Readback),
      // Worst case every candidate is occupied. The list is written straight into
      // host-visible memory so that reading it back costs only the voxels there are.
      out_indices_(context, candidate_count_ * 4, gpu::MemoryUse::Readback),
      out_positions_(context, candidate_count_ * 12, gpu::MemoryUse::Readback),
      carve_(context, carve_spv, 5, sizeof(CarveParams)),
      scan_(context, scan_spv, 3, sizeof(ScanParams)),
      compact_(context, compact_spv, 5, sizeof(CompactParams)),
      scan_bindings_(scan_, {&counts_, &offsets_, &total_}),
      compact_bindings_(compact_,
                        {&occupancy_, &offsets_, candidates_.get(), &out_indices_, &out_positions_}) {}

void GpuCarveStage::bindMasks(const gpu::Buffer& masks, const std::vector<std::size_t>& offsets) {
  if (offsets.size() != camera_count_)
    throw Error("GpuCarveStage: " + std::to_string(offsets.size()) + " mask offsets for " +
                std::to_string(camera_count_) + " cameras");
  std::vector<uint32_t> words(offsets.size());
  for (std::size_t c = 0; c < offsets.size(); ++c) {
    if (offsets[c] % 4 || offsets[c] + std::size_t(sizes_[c].area()) > masks.size())
      throw Error("GpuCarveStage: mask of camera " + std::to_string(c) +
                  " is misaligned or outside the mask buffer");
    words[c] = uint32_t(offsets[c]);
  }
  mask_offsets_ = gpu::makeDeviceBuffer(context_, words.data(), words.size() * 4);
  carve_bindings_ = std::make_unique<gpu::Bindings>(
      carve_, std::vector<const gpu::Buffer*>{lut_.get(), &masks, mask_offsets_.get(),
                                              &occupancy_, &counts_});
}

void GpuCarveStage::record(gpu::Sequence& seq) const {
  if (!carve_bindings_) throw Error("GpuCarveStage::record: bindMasks() was not called");
  const CarveParams carve{candidate_count_, camera_count_, word_count_};
  seq.dispatch(carve_, *carve_bindings_, &carve, sizeof carve, groups(word_count_, kCarveGroup));
  seq.barrier();
  const ScanParams scan{word_count_};
  seq.dispatch(scan_, scan_bindings_, &scan, sizeof scan, 1);
  seq.barrier();
  const CompactParams compact{word_count_,
                              uint32_t(grid_.nx),
                              uint32_t(grid_.ny),
                              float(grid_.voxel_size),
                              float(grid_.origin.x()),
                              float(grid_.origin.y()),
                              float(grid_.origin.z())};
  seq.dispatch(compact_, compact_bindings_, &compact, sizeof compact,
               groups(word_count_, kCompactGroup));
  seq.barrier();
}

std::size_t GpuCarveStage::occupiedCount() const {
  total_.invalidateForHostReads();
  return std::min<std::size_t>(*total_.as<uint32_t>(), candidate_count_);
}

void GpuCarveStage::read(VoxelList& out) const {
  const std::size_t n = occupiedCount();
  out_indices_.invalidateForHostReads();
  out_positions_.invalidateForHostReads();
  out.indices.resize(n);
  out.positions.resize(n);
  std::memcpy(out.indices.data(), out_indices_.mapped(), n * 4);
  static_assert(sizeof(Eigen::Vector3f) == 12, "positions are copied as packed xyz floats");
  std::memcpy(static_cast<void*>(out.positions.data()), out_positions_.mapped(), n * 12);
}

void GpuCarveStage::carve(const std::vector<cv::Mat>& masks, VoxelList& out) {
  if (masks.size() != camera_count_)
    throw Error("GpuCarveStage::carve: " + std::to_string(masks.size()) + " masks for " +
                std::to_string(camera_count_) + " cameras");
  if (!own_masks_) {
    std::vector<std::size_t> offsets;
    std::size_t bytes = 0;
    for (const cv::Size& s : sizes_) {
      offsets.push_back(bytes);
      bytes += (std::size_t(s.area()) + 3) & ~std::size_t(3);
    }
    own_masks_ = std::make_unique<gpu::Buffer>(context_, bytes, gpu::MemoryUse::Upload);
    bindMasks(*own_masks_, offsets);
    own_sequence_ = std::make_unique<gpu::Sequence>(context_);
    own_sequence_->begin();
    record(*own_sequence_);
    own_sequence_->end();
  }
  std::size_t at = 0;
  for (std::size_t c = 0; c < masks.size(); ++c) {
    if (masks[c].type() != CV_8UC1 || masks[c].size() != sizes_[c] || !masks[c].isContinuous())
      throw Error("GpuCarveStage::carve: mask of camera " + std::to_string(c) +
                  " is not a continuous 8-bit image of the camera's size");
    std::memcpy(own_masks_->as<uint8_t>() + at, masks[c].data, sizes_[c].area());
    at += (std::size_t(sizes_[c].area()) + 3) & ~std::size_t(3);
  }
  own_masks_->flushHostWrites();
  own_sequence_->run();
  read(out);
}

}  // namespace hulltrack::detail
