#version 450
// Visual-hull carving, pass 1 of 3 (carve -> scan -> compact). One dispatch carves up to
// four pieces of masks (a piece is one camera's mask, or a 64 KiB part of a larger one;
// a rig with more pieces takes several dispatches). One invocation owns 4 words of 32
// consecutive candidate voxels each and keeps their occupancy as bits in registers
// across its pieces: the first dispatch starts from "all occupied", every piece clears
// the voxels whose pixel in it is background, and the last dispatch writes the
// invocation's population count for the scan. A voxel is occupied when its pixel is
// foreground in every camera that sees it (the paper's Section 2), which does not depend
// on the order of the pieces.
//
// Why this shape, on lavapipe (llvmpipe): every storage-buffer load or store is a scalar
// loop over the 8 SIMD lanes with a bounds test and a branch per component, costing
// about the same whether it moves 4 bytes or 16, while a uniform-buffer load at a
// per-lane offset is one vector gather. So the masks are uniform buffers of one bit per
// pixel (a 640x480 mask is 38,400 bytes; a uniform buffer holds 64 KiB), the pixels of 4
// voxels come in one 16-byte storage load, and the occupancy of 128 voxels in another.
// `if` blocks run masked on every lane, both sides; only a loop stops early, when its
// last lane does: each piece's loop visits just the groups of 4 voxels still alive, so
// the later pieces, where almost everything is carved away, cost little. Each piece has
// its own uniform block and its own copy of the loop (a block chosen by index would
// gather from all four), and the occupancy stays in registers between them (a dispatch
// per camera loaded and stored it for every invocation four times).
layout(local_size_x = 64) in;

// [camera][candidate], each camera's entries padded to whole invocations (128).
layout(std430, binding = 0) readonly buffer Lut { uvec4 pixels[]; };
layout(std430, binding = 1) buffer Occupancy { uvec4 occupancy[]; };
// Per invocation, its 128 voxels' occupied count (written by the last dispatch).
layout(std430, binding = 2) writeonly buffer Counts { uint counts[]; };
// Piece k's mask: bit i of word j is pixel piece_first[k] + 32 j + i (1 = foreground).
layout(std140, binding = 3) uniform MaskBits0 { uvec4 mask_bits0[4096]; };
layout(std140, binding = 4) uniform MaskBits1 { uvec4 mask_bits1[4096]; };
layout(std140, binding = 5) uniform MaskBits2 { uvec4 mask_bits2[4096]; };
layout(std140, binding = 6) uniform MaskBits3 { uvec4 mask_bits3[4096]; };

layout(push_constant) uniform Params {
  uint candidate_count;
  uint invocation_count;  // words / 4
  uint piece_count;       // pieces in this dispatch, 1 to 4
  uint first_dispatch;    // start from all candidates, not from occupancy
  uint last_dispatch;     // write the counts too
  uvec4 lut_first;        // per piece: its camera's first uvec4 in pixels
  uvec4 piece_first;      // per piece: its first pixel
  uvec4 piece_pixels;     // per piece: its pixel count (at most 4096 * 128)
};

// carveWordK(w, bits): clears the bits of word w's voxels whose pixel is in piece K and
// background.
#define CARVE_WORD(K, MASK)                                                                     \
  uint carveWord##K(uint w, uint bits) {                                                        \
    uint todo = bits;                                                                           \
    while (todo != 0u) {                                                                        \
      const uint q = uint(findLSB(todo)) >> 2u;                                                 \
      todo &= ~(0xFu << (4u * q));                                                              \
      /* Pixels outside the piece, and not-seen (0xFFFFFFFF), wrap to >= its pixel count. */   \
      const uvec4 rel = pixels[lut_first[K] + w * 8u + q] - piece_first[K];                     \
      const uvec4 j = min(rel, uvec4(piece_pixels[K] - 1u)) >> 5u;                              \
      const uvec4 fg = uvec4(MASK[j.x >> 2u][j.x & 3u], MASK[j.y >> 2u][j.y & 3u],              \
                             MASK[j.z >> 2u][j.z & 3u], MASK[j.w >> 2u][j.w & 3u]) >>           \
                           (rel & 31u) & 1u;                                                    \
      const uvec4 carved = uvec4(lessThan(rel, uvec4(piece_pixels[K]))) & (fg ^ 1u);           \
      bits &= ~((carved.x | carved.y << 1u | carved.z << 2u | carved.w << 3u) << (4u * q));     \
    }                                                                                           \
    return bits;                                                                                \
  }                                                                                             \
  uvec4 carve##K(uint w, uvec4 bits) {                                                          \
    return uvec4(carveWord##K(w, bits.x), carveWord##K(w + 1u, bits.y),                         \
                 carveWord##K(w + 2u, bits.z), carveWord##K(w + 3u, bits.w));                   \
  }
CARVE_WORD(0, mask_bits0)
CARVE_WORD(1, mask_bits1)
CARVE_WORD(2, mask_bits2)
CARVE_WORD(3, mask_bits3)

// All 32 voxels of word w that are candidates (the padding after the last is none).
uint validBits(uint w) {
  const uint first = w * 32u;
  if (first >= candidate_count) return 0u;
  const uint n = candidate_count - first;
  return n >= 32u ? 0xFFFFFFFFu : (1u << n) - 1u;
}

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= invocation_count) return;
  const uint w = i * 4u;
  uvec4 bits;
  if (first_dispatch != 0u)
    bits = uvec4(validBits(w), validBits(w + 1u), validBits(w + 2u), validBits(w + 3u));
  else
    bits = occupancy[i];
  bits = carve0(w, bits);
  if (piece_count > 1u) bits = carve1(w, bits);
  if (piece_count > 2u) bits = carve2(w, bits);
  if (piece_count > 3u) bits = carve3(w, bits);
  occupancy[i] = bits;
  if (last_dispatch != 0u)
    counts[i] = bitCount(bits.x) + bitCount(bits.y) + bitCount(bits.z) + bitCount(bits.w);
}
