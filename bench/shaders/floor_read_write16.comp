#version 450
// As floor_read_write.comp with 16 pixels per invocation: 3 16-byte loads, 1 16-byte store.
layout(local_size_x = 256) in;
// Read as shaders/background.comp reads: through a view of 16-byte texels.
layout(binding = 0, rgba32ui) uniform readonly uimageBuffer frame_words;
layout(std430, binding = 1) writeonly buffer Masks { uvec4 mask_words[]; };
layout(push_constant) uniform Params { uint group_count; };
void main() {
  const uint g = gl_GlobalInvocationID.x;
  if (g >= group_count) return;
  const int t = int(3u * g);
  const uvec4 x =
      imageLoad(frame_words, t) ^ imageLoad(frame_words, t + 1) ^ imageLoad(frame_words, t + 2);
  mask_words[g] = x & 0x80808080u;
}
