"""Run lighting.glsl's own functions on given float32 inputs, on the GPU, and the reference's.

A full-screen pass whose fragment i reads its inputs from float32 data textures (texelFetch,
no filtering) and writes one function's result to a float32 target: the GLSL evaluated on
exactly the float32 values chosen, with no rasterisation or interpolation in between. The
shaders are assembled from the real shaders/common.glsl and shaders/lighting.glsl (copied
into a scratch folder beside the probe's own stage files), so what is probed is what ships.

Channels: the probe sets u_kd = (1, 0, 0) and u_ks = (0, 1, 0) with unit light intensities,
so red is the diffuse term and green the specular term of light_term / shade.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import numpy as np

from app.gpu.shaders import ProgramCache
from app.reference.shade import Lighting
from app.resources import shader_dir
from app.shading import Specialisation
from app.uniforms import coefficient_products

PROBE_VERT = """#version 330 core
// One triangle covering the viewport (no vertex buffer: gl_VertexID).
void main() {
    vec2 corner = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2);
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
"""

PROBE_FRAG = """#version 330 core
#include "lighting.glsl"

uniform sampler2D u_a;         // per-sample inputs, one texel each
uniform sampler2D u_b;
uniform sampler2D u_c;
layout(location = 0) out vec4 f_out;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec3 a = texelFetch(u_a, texel, 0).xyz;
    vec3 b = texelFetch(u_b, texel, 0).xyz;
    vec3 c = texelFetch(u_c, texel, 0).xyz;
#if PROBE == 1
    // N, L, V; kd·i_d and ks·i_s of PROBE_MATERIAL under unit intensities
    f_out = vec4(light_term(a, b, c, true, vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0)), 1.0);
#elif PROBE == 2
    f_out = vec4(shade(a, b, u_kd), 1.0);                                     // P, N
#else
    f_out = vec4(a * b, 1.0);  // the float32 product itself (uploaded products, app/uniforms.py)
#endif
}
"""

PROBES = {"light_term": 1, "shade": 2, "product": 3}
WIDTH = 256  # samples per row of the data textures
PROBE_MATERIAL = {"u_ka": (0.0, 0.0, 1.0), "u_kd": (1.0, 0.0, 0.0), "u_ks": (0.0, 1.0, 0.0)}


def _grid(count: int) -> tuple[int, int]:
    width = min(WIDTH, max(count, 1))
    return width, -(-count // width)


class LightingProbe:
    """Evaluates light_term(N, L, V), shade(P, N) or a·b per sample on the GPU."""

    def __init__(self, ctx):
        self.ctx = ctx
        self._folder = Path(tempfile.mkdtemp(prefix="shadelab-probe-"))
        for name in ("common.glsl", "lighting.glsl"):
            shutil.copy(shader_dir() / name, self._folder / name)
        (self._folder / "probe.vert").write_text(PROBE_VERT)
        (self._folder / "probe.frag").write_text(PROBE_FRAG)
        self.programs = ProgramCache(ctx, self._folder)

    def run(self, probe: str, a, b, c=None, *, spec: Specialisation, uniforms=None):
        """Per-sample results (M, 3) float32 of `probe` on float32 inputs a, b, c (M, 3)."""
        import moderngl

        from app.gpu.offscreen import parking_framebuffer
        from app.gpu.renderer import upload_value

        inputs = [np.asarray(v, np.float32) for v in (a, b, a if c is None else c)]
        count = len(inputs[0])
        width, height = _grid(count)
        defines = {**spec.defines(), "PROBE": PROBES[probe]}
        program = self.programs.get("probe.vert", "probe.frag", defines)
        ctx = self.ctx
        textures = []
        for unit, (name, values) in enumerate(zip(("u_a", "u_b", "u_c"), inputs, strict=True)):
            texels = np.zeros((width * height, 4), np.float32)
            texels[:count, :3] = values
            texture = ctx.texture((width, height), 4, texels.tobytes(), dtype="f4")
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            texture.use(unit)
            textures.append(texture)
            if name in program:
                program[name].value = unit
        values = {**{k: np.array(v, np.float32) for k, v in PROBE_MATERIAL.items()},
                  "u_ambient": np.ones(3, np.float32), **(uniforms or {})}
        values.update(coefficient_products(values, values))
        for name, value in values.items():
            if name in program:
                upload_value(program[name], np.asarray(value))
        out = ctx.texture((width, height), 4, dtype="f4")
        fbo = ctx.framebuffer([out])
        vao = ctx.vertex_array(program, [])
        try:
            fbo.use()
            fbo.viewport = (0, 0, width, height)
            ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE | moderngl.BLEND)
            vao.render(moderngl.TRIANGLES, vertices=3)
            result = np.frombuffer(out.read(), np.float32).reshape(-1, 4)[:count, :3].copy()
        finally:
            parking_framebuffer(ctx).use()
            for obj in (vao, fbo, out, *textures):
                obj.release()
        return result

    def release(self):
        self.programs.release()
        shutil.rmtree(self._folder, ignore_errors=True)


def reference(probe: str, a, b, c=None, *, spec: Specialisation, uniforms=None) -> np.ndarray:
    """The same function in app/reference/shade.py, float64 from the same float32 inputs."""
    frame = {"u_ambient": np.ones(3), **(uniforms or {})}
    lighting = Lighting(frame, {**PROBE_MATERIAL, "u_shininess": frame.get("u_shininess", 1.0),
                                **coefficient_products(PROBE_MATERIAL, frame)}, spec)
    a, b = (np.asarray(v, np.float32).astype(np.float64) for v in (a, b))
    if probe == "light_term":
        V = np.asarray(c, np.float32).astype(np.float64)
        return lighting.light_term(a, b, V, np.ones(len(a), bool), np.array([1.0, 0.0, 0.0]),
                                   np.array([0.0, 1.0, 0.0]))
    return lighting.shade(a, b)
