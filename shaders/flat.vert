#version 330 core
// Flat: the equation once per triangle, at its centroid with its face normal, computed at the
// provoking vertex (whose face slot holds them) and emitted through a `flat` output.
#include "lighting.glsl"
#include "transform.glsl"

flat out vec3 v_color;
#if TWO_SIDED
flat out vec3 v_color_back;    // the classic two-sided model: lit with -N for back faces
#endif

void main() {
    transform_position();
    vec3 centroid_view = (u_model_view * vec4(in_face_centroid, 1.0)).xyz;
    // Non-provoking vertices have a zero face slot; their result is never used.
    vec3 face_normal_view = normalize_or(u_normal_matrix * in_face_normal, vec3(0.0, 0.0, 1.0));
#if VERTEX_COLORS
    vec3 kd = in_face_color;       // the colour at the centroid, as the position is
#else
    vec3 kd = u_kd;
#endif
    v_color = shaded_output(centroid_view, face_normal_view, kd);
#if TWO_SIDED
    v_color_back = shaded_output(centroid_view, -face_normal_view, kd);
#endif
}
