#version 450
// Background subtraction of one camera's frame (the paper's Section 2), the GPU twin of
// BackgroundModel::classify in src/sensor/background_cpu.cpp. The per-pixel arithmetic
// is the integer / fixed-point recipe of include/hulltrack/background.hpp, step for step,
// so both twins give bit-identical masks and models.
//
// One invocation classifies 4 consecutive pixels: it reads their 12 bytes of BGR8 as 3
// words and writes their 4 mask bytes as one word, so no two invocations touch the same
// word and no 8-bit storage extension is needed. Invocation i takes the i-th group of 4
// pixels of the camera's list: all groups, or only those a voxel can see (the sensor's
// region), so that pixels outside the capture volume's image cost nothing.
layout(local_size_x = 256) in;

// All cameras' frames, BGR8 packed, rows contiguous; this camera from word frame_word.
layout(std430, binding = 0) readonly buffer Frames { uvec4 frame_words[]; };
// All cameras' masks, 1 byte per pixel (0 or 255); this camera from word mask_word.
layout(std430, binding = 1) writeonly buffer Masks { uvec4 mask_words[]; };
// Per pixel 2 words: M_B | M_G << 16, M_R (8.8 fixed point), so 2 uvec4 per 4 pixels;
// this camera from pixel 4 model_group. Read and written (the adaptive update).
layout(std430, binding = 2) buffer Means { uvec4 means[]; };
// Per pixel 3 words of Q15 int16 pairs: L00 | L10 << 16, L20 | L11 << 16, L21 | L22 << 16,
// so 3 uvec4 per 4 pixels. The model is padded to whole groups of 4 pixels per camera,
// so each invocation reads and writes its model with 16-byte loads and stores (lavapipe
// turns every load of a lane into its own memory access; fewer, wider ones are faster).
layout(std430, binding = 3) readonly buffer Whitening { uvec4 whitening[]; };
// All cameras' lists of the groups of 4 pixels to classify (group g = pixels 4g..4g+3 of
// the camera), increasing; this camera's from entry group_first.
layout(std430, binding = 4) readonly buffer Groups { uint groups[]; };

layout(push_constant) uniform Params {
  uint pixel_count;   // this camera's width * height
  uint frame_word;    // first word of this camera's frame in frame_words
  uint mask_word;     // first word of this camera's mask in mask_words
  uint model_group;   // first group of 4 pixels of this camera's model
  uint detect_shadows;
  uint shadow_lo_q10;
  uint shadow_hi_q10;
  uint shadow_chroma_q10;
  uint rate_q12;
  uint group_count;   // entries of this camera's group list
  uint group_first;   // its first entry in groups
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
    // sign(0) = 0 and the step of d = 0 is 0, as the CPU twin's d < 0 ? -step : step.
    const ivec3 updated = mean + sign(d) * ((abs(d) * int(rate_q12) + 2048) >> 12);
    m_lo = uint(updated.x) | (uint(updated.y) << 16);
    m_hi = uint(updated.z);
    return 0u;
  }
  if (detect_shadows != 0u) {
    const uvec3 mi = (uvec3(mean) + 128u) >> 8;
    const uvec3 c = uvec3(colour);
    const uint s_i = c.x + c.y + c.z;
    const uint s_m = mi.x + mi.y + mi.z;
    if (s_i < s_m && 1024u * s_i >= shadow_lo_q10 * s_m && 1024u * s_i <= shadow_hi_q10 * s_m) {
      const uvec3 diff = uvec3(abs(ivec3(c * s_m) - ivec3(mi * s_i)));
      const uint bound = shadow_chroma_q10 * s_i * s_m;
      if (all(lessThanEqual(1024u * diff, uvec3(bound)))) return 0u;
    }
  }
  return 255u;
}

// Classifies pixels 4k..4k+3 of the group of 16 whose first group of 4 in the model is
// g (n of them real, from frame words w0 w1 w2) and updates their means; returns their 4
// mask bytes. The model is read and written here, just before and after its use, so
// that no more than one group of 4's model is live at a time (llvmpipe keeps every live
// value as 8 lanes; more would spill).
uint classify4(uint n, uint w0, uint w1, uint w2, uint g) {
  const ivec3 p0 = n >= 1u ? ivec3(w0 & 0xFFu, (w0 >> 8) & 0xFFu, (w0 >> 16) & 0xFFu) : ivec3(0);
  const ivec3 p1 = n >= 2u ? ivec3(w0 >> 24, w1 & 0xFFu, (w1 >> 8) & 0xFFu) : ivec3(0);
  const ivec3 p2 = n >= 3u ? ivec3((w1 >> 16) & 0xFFu, w1 >> 24, w2 & 0xFFu) : ivec3(0);
  const ivec3 p3 = n >= 4u ? ivec3((w2 >> 8) & 0xFFu, (w2 >> 16) & 0xFFu, w2 >> 24) : ivec3(0);
  uvec4 ma = means[g * 2u], mb = means[g * 2u + 1u];
  const uvec4 wa = whitening[g * 3u], wb = whitening[g * 3u + 1u], wc = whitening[g * 3u + 2u];
  uint mask = classifyPixel(p0, ma.x, ma.y, wa.x, wa.y, wa.z);
  mask |= classifyPixel(p1, ma.z, ma.w, wa.w, wb.x, wb.y) << 8;
  mask |= classifyPixel(p2, mb.x, mb.y, wb.z, wb.w, wc.x) << 16;
  mask |= classifyPixel(p3, mb.z, mb.w, wc.y, wc.z, wc.w) << 24;
  means[g * 2u] = ma;
  means[g * 2u + 1u] = mb;
  return n >= 4u ? mask : mask & ((1u << (8u * n)) - 1u);
}

void main() {
  if (gl_GlobalInvocationID.x >= group_count) return;
  const uint group = groups[group_first + gl_GlobalInvocationID.x];  // of 16 pixels
  const uint n = min(16u, pixel_count - group * 16u);
  const uint base = frame_word / 4u + group * 3u;  // frames padded to 48 bytes per camera
  const uvec4 f0 = frame_words[base], f1 = frame_words[base + 1u], f2 = frame_words[base + 2u];
  const uint g = (model_group / 4u + group) * 4u;  // in groups of 4 pixels
  uvec4 mask;
  mask.x = classify4(min(n, 4u), f0.x, f0.y, f0.z, g);
  mask.y = classify4(n > 4u ? min(n - 4u, 4u) : 0u, f0.w, f1.x, f1.y, g + 1u);
  mask.z = classify4(n > 8u ? min(n - 8u, 4u) : 0u, f1.z, f1.w, f2.x, g + 2u);
  mask.w = classify4(n > 12u ? n - 12u : 0u, f2.y, f2.z, f2.w, g + 3u);
  mask_words[mask_word / 4u + group] = mask;
}
