#include "sensor/carve_gpu.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "carve_spv.h"
#include "gpu/context_impl.hpp"
#include "hulltrack/error.hpp"

namespace hulltrack::detail {

// One word of 32 slots per block of the LUT (VoxelLut::blockStarts), the block's
// candidates in its first slots; the words padded to whole invocations.
struct CarveSlots {
  uint32_t words = 0, padded_words = 0;
  std::vector<uint32_t> candidates;  // per slot: grid index (0 in unused slots, never read)
  std::vector<uint32_t> pixels;      // [camera][slot]: pixel, kNotSeen in unused slots
  std::vector<uint32_t> valid;       // per word: its slots that hold a candidate
  std::vector<uint32_t> corners;     // [camera][word]: the cull window's corner, or kNoCull
};

namespace {

// Push constants of shaders/carve.comp, in its order.
constexpr uint32_t kPiecesPerDispatch = 4;  // uniform blocks of shaders/carve.comp
struct CarveParams {
  uint32_t invocation_count, piece_count, first_dispatch, last_dispatch;
  uint32_t lut_first[kPiecesPerDispatch], piece_first[kPiecesPerDispatch],
      piece_pixels[kPiecesPerDispatch];
};
static_assert(sizeof(CarveParams) == 64);    // within the 128 bytes every device allows
constexpr uint32_t kWordsPerInvocation = 4;  // of 32 candidates each
// shaders/carve.comp's placement: the list's length and a spare word, then per
// invocation (first entry, length) of its run.
constexpr std::size_t kPlacementHeaderWords = 2;

constexpr uint32_t kCarveGroup = 64;

// shaders/carve.comp's bindings: the tables it reads through views of 16-byte texels or
// 32-bit words (pixels, occupancy, start bits, candidates), what it writes as storage
// buffers (placement, voxels, occupancy again), the pieces' mask bits as uniform buffers,
// then the invocations to run.
std::vector<gpu::Binding> carveBindings() {
  std::vector<gpu::Binding> b{
      gpu::kTexelQuads,     // pixels
      gpu::kTexelQuads,     // occupancy
      gpu::kStorageBuffer,  // placement
      gpu::kTexelQuads,     // start_bits
      gpu::kTexelWords,     // candidates
      gpu::kStorageBuffer,  // voxels
      gpu::kStorageBuffer,  // occupancy_out
  };
  b.resize(b.size() + kPiecesPerDispatch, gpu::kUniformBuffer);
  b.push_back(gpu::kTexelWords);  // to_run
  return b;
}

// A piece of a mask is one uniform buffer of shaders/carve.comp (uvec4 mask_bits[4096]):
// 64 KiB, one bit per pixel. A 640x480 mask is one piece; larger ones take several.
constexpr std::size_t kPieceBytes = 65536, kPiecePixels = kPieceBytes * 8;
uint32_t groups(uint32_t n, uint32_t size) { return (n + size - 1) / size; }

constexpr uint32_t kNoCull = 0xFFFFFFFFu;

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

// bits(p) |= bits(p + d) for every bit p of the stream (bit p is bit p % 32 of word
// p / 32; past the end reads 0), ascending, so each read is of a bit not yet changed.
void orAhead(std::vector<uint32_t>& bits, std::size_t d) {
  const std::size_t words = d / 32, shift = d % 32, n = bits.size();
  std::size_t k = 0;
#if defined(__SSE2__)
  // Whole words 4 at a time: each step loads the words ahead (k + words on, none of them
  // written yet) before it stores its own.
  if (shift == 0)
    for (; k + words + 4 <= n; k += 4) {
      __m128i* at = reinterpret_cast<__m128i*>(bits.data() + k);
      const __m128i ahead =
          _mm_loadu_si128(reinterpret_cast<const __m128i*>(bits.data() + k + words));
      _mm_storeu_si128(at, _mm_or_si128(_mm_loadu_si128(at), ahead));
    }
#endif
  for (; k < n; ++k) {
    const uint32_t lo = k + words < n ? bits[k + words] : 0;
    const uint32_t hi = k + words + 1 < n ? bits[k + words + 1] : 0;
    bits[k] |= shift == 0 ? lo : (lo >> shift | hi << (32 - shift));
  }
}

std::vector<std::size_t> pieceCounts(const std::vector<cv::Size>& sizes) {
  std::vector<std::size_t> n;
  for (const cv::Size& s : sizes)
    n.push_back((std::size_t(s.area()) + kPiecePixels - 1) / kPiecePixels);
  return n;
}

std::size_t totalPieces(const std::vector<cv::Size>& sizes) {
  std::size_t n = 0;
  for (std::size_t k : pieceCounts(sizes)) n += k;
  return n;
}

CarveSlots carveSlots(const VoxelLut& lut) {
  CarveSlots l;
  const std::vector<uint32_t>& starts = lut.blockStarts();
  l.words = uint32_t(starts.size() - 1);
  l.padded_words = (l.words + kWordsPerInvocation - 1) / kWordsPerInvocation * kWordsPerInvocation;
  const std::size_t slots = std::size_t(l.padded_words) * 32, k = lut.candidates().size();
  const std::size_t cams = lut.cameraCount();
  l.candidates.assign(slots, 0);
  l.pixels.assign(cams * slots, VoxelLut::kNotSeen);
  l.valid.assign(l.padded_words, 0);
  l.corners.assign(cams * l.padded_words, kNoCull);
  for (uint32_t w = 0; w < l.words; ++w) {
    const uint32_t first = starts[w], n = starts[w + 1] - first;  // 1..32
    l.valid[w] = n == 32 ? 0xFFFFFFFFu : (1u << n) - 1u;
    std::copy_n(lut.candidates().data() + first, n, l.candidates.data() + std::size_t(w) * 32);
    for (std::size_t c = 0; c < cams; ++c) {
      const uint32_t* px = lut.pixels().data() + c * k + first;
      std::copy_n(px, n, l.pixels.data() + c * slots + std::size_t(w) * 32);
      // The cull needs every candidate of the word seen (one that is not cannot be
      // carved by this camera) and all their pixels within one window.
      const uint32_t width = uint32_t(lut.imageSizes()[c].width);
      if (std::find(px, px + n, VoxelLut::kNotSeen) != px + n) continue;
      uint32_t x0 = ~0u, y0 = ~0u, x1 = 0, y1 = 0;
      for (uint32_t j = 0; j < n; ++j) {
        const uint32_t x = px[j] % width, y = px[j] / width;
        x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
      }
      if (x1 - x0 < kCullWindow && y1 - y0 < kCullWindow)
        l.corners[c * l.padded_words + w] = y0 * width + x0;
    }
  }
  return l;
}

}  // namespace

void dilateMaskBits(std::vector<uint32_t>& bits, std::size_t width) {
  static_assert(kCullWindow <= 32, "a row's window spans a word and the next");
  // Along the rows in one pass: bits p .. p + kCullWindow - 1 are in word k and the next,
  // which is read before it changes.
  const std::size_t n = bits.size();
  for (std::size_t k = 0; k < n; ++k) {
    uint64_t v = bits[k] | (k + 1 < n ? uint64_t(bits[k + 1]) << 32 : 0);
    for (std::size_t d = 1; d < kCullWindow; d *= 2) v |= v >> d;
    bits[k] = uint32_t(v);
  }
  for (std::size_t d = 1; d < kCullWindow; d *= 2) orAhead(bits, d * width);
}

// Throws hulltrack::Error before any device allocation when the table's buffers (the
// pixels and candidates of every slot, the output list) exceed the device's largest
// device-local memory heap.
static const VoxelLut& checkDeviceMemory(GpuContext& context, const VoxelLut& lut) {
  const std::size_t slots = (lut.blockStarts().size() + kWordsPerInvocation) * 32;
  const std::size_t need =
      slots * 4 * (lut.cameraCount() + 1) + lut.candidates().size() * 4 + slots / 8;
  const VkPhysicalDeviceMemoryProperties& memory = context.impl().memory;
  VkDeviceSize heap = 0;
  for (uint32_t h = 0; h < memory.memoryHeapCount; ++h)
    if (memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      heap = std::max(heap, memory.memoryHeaps[h].size);
  if (heap > 0 && need > heap)
    throw Error(fmt::format(
        "voxel size {} m: the voxel table of {} candidate voxels and {} cameras needs {:.1f} GB "
        "of device memory, and the device's largest heap holds {:.1f} GB: choose a larger "
        "voxel size or a smaller volume",
        lut.grid().voxel_size, lut.candidates().size(), lut.cameraCount(), double(need) / 1e9,
        double(heap) / 1e9));
  return lut;
}

GpuCarveStage::GpuCarveStage(GpuContext& context, const VoxelLut& lut)
    : GpuCarveStage(context, checkDeviceMemory(context, lut), carveSlots(lut)) {}

GpuCarveStage::GpuCarveStage(GpuContext& context, const VoxelLut& lut, const CarveSlots& layout)
    : context_(context),
      grid_(lut.grid()),
      candidate_count_(uint32_t(lut.candidates().size())),
      camera_count_(uint32_t(lut.cameraCount())),
      padded_words_(layout.padded_words),
      sizes_(lut.imageSizes()),
      lut_(gpu::makeDeviceBuffer(context, layout.pixels.data(), layout.pixels.size() * 4)),
      candidates_(
          gpu::makeDeviceBuffer(context, layout.candidates.data(), layout.candidates.size() * 4)),
      valid_words_(layout.valid),
      corner_pixels_(layout.corners),
      mask_bits_(context, totalPieces(sizes_) * kPieceBytes, gpu::MemoryUse::Upload),
      occupancy_(context, padded_words_ * 4, gpu::MemoryUse::DeviceOnly),
      placement_(context,
                 (kPlacementHeaderWords + 2 * std::size_t(padded_words_ / kWordsPerInvocation)) * 4,
                 gpu::MemoryUse::Readback),
      // Worst case every candidate is occupied. The list is written straight into
      // host-visible memory so that reading it back costs only the voxels there are.
      out_voxels_(context, std::max<std::size_t>(candidate_count_, 1) * 4,
                  gpu::MemoryUse::Readback),
      listed_(context, (1 + std::size_t(padded_words_ / kWordsPerInvocation)) * 4,
              gpu::MemoryUse::Upload),
      start_bits_(context, std::size_t(padded_words_) * 4, gpu::MemoryUse::Upload),
      dispatch_groups_(context, 3 * 4, gpu::MemoryUse::Upload),
      windows_(camera_count_),
      carve_(context, carve_spv, carveBindings(), sizeof(CarveParams)) {
  const VkPhysicalDeviceLimits& limits = context_.impl().properties.limits;
  if (limits.maxUniformBufferRange < kPieceBytes)
    throw Error("GpuCarveStage: the device's uniform buffers hold " +
                std::to_string(limits.maxUniformBufferRange) + " bytes, carving needs " +
                std::to_string(kPieceBytes));
  const std::vector<std::size_t> counts = pieceCounts(sizes_);
  std::size_t offset = 0;
  for (std::size_t c = 0; c < sizes_.size(); ++c)
    for (std::size_t k = 0; k < counts[c]; ++k, offset += kPieceBytes) {
      const std::size_t first = k * kPiecePixels;
      const uint32_t pixels =
          uint32_t(std::min(kPiecePixels, std::size_t(sizes_[c].area()) - first));
      pieces_.push_back({uint32_t(c), uint32_t(first), pixels, offset});
    }
  // Pieces in dispatches of kPiecesPerDispatch; a dispatch with fewer binds its first
  // piece to the unused blocks (never read: piece_count says how many there are).
  for (std::size_t first = 0; first < pieces_.size(); first += kPiecesPerDispatch) {
    std::vector<gpu::BufferRange> ranges{{lut_.get()},   {&occupancy_},       {&placement_},
                                         {&start_bits_}, {candidates_.get()}, {&out_voxels_},
                                         {&occupancy_}};
    for (std::size_t k = 0; k < kPiecesPerDispatch; ++k) {
      const Piece& p = pieces_[first + k < pieces_.size() ? first + k : first];
      ranges.push_back({&mask_bits_, p.offset, kPieceBytes});
    }
    ranges.push_back({&listed_});
    carve_bindings_.push_back(std::make_unique<gpu::Bindings>(carve_, ranges));
  }
  // Until the first masks, nothing to run.
  std::memset(listed_.mapped(), 0, listed_.size());
  listed_.flushHostWrites();
  std::memset(dispatch_groups_.mapped(), 0, dispatch_groups_.size());
  dispatch_groups_.as<uint32_t>()[1] = dispatch_groups_.as<uint32_t>()[2] = 1;
  dispatch_groups_.flushHostWrites();
  std::memset(mask_bits_.mapped(), 0, mask_bits_.size());
  mask_bits_.flushHostWrites();
}

void GpuCarveStage::setMasks(const std::vector<cv::Mat>& masks) {
  if (masks.size() != camera_count_)
    throw Error("GpuCarveStage: " + std::to_string(masks.size()) + " masks for " +
                std::to_string(camera_count_) + " cameras");
  for (std::size_t c = 0; c < masks.size(); ++c)
    if (!masks[c].empty() &&
        (masks[c].type() != CV_8UC1 || masks[c].size() != sizes_[c] || !masks[c].isContinuous()))
      throw Error("GpuCarveStage: mask of camera " + std::to_string(c) +
                  " is not a continuous 8-bit image of the camera's size");
  std::vector<uint32_t>& bits = scratch_bits_;
  culling_.clear();
  for (std::size_t c = 0; c < masks.size(); ++c) {
    // A camera without a frame sees no voxel: its pieces are all foreground, which clears
    // no voxel (as a pixel outside its image), and it culls no block. The recorded
    // dispatches stay as they are.
    if (masks[c].empty()) {
      for (const Piece& p : pieces_)
        if (p.camera == c)
          std::memset(mask_bits_.as<uint8_t>() + p.offset, 0xFF,
                      (std::size_t(p.pixels) + 31) / 32 * 4);
      continue;
    }
    culling_.push_back(uint32_t(c));
    const std::size_t n = std::size_t(sizes_[c].area());
    bits.assign((n + 31) / 32, 0);
    packBits(masks[c].data, n, bits.data());
    std::vector<uint32_t>& window = windows_[c];
    window = bits;
    dilateMaskBits(window, std::size_t(sizes_[c].width));
    for (const Piece& p : pieces_) {
      if (p.camera != c) continue;
      const std::size_t words = (std::size_t(p.pixels) + 31) / 32;
      std::memcpy(mask_bits_.as<uint8_t>() + p.offset, bits.data() + p.first / 32, words * 4);
    }
  }
  mask_bits_.flushHostWrites();
  listInvocations();
}

void GpuCarveStage::listInvocations() {
  // A word is culled when its window corner is background in some camera (all its
  // voxels' pixels are); an invocation runs when a word of it holds a candidate that no
  // camera culls, and starts from those words' candidates.
  listed_invocations_.clear();
  uint32_t* start = start_bits_.as<uint32_t>();
  const uint32_t invocations = padded_words_ / kWordsPerInvocation;
  for (uint32_t i = 0; i < invocations; ++i) {
    uint32_t bits[kWordsPerInvocation], any = 0;
    for (uint32_t k = 0; k < kWordsPerInvocation; ++k) {
      const uint32_t w = kWordsPerInvocation * i + k;
      bits[k] = valid_words_[w];
      for (const uint32_t c : culling_) {
        if (bits[k] == 0) break;
        const uint32_t corner = corner_pixels_[std::size_t(c) * padded_words_ + w];
        if (corner != kNoCull && !(windows_[c][corner / 32] >> (corner % 32) & 1u)) bits[k] = 0;
      }
      any |= bits[k];
    }
    if (any == 0) continue;
    std::copy_n(bits, kWordsPerInvocation,
                start + kWordsPerInvocation * listed_invocations_.size());
    listed_invocations_.push_back(i);
  }
  start_bits_.flushHostWrites();
  uint32_t* listed = listed_.as<uint32_t>();
  listed[0] = uint32_t(listed_invocations_.size());
  std::copy(listed_invocations_.begin(), listed_invocations_.end(), listed + 1);
  listed_.flushHostWrites();
  dispatch_groups_.as<uint32_t>()[0] = groups(uint32_t(listed_invocations_.size()), kCarveGroup);
  dispatch_groups_.flushHostWrites();
}

void GpuCarveStage::record(gpu::Sequence& seq, bool timestamps) const {
  const uint32_t invocations = padded_words_ / kWordsPerInvocation;
  // The list starts empty: its length is the last dispatch's atomic counter. (Every
  // invocation writes its run, so only the counter needs clearing.)
  seq.fill(placement_, 0, kPlacementHeaderWords * 4);
  seq.barrier();
  for (std::size_t d = 0; d < carve_bindings_.size(); ++d) {
    const std::size_t first = d * kPiecesPerDispatch;
    const std::size_t count = std::min<std::size_t>(kPiecesPerDispatch, pieces_.size() - first);
    CarveParams carve{};
    carve.invocation_count = invocations;
    carve.piece_count = uint32_t(count);
    carve.first_dispatch = d == 0;
    carve.last_dispatch = d + 1 == carve_bindings_.size();
    for (std::size_t k = 0; k < count; ++k) {
      const Piece& p = pieces_[first + k];
      carve.lut_first[k] = p.camera * padded_words_ * 8;  // 32 slots = 8 uvec4 per word
      carve.piece_first[k] = p.first;
      carve.piece_pixels[k] = p.pixels;
    }
    seq.dispatchIndirect(carve_, *carve_bindings_[d], &carve, sizeof carve, dispatch_groups_);
    seq.barrier();
    if (timestamps) seq.timestamp("carve");
  }
}

std::size_t GpuCarveStage::invocationCount() const { return padded_words_ / kWordsPerInvocation; }

std::size_t GpuCarveStage::occupiedCount() const {
  placement_.invalidateForHostReads();
  return std::min<std::size_t>(placement_.as<uint32_t>()[0], candidate_count_);
}

void GpuCarveStage::read(VoxelList& out) const {
  const std::size_t n = occupiedCount();
  out_voxels_.invalidateForHostReads();
  out.indices.resize(n);
  out.positions.resize(n);
  // The invocations' runs in invocation order: the LUT's candidate order, whatever order
  // the atomic counter handed them out in. Each voxel is its grid index; its centre is
  // computed here as the CPU twin computes it.
  const uint32_t* runs = placement_.as<uint32_t>() + kPlacementHeaderWords;
  const uint32_t* words = out_voxels_.as<uint32_t>();
  std::size_t listed = 0;
  for (const uint32_t i : listed_invocations_) {
    const std::size_t at = runs[2 * i], length = runs[2 * i + 1];
    if (length == 0) continue;
    if (at + length > n || listed + length > n)
      throw Error("GpuCarveStage: the device's list is inconsistent (a run past its end)");
    for (std::size_t k = 0; k < length; ++k, ++listed) {
      const uint32_t index = words[at + k];
      if (index >= grid_.count())
        throw Error("GpuCarveStage: the device's list is inconsistent (a voxel outside the grid)");
      out.indices[listed] = index;
      out.positions[listed] = grid_.centreFloat(index);
    }
  }
  if (listed != n) throw Error("GpuCarveStage: the device's list is inconsistent (runs short)");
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
