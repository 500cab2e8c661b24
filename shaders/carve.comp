#version 450
// Visual-hull carving, pass 1 of 3 (carve -> scan -> compact).
// One invocation tests 32 consecutive candidate voxels and writes their occupancy as the
// bits of one word, plus the word's population count for the scan. A voxel is occupied
// when its pixel is foreground in every camera that sees it (the paper's Section 2);
// cameras are tested in order and the loop stops at the first background pixel, which is
// where almost every empty voxel ends.
layout(local_size_x = 64) in;

// [camera][candidate], each camera's entries padded to a multiple of 32 (word_count * 32),
// so that a run's pixels in one camera are eight 16-byte loads: on lavapipe every load of
// every invocation is a memory access of its own, and four pixels per load carve faster.
layout(std430, binding = 0) readonly buffer Lut { uvec4 pixels[]; };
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

bool foreground(uint c, uint p) {
  const uint byte_index = mask_offset[c] + p;
  return ((mask_words[byte_index >> 2] >> ((byte_index & 3u) * 8u)) & 0xFFu) != 0u;
}

void main() {
  const uint w = gl_GlobalInvocationID.x;
  if (w >= word_count) return;
  // Four candidates at a time: one 16-byte load of their pixels per camera, then a mask
  // byte for each that is still possibly occupied.
  uint bits = 0u;
  for (uint q = 0u; q < 8u; ++q) {
    bvec4 alive = bvec4(true);
    for (uint c = 0u; c < camera_count && any(alive); ++c) {
      const uvec4 p = pixels[(c * word_count * 32u + w * 32u) / 4u + q];
      if (alive.x && p.x != kNotSeen) alive.x = foreground(c, p.x);
      if (alive.y && p.y != kNotSeen) alive.y = foreground(c, p.y);
      if (alive.z && p.z != kNotSeen) alive.z = foreground(c, p.z);
      if (alive.w && p.w != kNotSeen) alive.w = foreground(c, p.w);
    }
    bits |= (alive.x ? 1u : 0u) << (4u * q) | (alive.y ? 2u : 0u) << (4u * q) |
            (alive.z ? 4u : 0u) << (4u * q) | (alive.w ? 8u : 0u) << (4u * q);
  }
  // The padding of the last run is no voxel.
  const uint valid = min(32u, candidate_count - w * 32u);
  if (valid < 32u) bits &= (1u << valid) - 1u;
  occupancy[w] = bits;
  counts[w] = uint(bitCount(bits));
}
