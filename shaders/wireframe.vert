#version 330 core
// Wireframe overlay: every triangle's edges (drawn with polygon mode LINE), one colour.
#include "transform.glsl"

void main() {
    transform_position();
}
