#version 330 core
#include "lighting.glsl"
#include "outputs.glsl"

in vec3 v_position_view;
in vec3 v_normal_view;
#if FACE_SLOT
flat in vec3 v_face_normal_view;
#endif
#if VERTEX_COLORS
in vec3 v_kd;
#endif

void main() {
    // Renormalise; where vertex normals cancel (the interpolated normal is zero) use the face
    // normal (already unit: normalised once, at the provoking vertex), so the result stays
    // defined. Without the face slot (FACE_SLOT 0) the buffers are the shared vertices, drawn
    // only for meshes whose interpolated normals provably never vanish
    // (app/layout/shared.py): the fallback is never taken, +z keeps it defined all the same.
#if FACE_SLOT
    vec3 normal = normalize_or(v_normal_view, v_face_normal_view);
#else
    vec3 normal = normalize_or(v_normal_view, vec3(0.0, 0.0, 1.0));
#endif
#if TWO_SIDED
    if (!gl_FrontFacing) normal = -normal;
#endif
#if VERTEX_COLORS
    vec3 kd = v_kd;
#else
    vec3 kd = u_kd;
#endif
    write_outputs(shaded_output(v_position_view, normal, kd));
}
