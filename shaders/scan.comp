#version 450
// Visual-hull carving, pass 2 of 3: exclusive prefix sum of the voxel counts, one per
// carve invocation of 128 candidates (a quarter of the entries a count per word of 32
// made), so that pass 3 writes the occupied voxels in candidate order (a deterministic list,
// equal to the CPU twin's). One workgroup: each invocation sums a contiguous chunk, the 256
// chunk sums are scanned in shared memory, then each chunk is written out.
layout(local_size_x = 256) in;

layout(std430, binding = 0) readonly buffer Counts { uint counts[]; };
layout(std430, binding = 1) writeonly buffer Offsets { uint offsets[]; };
layout(std430, binding = 2) writeonly buffer Total { uint total[]; };

layout(push_constant) uniform Params { uint entry_count; };

shared uint partial[256];

void main() {
  const uint t = gl_LocalInvocationID.x;
  const uint per = (entry_count + 255u) / 256u;
  const uint begin = min(t * per, entry_count);
  const uint end = min(begin + per, entry_count);
  uint sum = 0u;
  for (uint i = begin; i < end; ++i) sum += counts[i];
  partial[t] = sum;
  barrier();
  // Hillis-Steele inclusive scan of the 256 chunk sums.
  for (uint d = 1u; d < 256u; d <<= 1u) {
    const uint v = t >= d ? partial[t - d] : 0u;
    barrier();
    partial[t] += v;
    barrier();
  }
  uint running = t == 0u ? 0u : partial[t - 1u];
  for (uint i = begin; i < end; ++i) {
    offsets[i] = running;
    running += counts[i];
  }
  if (t == 255u) total[0] = partial[255];
}
