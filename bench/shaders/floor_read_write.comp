#version 450
// The floor of the background stage on this device: per 4 pixels, read their 12 bytes of
// BGR8 (3 words) and write their 4 mask bytes (1 word), and nothing else: no model, no
// region list. bench_floor times it against the real shader over the same pixels.
layout(local_size_x = 256) in;
// Read as shaders/background.comp reads: through a view of 32-bit words.
layout(binding = 0, r32ui) uniform readonly uimageBuffer frame_words;
layout(std430, binding = 1) writeonly buffer Masks { uint mask_words[]; };
layout(push_constant) uniform Params { uint group_count; };
void main() {
  const uint g = gl_GlobalInvocationID.x;
  if (g >= group_count) return;
  // Some use of every byte, so that no load is optimised away.
  const int w = int(3u * g);
  const uint x = imageLoad(frame_words, w).x ^ imageLoad(frame_words, w + 1).x ^
                 imageLoad(frame_words, w + 2).x;
  mask_words[g] = x & 0x80808080u;
}
