#version 450
// Visual-hull carving, pass 3 of 3: writes each occupied voxel's grid index and world
// centre at its scanned offset, so the list is compact and in the LUT's candidate order
// (block by block, VoxelLut).
layout(local_size_x = 64) in;

// Per carve invocation, 4 words of 32 candidates (see carve.comp), and its first offset.
layout(std430, binding = 0) readonly buffer Occupancy { uvec4 occupancy[]; };
layout(std430, binding = 1) readonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 2) readonly buffer Candidates { uint candidates[]; };  // grid indices
// Per voxel of the list: its grid index and the bits of its centre's x, y, z. One 16-byte
// store per voxel: on lavapipe every storage-buffer store is a loop over the SIMD lanes,
// whatever its width, and an index and three floats stored apiece took four (the host
// splits the list into indices and positions as it reads it back).
layout(std430, binding = 3) writeonly buffer OutVoxels { uvec4 out_voxels[]; };

layout(push_constant) uniform Params {
  uint group_count;  // carve invocations
  uint nx;
  uint ny;
  float voxel_size;
  float origin_x;
  float origin_y;
  float origin_z;
};

// Writes word w's occupied voxels from offset `at` on; returns the offset after them.
uint writeWord(uint w, uint bits, uint at) {
  while (bits != 0u) {
    const uint b = uint(findLSB(bits));
    bits &= bits - 1u;
    const uint index = candidates[w * 32u + b];
    const uint x = index % nx;
    const uint y = (index / nx) % ny;
    const uint z = index / (nx * ny);
    // `precise`: no fused multiply-add, so the CPU twin (VoxelGrid::centreFloat) rounds
    // each step as here and lists the same positions bit for bit.
    precise float px = origin_x + (float(x) + 0.5) * voxel_size;
    precise float py = origin_y + (float(y) + 0.5) * voxel_size;
    precise float pz = origin_z + (float(z) + 0.5) * voxel_size;
    out_voxels[at] = uvec4(index, floatBitsToUint(px), floatBitsToUint(py), floatBitsToUint(pz));
    ++at;
  }
  return at;
}

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= group_count) return;
  const uvec4 bits = occupancy[i];
  if (bits == uvec4(0u)) return;
  uint at = offsets[i];
  at = writeWord(4u * i, bits.x, at);
  at = writeWord(4u * i + 1u, bits.y, at);
  at = writeWord(4u * i + 2u, bits.z, at);
  writeWord(4u * i + 3u, bits.w, at);
}
