#version 330 core
#include "outputs.glsl"

uniform vec3 u_wire_color;     // display colour of the edges

void main() {
    write_outputs(u_wire_color);
}
