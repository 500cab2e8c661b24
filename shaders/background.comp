#version 450
// Background subtraction of one camera's frame (the paper's Section 2), the GPU twin of
// BackgroundModel::classify in src/sensor/background_cpu.cpp. The per-pixel arithmetic
// is the integer / fixed-point recipe of include/hulltrack/background.hpp, step for step,
// so both twins give bit-identical masks and models.
//
// One invocation classifies 4 consecutive pixels: it reads their 12 bytes of BGR8 as 3
// words and writes their 4 mask bytes as one word, so no two invocations touch the same
// word and no 8-bit storage extension is needed.
layout(local_size_x = 64) in;

// All cameras' frames, BGR8 packed, rows contiguous; this camera from word frame_word.
layout(std430, binding = 0) readonly buffer Frames { uint frame_words[]; };
// All cameras' masks, 1 byte per pixel (0 or 255); this camera from word mask_word.
layout(std430, binding = 1) writeonly buffer Masks { uint mask_words[]; };
// Per pixel 2 words: M_B | M_G << 16, M_R (8.8 fixed point); this camera from pixel
// model_pixel. Read and written (the adaptive update).
layout(std430, binding = 2) buffer Means { uint means[]; };
// Per pixel 3 words of Q15 int16 pairs: L00 | L10 << 16, L20 | L11 << 16, L21 | L22 << 16.
layout(std430, binding = 3) readonly buffer Whitening { uint whitening[]; };

layout(push_constant) uniform Params {
  uint pixel_count;   // this camera's width * height
  uint frame_word;    // first word of this camera's frame in frame_words
  uint mask_word;     // first word of this camera's mask in mask_words
  uint model_pixel;   // first pixel of this camera's model in means / whitening
  uint detect_shadows;
  uint shadow_lo_q10;
  uint shadow_hi_q10;
  uint shadow_chroma_q10;
  uint rate_q12;
};

int lowHalf(uint w) { return int(w << 16) >> 16; }  // sign-extended int16
int highHalf(uint w) { return int(w) >> 16; }

// Classifies pixel `p` (camera-relative) of colour (b, g, r); returns 255 or 0 and
// applies the adaptive update to its mean.
uint classifyPixel(uint p, uint b, uint g, uint r) {
  const uint model = model_pixel + p;
  const uint m0 = means[model * 2u], m1 = means[model * 2u + 1u];
  const int mean[3] = int[3](int(m0 & 0xFFFFu), int(m0 >> 16), int(m1 & 0xFFFFu));
  const int colour[3] = int[3](int(b), int(g), int(r));
  int d[3];
  int q[3];
  for (int c = 0; c < 3; ++c) {
    d[c] = colour[c] * 256 - mean[c];
    q[c] = (d[c] + 32) >> 6;  // arithmetic shift: quarter levels
  }
  const uint w0 = whitening[model * 3u], w1 = whitening[model * 3u + 1u],
             w2 = whitening[model * 3u + 2u];
  const int e0 = abs(lowHalf(w0) * q[0] + highHalf(w0) * q[1] + lowHalf(w1) * q[2]);
  const int e1 = abs(highHalf(w1) * q[1] + lowHalf(w2) * q[2]);
  const int e2 = abs(highHalf(w2) * q[2]);
  bool candidate = e0 > (1 << 17) || e1 > (1 << 17) || e2 > (1 << 17);
  if (!candidate) {
    const int g0 = e0 >> 3, g1 = e1 >> 3, g2 = e2 >> 3;
    candidate = g0 * g0 + g1 * g1 + g2 * g2 > (1 << 28);
  }
  if (!candidate) {
    const int a = int(rate_q12);
    int updated[3];
    for (int c = 0; c < 3; ++c) {
      const int step = (abs(d[c]) * a + 2048) >> 12;
      updated[c] = mean[c] + (d[c] < 0 ? -step : step);
    }
    means[model * 2u] = uint(updated[0]) | (uint(updated[1]) << 16);
    means[model * 2u + 1u] = uint(updated[2]);
    return 0u;
  }
  if (detect_shadows != 0u) {
    const uint mi[3] = uint[3]((uint(mean[0]) + 128u) >> 8, (uint(mean[1]) + 128u) >> 8,
                               (uint(mean[2]) + 128u) >> 8);
    const uint s_i = b + g + r;
    const uint s_m = mi[0] + mi[1] + mi[2];
    bool shadow = s_i < s_m && 1024u * s_i >= shadow_lo_q10 * s_m &&
                  1024u * s_i <= shadow_hi_q10 * s_m;
    const uint bound = shadow_chroma_q10 * s_i * s_m;
    for (int c = 0; c < 3 && shadow; ++c) {
      const int diff = int(uint(colour[c]) * s_m) - int(mi[c] * s_i);
      shadow = 1024u * uint(abs(diff)) <= bound;
    }
    if (shadow) return 0u;
  }
  return 255u;
}

uint frameByte(uint words[3], uint byte_index) {
  return (words[byte_index >> 2] >> ((byte_index & 3u) * 8u)) & 0xFFu;
}

void main() {
  const uint group = gl_GlobalInvocationID.x;
  const uint first = group * 4u;
  if (first >= pixel_count) return;
  const uint n = min(4u, pixel_count - first);
  // The 3n bytes of these pixels are bytes 12 group .. 12 group + 3n - 1 of the frame:
  // words 3 group + k for 4k < 3n (never past the camera's frame).
  uint words[3] = uint[3](0u, 0u, 0u);
  for (uint k = 0u; k < 3u && 4u * k < 3u * n; ++k)
    words[k] = frame_words[frame_word + group * 3u + k];
  uint mask = 0u;
  for (uint i = 0u; i < n; ++i) {
    const uint v = classifyPixel(first + i, frameByte(words, 3u * i), frameByte(words, 3u * i + 1u),
                                 frameByte(words, 3u * i + 2u));
    mask |= v << (8u * i);
  }
  mask_words[mask_word + group] = mask;
}
