"""The batch benchmark's mesh set: 50 binary PLY files of 1k to 50k triangles.

    python benchmarks/make_batch_set.py [DIR] [--count 50]

Face counts are spaced evenly in log scale from 1,000 to 50,000 (rounded to what each shape
can have); the shapes cycle through shadelab's builtin torus, UV sphere and cylinder (sharp
rims: crease splitting), each written with positions and faces only, as an exported mesh
would be. DIR defaults to <tmp>/shadelab-batch-set.
Existing files are kept (same names, same content).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

from app.meshes.builtins import builtin_arrays

DEFAULT_DIR = Path(tempfile.gettempdir()) / "shadelab-batch-set"
LOW, HIGH = 1_000, 50_000


def builtin_for(index: int, faces: int) -> str:
    """A builtin spec of about `faces` triangles; the shape depends on index."""
    kind = index % 3
    if kind == 0:  # torus: 2 * sections * tube_sections faces, sections = 2 * tube
        tube = max(3, round(math.sqrt(faces / 4)))
        return f"builtin:torus?sections={2 * tube}&tube_sections={tube}"
    if kind == 1:  # UV sphere: 2 * segments * (rings - 1) faces, segments = 2 * rings
        rings = max(3, round(math.sqrt(faces / 4)))
        return f"builtin:uvsphere?segments={2 * rings}&rings={rings + 1}"
    return f"builtin:cylinder?sections={max(3, round(faces / 4))}"  # 4 * sections faces


def write_ply(path: Path, positions: np.ndarray, faces: np.ndarray) -> None:
    """Binary little-endian PLY: float32 x, y, z; uchar-counted int32 vertex lists."""
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(positions)}\n"
              "property float x\nproperty float y\nproperty float z\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
              "end_header\n").encode("ascii")
    rows = np.empty(len(faces), dtype=[("n", "u1"), ("v", "<i4", 3)])
    rows["n"], rows["v"] = 3, faces
    tmp = path.with_suffix(".tmp")
    tmp.write_bytes(header + positions.astype("<f4").tobytes() + rows.tobytes())
    tmp.replace(path)


def make_set(folder: Path, count: int = 50) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for index in range(count):
        target = LOW * (HIGH / LOW) ** (index / max(count - 1, 1))
        spec = builtin_for(index, target)
        name = spec.split(":")[1].split("?")[0]
        path = folder / f"mesh{index:02d}_{name}.ply"
        if not path.exists():
            positions, faces = builtin_arrays(spec)
            write_ply(path, positions, faces)
        paths.append(path)
    return paths


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="?", default=str(DEFAULT_DIR))
    parser.add_argument("--count", type=int, default=50)
    args = parser.parse_args()
    paths = make_set(Path(args.folder), args.count)
    print(f"{len(paths)} meshes in {args.folder}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
