// Fragment outputs shared by every program. Attachments, by location:
//   0  colour: RGBA32F (analysis, unclamped) or RGBA8 (display and PNG)
//   1  face id: R32I, index of the prepared triangle (gl_PrimitiveID + object offset)
//   2  colour again, RGBA8: GL's own 8-bit image beside the float one
// FACE_IDS (set by the renderer from the framebuffer it draws into) compiles locations 1 and 2
// in only for the analysis targets: reading gl_PrimitiveID costs llvmpipe per-triangle setup
// (~20 % of a Phong frame at 330k triangles, benchmarks/bench_gpu.py).
#ifndef FACE_IDS
#define FACE_IDS 0
#endif

layout(location = 0) out vec4 f_color;
#if FACE_IDS
layout(location = 1) out int f_face;
layout(location = 2) out vec4 f_color8;

uniform int u_face_offset;     // first face id of this object
#endif

void write_outputs(vec3 color) {
    f_color = vec4(color, 1.0);
#if FACE_IDS
    f_color8 = f_color;
    f_face = gl_PrimitiveID + u_face_offset;
#endif
}
