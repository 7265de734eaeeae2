"""with_normals (+ build_layout) against trimesh's vertex_normals, side by side, on icospheres.

    python benchmarks/bench_prepare.py [--subdivisions 8] [--repeats 7]

The target: preparing the 1.3M-face icosphere (weld, normals, creases and the layout)
takes at most 2x the time a fresh `trimesh.Trimesh(v, f, process=False).vertex_normals` takes.
Each contender is warmed up once, then the repeats interleave them (so machine load hits all
alike) and the medians are compared. mesh_from_arrays (the validation every load ends in) is
timed too, for information: it is loading, not preparation.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time

import numpy as np
import trimesh

from app.layout import build_layout
from app.machine import cpu_name, usable_cores
from app.meshes import mesh_from_arrays, with_normals


def machine_description() -> str:
    return (f"machine: {cpu_name()}; {os.cpu_count()} cores, {usable_cores()} usable; Python "
            f"{platform.python_version()}, NumPy {np.__version__}, trimesh {trimesh.__version__}")


def seconds(run) -> float:
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--subdivisions", type=int, default=8, help="icosphere level (default 8)")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats (default 7)")
    args = parser.parse_args()
    print(machine_description())

    shape = trimesh.creation.icosphere(subdivisions=args.subdivisions)
    vertices, faces = np.array(shape.vertices), np.array(shape.faces)
    loaded = mesh_from_arrays(vertices, faces, name=f"icosphere {args.subdivisions}")
    smoothed = with_normals(loaded)

    contenders = {
        "trimesh vertex_normals": lambda: trimesh.Trimesh(vertices, faces,
                                                          process=False).vertex_normals,
        "mesh_from_arrays": lambda: mesh_from_arrays(vertices, faces),
        "with_normals": lambda: with_normals(loaded),
        "build_layout": lambda: build_layout(smoothed),
    }
    times = {name: [] for name in contenders}
    for run in contenders.values():  # warm-up
        run()
    for _ in range(args.repeats):
        for name, run in contenders.items():
            times[name].append(seconds(run))
    median = {name: statistics.median(values) for name, values in times.items()}

    print(f"icosphere {args.subdivisions}: {len(faces)} faces, {len(vertices)} vertices; "
          f"smoothed: {len(smoothed.positions)} vertices, {smoothed.crease_splits} crease "
          f"splits; median of {args.repeats} after one warm-up")
    for name, value in median.items():
        spread = f"{min(times[name]) * 1e3:7.1f} .. {max(times[name]) * 1e3:7.1f}"
        print(f"  {name:24} {value * 1e3:8.1f} ms   (range {spread} ms)")
    base = median["trimesh vertex_normals"]
    total = median["with_normals"] + median["build_layout"]
    print(f"  with_normals / vertex_normals            {median['with_normals'] / base:5.2f}x")
    print(f"  (with_normals + build_layout) / vertex_normals "
          f"{total / base:5.2f}x   (target <= 2x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
