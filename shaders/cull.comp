#version 450
// Visual-hull carving, pass 1 of 4 (cull -> carve -> scan -> compact), on grids of a
// million candidates or more (src/sensor/carve_gpu.cpp says why).
// One invocation per run of 32 consecutive candidate voxels (a word of the occupancy
// bits). The run is culled, its occupancy 0, when in some camera all its pixels lie in
// tiles of the mask without foreground (the summed-area table of the masks' 8x8-pixel
// tiles, written by the host after cleanup): then every voxel of the run is background
// in that camera. That is most of the volume, since the person fills a few per cent of
// it. The runs left are listed for the carve pass, so that it works on them densely:
// runs of the same SIMD batch that carve would otherwise wait for are gone (lavapipe
// runs 8 invocations in step, and a culled run beside a kept one saved nothing).
layout(local_size_x = 64) in;

// Per camera: byte of its mask (unused here), first entry of its tile sums in sums, and
// the sums' row stride (tiles per row + 1).
layout(std430, binding = 0) readonly buffer Cameras { uvec4 cameras[]; };
// Per camera and run ([camera][word]): the rectangle of tiles holding the run's pixels,
// tx0 | tx1 << 8 | ty0 << 16 | ty1 << 24 (inclusive), or kNoTest when the camera does
// not see every voxel of the run.
layout(std430, binding = 1) readonly buffer Rects { uint rects[]; };
// sums[first + ty * stride + tx] = foreground tiles above and left of tile (tx, ty).
layout(std430, binding = 2) readonly buffer Sums { uint sums[]; };
// kept[0] = number of runs kept (zeroed before this pass), kept[1 + i] = their words.
// The occupancy words and counts of all runs are zeroed before this pass too, so a culled
// run costs no write.
layout(std430, binding = 3) buffer Kept { uint kept[]; };

layout(push_constant) uniform Params {
  uint camera_count;
  uint word_count;
};

const uint kNoTest = 0xFFFFFFFFu;

// True when rectangle `r` of camera `c`'s tiles holds no foreground pixel.
bool emptyTiles(uint c, uint r) {
  const uvec4 cam = cameras[c];
  const uint x0 = r & 0xFFu, x1 = ((r >> 8) & 0xFFu) + 1u;
  const uint y0 = (r >> 16) & 0xFFu, y1 = (r >> 24) + 1u;
  const uint base = cam.y, stride = cam.z;
  return sums[base + y1 * stride + x1] + sums[base + y0 * stride + x0] ==
         sums[base + y0 * stride + x1] + sums[base + y1 * stride + x0];
}

void main() {
  const uint w = gl_GlobalInvocationID.x;
  if (w >= word_count) return;
  for (uint c = 0u; c < camera_count; ++c) {
    const uint r = rects[c * word_count + w];
    if (r != kNoTest && emptyTiles(c, r)) return;
  }
  kept[1u + atomicAdd(kept[0], 1u)] = w;
}
