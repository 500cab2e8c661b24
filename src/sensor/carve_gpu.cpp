#include "sensor/carve_gpu.hpp"

#include <algorithm>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "carve_spv.h"
#include "compact_spv.h"
#include "gpu/context_impl.hpp"
#include "hulltrack/error.hpp"
#include "scan_spv.h"

namespace hulltrack::detail {
namespace {

// Push constants of shaders/carve.comp, in its order (std430: the uvec4s start at 32).
constexpr uint32_t kPiecesPerDispatch = 4;  // uniform blocks of shaders/carve.comp
struct CarveParams {
  uint32_t candidate_count, invocation_count, piece_count, first_dispatch, last_dispatch;
  uint32_t pad[3];
  uint32_t lut_first[kPiecesPerDispatch], piece_first[kPiecesPerDispatch],
      piece_pixels[kPiecesPerDispatch];
};
static_assert(sizeof(CarveParams) == 80);
constexpr uint32_t kWordsPerInvocation = 4;  // of 32 candidates each
struct ScanParams {
  uint32_t entry_count;
};
struct CompactParams {
  uint32_t group_count, nx, ny;
  float voxel_size, origin_x, origin_y, origin_z;
};

constexpr uint32_t kCarveGroup = 64, kCompactGroup = 64;

// A piece of a mask is one uniform buffer of shaders/carve.comp (uvec4 mask_bits[4096]):
// 64 KiB, one bit per pixel. A 640x480 mask is one piece; larger ones take several
// passes.
constexpr std::size_t kPieceBytes = 65536, kPiecePixels = kPieceBytes * 8;
uint32_t groups(uint32_t n, uint32_t size) { return (n + size - 1) / size; }

// Bit i of word k of `dst` = (src[32 k + i] != 0), for n bytes of src; the last word's
// missing bits are 0.
void packBits(const uint8_t* src, std::size_t n, uint32_t* dst) {
  std::size_t i = 0;
#if defined(__SSE2__)
  const __m128i zero = _mm_setzero_si128();
  for (; i + 32 <= n; i += 32) {
    const int lo = _mm_movemask_epi8(
        _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i)), zero));
    const int hi = _mm_movemask_epi8(
        _mm_cmpeq_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(src + i + 16)), zero));
    dst[i / 32] = ~(uint32_t(lo) | uint32_t(hi) << 16);
  }
#endif
  for (; i < n; i += 32) {
    uint32_t word = 0;
    for (std::size_t b = 0; b < 32 && i + b < n; ++b) word |= uint32_t(src[i + b] != 0) << b;
    dst[i / 32] = word;
  }
}

std::vector<std::size_t> pieceCounts(const std::vector<cv::Size>& sizes) {
  std::vector<std::size_t> n;
  for (const cv::Size& s : sizes) n.push_back((std::size_t(s.area()) + kPiecePixels - 1) / kPiecePixels);
  return n;
}

std::size_t totalPieces(const std::vector<cv::Size>& sizes) {
  std::size_t n = 0;
  for (std::size_t k : pieceCounts(sizes)) n += k;
  return n;
}

// The LUT with each camera's entries padded to `stride` (whole invocations of the carve
// pass; the padding is never a voxel), for the carve pass's 16-byte loads of 4 pixels.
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
      padded_words_((word_count_ + kWordsPerInvocation - 1) / kWordsPerInvocation *
                    kWordsPerInvocation),
      sizes_(lut.imageSizes()),
      lut_([&] {
        const auto padded = paddedLut(lut, std::size_t(padded_words_) * 32);
        return gpu::makeDeviceBuffer(context, padded.data(), padded.size() * 4);
      }()),
      candidates_(gpu::makeDeviceBuffer(context, lut.candidates().data(), candidate_count_ * 4)),
      mask_bits_(context, totalPieces(sizes_) * kPieceBytes, gpu::MemoryUse::Upload),
      occupancy_(context, padded_words_ * 4, gpu::MemoryUse::DeviceOnly),
      counts_(context, padded_words_ / kWordsPerInvocation * 4, gpu::MemoryUse::DeviceOnly),
      offsets_(context, padded_words_ / kWordsPerInvocation * 4, gpu::MemoryUse::DeviceOnly),
      total_(context, 4, gpu::MemoryUse::Readback),
      // Worst case every candidate is occupied. The list is written straight into
      // host-visible memory so that reading it back costs only the voxels there are.
      out_indices_(context, candidate_count_ * 4, gpu::MemoryUse::Readback),
      out_positions_(context, candidate_count_ * 12, gpu::MemoryUse::Readback),
      carve_(context, carve_spv, 3, sizeof(CarveParams), kPiecesPerDispatch),
      scan_(context, scan_spv, 3, sizeof(ScanParams)),
      compact_(context, compact_spv, 5, sizeof(CompactParams)),
      scan_bindings_(scan_, {&counts_, &offsets_, &total_}),
      compact_bindings_(compact_,
                        {&occupancy_, &offsets_, candidates_.get(), &out_indices_, &out_positions_}) {
  if (context_.impl().properties.limits.maxUniformBufferRange < kPieceBytes)
    throw Error("GpuCarveStage: the device's uniform buffers hold " +
                std::to_string(context_.impl().properties.limits.maxUniformBufferRange) +
                " bytes, carving needs " + std::to_string(kPieceBytes));
  const std::vector<std::size_t> counts = pieceCounts(sizes_);
  std::size_t offset = 0;
  for (std::size_t c = 0; c < sizes_.size(); ++c)
    for (std::size_t k = 0; k < counts[c]; ++k, offset += kPieceBytes) {
      const std::size_t first = k * kPiecePixels;
      const uint32_t pixels = uint32_t(std::min(kPiecePixels, std::size_t(sizes_[c].area()) - first));
      // Only the pixels between the piece's first and last LUT pixel are ever read.
      uint32_t lo = pixels, hi = 0;
      const uint32_t* lut_pixels = lut.pixels().data() + c * candidate_count_;
      for (std::size_t j = 0; j < candidate_count_; ++j) {
        const uint32_t p = lut_pixels[j] - uint32_t(first);  // not seen / before: wraps
        if (p < pixels) lo = std::min(lo, p), hi = std::max(hi, p + 1);
      }
      if (lo >= hi) lo = hi = 0;
      pieces_.push_back({uint32_t(c), uint32_t(first), pixels, offset, lo / 32 * 32, hi});
    }
  // Pieces in dispatches of kPiecesPerDispatch; a dispatch with fewer binds its first
  // piece to the unused blocks (never read: piece_count says how many there are).
  for (std::size_t first = 0; first < pieces_.size(); first += kPiecesPerDispatch) {
    std::vector<gpu::BufferRange> ranges{{lut_.get()}, {&occupancy_}, {&counts_}};
    for (std::size_t k = 0; k < kPiecesPerDispatch; ++k) {
      const Piece& p = pieces_[first + k < pieces_.size() ? first + k : first];
      ranges.push_back({&mask_bits_, p.offset, kPieceBytes});
    }
    carve_bindings_.push_back(std::make_unique<gpu::Bindings>(carve_, ranges));
  }
  std::memset(mask_bits_.mapped(), 0, mask_bits_.size());
  mask_bits_.flushHostWrites();
}

void GpuCarveStage::setMasks(const std::vector<cv::Mat>& masks) {
  if (masks.size() != camera_count_)
    throw Error("GpuCarveStage: " + std::to_string(masks.size()) + " masks for " +
                std::to_string(camera_count_) + " cameras");
  for (std::size_t c = 0; c < masks.size(); ++c)
    if (masks[c].type() != CV_8UC1 || masks[c].size() != sizes_[c] || !masks[c].isContinuous())
      throw Error("GpuCarveStage: mask of camera " + std::to_string(c) +
                  " is not a continuous 8-bit image of the camera's size");
  for (const Piece& p : pieces_)
    packBits(masks[p.camera].data + p.first + p.read_first, p.read_end - p.read_first,
             reinterpret_cast<uint32_t*>(mask_bits_.as<uint8_t>() + p.offset) + p.read_first / 32);
  mask_bits_.flushHostWrites();
}

void GpuCarveStage::record(gpu::Sequence& seq) const {
  const uint32_t invocations = padded_words_ / kWordsPerInvocation;
  for (std::size_t d = 0; d < carve_bindings_.size(); ++d) {
    const std::size_t first = d * kPiecesPerDispatch;
    const std::size_t count = std::min<std::size_t>(kPiecesPerDispatch, pieces_.size() - first);
    CarveParams carve{};
    carve.candidate_count = candidate_count_;
    carve.invocation_count = invocations;
    carve.piece_count = uint32_t(count);
    carve.first_dispatch = d == 0;
    carve.last_dispatch = d + 1 == carve_bindings_.size();
    for (std::size_t k = 0; k < count; ++k) {
      const Piece& p = pieces_[first + k];
      carve.lut_first[k] = p.camera * padded_words_ * 8;  // 32 candidates = 8 uvec4 per word
      carve.piece_first[k] = p.first;
      carve.piece_pixels[k] = p.pixels;
    }
    seq.dispatch(carve_, *carve_bindings_[d], &carve, sizeof carve, groups(invocations, kCarveGroup));
    seq.barrier();
  }
  const ScanParams scan{invocations};
  seq.dispatch(scan_, scan_bindings_, &scan, sizeof scan, 1);
  seq.barrier();
  const CompactParams compact{invocations,
                              uint32_t(grid_.nx),
                              uint32_t(grid_.ny),
                              float(grid_.voxel_size),
                              float(grid_.origin.x()),
                              float(grid_.origin.y()),
                              float(grid_.origin.z())};
  seq.dispatch(compact_, compact_bindings_, &compact, sizeof compact,
               groups(invocations, kCompactGroup));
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
  setMasks(masks);
  if (!own_sequence_) {
    own_sequence_ = std::make_unique<gpu::Sequence>(context_);
    own_sequence_->begin();
    record(*own_sequence_);
    own_sequence_->end();
  }
  own_sequence_->run();
  read(out);
}

}  // namespace hulltrack::detail
