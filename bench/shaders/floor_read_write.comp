#version 450
// The floor of the background stage on this device: per 4 pixels, read their 12 bytes of
// BGR8 (3 words) and write their 4 mask bytes (1 word), and nothing else: no model, no
// region list. bench_floor times it against the real shader over the same pixels.
layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Frames { uint frame_words[]; };
layout(std430, binding = 1) writeonly buffer Masks { uint mask_words[]; };
layout(push_constant) uniform Params { uint group_count; };
void main() {
  const uint g = gl_GlobalInvocationID.x;
  if (g >= group_count) return;
  // Some use of every byte, so that no load is optimised away.
  const uint x = frame_words[3u * g] ^ frame_words[3u * g + 1u] ^ frame_words[3u * g + 2u];
  mask_words[g] = x & 0x80808080u;
}
