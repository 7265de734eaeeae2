// Helpers shared by every stage.

// A vector shorter than this (squared length) is undefined: it cannot be normalised.
// app/reference/shade.py uses the same constant.
const float UNDEFINED_LENGTH2 = 1e-30;

// Unit vector, or `fallback` where v is undefined (zero length).
vec3 normalize_or(vec3 v, vec3 fallback) {
    float l2 = dot(v, v);
    return l2 > UNDEFINED_LENGTH2 ? v * inversesqrt(l2) : fallback;
}

// FACE_SLOT (set by the renderer from the buffers it draws): 1 when they carry the face slot
// (the provoking-vertex layout), 0 for the shared vertices (app/layout/per_mode.py).
#ifndef FACE_SLOT
#define FACE_SLOT 1
#endif
