#version 450
// Visual-hull carving, pass 1 of 3 (carve -> scan -> compact).
// One invocation tests 32 consecutive candidate voxels and writes their occupancy as the
// bits of one word, plus the word's population count for the scan. A voxel is occupied
// when its pixel is foreground in every camera that sees it (the paper's Section 2);
// cameras are tested in order and the loop stops at the first background pixel, which is
// where almost every empty voxel ends.
layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer Lut { uint pixels[]; };  // [camera][candidate]
layout(std430, binding = 1) readonly buffer Masks { uint mask_words[]; };  // bytes, 4 per word
layout(std430, binding = 2) readonly buffer MaskOffsets { uint mask_offset[]; };  // bytes
layout(std430, binding = 3) writeonly buffer Occupancy { uint occupancy[]; };
layout(std430, binding = 4) writeonly buffer Counts { uint counts[]; };

layout(push_constant) uniform Params {
  uint candidate_count;
  uint camera_count;
  uint word_count;
};

const uint kNotSeen = 0xFFFFFFFFu;

void main() {
  const uint w = gl_GlobalInvocationID.x;
  if (w >= word_count) return;
  const uint first = w * 32u;
  const uint last = min(first + 32u, candidate_count);
  uint bits = 0u;
  for (uint j = first; j < last; ++j) {
    bool occupied = true;
    for (uint c = 0u; c < camera_count && occupied; ++c) {
      const uint p = pixels[c * candidate_count + j];
      if (p != kNotSeen) {
        const uint byte_index = mask_offset[c] + p;
        occupied = ((mask_words[byte_index >> 2] >> ((byte_index & 3u) * 8u)) & 0xFFu) != 0u;
      }
    }
    if (occupied) bits |= 1u << (j - first);
  }
  occupancy[w] = bits;
  counts[w] = uint(bitCount(bits));
}
