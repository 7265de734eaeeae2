"""Where Phong's per-frame cost over the floor goes: the Phong program, one difference at a time.

    python benchmarks/phong_ablation.py MESH [--floor DIR] [--frames 20] [--warmup 5]
        [--variants NAME ...]

Every variant is the shipped Phong program with ONE difference, made either through the
normal #define path (a define overridden where the renderer asks for the program) or as a
textual edit of a temporary copy of shaders/ (each edit must match exactly once, so a variant
cannot silently be the shipped program). The shipped shaders are never changed. Most
variants are not exact (they drop a rule of the equation); they say what the rule costs.

The scene, mesh and frame are benchmarks/scale_frames.py's: the floor's own renderer on its
.npy buffers, shadelab on the floor's PLY in the floor's scene (one point light), lean 8-bit
target, 1024x1024; every variant has its own Renderer (its own program cache and buffers) in
the one context, and all take turns frame by frame (the order rotates). One frame = draw,
ctx.finish(), read back. Prints, per variant, the median frame time and the median of the
per-frame ratios to the floor frame of the same turn, with the order-statistic 95 %
interval of that median, then the renderer and the load average before and after.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from math import comb
from pathlib import Path

import numpy as np
import scale_frames as sf
from scale_setup import DEFAULT_FLOOR, mesh_dir, mesh_meta

from app import api
from app.gpu.engine import GLEngine
from app.gpu.offscreen import renderer_string, shared_context
from app.gpu.renderer import Renderer
from app.gpu.shaders import ProgramCache
from app.resources import shader_dir
from app.uniforms import frame_uniforms

# The floor's arithmetic inside shadelab's program (view space, the scene's one point light):
# normalize, no defined-ness tests, no coincident test, pow. What the floor's program does.
_FLOOR_ARITHMETIC = """\
    vec3 n = normalize(v_normal_view);
    vec3 l = normalize(u_point_position_view[0] - v_position_view);
    vec3 v = normalize(-v_position_view);
    float d = max(dot(n, l), 0.0);
    float s = d > 0.0 ? pow(max(dot(reflect(-l, n), v), 0.0), u_shininess) : 0.0;
    write_outputs(u_ka_ia + u_point_kd_id[0] * d + u_point_ks_is[0] * s);
}
"""

_SHADE_CALL = "    write_outputs(shaded_output(v_position_view, normal, kd));\n}\n"

# name -> (what differs from the shipped program, define overrides, edits (file, old, new))
VARIANTS: dict[str, tuple[str, dict[str, int], tuple[tuple[str, str, str], ...]]] = {
    "shipped": ("the shipped Phong program", {}, ()),
    "products-per-fragment": (
        "ka·i_a, kd·i_d, ks·i_s multiplied per fragment from the raw uniforms (the program "
        "before they were uploaded; the raw values are written for it)", {},
        (("lighting.glsl", "uniform vec3 u_ka_ia;\n",
          "uniform vec3 u_ka_ia;\nuniform vec3 u_ks;\n"),
         ("lighting.glsl", "uniform vec3 u_point_ks_is[NUM_POINT_LIGHTS];",
          "uniform vec3 u_point_ks_is[NUM_POINT_LIGHTS];\n"
          "uniform vec3 u_point_specular[NUM_POINT_LIGHTS];"),
         ("lighting.glsl", "uniform vec3 u_dir_ks_is[NUM_DIR_LIGHTS];",
          "uniform vec3 u_dir_ks_is[NUM_DIR_LIGHTS];\n"
          "uniform vec3 u_dir_specular[NUM_DIR_LIGHTS];"),
         ("lighting.glsl", "            u_point_ks_is[m]);",
          "            u_ks * u_point_specular[m]);"),
         ("lighting.glsl", "u_dir_ks_is[m]);", "u_ks * u_dir_specular[m]);"),
         ("lighting.glsl", "    return kd_id;\n", "    return kd * i_d;\n"),
         ("lighting.glsl", "    return u_ka_ia;\n", "    return u_ka * u_ambient;\n"))),
    "no-coincident-test": (
        "no test of a point light at the shaded point", {},
        (("lighting.glsl", "t2 > UNDEFINED_LENGTH2 && t2 > at2", "t2 > UNDEFINED_LENGTH2"),)),
    "view-always-defined": (
        "no view_defined test (V from inversesqrt(p2) always)", {},
        (("lighting.glsl", "bool view_defined = p2 > UNDEFINED_LENGTH2;",
          "bool view_defined = true;"),
         ("lighting.glsl", "vec3 V = view_defined ? -P * inversesqrt(p2) : vec3(0.0);",
          "vec3 V = -P * inversesqrt(p2);"))),
    "fragment-normalize": (
        "the fragment normal by normalize(), no normalize_or fallback", {},
        (("phong.frag", "vec3 normal = normalize_or(v_normal_view, v_face_normal_view);",
          "vec3 normal = normalize(v_normal_view);"),
         ("phong.frag", "vec3 normal = normalize_or(v_normal_view, vec3(0.0, 0.0, 1.0));",
          "vec3 normal = normalize(v_normal_view);"))),
    "face-slot-flipped": (
        "FACE_SLOT flipped (1 adds the flat varying v_face_normal_view, 0 drops it)",
        {"FACE_SLOT": -1}, ()),
    "two-sided-flipped": ("TWO_SIDED flipped", {"TWO_SIDED": -1}, ()),
    "no-ambient": ("TERM_AMBIENT 0", {"TERM_AMBIENT": 0}, ()),
    "no-diffuse": ("TERM_DIFFUSE 0", {"TERM_DIFFUSE": 0}, ()),
    "no-specular": ("TERM_SPECULAR 0", {"TERM_SPECULAR": 0}, ()),
    "naive-form": ("SPECULAR_FORM 2 (pow)", {"SPECULAR_FORM": 2}, ()),
    "no-light-loop": (
        "the point-light loop written as one block (m = 0)", {},
        (("lighting.glsl", "for (int m = 0; m < NUM_POINT_LIGHTS; ++m) {\n#if GENERAL\n"
          "        if (m >= u_point_count) break;\n#endif\n        vec3 to_light",
          "{ const int m = 0;\n        vec3 to_light"),)),
    "no-early-return": (
        "light_term without its early return (the rule as a factor)", {},
        (("lighting.glsl", "    if (!(ln > 0.0)) return vec3(0.0);              "
          "// also excludes NaN\n    vec3 result = vec3(0.0);",
          "    vec3 result = vec3(0.0);\n    if (ln > 0.0) {"),
         ("lighting.glsl", "view_defined) result += ks_is * specular_term(N, L, V);\n#endif\n",
          "view_defined) result += ks_is * specular_term(N, L, V);\n#endif\n    }\n"))),
    "vertex-no-normalize": (
        "the vertex normal not normalised in the vertex shader", {},
        (("phong.vert", "v_normal_view = normalize_or(u_normal_matrix * in_normal, vec3(0.0));",
          "v_normal_view = u_normal_matrix * in_normal;"),)),
    "normalize-not-inversesqrt": (
        "normalize() where the program multiplies by inversesqrt()", {},
        (("common.glsl", "v * inversesqrt(l2)", "normalize(v)"),
         ("lighting.glsl", "-P * inversesqrt(p2)", "normalize(-P)"),
         ("lighting.glsl", "to_light * inversesqrt(t2)", "normalize(to_light)"))),
    "floor-arithmetic": (
        "the floor's fragment arithmetic in shadelab's program (no rule, pow)", {},
        (("phong.frag", _SHADE_CALL, _FLOOR_ARITHMETIC),)),
}


# Variants whose program reads the raw coefficients and intensities, which frame_uniforms no
# longer produces (they reach the shipped program only as products).
RAW_COEFFICIENTS = {"products-per-fragment"}


def with_raw_coefficients(prepared, uniforms):
    """`uniforms` plus u_ks per object and the lights' u_point_specular / u_dir_specular."""
    lights = prepared.scene.lights
    specular = lambda kind: np.array([light.specular for light in lights  # noqa: E731
                                      if light.kind == kind], np.float32).reshape(-1, 3)
    values = {**uniforms.values, "u_point_specular": specular("point"),
              "u_dir_specular": specular("directional")}
    objects = tuple(replace(obj_uniforms, values={
        **obj_uniforms.values, "u_ks": np.array(obj.spec.material.ks, np.float32)})
        for obj_uniforms, obj in zip(uniforms.objects, prepared.objects, strict=True))
    return replace(uniforms, values=values, objects=objects)


class _VariantPrograms(ProgramCache):
    """A program cache that overrides defines (-1: flip a 0/1 define) on the way in."""

    def __init__(self, ctx, directory: Path, overrides: dict[str, int]):
        super().__init__(ctx, directory)
        self.overrides = overrides

    def get(self, vertex, fragment, defines):
        changed = dict(defines)
        for key, value in self.overrides.items():
            changed[key] = 1 - int(changed.get(key, 0)) if value == -1 else value
        return super().get(vertex, fragment, changed)


def variant_shaders(edits, into: Path) -> Path:
    """A copy of shaders/ with `edits` made; each edit's text must occur exactly once."""
    shutil.copytree(shader_dir(), into)
    for name, old, new in edits:
        path = into / name
        text = path.read_text(encoding="utf-8")
        if text.count(old) != 1:
            raise SystemExit(f"phong_ablation: {name}: the edit's text occurs "
                             f"{text.count(old)} times, not once: {old[:60]!r}")
        path.write_text(text.replace(old, new), encoding="utf-8")
    return into


def median_interval(values: list[float]) -> tuple[float, float, float]:
    """Median and its distribution-free 95 % interval (order statistics of a binomial)."""
    xs, n = sorted(values), len(values)
    k = 0  # the largest k with P(Bin(n, 1/2) < k) <= 2.5 %
    while k + 1 < n and sum(comb(n, i) for i in range(k + 1)) / 2 ** n <= 0.025:
        k += 1
    return statistics.median(xs), xs[max(k - 1, 0)], xs[min(n - k, n - 1)]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mesh")
    parser.add_argument("--floor", default=str(DEFAULT_FLOOR))
    parser.add_argument("--frames", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=5)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--gouraud", action="store_true", help="also the Gouraud program")
    args = parser.parse_args()
    floor_path = Path(args.floor)
    if not (floor_path / "floor_mgl.py").is_file():
        print(f"phong_ablation: error: {floor_path}: no floor_mgl.py (the floor is needed)",
              file=sys.stderr)
        return 2
    fm = sf.import_floor(floor_path)
    common = fm.C
    meta = mesh_meta(args.mesh)
    load_before = os.getloadavg()

    ctx = shared_context()
    vn, idx = fm.load_mesh(args.mesh, "npy")
    floor = fm.Floor(ctx, vn, idx, meta["radius"])
    prepared = api.prepare(sf.floor_scene(floor_path, mesh_dir() / f"{args.mesh}.ply",
                                          meta["radius"]))
    work = Path(tempfile.mkdtemp(prefix="phong_ablation_"))
    try:
        engines = {}
        for name in args.variants:
            _, overrides, edits = VARIANTS[name]
            directory = variant_shaders(edits, work / name)
            engines[name] = (GLEngine(ctx, renderer=Renderer(
                ctx, _VariantPrograms(ctx, directory, overrides))), "phong")
        if args.gouraud:
            engines["gouraud"] = (GLEngine(ctx), "gouraud")
        names = ["floor", *engines]
        times: dict[str, list[float]] = {name: [] for name in names}
        reads: dict[str, list[float]] = {name: [] for name in names}
        for i in range(args.warmup + args.frames):
            rotation = common.rot_y(common.frame_angle(i))
            scene = sf.turned(prepared, rotation)
            uniforms = frame_uniforms(scene)
            raw = with_raw_coefficients(scene, uniforms)
            for name in names[i % len(names):] + names[:i % len(names)]:
                if name == "floor":
                    floor.set_model(rotation)
                    start = time.perf_counter()
                    floor.draw()
                    ctx.finish()
                    drawn = time.perf_counter()
                    floor.read(components=4)
                else:
                    engine, mode = engines[name]
                    start = time.perf_counter()
                    target = engine.draw(scene, raw if name in RAW_COEFFICIENTS else uniforms,
                                         mode, analysis=False)
                    ctx.finish()
                    drawn = time.perf_counter()
                    target.read()
                if i >= args.warmup:
                    times[name].append(time.perf_counter() - start)
                    reads[name].append(time.perf_counter() - drawn)
        error = ctx.error
    finally:
        shutil.rmtree(work, ignore_errors=True)
    load_after = os.getloadavg()
    base = times["floor"]
    print(f"{args.mesh}: {meta['faces']} faces, {args.frames} frames a variant, "
          f"{len(names)} variants taking turns; frame ms median (of it the readback); ratio "
          "to the floor's frame of the same turn, median [95 % interval]")
    shipped = times.get("shipped")
    for name in names:
        ms = 1000 * statistics.median(times[name])
        ratio = median_interval([a / b for a, b in zip(times[name], base, strict=True)])
        read = 1000 * statistics.median(reads[name])
        line = (f"  {name:26s} {ms:7.2f} ms (read {read:5.2f})  "
                f"{ratio[0]:.3f} [{ratio[1]:.3f}..{ratio[2]:.3f}]")
        if shipped is not None and name not in ("floor", "shipped"):
            own = median_interval([a / b for a, b in zip(times[name], shipped, strict=True)])
            line += f"  to shipped {own[0]:.3f} [{own[1]:.3f}..{own[2]:.3f}]"
        print(line)
    print(f"renderer: {renderer_string(ctx)}; GL error: {error}; cores: {os.cpu_count()}; "
          f"load average before {load_before[0]:.2f}, after {load_after[0]:.2f}; "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    return 0 if error == "GL_NO_ERROR" else 1


if __name__ == "__main__":
    raise SystemExit(main())
