#version 450
// Test shader of gpu::Kernel's texel bindings: word i of a 32-bit-word view becomes the
// 16-byte texel i of another view, (w, w + 1, 2 w, ~w).
layout(local_size_x = 64) in;
layout(binding = 0, r32ui) uniform readonly uimageBuffer words;
layout(binding = 1, rgba32ui) uniform writeonly uimageBuffer quads;
layout(push_constant) uniform Params { uint count; };
void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= count) return;
  const uint w = imageLoad(words, int(i)).x;
  imageStore(quads, int(i), uvec4(w, w + 1u, 2u * w, ~w));
}
