#version 330 core
#include "lighting.glsl"
#include "outputs.glsl"

in vec3 v_position_view;
in vec3 v_normal_view;
flat in vec3 v_face_normal_view;

void main() {
    // Renormalise; where vertex normals cancel (the interpolated normal is zero) use the face
    // normal, so the result stays defined.
    vec3 face_normal = normalize_or(v_face_normal_view, vec3(0.0, 0.0, 1.0));
    vec3 normal = normalize_or(v_normal_view, face_normal);
#if TWO_SIDED
    if (!gl_FrontFacing) normal = -normal;
#endif
    write_outputs(shaded_output(v_position_view, normal));
}
