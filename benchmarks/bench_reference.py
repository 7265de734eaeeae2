"""Speed of the whole reference renderer (ReferenceEngine.render: raster and shading) per mode.

    python benchmarks/bench_reference.py [--repeats N] [--quick]

Targets (on a 2-core machine without a GPU): the bunny from ../shared/meshes (16k
faces) at 256x256 in <= 2 s per mode, a 330k-face icosphere (builtin:icosphere?subdivisions=7)
at 512x512 in <= 20 s. Then how the time grows with faces (icospheres 3..7 at 256x256) and
with pixels (icosphere 5 at 128..1024 square), as a power-law exponent between the extremes.
Each case is a fitted scene (app/fitted_scene.py: the camera frames the mesh, two lights), prepared
once (mesh preparation is not timed). Per case: faces, covered pixels, the median of N warm
runs and its split into the vertex stage (gl_Position, flat/Gouraud lighting), raster (clip,
cover, depth, interpolate) and the fragment stage (Phong lighting).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from timing import machine_line

from app import api
from app.reference.render import ReferenceEngine
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"
STAGES = ("vertex", "raster", "fragment")


def median_run(run, repeats: int):
    """Median wall time of `repeats` runs after one warm-up, and the run that had it."""
    run()  # warm-up: first-touch allocations, imports
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        frame = run()
        runs.append((time.perf_counter() - start, frame))
    runs.sort(key=lambda item: item[0])
    return runs[len(runs) // 2]


def case(name: str, spec: str, size: int, modes, repeats: int, engine) -> list[dict]:
    prepared = api.prepare(api.load(spec))
    uniforms = frame_uniforms(prepared, size=(size, size))
    rows = []
    for mode in modes:
        total, frame = median_run(lambda m=mode: engine.render(prepared, uniforms, m), repeats)
        rows.append({"name": name, "mode": mode, "faces": prepared.face_count, "size": size,
                     "covered": int((frame.face >= 0).sum()), "total": total,
                     **frame.info["timings"]})
    return rows


def growth(rows, key, fixed, fixed_value, mode):
    """Exponent k in time ~ key^k between the smallest and largest case at fixed `fixed`."""
    chosen = sorted((r for r in rows if r[fixed] == fixed_value and r["mode"] == mode),
                    key=lambda r: r[key])
    if len(chosen) < 2:
        return None
    lo, hi = chosen[0], chosen[-1]
    scale = (lambda r: r[key] ** 2) if key == "size" else (lambda r: r[key])
    return np.log(hi["total"] / lo["total"]) / np.log(scale(hi) / scale(lo))


def print_rows(rows) -> None:
    print(f"{'mesh':16s} {'mode':8s} {'faces':>7s} {'pixels':>9s} {'covered':>8s} "
          f"{'total s':>8s} {'vertex':>7s} {'raster':>7s} {'fragment':>8s}")
    for r in rows:
        print(f"{r['name']:16s} {r['mode']:8s} {r['faces']:7d} {r['size']:>4d}x{r['size']:<4d} "
              f"{r['covered']:8d} {r['total']:8.3f} " + " ".join(
                  f"{r[stage]:{7 if stage != 'fragment' else 8}.3f}" for stage in STAGES))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="skip the 1024x1024 case")
    args = parser.parse_args()

    print(machine_line())
    print(f"ReferenceEngine.render, median of {args.repeats} warm runs; no GL involved\n")
    engine = ReferenceEngine()
    icosphere = "builtin:icosphere?subdivisions={}".format

    print("targets")
    targets = []
    bunny = SHARED_MESHES / "bunny.ply"
    if bunny.is_file():
        targets += case("bunny", str(bunny), 256, MODE_NAMES, args.repeats, engine)
    else:
        print(f"({bunny} absent: bunny case skipped)")
    targets += case("icosphere(7)", icosphere(7), 512, MODE_NAMES, args.repeats, engine)
    print_rows(targets)
    for name, limit in (("bunny", 2.0), ("icosphere(7)", 20.0)):
        worst = max((r["total"] for r in targets if r["name"] == name), default=None)
        if worst is not None:
            print(f"{name}: slowest mode {worst:.3f} s, target <= {limit:g} s: "
                  f"{'met' if worst <= limit else 'MISSED'}")

    print("\ngrowth with faces (256x256) and with pixels (icosphere(5))")
    sweep = []
    for subdivisions in range(3, 8):
        sweep += case(f"icosphere({subdivisions})", icosphere(subdivisions), 256, MODE_NAMES,
                      args.repeats, engine)
    sizes = (128, 256, 512) if args.quick else (128, 256, 512, 1024)
    for size in sizes:
        if size != 256:
            sweep += case("icosphere(5)", icosphere(5), size, MODE_NAMES, args.repeats, engine)
    print_rows(sweep)
    five = next(r["faces"] for r in sweep if r["name"] == "icosphere(5)")
    for mode in MODE_NAMES:
        k_faces = growth(sweep, "faces", "size", 256, mode)
        k_pixels = growth(sweep, "size", "faces", five, mode)
        print(f"{mode:8s} time ~ faces^{k_faces:.2f} (256x256), ~ pixels^{k_pixels:.2f} "
              f"(icosphere(5))")


if __name__ == "__main__":
    main()
