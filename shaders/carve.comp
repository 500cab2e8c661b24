#version 450
// Visual-hull carving and compaction in one pass. One dispatch carves up to four pieces
// of masks (a piece is one camera's mask, or a 64 KiB part of a larger one; a rig with
// more pieces takes several dispatches). One invocation owns 4 words of 32 slots, a word
// per block of voxels (VoxelLut: 4x4x2 voxels), and keeps their occupancy as bits in
// registers across its pieces: the first dispatch starts from the slots the host left
// (below), every piece clears the voxels whose pixel in it is background, and the
// last dispatch appends the invocation's occupied voxels to the list. A voxel is
// occupied when its pixel is foreground in every camera that sees it (the paper's
// Section 2), which does not depend on the order of the pieces. A camera that has no
// frame this time (it dropped out) sees no voxel: the host gives it all-foreground
// pieces and culls nothing by it (GpuCarveStage::setMasks), so it clears nothing, as a
// camera clears no voxel outside its image, and the recorded dispatches need no change.
//
// The list is compacted by one atomic add per invocation with voxels, which reserves its
// run of entries; each invocation also records where its run went, so the host reads
// the runs in invocation order and the list comes out in the LUT's candidate order,
// every frame the same (and the CPU twin's). A scan of the counts and a compaction pass
// cost lavapipe two more dispatches, the scan's barriers making it run as coroutines.
//
// Most blocks are nowhere near the person. The host culls them first (GpuCarveStage::
// setMasks): per block and camera one bit of the silhouette dilated over a window that
// holds all the block's pixels, background there meaning all 32 voxels are background in
// that camera. It runs only the invocations with a word left, each starting from its
// words' slots that hold a candidate and survived (start_bits). (Until 2026-12-22 each
// piece made that test here, in every invocation: on lavapipe, with loops that run once
// masked even with nothing to carve, that was most of the half-inch stage.)
//
// Why this shape, on lavapipe (llvmpipe): a storage-buffer load is a scalar loop over
// the 8 SIMD lanes with a bounds test and a branch per component, while an image load is
// one vector gather, and so is a uniform-buffer load at a per-lane offset (for stores it
// is the other way round: a storage-buffer store is the cheaper). So every table is read
// through a storage texel buffer (an imageBuffer through a view of 32-bit words or
// 16-byte texels; on other GPUs a plain memory access too), what is written is a storage
// buffer, and the masks are uniform buffers of one bit per pixel (a 640x480 mask is
// 38,400 bytes; a uniform buffer holds 64 KiB). `if` blocks run masked on every lane,
// both sides; only a loop stops early, when its last lane does: each piece's loop visits
// just the groups of 4 voxels still alive, so the later pieces, where almost everything
// is carved away, cost little. Each piece has its own uniform block and its own copy of
// the loop (a block chosen by index would gather from all four), and the occupancy stays
// in registers between them (a dispatch per camera loaded and stored it for every
// invocation four times).
layout(local_size_x = 64) in;

// A word per block of voxels (VoxelLut::blockStarts), 32 slots; 4 words per invocation.
// [camera][slot], each camera's entries padded to whole invocations (128 slots); a
// 16-byte texel holds 4 slots' pixels.
layout(binding = 0, rgba32ui) uniform readonly uimageBuffer pixels;
// Between dispatches (a rig of more than four pieces), each invocation's 128 slots: read
// here, written through occupancy_out (the same buffer; binding 6).
layout(binding = 1, rgba32ui) uniform readonly uimageBuffer occupancy;
// The list's length so far (zeroed before the first dispatch; the atomic counter), then
// per invocation the first entry and the length of its run (written by the last
// dispatch; the length 0 for an invocation without voxels).
layout(std430, binding = 2) buffer Placement {
  uint listed;
  uint unused;
  uvec2 runs[];
};
// Per entry of to_run, its invocation's 4 words' slots that hold a candidate and that no
// camera's cull cleared (where the first dispatch starts).
layout(binding = 3, rgba32ui) uniform readonly uimageBuffer start_bits;
// Per slot the candidate's grid index (VoxelLut::candidates, padded like the slots).
layout(binding = 4, r32ui) uniform readonly uimageBuffer candidates;
// Per voxel of the list: its grid index. (Its centre is the host's, from the index, as
// the CPU twin computes it: here it would take three integer divisions per voxel, which
// lavapipe runs lane by lane; listing the centres was a third of the half-inch carve.)
layout(std430, binding = 5) writeonly buffer Voxels { uint voxels[]; };
layout(std430, binding = 6) writeonly buffer OccupancyOut { uvec4 occupancy_out[]; };
// Piece k's mask: bit i of word j is pixel piece_first[k] + 32 j + i (1 = foreground).
layout(std140, binding = 7) uniform MaskBits0 { uvec4 mask_bits0[4096]; };
layout(std140, binding = 8) uniform MaskBits1 { uvec4 mask_bits1[4096]; };
layout(std140, binding = 9) uniform MaskBits2 { uvec4 mask_bits2[4096]; };
layout(std140, binding = 10) uniform MaskBits3 { uvec4 mask_bits3[4096]; };
// The invocations to run, increasing: word 0 their count, then each one's index. The
// dispatch's group count, read when it runs, covers the count.
layout(binding = 11, r32ui) uniform readonly uimageBuffer to_run;

layout(push_constant) uniform Params {
  uint invocation_count;  // words / 4 (the listed invocations are among them)
  uint piece_count;       // pieces in this dispatch, 1 to 4
  uint first_dispatch;    // start from start_bits, not from occupancy
  uint last_dispatch;     // write the counts too
  uvec4 lut_first;        // per piece: its camera's first uvec4 in pixels
  uvec4 piece_first;      // per piece: its first pixel
  uvec4 piece_pixels;     // per piece: its pixel count (at most 4096 * 128)
};

// The bits of 4 pixels in a piece's bit block BITS: j their words (clamped into the
// piece; the caller discards pixels outside it), rel their offsets in the piece.
#define PIECE_BITS(BITS, j, rel)                                                                \
  (uvec4(BITS[j.x >> 2u][j.x & 3u], BITS[j.y >> 2u][j.y & 3u], BITS[j.z >> 2u][j.z & 3u],       \
         BITS[j.w >> 2u][j.w & 3u]) >>                                                          \
       (rel & 31u) &                                                                            \
   1u)

// carveK(i, bits): clears the bits of invocation i's voxels whose pixel is in piece K and
// background.
#define CARVE(K, MASK)                                                                          \
  uint carveWord##K(uint w, uint bits) {                                                        \
    uint todo = bits;                                                                           \
    while (todo != 0u) {                                                                        \
      const uint q = uint(findLSB(todo)) >> 2u;                                                 \
      todo &= ~(0xFu << (4u * q));                                                              \
      /* Pixels outside the piece, and not-seen (0xFFFFFFFF), wrap to >= its pixel count. */   \
      const uvec4 rel = imageLoad(pixels, int(lut_first[K] + w * 8u + q)) - piece_first[K];                     \
      const uvec4 j = min(rel, uvec4(piece_pixels[K] - 1u)) >> 5u;                              \
      const uvec4 carved = uvec4(lessThan(rel, uvec4(piece_pixels[K]))) &                      \
                           (PIECE_BITS(MASK, j, rel) ^ 1u);                                     \
      bits &= ~((carved.x | carved.y << 1u | carved.z << 2u | carved.w << 3u) << (4u * q));     \
    }                                                                                           \
    return bits;                                                                                \
  }                                                                                             \
  uvec4 carve##K(uint i, uvec4 bits) {                                                          \
    const uint w = 4u * i;                                                                      \
    return uvec4(carveWord##K(w, bits.x), carveWord##K(w + 1u, bits.y),                         \
                 carveWord##K(w + 2u, bits.z), carveWord##K(w + 3u, bits.w));                   \
  }
CARVE(0, mask_bits0)
CARVE(1, mask_bits1)
CARVE(2, mask_bits2)
CARVE(3, mask_bits3)

// Writes word w's occupied voxels into the list from entry `at` on; returns the entry
// after them.
uint listWord(uint w, uint bits, uint at) {
  while (bits != 0u) {
    const uint b = uint(findLSB(bits));
    bits &= bits - 1u;
    voxels[at] = imageLoad(candidates, int(w * 32u + b)).x;
    ++at;
  }
  return at;
}

void main() {
  const uint entry = gl_GlobalInvocationID.x;
  if (entry >= imageLoad(to_run, 0).x) return;
  const uint i = imageLoad(to_run, int(entry) + 1).x;
  if (i >= invocation_count) return;
  // The voxel loops visit only the words that no camera ruled out, about the dilated hull.
  uvec4 bits;
  if (first_dispatch != 0u)
    bits = imageLoad(start_bits, int(entry));
  else
    bits = imageLoad(occupancy, int(i));
  bits = carve0(i, bits);
  if (piece_count > 1u) bits = carve1(i, bits);
  if (piece_count > 2u) bits = carve2(i, bits);
  if (piece_count > 3u) bits = carve3(i, bits);
  if (last_dispatch == 0u) {
    occupancy_out[i] = bits;
    return;
  }
  const uint n = bitCount(bits.x) + bitCount(bits.y) + bitCount(bits.z) + bitCount(bits.w);
  uint at = 0u;
  if (n != 0u) at = atomicAdd(listed, n);
  runs[i] = uvec2(at, n);
  at = listWord(4u * i, bits.x, at);
  at = listWord(4u * i + 1u, bits.y, at);
  at = listWord(4u * i + 2u, bits.z, at);
  listWord(4u * i + 3u, bits.w, at);
}
