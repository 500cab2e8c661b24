#version 450
// The memory traffic of shaders/background.comp with none of its arithmetic: per 4
// pixels the region entry, 3 frame words, the model (2 + 3 16-byte loads), the updated
// means (2 16-byte stores) and the mask word.
layout(local_size_x = 256) in;
layout(std430, binding = 0) readonly buffer Frames { uint frame_words[]; };
layout(std430, binding = 1) writeonly buffer Masks { uint mask_words[]; };
layout(std430, binding = 2) buffer Means { uvec4 means[]; };
layout(std430, binding = 3) readonly buffer Whitening { uvec4 whitening[]; };
layout(std430, binding = 4) readonly buffer Groups { uint groups[]; };
layout(push_constant) uniform Params { uint pad[5]; uint group_count; };  // as background.comp's
void main() {
  if (gl_GlobalInvocationID.x >= group_count) return;
  const uint g = groups[gl_GlobalInvocationID.x];
  const uint x = frame_words[3u * g] ^ frame_words[3u * g + 1u] ^ frame_words[3u * g + 2u];
  uvec4 ma = means[g * 2u], mb = means[g * 2u + 1u];
  const uvec4 w = whitening[g * 3u] ^ whitening[g * 3u + 1u] ^ whitening[g * 3u + 2u];
  ma ^= w ^ x;
  mb ^= w;
  means[g * 2u] = ma;
  means[g * 2u + 1u] = mb;
  mask_words[g] = (ma.x ^ mb.y ^ ma.z ^ mb.w) & 0x80808080u;
}
