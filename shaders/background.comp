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

// The buffers are read through storage texel buffers (imageBuffers through views of
// 32-bit words or 16-byte texels) and written as storage buffers: on lavapipe (llvmpipe)
// a storage-buffer load is a scalar loop over the SIMD lanes with a branch per lane,
// while an image load is one vector gather, and for stores it is the other way round (a
// probe per invocation: five 16-byte loads, 3.5 ms as storage buffers against 0.4 ms as
// images; two 16-byte stores, 0.23 ms more as storage buffers against 0.43 ms as
// images). On other GPUs both are plain memory accesses.
// All cameras' frames, BGR8 packed, rows contiguous, as 32-bit texels: group g is texels
// 3g..3g+2.
layout(binding = 0, r32ui) uniform readonly uimageBuffer frame_words;
// All cameras' masks, 1 byte per pixel (0 or 255): group g is word g.
layout(std430, binding = 1) writeonly buffer Masks { uint mask_words[]; };
// Per pixel 2 words: M_B | M_G << 16, M_R | N << 16 (8.8 fixed point means, the noise N
// of the shadow test, which the update leaves alone), so group g is 16-byte texels 2g
// and 2g + 1. Read here, and on update frames written through means_out, the same
// buffer (the adaptive update; each invocation writes only what it read).
layout(binding = 2, rgba32ui) uniform readonly uimageBuffer means;
// Per pixel 3 words of Q15 int16 pairs: L00 | L10 << 16, L20 | L11 << 16, L21 | L22 << 16,
// so group g is 16-byte texels 3g..3g+2.
layout(binding = 3, rgba32ui) uniform readonly uimageBuffer whitening;
// The groups of 4 pixels to classify, all cameras', increasing: g | (n - 1) << 30, where
// n (1 to 4) is how many of the group's pixels are the camera's (the last group of a
// camera whose pixel count is no multiple of 4 has fewer).
layout(binding = 4, r32ui) uniform readonly uimageBuffer groups;
// The means' buffer again, for the update's stores.
layout(std430, binding = 5) writeonly buffer MeansOut { uvec4 means_out[]; };

layout(push_constant) uniform Params {
  uint detect_shadows;
  uint shadow_lo_q10;
  uint shadow_hi_q10;
  uint shadow_chroma_q10;
  uint rate_q12;
  uint group_count;  // entries of groups
  uint shadow_noise_q6;
  // Squared quarter-level distance within which a pixel is background by its mean alone.
  uint certain_q2;
};

int lowHalf(uint w) { return int(w << 16) >> 16; }  // sign-extended int16
int highHalf(uint w) { return int(w) >> 16; }

// A pixel's mean (8.8 fixed point, B G R) from its two words; its difference to a colour,
// d = 256 colour - mean, in quarter levels q = (d + 32) >> 6 (arithmetic shift); and
// q . q.
ivec3 meanOf(uint m_lo, uint m_hi) {
  return ivec3(int(m_lo & 0xFFFFu), int(m_lo >> 16), int(m_hi & 0xFFFFu));
}
ivec3 quarterLevels(ivec3 d) { return (d + 32) >> 6; }
uint squaredLength(ivec3 q) { return uint(q.x * q.x + q.y * q.y + q.z * q.z); }

// Whether a pixel of quarter-level difference q is a candidate (header comment, step 1),
// by its whitening words w0 w1 w2. Written with vectors and no dynamically indexed local
// arrays: lavapipe (llvmpipe) would spill those to memory.
bool candidate(ivec3 q, uint w0, uint w1, uint w2) {
  const ivec3 e = abs(ivec3(lowHalf(w0) * q.x + highHalf(w0) * q.y + lowHalf(w1) * q.z,
                            highHalf(w1) * q.y + lowHalf(w2) * q.z, highHalf(w2) * q.z));
  if (max(e.x, max(e.y, e.z)) > (1 << 17)) return true;
  const ivec3 g = e >> 3;
  return g.x * g.x + g.y * g.y + g.z * g.z > (1 << 28);
}

// Whether a candidate pixel of colour `colour` is a shadow of its mean (step 2).
bool shadow(ivec3 colour, ivec3 mean, uint m_hi) {
  if (detect_shadows == 0u) return false;
  const uvec3 mi = (uvec3(mean) + 128u) >> 8;
  const uvec3 c = uvec3(colour);
  const uint s_i = c.x + c.y + c.z;
  const uint s_m = mi.x + mi.y + mi.z;
  if (!(s_i < s_m && 1024u * s_i >= shadow_lo_q10 * s_m && 1024u * s_i <= shadow_hi_q10 * s_m))
    return false;
  const uvec3 diff = uvec3(abs(ivec3(c * s_m) - ivec3(mi * s_i)));
  const uint bound = shadow_chroma_q10 * s_i * s_m + shadow_noise_q6 * (m_hi >> 16) * s_m;
  return all(lessThanEqual(1024u * diff, uvec3(bound)));
}

// The adaptive update of a background pixel's mean words (step 4): sign(0) = 0 and the
// step of d = 0 is 0, as the CPU twin's d < 0 ? -step : step.
void update(ivec3 mean, ivec3 d, inout uint m_lo, inout uint m_hi) {
  const ivec3 updated = mean + sign(d) * ((abs(d) * int(rate_q12) + 2048) >> 12);
  m_lo = uint(updated.x) | (uint(updated.y) << 16);
  m_hi = uint(updated.z) | (m_hi & 0xFFFF0000u);
}

void main() {
  if (gl_GlobalInvocationID.x >= group_count) return;
  const uint entry = imageLoad(groups, int(gl_GlobalInvocationID.x)).x;
  const uint group = entry & 0x3FFFFFFFu;
  const uint n = (entry >> 30u) + 1u;
  // The 3n bytes of these pixels are bytes 0 .. 3n - 1 of words 3 group .. 3 group + 2
  // (the words past them are the camera's padding).
  const int word = int(group * 3u);
  const uint w0 = imageLoad(frame_words, word).x, w1 = imageLoad(frame_words, word + 1).x,
             w2 = imageLoad(frame_words, word + 2).x;
  // Pixel i is bytes 3i, 3i + 1, 3i + 2 of w0 w1 w2 (little-endian).
  const ivec3 p0 = ivec3(w0 & 0xFFu, (w0 >> 8) & 0xFFu, (w0 >> 16) & 0xFFu);
  // Pixels past the camera's end (n < 4) are black and classified against the model's
  // zero padding, so they stay background and the padding stays zero; they are dropped
  // from the mask word.
  const ivec3 p1 = n >= 2u ? ivec3(w0 >> 24, w1 & 0xFFu, (w1 >> 8) & 0xFFu) : ivec3(0);
  const ivec3 p2 = n >= 3u ? ivec3((w1 >> 16) & 0xFFu, w1 >> 24, w2 & 0xFFu) : ivec3(0);
  const ivec3 p3 = n >= 4u ? ivec3((w2 >> 8) & 0xFFu, (w2 >> 16) & 0xFFu, w2 >> 24) : ivec3(0);
  const int mean_texel = int(group * 2u);
  uvec4 ma = imageLoad(means, mean_texel), mb = imageLoad(means, mean_texel + 1);
  const ivec3 mean0 = meanOf(ma.x, ma.y), mean1 = meanOf(ma.z, ma.w), mean2 = meanOf(mb.x, mb.y),
              mean3 = meanOf(mb.z, mb.w);
  const ivec3 d0 = p0 * 256 - mean0, d1 = p1 * 256 - mean1, d2 = p2 * 256 - mean2,
              d3 = p3 * 256 - mean3;
  const ivec3 q0 = quarterLevels(d0), q1 = quarterLevels(d1), q2 = quarterLevels(d2),
              q3 = quarterLevels(d3);
  // Pixels within certain_q2 of their mean are background whatever their whitening (the
  // floor bounds every whitening matrix; BackgroundFixedPoint::certain_q2), so a group of
  // such pixels, most of the image, skips the whitening's three 16-byte loads. (This
  // paid on lavapipe while they were storage-buffer loads, a loop over the lanes that
  // need them; as texel gathers, a scratch A/B measured the shader 5 % faster without
  // the `if` there. It stays for GPUs, where a wave with no pixel outside skips them.)
  const uvec4 near =
      uvec4(squaredLength(q0), squaredLength(q1), squaredLength(q2), squaredLength(q3));
  bvec4 cand = bvec4(false);
  if (any(greaterThan(near, uvec4(certain_q2)))) {
    const int w = int(group * 3u);
    const uvec4 wa = imageLoad(whitening, w), wb = imageLoad(whitening, w + 1),
                wc = imageLoad(whitening, w + 2);
    cand = bvec4(candidate(q0, wa.x, wa.y, wa.z), candidate(q1, wa.w, wb.x, wb.y),
                 candidate(q2, wb.z, wb.w, wc.x), candidate(q3, wc.y, wc.z, wc.w));
  }
  uint mask = 0u;
  if (cand.x && !shadow(p0, mean0, ma.y)) mask |= 0xFFu;
  if (cand.y && !shadow(p1, mean1, ma.w)) mask |= 0xFF00u;
  if (cand.z && !shadow(p2, mean2, mb.y)) mask |= 0xFF0000u;
  if (cand.w && !shadow(p3, mean3, mb.w)) mask |= 0xFF000000u;
  if (n < 4u) mask &= (1u << (8u * n)) - 1u;
  if (kUpdateModel) {
    if (!cand.x) update(mean0, d0, ma.x, ma.y);
    if (!cand.y) update(mean1, d1, ma.z, ma.w);
    if (!cand.z) update(mean2, d2, mb.x, mb.y);
    if (!cand.w) update(mean3, d3, mb.z, mb.w);
    means_out[group * 2u] = ma;
    means_out[group * 2u + 1u] = mb;
  }
  mask_words[group] = mask;
}
