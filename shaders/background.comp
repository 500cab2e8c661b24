#version 450
// Background subtraction of one camera's frame (the paper's Section 2), the GPU twin of
// BackgroundModel::classify in src/sensor/background_cpu.cpp. The per-pixel arithmetic
// is the integer / fixed-point recipe of include/hulltrack/background.hpp, step for step,
// so both twins give bit-identical masks and models.
//
// One invocation classifies 4 consecutive pixels of one camera: it reads their 12 bytes
// of BGR8 as 3 words and writes their 4 mask bytes as one word, so no two invocations
// touch the same word and no 8-bit storage extension is needed. All cameras go in one
// dispatch: every camera is padded to whole groups of 4 pixels in the frames, masks and
// models alike, so that a group's index across all cameras locates all of its data.
// Invocation i takes the i-th entry of the list of groups to classify: all groups, or
// only those a voxel can see (the sensor's region), so that pixels outside the capture
// volume's image cost nothing.
layout(local_size_x = 256) in;

// false: the pipeline of the frames between model updates (BackgroundOptions::
// update_interval), which only classifies. A specialization constant, so the update and
// the model's write-back are compiled out there (an `if` on a push constant would still
// run them masked on lavapipe).
layout(constant_id = 0) const bool kUpdateModel = true;

// All cameras' frames, BGR8 packed, rows contiguous: group g is words 3g..3g+2.
layout(std430, binding = 0) readonly buffer Frames { uint frame_words[]; };
// All cameras' masks, 1 byte per pixel (0 or 255): group g is word g.
layout(std430, binding = 1) writeonly buffer Masks { uint mask_words[]; };
// Per pixel 2 words: M_B | M_G << 16, M_R | N << 16 (8.8 fixed point means, the noise N
// of the shadow test, which the update leaves alone), so group g is uvec4s 2g and 2g + 1.
// Read, and written on update frames (the adaptive update).
layout(std430, binding = 2) buffer Means { uvec4 means[]; };
// Per pixel 3 words of Q15 int16 pairs: L00 | L10 << 16, L20 | L11 << 16, L21 | L22 << 16,
// so group g is uvec4s 3g..3g+2: each invocation reads and writes its model with 16-byte
// loads and stores (on lavapipe every load is a loop over the SIMD lanes; fewer, wider
// ones are faster).
layout(std430, binding = 3) readonly buffer Whitening { uvec4 whitening[]; };
// The groups of 4 pixels to classify, all cameras', increasing: g | (n - 1) << 30, where
// n (1 to 4) is how many of the group's pixels are the camera's (the last group of a
// camera whose pixel count is no multiple of 4 has fewer).
layout(std430, binding = 4) readonly buffer Groups { uint groups[]; };

layout(push_constant) uniform Params {
  uint detect_shadows;
  uint shadow_lo_q10;
  uint shadow_hi_q10;
  uint shadow_chroma_q10;
  uint rate_q12;
  uint group_count;  // entries of groups
  uint shadow_noise_q6;
};

int lowHalf(uint w) { return int(w << 16) >> 16; }  // sign-extended int16
int highHalf(uint w) { return int(w) >> 16; }

// Classifies one pixel of colour `colour` (B, G, R) against its mean (words m_lo, m_hi,
// updated in place by the adaptive step) and whitening (words w0 w1 w2); returns 255 or
// 0. Written with vectors and no dynamically indexed local arrays: lavapipe (llvmpipe)
// would spill those to memory.
uint classifyPixel(ivec3 colour, inout uint m_lo, inout uint m_hi, uint w0, uint w1, uint w2) {
  const ivec3 mean = ivec3(int(m_lo & 0xFFFFu), int(m_lo >> 16), int(m_hi & 0xFFFFu));
  const ivec3 d = colour * 256 - mean;
  const ivec3 q = (d + 32) >> 6;  // arithmetic shift: quarter levels
  const ivec3 e = abs(ivec3(lowHalf(w0) * q.x + highHalf(w0) * q.y + lowHalf(w1) * q.z,
                            highHalf(w1) * q.y + lowHalf(w2) * q.z, highHalf(w2) * q.z));
  bool candidate = max(e.x, max(e.y, e.z)) > (1 << 17);
  if (!candidate) {
    const ivec3 g = e >> 3;
    candidate = g.x * g.x + g.y * g.y + g.z * g.z > (1 << 28);
  }
  if (!candidate) {
    if (kUpdateModel) {
      // sign(0) = 0 and the step of d = 0 is 0, as the CPU twin's d < 0 ? -step : step.
      const ivec3 updated = mean + sign(d) * ((abs(d) * int(rate_q12) + 2048) >> 12);
      m_lo = uint(updated.x) | (uint(updated.y) << 16);
      m_hi = uint(updated.z) | (m_hi & 0xFFFF0000u);
    }
    return 0u;
  }
  if (detect_shadows != 0u) {
    const uvec3 mi = (uvec3(mean) + 128u) >> 8;
    const uvec3 c = uvec3(colour);
    const uint s_i = c.x + c.y + c.z;
    const uint s_m = mi.x + mi.y + mi.z;
    if (s_i < s_m && 1024u * s_i >= shadow_lo_q10 * s_m && 1024u * s_i <= shadow_hi_q10 * s_m) {
      const uvec3 diff = uvec3(abs(ivec3(c * s_m) - ivec3(mi * s_i)));
      const uint bound = shadow_chroma_q10 * s_i * s_m + shadow_noise_q6 * (m_hi >> 16) * s_m;
      if (all(lessThanEqual(1024u * diff, uvec3(bound)))) return 0u;
    }
  }
  return 255u;
}

void main() {
  if (gl_GlobalInvocationID.x >= group_count) return;
  const uint entry = groups[gl_GlobalInvocationID.x];
  const uint group = entry & 0x3FFFFFFFu;
  const uint n = (entry >> 30u) + 1u;
  // The 3n bytes of these pixels are bytes 0 .. 3n - 1 of words 3 group .. 3 group + 2
  // (the words past them are the camera's padding).
  const uint w0 = frame_words[group * 3u], w1 = frame_words[group * 3u + 1u],
             w2 = frame_words[group * 3u + 2u];
  // Pixel i is bytes 3i, 3i + 1, 3i + 2 of w0 w1 w2 (little-endian).
  const ivec3 p0 = ivec3(w0 & 0xFFu, (w0 >> 8) & 0xFFu, (w0 >> 16) & 0xFFu);
  // Pixels past the camera's end (n < 4) are black and classified against the model's
  // zero padding, so they stay background and the padding stays zero; they are dropped
  // from the mask word.
  const ivec3 p1 = n >= 2u ? ivec3(w0 >> 24, w1 & 0xFFu, (w1 >> 8) & 0xFFu) : ivec3(0);
  const ivec3 p2 = n >= 3u ? ivec3((w1 >> 16) & 0xFFu, w1 >> 24, w2 & 0xFFu) : ivec3(0);
  const ivec3 p3 = n >= 4u ? ivec3((w2 >> 8) & 0xFFu, (w2 >> 16) & 0xFFu, w2 >> 24) : ivec3(0);
  uvec4 ma = means[group * 2u], mb = means[group * 2u + 1u];
  const uvec4 wa = whitening[group * 3u], wb = whitening[group * 3u + 1u],
              wc = whitening[group * 3u + 2u];
  uint mask = classifyPixel(p0, ma.x, ma.y, wa.x, wa.y, wa.z);
  mask |= classifyPixel(p1, ma.z, ma.w, wa.w, wb.x, wb.y) << 8;
  mask |= classifyPixel(p2, mb.x, mb.y, wb.z, wb.w, wc.x) << 16;
  mask |= classifyPixel(p3, mb.z, mb.w, wc.y, wc.z, wc.w) << 24;
  if (n < 4u) mask &= (1u << (8u * n)) - 1u;
  if (kUpdateModel) {
    means[group * 2u] = ma;
    means[group * 2u + 1u] = mb;
  }
  mask_words[group] = mask;
}
