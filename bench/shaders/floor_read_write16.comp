#version 450
// As floor_read_write.comp with 16 pixels per invocation: 3 16-byte loads, 1 16-byte store.
layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Frames { uvec4 frame_words[]; };
layout(std430, binding = 1) writeonly buffer Masks { uvec4 mask_words[]; };
layout(push_constant) uniform Params { uint group_count; };
void main() {
  const uint g = gl_GlobalInvocationID.x;
  if (g >= group_count) return;
  const uvec4 x = frame_words[3u * g] ^ frame_words[3u * g + 1u] ^ frame_words[3u * g + 2u];
  mask_words[g] = x & 0x80808080u;
}
