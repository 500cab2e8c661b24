#version 450
// The memory traffic of shaders/background.comp with none of its arithmetic: per 4
// pixels the region entry, 3 frame words, the model (2 + 3 16-byte loads), the updated
// means (2 16-byte stores) and the mask word.
layout(local_size_x = 256) in;
// Its bindings, read through texel views and written as storage buffers.
layout(binding = 0, r32ui) uniform readonly uimageBuffer frame_words;
layout(std430, binding = 1) writeonly buffer Masks { uint mask_words[]; };
layout(binding = 2, rgba32ui) uniform readonly uimageBuffer means;
layout(binding = 3, rgba32ui) uniform readonly uimageBuffer whitening;
layout(binding = 4, r32ui) uniform readonly uimageBuffer groups;
layout(std430, binding = 5) writeonly buffer MeansOut { uvec4 means_out[]; };
layout(push_constant) uniform Params { uint pad[5]; uint group_count; };  // as background.comp's
void main() {
  if (gl_GlobalInvocationID.x >= group_count) return;
  const uint g = imageLoad(groups, int(gl_GlobalInvocationID.x)).x & 0x3FFFFFFFu;
  const int f = int(3u * g), m = int(2u * g);
  const uint x = imageLoad(frame_words, f).x ^ imageLoad(frame_words, f + 1).x ^
                 imageLoad(frame_words, f + 2).x;
  uvec4 ma = imageLoad(means, m), mb = imageLoad(means, m + 1);
  const uvec4 w = imageLoad(whitening, f) ^ imageLoad(whitening, f + 1) ^
                  imageLoad(whitening, f + 2);
  ma ^= w ^ x;
  mb ^= w;
  means_out[g * 2u] = ma;
  means_out[g * 2u + 1u] = mb;
  mask_words[g] = (ma.x ^ mb.y ^ ma.z ^ mb.w) & 0x80808080u;
}
