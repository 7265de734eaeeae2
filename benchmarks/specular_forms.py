"""Specular forms measured: naive pow(R·V, α) against stable exp(α·log1p(-|R-V|²/2)), on the GPU.

    python benchmarks/specular_forms.py [--out docs] [--size 512] [--repeats 9]

For α from 1 to 20000 and both forms (RenderSettings.specular "naive" / "stable"), two
measurements against float64 references built from the same float32 inputs:

* form: lighting.glsl's own light_term on exact float32 (N, L, V) through the GLSL probe
  (tests/hard_cases/glsl_probe.py), no rasterisation in between. Rows are random
  orientations (N uniform, L·N >= 0.2), columns sweep V away from R by θ from 0 to where the
  lobe falls to 1e-4. Reference: the given float32 vectors normalised in float64,
  R = 2(L·N)N - L, (R·V)^α = exp(α·log1p(-|R - V|²/2)).
* pipeline: a Phong render of a plane seen 30° off its normal, the camera on the mirror
  direction (R = V at the image centre) and the field of view spanning the lobe, through
  shadelab's GLEngine, against ReferenceEngine (float64 from the same float32 uniforms and
  vertices). It adds what a user sees on top of the form: V from interpolated positions.

Relative error |gpu - ref| / ref over the samples where ref >= THRESHOLD (the lobe above
1e-3 of its peak ks·i_s). Also the GPU time of each form: a warm Phong render of the lobe at
--size², median of --repeats (wall clock after ctx.finish; llvmpipe's timer queries read ~27x
low). Writes OUT/specular-forms.md (the table) and OUT/specular-forms.png (log-log).
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # the probe and the array-scene helpers live in tests/
    sys.path.insert(0, str(REPO))

from app.gpu.engine import GLEngine  # noqa: E402
from app.gpu.offscreen import renderer_string, shared_context  # noqa: E402
from app.reference.render import ReferenceEngine  # noqa: E402
from app.scene import Camera, Material  # noqa: E402
from app.shading import Specialisation  # noqa: E402
from app.uniforms import frame_uniforms  # noqa: E402
from tests.hard_cases.glsl_probe import LightingProbe  # noqa: E402
from tests.helpers import array_scene, directional, mesh_with_normals  # noqa: E402

ALPHAS = (1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 20000)
FORMS = ("stable", "naive")
THRESHOLD = 1e-3  # relative errors are taken where the reference lobe is >= this
LOBE_FLOOR = 1e-4  # the sweep of θ ends where the lobe has fallen to this
OBLIQUE_DEGREES = 30.0


def unit64(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def lobe_inputs(alpha: float, rows: int = 64, columns: int = 128, seed: int = 0):
    """float32 (N, L, V), (rows·columns, 3) each: V at θ = 0 .. θ(LOBE_FLOOR) from R."""
    rng = np.random.default_rng(seed)
    n = unit64(rng.normal(size=(rows, 3)))
    light = unit64(rng.normal(size=(rows, 3)))
    while True:  # rejection rounds: every L within ~78° of its N (L·N >= 0.2)
        bad = (light * n).sum(axis=1) < 0.2
        if not bad.any():
            break
        light[bad] = unit64(rng.normal(size=(int(bad.sum()), 3)))
    r = unit64(2 * (light * n).sum(axis=1, keepdims=True) * n - light)
    axis = unit64(np.cross(r, rng.normal(size=(rows, 3))))  # a random direction across R
    theta_max = math.acos(LOBE_FLOOR ** (1.0 / alpha)) if alpha > 0 else math.pi / 2
    theta = np.linspace(0.0, theta_max, columns)
    v = (np.cos(theta)[None, :, None] * r[:, None]
         + np.sin(theta)[None, :, None] * axis[:, None])  # rotate R towards axis by θ
    repeat = lambda a: np.repeat(a, columns, axis=0).astype(np.float32)  # noqa: E731
    return repeat(n), repeat(light), v.reshape(-1, 3).astype(np.float32)


def exact_specular(n32, l32, v32, alpha: float) -> np.ndarray:
    """(R·V)^α in float64 for the directions of the float32 inputs; 0 outside the lobe."""
    n, light, v = (unit64(x) for x in (n32, l32, v32))
    ln = (light * n).sum(axis=1)
    r = 2 * ln[:, None] * n - light
    d = 0.5 * ((r - v) ** 2).sum(axis=1)  # 1 - R·V for unit vectors, without cancellation
    inside = (ln > 0) & (d < 1)
    return np.where(inside, np.exp(alpha * np.log1p(-np.minimum(d, 1.0 - 1e-300))), 0.0)


def relative_errors(gpu: np.ndarray, ref: np.ndarray) -> np.ndarray:
    lobe = ref >= THRESHOLD
    return np.abs(gpu[lobe].astype(np.float64) - ref[lobe]) / ref[lobe]


def measure_form(probe: LightingProbe, alpha: float, form: str) -> np.ndarray:
    """Relative errors of lighting.glsl's specular term (probe, exact inputs) over the lobe."""
    n, light, v = lobe_inputs(alpha)
    gpu = probe.run("light_term", n, light, v, spec=Specialisation(specular_form=form),
                    uniforms={"u_shininess": np.float32(alpha)})[:, 1]  # green = specular
    if not np.isfinite(gpu).all():
        raise AssertionError(f"non-finite specular values, alpha {alpha}, {form}")
    return relative_errors(gpu, exact_specular(n, light, v, alpha))


def lobe_scene(alpha: float, form: str, size: int):
    """A plane lit so that R leaves it 30° off its normal, seen from 3 units along R."""
    phi = math.radians(OBLIQUE_DEGREES)
    towards_light = (math.sin(phi), 0.0, math.cos(phi))
    mirror = np.array([-math.sin(phi), 0.0, math.cos(phi)])
    half = 50.0
    corners = np.array([[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]])
    mesh = mesh_with_normals(corners, [[0, 1, 2], [0, 2, 3]], np.tile([0.0, 0.0, 1.0], (4, 1)))
    fov = min(120.0, 2 * math.degrees(math.atan(3 * math.sqrt(2 / alpha))))
    camera = Camera(eye=tuple(3 * mirror), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                    fov_y=fov)
    material = Material(ka=(0, 0, 0), kd=(0, 0, 0), ks=(1, 1, 1), shininess=float(alpha))
    return array_scene([(mesh, material)], lights=[directional(towards_light)], camera=camera,
                       size=(size, size), specular=form)


def measure_pipeline(gl: GLEngine, ref: ReferenceEngine, alpha: float, form: str,
                     size: int) -> np.ndarray:
    """Relative errors of a Phong render of the lobe, GPU against the reference."""
    prepared = lobe_scene(alpha, form, size)
    uniforms = frame_uniforms(prepared)
    gpu = gl.render(prepared, uniforms, "phong").color[..., 1]
    exact = ref.render(prepared, uniforms, "phong").color[..., 1].astype(np.float64)
    if not np.isfinite(gpu).all():
        raise AssertionError(f"non-finite pixels, alpha {alpha}, {form}")
    return relative_errors(gpu, exact)


def render_seconds(gl: GLEngine, alpha: float, form: str, size: int, repeats: int) -> float:
    prepared = lobe_scene(alpha, form, size)
    uniforms = frame_uniforms(prepared)
    gl.draw(prepared, uniforms, "phong")  # warm-up: JIT compilation of the program
    gl.ctx.finish()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        gl.draw(prepared, uniforms, "phong")
        gl.ctx.finish()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def sweep(size: int, repeats: int) -> list[dict]:
    ctx = shared_context()
    probe, gl, ref = LightingProbe(ctx), GLEngine(ctx), ReferenceEngine()
    rows = []
    try:
        for alpha in ALPHAS:
            row = {"alpha": alpha}
            for form in FORMS:
                for kind, errors in (("form", measure_form(probe, alpha, form)),
                                     ("pipeline", measure_pipeline(gl, ref, alpha, form, 128))):
                    row[f"{kind} {form} max"] = float(errors.max())
                    row[f"{kind} {form} median"] = float(np.median(errors))
                    row[f"{kind} {form} samples"] = int(errors.size)
                row[f"{form} ms"] = 1e3 * render_seconds(gl, alpha, form, size, repeats)
            rows.append(row)
            print(f"alpha {alpha:>6}: form stable {row['form stable max']:.2e} naive "
                  f"{row['form naive max']:.2e}; pipeline stable {row['pipeline stable max']:.2e}"
                  f" naive {row['pipeline naive max']:.2e}", flush=True)
    finally:
        probe.release()
        gl.release()
    return rows


def write_table(rows: list[dict], path: Path, machine: str, command: str, size: int) -> None:
    head = ("| α | form, stable: max | median | form, naive: max | median | "
            "pipeline, stable: max | median | pipeline, naive: max | median | "
            f"stable ms | naive ms |\n|{'---|' * 11}\n")
    lines = [f"| {r['alpha']} | {r['form stable max']:.1e} | {r['form stable median']:.1e} | "
             f"{r['form naive max']:.1e} | {r['form naive median']:.1e} | "
             f"{r['pipeline stable max']:.1e} | {r['pipeline stable median']:.1e} | "
             f"{r['pipeline naive max']:.1e} | {r['pipeline naive median']:.1e} | "
             f"{r['stable ms']:.2f} | {r['naive ms']:.2f} |" for r in rows]
    samples = rows[-1]["form stable samples"], rows[-1]["pipeline stable samples"]
    path.write_text(f"""# Specular forms: naive `pow` against the stable form

Made by `{command}` on {machine}.

The specular term (R·V)^α in float32 two ways ([the forms](model.md#specular-forms)): **naive**
`pow(min(R·V, 1), α)`, and **stable** d = |R − V|²/2 (= 1 − R·V without cancellation),
`exp(α·log1p(−d))` with a short series for d < 1/16. Relative error |GPU − reference| /
reference, over the samples where the reference lobe is at least {THRESHOLD:g} of its peak
ks·i_s (at α = 20000: {samples[0]} probe samples, {samples[1]} pixels).

- **form**: lighting.glsl's `light_term` on exact float32 (N, L, V) through the GLSL probe:
  64 random orientations × 128 angles from R = V out to where the lobe is {LOBE_FLOOR:g}.
  The reference normalises the same float32 vectors in float64 and evaluates
  exp(α·log1p(−|R − V|²/2)) exactly. This is the error of the form itself, including the
  float32 R = 2(L·N)N − L.
- **pipeline**: a Phong render ({128}×{128}) of a plane lit and seen {OBLIQUE_DEGREES:g}° off its
  normal (R = V at the image centre), GLEngine against ReferenceEngine. On top of the form,
  V comes from interpolated positions.
- **ms**: GPU time of one warm Phong render of that scene at {size}×{size} (median).

{head}{chr(10).join(lines)}

![max relative error against α, log-log](specular-forms.png)

What it shows: the naive form's error grows in proportion to α (≈{_slope(rows):.1e}·α here;
[llvmpipe.md](llvmpipe.md#specular-power) records 8e-7·α): `pow` sees R·V rounded
to float32, whose spacing near 1 is 6e-8, and raises that error to the power α. The stable
form computes 1 − R·V from R − V, which
has no cancellation, so its error stays near float32 precision times α·d (≤ ~10 over the
lobe). It stays within 1e-4 up to α = 20000 on exact inputs
(tests/hard_cases/test_specular_forms.py asserts this). Through the pipeline at 30°, the
float32 V from interpolated positions adds its own error, α·sin θ·δθ, for both forms: the
stable form's render reaches {rows[-1]['pipeline stable max']:.1e} at α = {rows[-1]['alpha']}
(the bound of 1e-4 is the form's; app/tolerance.py adds the direction terms for Phong). At
α ≤ 2 the stable form is the less accurate one: its log(1 − d) branch (d >= 1/16) cancels
where R·V is small, which only low exponents reach with the lobe above {THRESHOLD:g}. On
llvmpipe the two forms cost the same within the timing noise.
""")


def _slope(rows) -> float:
    return max(r["form naive max"] / r["alpha"] for r in rows if r["alpha"] >= 512)


def write_plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    alphas = np.array([r["alpha"] for r in rows], np.float64)
    fig, ax = plt.subplots(figsize=(6.4, 4.4), dpi=120)
    styles = {"stable": "tab:blue", "naive": "tab:red"}
    for form, colour in styles.items():
        ax.loglog(alphas, [r[f"form {form} max"] for r in rows], "o-", color=colour,
                  label=f"{form}, exact inputs (max)")
        ax.loglog(alphas, [r[f"pipeline {form} max"] for r in rows], "s--", color=colour,
                  alpha=0.6, label=f"{form}, Phong render (max)")
    ax.axhline(1e-4, color="grey", lw=0.8, ls=":")
    ax.text(1.2, 1.2e-4, "1e-4", color="grey", fontsize=8)
    ax.loglog(alphas, 8e-7 * alphas, color="grey", lw=0.8, ls="-.", label="8e-7·α (notes)")
    ax.set_xlabel("shininess α")
    ax.set_ylabel(f"max relative error (lobe ≥ {THRESHOLD:g})")
    ax.set_title("Specular term in float32 on llvmpipe: naive pow vs stable form")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(REPO / "docs"), help="folder for .md and .png")
    parser.add_argument("--size", type=int, default=512, help="render size for the timing")
    parser.add_argument("--repeats", type=int, default=9)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = shared_context()
    machine = (f"{platform.machine()}, {os.cpu_count()} cores, "
               f"GL {renderer_string(ctx)}, Python {platform.python_version()}")
    print(machine)
    rows = sweep(args.size, args.repeats)
    command = "python benchmarks/specular_forms.py" + "".join(
        f" {a}" for a in (argv if argv is not None else sys.argv[1:]))
    write_table(rows, out / "specular-forms.md", machine, command, args.size)
    write_plot(rows, out / "specular-forms.png")
    print(f"wrote {out / 'specular-forms.md'} and {out / 'specular-forms.png'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
