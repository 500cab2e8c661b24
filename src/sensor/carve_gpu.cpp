#include "sensor/carve_gpu.hpp"

#include <algorithm>
#include <cstring>

#include "carve_spv.h"
#include "compact_spv.h"
#include "cull_spv.h"
#include "hulltrack/error.hpp"
#include "scan_spv.h"

namespace hulltrack::detail {
namespace {

struct CullParams {
  uint32_t camera_count, word_count;
};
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

constexpr uint32_t kCullGroup = 64, kCarveGroup = 64, kCompactGroup = 64;

uint32_t groups(uint32_t n, uint32_t size) { return (n + size - 1) / size; }

constexpr uint32_t kNoTest = 0xFFFFFFFFu;

// The initial list of kept runs: none yet (the cull pass counts them), or all of them.
std::vector<uint32_t> initialKept(uint32_t words, bool culling) {
  std::vector<uint32_t> kept(std::size_t(words) + 1, 0);
  if (!culling) {
    kept[0] = words;
    for (uint32_t w = 0; w < words; ++w) kept[w + 1] = w;
  }
  return kept;
}

// The smallest tile side (2^shift, at least 8 pixels) that keeps every camera within 256
// tiles a side, so that a tile coordinate fits the 8 bits of a packed rectangle.
uint32_t tileShift(const std::vector<cv::Size>& sizes) {
  uint32_t shift = 3;
  for (const cv::Size& s : sizes)
    while ((uint32_t(std::max(s.width, s.height)) + (1u << shift) - 1) >> shift > 256) ++shift;
  return shift;
}

uint32_t tilesAlong(int pixels, uint32_t shift) {
  return (uint32_t(pixels) + (1u << shift) - 1) >> shift;
}

// Per camera and run of 32 candidates, the packed tile rectangle of the run's pixels
// (shaders/carve.comp), or kNoTest when the camera does not see every voxel of the run.
std::vector<uint32_t> runRectangles(const VoxelLut& lut, uint32_t shift, uint32_t words) {
  const std::size_t k = lut.candidates().size();
  std::vector<uint32_t> rects(lut.cameraCount() * words, kNoTest);
  for (std::size_t c = 0; c < lut.cameraCount(); ++c) {
    const uint32_t width = uint32_t(lut.imageSizes()[c].width);
    const uint32_t* pixels = lut.pixels().data() + c * k;
    for (uint32_t w = 0; w < words; ++w) {
      uint32_t tx0 = 255, tx1 = 0, ty0 = 255, ty1 = 0;
      bool all_seen = true;
      for (std::size_t j = std::size_t(w) * 32; j < std::min<std::size_t>(k, w * 32 + 32); ++j) {
        const uint32_t p = pixels[j];
        if (p == VoxelLut::kNotSeen) {
          all_seen = false;
          break;
        }
        const uint32_t tx = (p % width) >> shift, ty = (p / width) >> shift;
        tx0 = std::min(tx0, tx), tx1 = std::max(tx1, tx);
        ty0 = std::min(ty0, ty), ty1 = std::max(ty1, ty);
      }
      if (all_seen) rects[c * words + w] = tx0 | tx1 << 8 | ty0 << 16 | ty1 << 24;
    }
  }
  return rects;
}

// The LUT with each camera's entries padded to whole runs of 32 candidates (the padding
// is never read as a voxel), so that the carve pass reads a run's pixels in one camera
// with eight 16-byte loads: on lavapipe every load of every invocation is a memory access
// of its own, and four pixels per load carve faster than one.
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
      culling_(candidate_count_ >= kCullFromCandidates),
      lut_([&] {
        const auto padded = paddedLut(lut, std::size_t(word_count_) * 32);
        return gpu::makeDeviceBuffer(context, padded.data(), padded.size() * 4);
      }()),
      candidates_(gpu::makeDeviceBuffer(context, lut.candidates().data(), candidate_count_ * 4)),
      kept_([&] {
        const auto kept = initialKept(word_count_, culling_);
        return gpu::makeDeviceBuffer(context, kept.data(), kept.size() * 4);
      }()),
      occupancy_(context, word_count_ * 4, gpu::MemoryUse::DeviceOnly),
      counts_(context, word_count_ * 4, gpu::MemoryUse::DeviceOnly),
      offsets_(context, word_count_ * 4, gpu::MemoryUse::DeviceOnly),
      total_(context, 4, gpu::MemoryUse::Readback),
      // Worst case every candidate is occupied. The list is written straight into
      // host-visible memory so that reading it back costs only the voxels there are.
      out_indices_(context, candidate_count_ * 4, gpu::MemoryUse::Readback),
      out_positions_(context, candidate_count_ * 12, gpu::MemoryUse::Readback),
      cull_(context, cull_spv, 4, sizeof(CullParams)),
      carve_(context, carve_spv, 6, sizeof(CarveParams)),
      scan_(context, scan_spv, 3, sizeof(ScanParams)),
      compact_(context, compact_spv, 6, sizeof(CompactParams)),
      scan_bindings_(scan_, {&counts_, &offsets_, &total_}),
      compact_bindings_(compact_, {&occupancy_, &offsets_, candidates_.get(), &out_indices_,
                                   &out_positions_, kept_.get()}) {
  if (culling_) setUpCulling(lut);
}

void GpuCarveStage::setUpCulling(const VoxelLut& lut) {
  tile_shift_ = tileShift(sizes_);
  uint32_t total = 0;
  for (const cv::Size& s : sizes_) {
    tiles_x_.push_back(tilesAlong(s.width, tile_shift_));
    tiles_y_.push_back(tilesAlong(s.height, tile_shift_));
    sum_first_.push_back(total);
    total += (tiles_x_.back() + 1) * (tiles_y_.back() + 1);
  }
  const std::vector<uint32_t> rects = runRectangles(lut, tile_shift_, word_count_);
  rects_ = gpu::makeDeviceBuffer(context_, rects.data(), rects.size() * 4);
  sums_ = std::make_unique<gpu::Buffer>(context_, std::size_t(total) * 4, gpu::MemoryUse::Upload);
  // Until the first summary every tile counts as foreground: nothing is skipped.
  uint32_t* sums = sums_->as<uint32_t>();
  for (std::size_t c = 0; c < sizes_.size(); ++c)
    for (uint32_t y = 0; y <= tiles_y_[c]; ++y)
      for (uint32_t x = 0; x <= tiles_x_[c]; ++x)
        sums[sum_first_[c] + y * (tiles_x_[c] + 1) + x] = x * y;
  sums_->flushHostWrites();
}

void GpuCarveStage::summariseMasks(const std::vector<cv::Mat>& masks) {
  if (masks.size() != camera_count_)
    throw Error("GpuCarveStage::summariseMasks: " + std::to_string(masks.size()) +
                " masks for " + std::to_string(camera_count_) + " cameras");
  if (!culling_) return;
  uint32_t* sums = sums_->as<uint32_t>();
  for (std::size_t c = 0; c < masks.size(); ++c) {
    const cv::Mat& m = masks[c];
    if (m.type() != CV_8UC1 || m.size() != sizes_[c])
      throw Error("GpuCarveStage::summariseMasks: mask of camera " + std::to_string(c) +
                  " is not an 8-bit image of the camera's size");
    const uint32_t tx = tiles_x_[c], stride = tx + 1, side = 1u << tile_shift_;
    uint32_t* table = sums + sum_first_[c];
    std::fill_n(table, stride, 0u);  // row 0: nothing above
    for (uint32_t ty = 0; ty < tiles_y_[c]; ++ty) {
      // Which tiles of this row of tiles hold foreground: 8 bytes at a time.
      row_tiles_.assign(tx, 0);
      const int y_end = std::min<int>(m.rows, int((ty + 1) * side));
      for (int y = int(ty * side); y < y_end; ++y) {
        const uint8_t* row = m.ptr<uint8_t>(y);
        for (uint32_t t = 0; t < tx; ++t) {
          if (row_tiles_[t]) continue;
          const int x0 = int(t * side), x1 = std::min<int>(m.cols, int((t + 1) * side));
          int x = x0;
          uint64_t any = 0;
          for (; x + 8 <= x1; x += 8) {
            uint64_t chunk;
            std::memcpy(&chunk, row + x, 8);
            any |= chunk;
          }
          for (; x < x1; ++x) any |= row[x];
          row_tiles_[t] = any != 0;
        }
      }
      // Summed-area row: this row's running count plus the row above.
      uint32_t* above = table + ty * stride;
      uint32_t* here = above + stride;
      here[0] = 0;
      uint32_t running = 0;
      for (uint32_t t = 0; t < tx; ++t) {
        running += row_tiles_[t];
        here[t + 1] = above[t + 1] + running;
      }
    }
  }
  sums_->flushHostWrites();
}

void GpuCarveStage::bindMasks(const gpu::Buffer& masks, const std::vector<std::size_t>& offsets) {
  if (offsets.size() != camera_count_)
    throw Error("GpuCarveStage: " + std::to_string(offsets.size()) + " mask offsets for " +
                std::to_string(camera_count_) + " cameras");
  // Per camera (shaders/carve.comp, cull.comp): mask byte, first tile sum, sums per row
  // (0 without culling), unused.
  std::vector<uint32_t> cameras(offsets.size() * 4, 0);
  for (std::size_t c = 0; c < offsets.size(); ++c) {
    if (offsets[c] % 4 || offsets[c] + std::size_t(sizes_[c].area()) > masks.size())
      throw Error("GpuCarveStage: mask of camera " + std::to_string(c) +
                  " is misaligned or outside the mask buffer");
    cameras[c * 4] = uint32_t(offsets[c]);
    if (culling_) {
      cameras[c * 4 + 1] = sum_first_[c];
      cameras[c * 4 + 2] = tiles_x_[c] + 1;
    }
  }
  cameras_ = gpu::makeDeviceBuffer(context_, cameras.data(), cameras.size() * 4);
  if (culling_)
    cull_bindings_ = std::make_unique<gpu::Bindings>(
        cull_, std::vector<const gpu::Buffer*>{cameras_.get(), rects_.get(), sums_.get(),
                                               kept_.get()});
  carve_bindings_ = std::make_unique<gpu::Bindings>(
      carve_, std::vector<const gpu::Buffer*>{lut_.get(), &masks, cameras_.get(), &occupancy_,
                                              &counts_, kept_.get()});
}

void GpuCarveStage::record(gpu::Sequence& seq) const {
  if (!carve_bindings_) throw Error("GpuCarveStage::record: bindMasks() was not called");
  if (culling_) {
    // Culled runs are written by no pass: their occupancy and counts start at zero.
    seq.fill(*kept_, 0);
    seq.fill(occupancy_, 0);
    seq.fill(counts_, 0);
    seq.barrier();
    const CullParams cull{camera_count_, word_count_};
    seq.dispatch(cull_, *cull_bindings_, &cull, sizeof cull, groups(word_count_, kCullGroup));
    seq.barrier();
  }
  // As many invocations as runs; those past the number kept return at once.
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
  summariseMasks(masks);
  own_sequence_->run();
  read(out);
}

}  // namespace hulltrack::detail
