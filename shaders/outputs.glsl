// Fragment outputs shared by every program. Attachments, by location:
//   0  colour: RGBA32F (analysis, unclamped) or RGBA8 (display and PNG)
//   1  face id: R32I, index of the prepared triangle (gl_PrimitiveID + object offset)
//   2  colour again, RGBA8, when the analysis framebuffer also wants GL's own 8-bit image
layout(location = 0) out vec4 f_color;
layout(location = 1) out int f_face;
layout(location = 2) out vec4 f_color8;

uniform int u_face_offset;     // first face id of this object

void write_outputs(vec3 color) {
    f_color = vec4(color, 1.0);
    f_color8 = f_color;
    f_face = gl_PrimitiveID + u_face_offset;
}
