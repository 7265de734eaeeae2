"""Per-frame cost of shadelab's programs against a bare-moderngl baseline, and its targets.

    python benchmarks/bench_gpu.py [--size 1024] [--repeats 9] [--subdivisions 3 5 7]

For icospheres (subdivisions 3, 5, 7: 1.3k, 20k, 330k faces) read from PLY files written by
trimesh (the bare floor's meshes and triangle order: shadelab's builtin order costs llvmpipe's
vertex stage about twice as much, and a baseline drawing it would flatter every ratio), at
SIZE x SIZE, no MSAA, each measured side by side in one run on one context:
  * baseline: bare moderngl - one VBO of interleaved positions and normals, an index buffer,
    a minimal per-fragment Phong program (one point light), an RGBA8 framebuffer + depth;
  * shadelab flat / gouraud / phong: GLEngine.draw into the lean 8-bit target (what PNG output
    uses), same mesh, size, light and material;
  * shadelab phong with the general program (uniform light arrays, loop to MAX_LIGHTS).
One frame = clear, draw, read the 8-bit RGB image (the read waits for the GPU); also the
draw alone, closed with ctx.finish(). Warm-up first (llvmpipe JIT-compiles on first use), then
the median of the repeats. Ratios are to the baseline of the same mesh in the same run.
Then the whole `shadelab render` process (start to PNG written) for the 1.3k-face icosphere at
1024x1024, median of 5 runs.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import moderngl
import numpy as np
from timing import machine_line, median_time

from app import api
from app.gpu.engine import GLEngine
from app.gpu.offscreen import renderer_string, shared_context
from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms

REPO = Path(__file__).resolve().parents[1]

BASELINE_VS = """
#version 330 core
in vec3 in_position;
in vec3 in_normal;
uniform mat4 u_model_view;
uniform mat4 u_projection;
uniform mat3 u_normal_matrix;
out vec3 v_position;
out vec3 v_normal;
void main() {
    vec4 p = u_model_view * vec4(in_position, 1.0);
    gl_Position = u_projection * p;
    v_position = p.xyz;
    v_normal = u_normal_matrix * in_normal;
}
"""
BASELINE_FS = """
#version 330 core
in vec3 v_position;
in vec3 v_normal;
uniform vec3 u_light;
uniform vec3 u_ka, u_kd, u_ks, u_ambient, u_id, u_is;
uniform float u_shininess;
out vec4 f_color;
void main() {
    vec3 N = normalize(v_normal);
    vec3 L = normalize(u_light - v_position);
    vec3 V = normalize(-v_position);
    float ln = max(dot(L, N), 0.0);
    vec3 R = 2.0 * ln * N - L;
    float spec = ln > 0.0 ? pow(max(dot(R, V), 0.0), u_shininess) : 0.0;
    f_color = vec4(u_ka * u_ambient + u_kd * u_id * ln + u_ks * u_is * spec, 1.0);
}
"""

MATERIAL = Material(ka=(0.1, 0.1, 0.1), kd=(0.6, 0.5, 0.4), ks=(0.5, 0.5, 0.5), shininess=32.0)
LIGHT = Light(kind="point", position=(2.0, 3.0, 4.0))


MESH_DIR = Path(tempfile.gettempdir()) / "shadelab-bench-gpu"


def icosphere_file(subdivisions: int) -> str:
    """A binary PLY of trimesh's icosphere (positions and faces, trimesh's order)."""
    import trimesh

    path = MESH_DIR / f"icosphere{subdivisions}.ply"
    if not path.exists():
        MESH_DIR.mkdir(parents=True, exist_ok=True)
        shape = trimesh.creation.icosphere(subdivisions=subdivisions)
        path.write_bytes(trimesh.exchange.ply.export_ply(shape, encoding="binary",
                                                         vertex_normal=False))
    return str(path)


def scene_for(subdivisions: int, size: int) -> Scene:
    return Scene(camera=Camera(eye=(0.0, 0.0, 3.0), fov_y=45.0),
                 objects=(SceneObject(mesh=icosphere_file(subdivisions), material=MATERIAL),),
                 lights=(LIGHT,), ambient=(1.0, 1.0, 1.0),
                 render=RenderSettings(size=(size, size)))


class Baseline:
    """The bare-moderngl comparison: nothing shadelab-specific."""

    def __init__(self, ctx, prepared, uniforms):
        mesh = prepared.objects[0].mesh  # the welded mesh: V vertices, F faces
        vertices = np.hstack([mesh.positions, mesh.normals]).astype("f4")
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=BASELINE_VS, fragment_shader=BASELINE_FS)
        self.vbo = ctx.buffer(vertices.tobytes())
        self.ibo = ctx.buffer(mesh.faces.astype("u4").tobytes())
        self.vao = ctx.vertex_array(self.program, [(self.vbo, "3f 3f", "in_position",
                                                    "in_normal")], self.ibo,
                                    index_element_size=4)
        self.fbo = ctx.framebuffer([ctx.texture(uniforms.size, 4)],
                                   ctx.depth_renderbuffer(uniforms.size))
        obj = uniforms.objects[0].values
        values = {"u_model_view": obj["u_model_view"].T, "u_projection":
                  uniforms.values["u_projection"].T, "u_normal_matrix": obj["u_normal_matrix"].T,
                  "u_light": uniforms.values["u_point_position_view"][0],
                  "u_ka": obj["u_ka"], "u_kd": obj["u_kd"], "u_ks": np.float32(MATERIAL.ks),
                  "u_ambient": uniforms.values["u_ambient"], "u_id": np.ones(3, "f4"),
                  "u_is": np.ones(3, "f4"), "u_shininess": obj["u_shininess"]}
        for name, value in values.items():
            self.program[name].write(np.ascontiguousarray(value, "f4").tobytes())

    def draw(self):
        self.fbo.use()
        self.fbo.clear(0.0, 0.0, 0.0, 1.0, depth=1.0)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.vao.render(moderngl.TRIANGLES)

    def frame(self):
        self.draw()
        return self.fbo.read(components=3)


def process_time(repeats: int = 5) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "app", "render", "builtin:icosphere?subdivisions=3",
               "--size", "1024x1024", "-o", str(Path(tmp) / "out.png")]
        env = {**os.environ, "PYTHONPATH": str(REPO)}
        times = []
        for _ in range(repeats + 1):
            start = time.perf_counter()
            subprocess.run(cmd, check=True, env=env, capture_output=True)
            times.append(time.perf_counter() - start)
        return statistics.median(times[1:])  # the first run warms the file cache


def measure_mesh(ctx, engine, subdivisions: int, size: int, repeats: int) -> None:
    """One table block: the baseline and every variant on one mesh, interleaved."""
    prepared = api.prepare(scene_for(subdivisions, size))
    uniforms = frame_uniforms(prepared)
    baseline = Baseline(ctx, prepared, uniforms)

    def finished(draw):
        def run():
            draw()
            ctx.finish()
        return run

    def ours(mode, general=False):
        return lambda: engine.draw(prepared, uniforms, mode, general=general, analysis=False)

    variants = {"baseline": (baseline.frame, finished(baseline.draw))}
    for name, draw in [(m, ours(m)) for m in MODE_NAMES] + [
            ("phong (general)", ours("phong", general=True))]:
        variants[name] = (lambda draw=draw: draw().read(), finished(draw))
    # interleave variants so drift on a shared machine hits all of them alike
    results = {name: ([], []) for name in variants}
    for _ in range(3):
        for name, (frame, draw) in variants.items():
            results[name][0].append(median_time(frame, max(1, repeats // 3), warmup=2))
            results[name][1].append(median_time(draw, max(1, repeats // 3), warmup=2))
    base_frame = statistics.median(results["baseline"][0])
    base_draw = statistics.median(results["baseline"][1])
    for name, (frames, draws) in results.items():
        f, d = statistics.median(frames), statistics.median(draws)
        print(f"{prepared.face_count:>8} {name:<16} {f * 1e3:>9.2f} {f / base_frame:>7.2f} "
              f"{d * 1e3:>8.2f} {d / base_draw:>7.2f}")
    assert ctx.error == "GL_NO_ERROR"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1024)
    parser.add_argument("--repeats", type=int, default=9)
    parser.add_argument("--subdivisions", type=int, nargs="+", default=[3, 5, 7])
    parser.add_argument("--no-process", action="store_true", help="skip the whole-process run")
    args = parser.parse_args(argv)

    ctx = shared_context()
    engine = GLEngine(ctx)
    print(f"renderer: {renderer_string(ctx)}; {machine_line()}")
    print(f"size {args.size}x{args.size}, no MSAA; median of {args.repeats} after warm-up; "
          "frame = clear + draw + 8-bit readback")
    header = (f"{'faces':>8} {'variant':<16} {'frame ms':>9} {'x base':>7} "
              f"{'draw ms':>8} {'x base':>7}")
    print(header)
    for subdivisions in args.subdivisions:
        measure_mesh(ctx, engine, subdivisions, args.size, args.repeats)
    if not args.no_process:
        print(f"shadelab render whole process, 1280-face icosphere, 1024x1024 PNG: "
              f"{process_time():.3f} s (median of 5)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
