// Vertex inputs and transforms shared by every program (the layout of app/layout/build.py).
in vec3 in_position;           // model space, recentred
in vec3 in_normal;             // smooth unit normal, model space
in vec3 in_face_normal;        // face slot: valid at the triangle's provoking vertex
in vec3 in_face_centroid;      // face slot
#ifndef VERTEX_COLORS
#define VERTEX_COLORS 0        // programs without lighting (the wireframe) are not told
#endif
#if VERTEX_COLORS
in vec3 in_color;              // per-vertex kd (displayed intensity)
in vec3 in_face_color;         // face slot: the colour at the triangle's centroid
#endif

uniform mat4 u_model_view;     // float64 view·model on the CPU, uploaded float32
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;  // inverse-transpose of mat3(u_model_view)

// Position in view space; sets gl_Position. The reference evaluates the same two products.
vec3 transform_position() {
    vec4 p_view = u_model_view * vec4(in_position, 1.0);
    gl_Position = u_projection * p_view;
    return p_view.xyz;
}
