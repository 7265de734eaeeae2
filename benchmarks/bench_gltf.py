"""shadelab's glTF reader against trimesh's glTF loader, side by side, and deep node chains.

    python benchmarks/bench_gltf.py [--repeats 5] [--depths 100,1000,10000]
                                    [--trimesh-depths 100,200,400]

Files: the shared Duck.glb (when ../shared/meshes is there) and two generated ones: a
1.3M-triangle icosphere in one primitive, and 400 small primitives under 400 nodes. Each
contender is warmed up, then the repeats interleave them and the medians are compared (the
machine is shared: compare the ratio, measured in one run). Depths: a triangle under a chain
of N translated nodes, read by shadelab (and by trimesh for the smaller N: it grows faster
than N there).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import trimesh

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:  # the glTF file builder lives in tests/
    sys.path.insert(0, str(REPO))

from timing import machine_line  # noqa: E402

from app.meshes.gltf import read_gltf  # noqa: E402
from tests.meshes.gltf_builder import GltfBuilder, node_chain  # noqa: E402

SHARED_DUCK = REPO.parent / "shared" / "meshes" / "Duck.glb"


def ours(path: Path):
    def run():  # the parts, and the merged mesh a whole-file object draws
        raw = read_gltf(path.read_bytes(), path)
        return raw.positions, raw.faces
    return run


def theirs(path: Path):
    return lambda: trimesh.load_scene(str(path), process=False,
                                      skip_materials=True).to_geometry()


def generated(folder: Path) -> dict[str, Path]:
    sphere = trimesh.creation.icosphere(subdivisions=8)
    big = GltfBuilder()
    big.node(big.mesh(big.primitive(sphere.vertices, sphere.faces, index_dtype="uint32")))
    many = GltfBuilder()
    small = trimesh.creation.icosphere(subdivisions=1)
    for i in range(400):
        many.node(many.mesh(many.primitive(small.vertices, small.faces)),
                  translation=[float(i), 0.0, 0.0])
    return {"icosphere 1.3M triangles": big.write_glb(folder / "big.glb"),
            "400 nodes x 80 triangles": many.write_glb(folder / "many.glb")}


def interleaved(contenders: dict, repeats: int) -> dict[str, list[float]]:
    times = {name: [] for name in contenders}
    for run in contenders.values():
        run()  # warm-up
    for _ in range(repeats):
        for name, run in contenders.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    return times


def spread(samples: list[float]) -> str:
    low, high = min(samples), max(samples)
    return (f"{statistics.median(samples) * 1e3:8.1f} ms  (min {low * 1e3:.1f}, "
            f"max {high * 1e3:.1f})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--depths", default="100,200,400,1000,10000")
    parser.add_argument("--trimesh-depths", default="100,200,400")
    args = parser.parse_args()
    print(machine_line(), f"trimesh {trimesh.__version__}")
    print(f"load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        files = generated(folder)
        if SHARED_DUCK.is_file():
            files = {"Duck.glb (4212 triangles)": SHARED_DUCK, **files}
        print(f"\nreading (median of {args.repeats}, interleaved)")
        for label, path in files.items():
            times = interleaved({"shadelab": ours(path), "trimesh": theirs(path)},
                                args.repeats)
            ratio = statistics.median(times["trimesh"]) / statistics.median(times["shadelab"])
            print(f"  {label}\n    shadelab {spread(times['shadelab'])}\n"
                  f"    trimesh  {spread(times['trimesh'])}\n    trimesh / shadelab {ratio:.2f}")
        print("\nnode chains (one run each)")
        trimesh_depths = {int(d) for d in args.trimesh_depths.split(",") if d}
        for depth in (int(d) for d in args.depths.split(",")):
            path = node_chain(depth).write_glb(folder / f"chain{depth}.glb")
            start = time.perf_counter()
            raw = read_gltf(path.read_bytes(), path)
            mine = time.perf_counter() - start
            assert np.all(raw.parts[0].positions[:, 2] == depth)
            line = f"  depth {depth:6d}: shadelab {mine * 1e3:8.1f} ms"
            if depth in trimesh_depths:
                start = time.perf_counter()
                theirs(path)()
                line += f", trimesh {(time.perf_counter() - start) * 1e3:9.1f} ms"
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
