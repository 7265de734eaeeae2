#version 330 core
// Phong: position and normal interpolated; the equation is evaluated per fragment.
#include "common.glsl"
#include "transform.glsl"

out vec3 v_position_view;
out vec3 v_normal_view;        // unit at the vertices; renormalised per fragment
#if FACE_SLOT
flat out vec3 v_face_normal_view;  // the fallback where the interpolated normal vanishes
#endif
#if VERTEX_COLORS
out vec3 v_kd;                 // the vertex colour, interpolated: kd per fragment
#endif

void main() {
    v_position_view = transform_position();
    v_normal_view = normalize_or(u_normal_matrix * in_normal, vec3(0.0));
#if FACE_SLOT
    v_face_normal_view = normalize_or(u_normal_matrix * in_face_normal, vec3(0.0));
#endif
#if VERTEX_COLORS
    v_kd = in_color;
#endif
}
