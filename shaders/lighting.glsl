// The illumination equation, once (docs/model.md). Included by every program; mirrored line
// for line by app/reference/shade.py (same function and variable names).
//
//   I = ka·ia + Σ_m [ kd·i_md·(L·N)        if L·N > 0
//                   + ks·i_ms·(R·V)^α      if L·N > 0 and R·V > 0 ],   R = 2(L·N)N − L
//
// All vectors are view space (eye at the origin). Specialised by #defines injected after
// #version: NUM_POINT_LIGHTS, NUM_DIR_LIGHTS, SPECULAR_MODEL (the specular term's model:
// specular_term below), SPECULAR_FORM (1 stable, 2 naive), TERM_AMBIENT, TERM_DIFFUSE,
// TERM_SPECULAR (terms zero for the object compile out), SHOW_NORMALS, UNLIT (the colour
// itself, no lighting), VERTEX_COLORS (kd per vertex), GENERAL (run-time light counts: the
// benchmark baseline). The values are app/shading.py's.
//
// kd is an argument: the material's u_kd, or with VERTEX_COLORS the part's colour at the
// point (the stage passes in_color, in_face_color or the interpolated v_kd), which then
// tints ka too: the ambient term is u_ka·kd·i_a (docs/model.md#vertex-colours).

#include "common.glsl"

uniform vec3 u_ambient;        // i_a
uniform vec3 u_ka;             // material
uniform vec3 u_kd;
uniform float u_shininess;     // alpha >= 0
// The material-by-light products, multiplied once on the CPU (app/uniforms.py,
// coefficient_products: the same float32 rounding as this program's own product), not per
// fragment (docs/scale.md#phong-per-frame): ka·i_a here, kd·i_d and ks·i_s per light below.
// With VERTEX_COLORS kd varies over the surface: ka·kd·i_a and kd·i_d are formed per point.
uniform vec3 u_ka_ia;

// A point light closer to the shaded point than 1e-5 of their distances from the eye is at
// the point (squared: 1e-10). app/reference/shade.py uses the same constant.
const float COINCIDENT_REL2 = 1e-10;

#if GENERAL
// The general program (benchmark baseline only): arrays of the maximum size, counts at run time.
uniform int u_point_count;
uniform int u_dir_count;
#endif
#if NUM_POINT_LIGHTS > 0
uniform vec3 u_point_position_view[NUM_POINT_LIGHTS];
uniform vec3 u_point_diffuse[NUM_POINT_LIGHTS];    // i_d
uniform vec3 u_point_kd_id[NUM_POINT_LIGHTS];      // kd·i_d
uniform vec3 u_point_ks_is[NUM_POINT_LIGHTS];      // ks·i_s
#endif
#if NUM_DIR_LIGHTS > 0
uniform vec3 u_dir_direction_view[NUM_DIR_LIGHTS]; // unit, towards the light
uniform vec3 u_dir_diffuse[NUM_DIR_LIGHTS];
uniform vec3 u_dir_kd_id[NUM_DIR_LIGHTS];
uniform vec3 u_dir_ks_is[NUM_DIR_LIGHTS];
#endif

// Below this d, the stable form evaluates log1p(−d) by its Taylor series (the reference
// evaluates log1p exactly in float64, so it has no twin of this constant).
const float LOG1P_SERIES_LIMIT = 0.0625;

// (A·B)^alpha for unit A and B with A·B > 0; 0 where A·B <= 0 (the inclusion rule), by the
// scene's specular form (docs/model.md#specular-forms).
float specular_power(vec3 A, vec3 B, float alpha) {
#if SPECULAR_FORM == 1
    // stable: d = |A − B|²/2 equals 1 − A·B without cancellation; (A·B)^α = exp(α·log1p(−d))
    vec3 w = A - B;
    float d = 0.5 * dot(w, w);
    if (d >= 1.0) return 0.0;                       // A·B <= 0
    float ln_ab = (d < LOG1P_SERIES_LIMIT)
        ? -d * (1.0 + d * (0.5 + d * (1.0 / 3.0 + d * (0.25 + d * 0.2))))   // log1p(−d) series
        : log(1.0 - d);
    return exp(alpha * ln_ab);
#elif SPECULAR_FORM == 2
    // naive: pow(A·B, α); the base is clamped to 1 (A·B may round to 1 + 1 ulp)
    float ab = dot(A, B);
    if (ab <= 0.0) return 0.0;
    return pow(min(ab, 1.0), alpha);
#else
#error SPECULAR_FORM is none of the ids of SPECULAR_FORM_IDS in app/shading.py
#endif
}

// The specular term's factor for unit N, L, V where L·N > 0, by the scene's specular model
// (docs/model.md#specular-models): SPECULAR_MODEL 1, Phong: (R·V)^α, R = 2(L·N)N − L;
// 2, Blinn-Phong: (N·H)^α, H = normalize(L + V), none where H is undefined (L = −V).
float specular_term(vec3 N, vec3 L, vec3 V) {
#if SPECULAR_MODEL == 1
    vec3 R = 2.0 * dot(L, N) * N - L;
    return specular_power(R, V, u_shininess);
#elif SPECULAR_MODEL == 2
    vec3 h = L + V;
    float h2 = dot(h, h);
    if (!(h2 > UNDEFINED_LENGTH2)) return 0.0;
    return specular_power(h * inversesqrt(h2), N, u_shininess);
#else
#error SPECULAR_MODEL is none of the defines of SPECULAR_MODEL_TABLE in app/shading.py
#endif
}

// One light's diffuse + specular at a point with unit normal N, unit light vector L and unit
// view vector V (view_defined false when the eye is on the surface: no specular then);
// kd_id = kd·i_d and ks_is = ks·i_s are the light's products with the material.
vec3 light_term(vec3 N, vec3 L, vec3 V, bool view_defined, vec3 kd_id, vec3 ks_is) {
    float ln = dot(L, N);
    if (!(ln > 0.0)) return vec3(0.0);              // also excludes NaN
    vec3 result = vec3(0.0);
#if TERM_DIFFUSE
    result += kd_id * ln;
#endif
#if TERM_SPECULAR
    if (view_defined) result += ks_is * specular_term(N, L, V);
#endif
    return result;
}

// kd·i_d of a light: the uploaded product, or kd·i_d formed here from a vertex colour kd.
vec3 diffuse_product(vec3 kd, vec3 kd_id, vec3 i_d) {
#if VERTEX_COLORS
    return kd * i_d;
#else
    return kd_id;
#endif
}

// The ambient term ka·i_a: uploaded, or tinted by a vertex colour (ka·kd)·i_a.
vec3 ambient_term(vec3 kd) {
#if VERTEX_COLORS
    return u_ka * kd * u_ambient;
#else
    return u_ka_ia;
#endif
}

// The equation at view-space point P with unit normal N and diffuse coefficient kd.
vec3 shade(vec3 P, vec3 N, vec3 kd) {
    vec3 I = vec3(0.0);
#if TERM_AMBIENT
    I += ambient_term(kd);
#endif
#if TERM_DIFFUSE || TERM_SPECULAR
    float p2 = dot(P, P);
    bool view_defined = p2 > UNDEFINED_LENGTH2;
    vec3 V = view_defined ? -P * inversesqrt(p2) : vec3(0.0);
#if NUM_POINT_LIGHTS > 0
    for (int m = 0; m < NUM_POINT_LIGHTS; ++m) {
#if GENERAL
        if (m >= u_point_count) break;
#endif
        vec3 to_light = u_point_position_view[m] - P;
        float t2 = dot(to_light, to_light);
        // A light at the point contributes nothing. "At" is relative: float32 rounding of P
        // leaves a light placed exactly on a vertex ~1e-7·|P| away, in a random direction.
        float at2 = COINCIDENT_REL2 * (dot(P, P) + dot(u_point_position_view[m],
                                                        u_point_position_view[m]));
        if (t2 > UNDEFINED_LENGTH2 && t2 > at2) {
            vec3 L = to_light * inversesqrt(t2);
            I += light_term(N, L, V, view_defined,
                            diffuse_product(kd, u_point_kd_id[m], u_point_diffuse[m]),
                            u_point_ks_is[m]);
        }
    }
#endif
#if NUM_DIR_LIGHTS > 0
    for (int m = 0; m < NUM_DIR_LIGHTS; ++m) {
#if GENERAL
        if (m >= u_dir_count) break;
#endif
        I += light_term(N, u_dir_direction_view[m], V, view_defined,
                        diffuse_product(kd, u_dir_kd_id[m], u_dir_diffuse[m]), u_dir_ks_is[m]);
    }
#endif
#endif
    return I;
}

// Colour output: the lit intensity; the normal as colour (viewer's N key); for an unlit
// surface its colour kd, whatever the lights and the ambient light (docs/model.md#unlit).
vec3 shaded_output(vec3 P, vec3 N, vec3 kd) {
#if SHOW_NORMALS
    return 0.5 * N + 0.5;
#elif UNLIT
    return kd;
#else
    return shade(P, N, kd);
#endif
}
