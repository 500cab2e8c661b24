#pragma once
// The 2 x 2 block means of BGR8 rows, the inner loop of reduceImage() at scale 2 and of
// the sensor's reduction of each frame. Each output byte is (a + b + c + d + 2) >> 2 of
// the four bytes of its channel in the block, cv::resize's INTER_AREA at an exact factor
// of 2, so the two give the same pixels (tests/test_image_scale.cpp).
#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "sensor/selection.hpp"

namespace hulltrack::detail {

// `count` reduced pixels from the rows `top` and `bottom` (each at the block's first
// byte; 6 bytes per reduced pixel) into `out` (3 bytes each). `readable`: how many bytes
// from `top`, and from `bottom`, may be read; at least 6 * count. The vector path reads
// a few bytes past a block where the row has them, so the row's end is its bound.
// Vectorised with SSSE3 where the CPU has it, plain C++ otherwise.
void reduceBgrBlocks2(const uint8_t* top, const uint8_t* bottom, std::size_t readable, int count,
                      uint8_t* out);

// The sensor's reduction of a frame: `frame` (BGR8, the input camera's size) reduced by
// `scale` (1, 2 or 4) into `out` (BGR8 of the reduced size) at the pixels of `spans` (rows
// of the reduced image) only, the others left as they are. Reducing a span of whole
// blocks gives the same pixels as reducing the whole image (each reduced pixel is the
// mean of its own block, reduceImage's arithmetic).
//
// The frames come from host memory, not from cache, and a span's input rows are short
// runs a row apart, which the hardware's prefetchers do not see coming: each span waits
// for memory, whatever its width. So the input rows of the span `prefetch_ahead` on (0:
// none) are requested while one is reduced (bench_sensor's BM_ReduceSpansOfColdFrames).
constexpr std::size_t kPrefetchSpans = 2;
void reduceSpans(const cv::Mat& frame, const std::vector<RowSpan>& spans, int scale, cv::Mat& out,
                 std::size_t prefetch_ahead = kPrefetchSpans);

}  // namespace hulltrack::detail
