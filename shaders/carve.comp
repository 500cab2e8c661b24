#version 450
// Visual-hull carving, pass 1 of 3 (carve -> scan -> compact), run once per camera (and
// per 64 KiB piece of a camera's mask, see below). One invocation owns 4 words of 32
// consecutive candidate voxels each and keeps their occupancy as bits: the first pass
// starts from "all occupied", every pass clears the voxels whose pixel in its camera is
// background, and the last one also writes each word's population count for the scan.
// A voxel is occupied when its pixel is foreground in every camera that sees it (the
// paper's Section 2), which does not depend on the order of the passes.
//
// Why this shape, on lavapipe (llvmpipe): every storage-buffer load or store is a scalar
// loop over the 8 SIMD lanes with a bounds test and a branch per component, costing
// about the same whether it moves 4 bytes or 16, while a uniform-buffer load at a
// per-lane offset is one vector gather. So the masks are uniform buffers of one bit per
// pixel (a 640x480 mask is 38,400 bytes; a uniform buffer holds 64 KiB), the pixels of 4
// voxels come in one 16-byte storage load, and the occupancy of 128 voxels in another.
// `if` blocks run masked on every lane, both sides; only a loop stops early, when its
// last lane does: the loop below visits just the groups of 4 voxels that are still
// alive, so the later passes, where almost everything is carved away, cost little.
layout(local_size_x = 64) in;

// [camera][candidate], each camera's entries padded to whole invocations (128).
layout(std430, binding = 0) readonly buffer Lut { uvec4 pixels[]; };
layout(std430, binding = 1) buffer Occupancy { uvec4 occupancy[]; };
layout(std430, binding = 2) writeonly buffer Counts { uvec4 counts[]; };
// This pass's piece of this camera's mask: bit i of word j is pixel piece_first + 32 j + i
// (1 = foreground).
layout(std140, binding = 3) uniform MaskBits { uvec4 mask_bits[4096]; };

layout(push_constant) uniform Params {
  uint candidate_count;
  uint invocation_count;  // words / 4
  uint lut_first;         // this camera's first uvec4 in pixels
  uint piece_first;       // first pixel of the piece
  uint piece_pixels;      // pixels in the piece (at most 4096 * 128)
  uint first_pass;        // start from all candidates, not from occupancy
  uint last_pass;         // write the counts too
};

// Clears the bits of word w's voxels whose pixel is in the piece and background.
uint carveWord(uint w, uint bits) {
  uint todo = bits;
  while (todo != 0u) {
    const uint q = uint(findLSB(todo)) >> 2u;
    todo &= ~(0xFu << (4u * q));
    // Pixels outside the piece, and not-seen (0xFFFFFFFF), wrap to at least piece_pixels.
    const uvec4 rel = pixels[lut_first + w * 8u + q] - piece_first;
    const uvec4 j = min(rel, uvec4(piece_pixels - 1u)) >> 5u;
    const uvec4 fg = uvec4(mask_bits[j.x >> 2u][j.x & 3u], mask_bits[j.y >> 2u][j.y & 3u],
                           mask_bits[j.z >> 2u][j.z & 3u], mask_bits[j.w >> 2u][j.w & 3u]) >>
                     (rel & 31u) & 1u;
    const uvec4 carved = uvec4(lessThan(rel, uvec4(piece_pixels))) & (fg ^ 1u);
    bits &= ~((carved.x | carved.y << 1u | carved.z << 2u | carved.w << 3u) << (4u * q));
  }
  return bits;
}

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
  if (first_pass != 0u)
    bits = uvec4(validBits(w), validBits(w + 1u), validBits(w + 2u), validBits(w + 3u));
  else
    bits = occupancy[i];
  bits = uvec4(carveWord(w, bits.x), carveWord(w + 1u, bits.y), carveWord(w + 2u, bits.z),
               carveWord(w + 3u, bits.w));
  occupancy[i] = bits;
  if (last_pass != 0u) counts[i] = uvec4(bitCount(bits));
}
