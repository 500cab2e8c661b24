#pragma once
// The 2 x 2 block means of BGR8 rows, the inner loop of reduceImage() at scale 2 and of
// the sensor's reduction of each frame. Each output byte is (a + b + c + d + 2) >> 2 of
// the four bytes of its channel in the block, cv::resize's INTER_AREA at an exact factor
// of 2, so the two give the same pixels (tests/test_image_scale.cpp).
#include <cstddef>
#include <cstdint>

namespace hulltrack::detail {

// `count` reduced pixels from the rows `top` and `bottom` (each at the block's first
// byte; 6 bytes per reduced pixel) into `out` (3 bytes each). `readable`: how many bytes
// from `top`, and from `bottom`, may be read; at least 6 * count. The vector path reads
// a few bytes past a block where the row has them, so the row's end is its bound.
// Vectorised with SSSE3 where the CPU has it, plain C++ otherwise.
void reduceBgrBlocks2(const uint8_t* top, const uint8_t* bottom, std::size_t readable, int count,
                      uint8_t* out);

}  // namespace hulltrack::detail
