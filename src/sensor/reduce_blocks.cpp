#include "sensor/reduce_blocks.hpp"

#include <array>
#include <cstring>

#include "hulltrack/image_scale.hpp"

#if defined(__x86_64__) || defined(__i386__)
#include <tmmintrin.h>
#define HULLTRACK_REDUCE_SSSE3 1
#endif

namespace hulltrack::detail {
namespace {

// Reduced pixels [from, count), one byte at a time.
void reducePlain(const uint8_t* top, const uint8_t* bottom, int from, int count, uint8_t* out) {
  for (int k = from; k < count; ++k)
    for (int ch = 0; ch < 3; ++ch) {
      const int i = 6 * k + ch;
      out[3 * k + ch] = uint8_t((top[i] + top[i + 3] + bottom[i] + bottom[i + 3] + 2) >> 2);
    }
}

#ifdef HULLTRACK_REDUCE_SSSE3
// One step takes 8 reduced pixels: 48 bytes of each row as three 16-byte chunks. For a
// chunk, the sum of byte i and byte i + 3 of both rows (the same channel of the block's
// two pixels, from a second load 3 bytes on) gives a mean at every byte, of which the
// bytes i with i mod 6 < 3 are the block's: the shuffles gather those 24 into the output.
// The second loads of the last chunk read 3 bytes past the 48.
constexpr std::size_t kStepBytes = 48 + 3;

// The shuffle taking output bytes [16 half, 16 half + 16) from chunk `chunk`'s means
// (0x80: a zero byte, filled by another chunk's shuffle).
constexpr std::array<uint8_t, 16> gatherMask(int half, int chunk) {
  std::array<uint8_t, 16> m{};
  for (int q = 0; q < 16; ++q) {
    const int p = 16 * half + q;  // output byte: reduced pixel p / 3, channel p % 3
    const int i = 6 * (p / 3) + p % 3;
    m[q] = (p < 24 && i / 16 == chunk) ? uint8_t(i % 16) : uint8_t(0x80);
  }
  return m;
}
constexpr std::array<std::array<uint8_t, 16>, 6> kGather = {
    gatherMask(0, 0), gatherMask(0, 1), gatherMask(0, 2),
    gatherMask(1, 0), gatherMask(1, 1), gatherMask(1, 2)};

__attribute__((target("ssse3"))) int reduceSsse3(const uint8_t* top, const uint8_t* bottom,
                                                 std::size_t readable, int count,
                                                 uint8_t* out) {
  const __m128i zero = _mm_setzero_si128(), two = _mm_set1_epi16(2);
  __m128i gather[6];
  for (int g = 0; g < 6; ++g)
    gather[g] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(kGather[g].data()));
  auto load = [](const uint8_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); };
  int k = 0;
  for (; k + 8 <= count && std::size_t(6 * k) + kStepBytes <= readable; k += 8) {
    __m128i means[3];
    for (int c = 0; c < 3; ++c) {
      const std::size_t at = std::size_t(6 * k + 16 * c);
      const __m128i a0 = load(top + at), a1 = load(top + at + 3), b0 = load(bottom + at),
                    b1 = load(bottom + at + 3);
      const __m128i lo = _mm_add_epi16(
          _mm_add_epi16(_mm_unpacklo_epi8(a0, zero), _mm_unpacklo_epi8(a1, zero)),
          _mm_add_epi16(_mm_unpacklo_epi8(b0, zero), _mm_unpacklo_epi8(b1, zero)));
      const __m128i hi = _mm_add_epi16(
          _mm_add_epi16(_mm_unpackhi_epi8(a0, zero), _mm_unpackhi_epi8(a1, zero)),
          _mm_add_epi16(_mm_unpackhi_epi8(b0, zero), _mm_unpackhi_epi8(b1, zero)));
      means[c] = _mm_packus_epi16(_mm_srli_epi16(_mm_add_epi16(lo, two), 2),
                                  _mm_srli_epi16(_mm_add_epi16(hi, two), 2));
    }
    const __m128i first = _mm_or_si128(
        _mm_or_si128(_mm_shuffle_epi8(means[0], gather[0]), _mm_shuffle_epi8(means[1], gather[1])),
        _mm_shuffle_epi8(means[2], gather[2]));
    const __m128i second = _mm_or_si128(
        _mm_or_si128(_mm_shuffle_epi8(means[0], gather[3]), _mm_shuffle_epi8(means[1], gather[4])),
        _mm_shuffle_epi8(means[2], gather[5]));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + 3 * k), first);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(out + 3 * k + 16), second);
  }
  return k;
}

bool hasSsse3() {
  static const bool has = __builtin_cpu_supports("ssse3");
  return has;
}
#endif

}  // namespace

void reduceBgrBlocks2(const uint8_t* top, const uint8_t* bottom, std::size_t readable, int count,
                      uint8_t* out) {
  int done = 0;
#ifdef HULLTRACK_REDUCE_SSSE3
  if (hasSsse3()) done = reduceSsse3(top, bottom, readable, count, out);
#else
  (void)readable;
#endif
  reducePlain(top, bottom, done, count, out);
}

void reduceSpans(const cv::Mat& frame, const std::vector<RowSpan>& spans, int scale, cv::Mat& out,
                 std::size_t prefetch_ahead) {
  for (std::size_t k = 0; k < spans.size(); ++k) {
    // (Here, not in a function of its own: GCC takes a function that only prefetches
    // for one without effects, and drops the calls.)
    if (prefetch_ahead > 0 && k + prefetch_ahead < spans.size()) {
      const RowSpan& ahead = spans[k + prefetch_ahead];
      const int first = ahead.x0 * 3 * scale, end = ahead.x1 * 3 * scale;
      for (int r = 0; r < scale; ++r) {
        const uint8_t* row = frame.ptr<uint8_t>(ahead.y * scale + r);
        for (int b = first; b < end; b += 64) __builtin_prefetch(row + b);
        __builtin_prefetch(row + end - 1);
      }
    }
    const RowSpan& span = spans[k];
    const int width = span.x1 - span.x0;
    uint8_t* into = out.ptr<uint8_t>(span.y) + 3 * span.x0;
    if (scale == 1) {
      std::memcpy(into, frame.ptr<uint8_t>(span.y) + 3 * span.x0, std::size_t(width) * 3);
    } else if (scale == 2) {
      // Bounded by the input row's end, not the span's: the vector path reads a few
      // bytes past a block.
      const std::size_t first = std::size_t(span.x0) * 6;
      reduceBgrBlocks2(frame.ptr<uint8_t>(2 * span.y) + first,
                       frame.ptr<uint8_t>(2 * span.y + 1) + first,
                       std::size_t(frame.cols) * 3 - first, width, into);
    } else {
      cv::Mat row(1, width, CV_8UC3, into);
      reduceImage(frame(cv::Rect(span.x0 * scale, span.y * scale, width * scale, scale)), scale,
                  row);
    }
  }
}

}  // namespace hulltrack::detail
