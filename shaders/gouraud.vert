#version 330 core
// Gouraud: the equation at every vertex with its vertex normal; the colour is interpolated.
#include "lighting.glsl"
#include "transform.glsl"

out vec3 v_color;
#if TWO_SIDED
out vec3 v_color_back;
#endif

void main() {
    vec3 position_view = transform_position();
    vec3 normal_view = normalize_or(u_normal_matrix * in_normal, vec3(0.0, 0.0, 1.0));
#if VERTEX_COLORS
    vec3 kd = in_color;            // the equation with each vertex's own kd
#else
    vec3 kd = u_kd;
#endif
    v_color = shaded_output(position_view, normal_view, kd);
#if TWO_SIDED
    v_color_back = shaded_output(position_view, -normal_view, kd);
#endif
}
