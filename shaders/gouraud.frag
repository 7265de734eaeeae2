#version 330 core
#include "outputs.glsl"

in vec3 v_color;
#if TWO_SIDED
in vec3 v_color_back;
#endif

void main() {
#if TWO_SIDED
    write_outputs(gl_FrontFacing ? v_color : v_color_back);
#else
    write_outputs(v_color);
#endif
}
