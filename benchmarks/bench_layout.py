"""Provoking-vertex layout: vertex count against max(V, F) and 3F, and its time, per mesh.

    python benchmarks/bench_layout.py [--repeats N]

Per mesh: V, F, layout vertex count, its ratio to max(V, F), the triangle-soup count 3F,
whether the count is optimal (scipy's Hopcroft-Karp maximum matching as the oracle), the
first call's time and the median of the warm repeats. Then, side by side on the 1.3M-face
icosphere: trimesh's vertex_normals against the layout and against with_normals + layout, for
the issue's "within 2x of vertex_normals" target.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import trimesh
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from app.errors import ShadelabError
from app.layout import build_layout
from app.meshes import MeshData, MeshWithNormals

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"
REAL_MESHES = ["bunny.off", "bunny.ply", "spot_triangulated.obj"]


def timed(run, repeats: int) -> tuple[float, float, object]:
    """(first call, median of `repeats` further calls) in seconds, and the last result."""
    start = time.perf_counter()
    result = run()
    first = time.perf_counter() - start
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return first, statistics.median(times), result


def arrays_prepared(shape: trimesh.Trimesh, name: str) -> MeshWithNormals:
    """A MeshWithNormals from a trimesh (merged vertices, trimesh's vertex normals)."""
    positions = np.asarray(shape.vertices, dtype=np.float64)
    faces = np.asarray(shape.faces, dtype=np.int64)
    normals = np.asarray(shape.vertex_normals, dtype=np.float64)
    source = MeshData(positions, faces, None, name, len(positions), len(faces), 0)
    return MeshWithNormals(positions, normals, faces, np.zeros(3), "area", len(positions), 0,
                        bool(shape.is_watertight), source)


def maximum_matching_size(faces: np.ndarray, vertex_count: int) -> int:
    rows = np.repeat(np.arange(len(faces)), 3)
    graph = csr_matrix((np.ones(rows.size), (rows, faces.ravel())),
                       shape=(len(faces), vertex_count))
    return int((maximum_bipartite_matching(graph, perm_type="column") >= 0).sum())


def welded_meshes():
    """The issue's meshes as trimesh welds them (no crease splits), with trimesh's normals."""
    for subdivisions in range(3, 9):
        shape = trimesh.creation.icosphere(subdivisions=subdivisions)
        yield f"icosphere {subdivisions}", arrays_prepared(shape, "icosphere")
    yield "torus", arrays_prepared(trimesh.creation.torus(major_radius=1.0, minor_radius=0.3),
                                   "torus")
    for name in real_mesh_names():
        shape = trimesh.load(SHARED_MESHES / name, force="mesh")
        shape.merge_vertices(merge_tex=True, merge_norm=True)  # weld seams, as with_normals does
        yield name, arrays_prepared(shape, name)


def app_meshes():
    """The same through app.meshes (default normals, 30-degree creases)."""
    from app import meshes

    specs = [f"builtin:icosphere?subdivisions={s}" for s in (3, 6)] + ["builtin:torus"]
    specs += [str(SHARED_MESHES / name) for name in real_mesh_names()]
    for spec in specs:
        try:
            mesh = meshes.with_normals(meshes.load_mesh(spec))
        except ShadelabError as exc:
            print(f"({spec}: {exc})")
            continue
        yield f"{Path(spec).name.removeprefix('builtin:')} ({mesh.crease_splits} splits)", mesh


def real_mesh_names() -> list[str]:
    if not SHARED_MESHES.is_dir():
        print(f"(skipping real meshes: {SHARED_MESHES} is absent)")
        return []
    return REAL_MESHES


def layout_table(title: str, named_meshes, repeats: int) -> None:
    print(f"\n{title}")
    print(f"{'mesh':42} {'V':>8} {'F':>8} {'layout':>8} {'/max(V,F)':>9} {'3F':>8} "
          f"{'optimal':>7} {'first ms':>9} {'median ms':>9}")
    for name, mesh in named_meshes:
        first, median, layout = timed(lambda mesh=mesh: build_layout(mesh), repeats)
        vertex_count, face_count = len(mesh.positions), len(mesh.faces)
        best = maximum_matching_size(mesh.faces, vertex_count)
        used = len(np.unique(mesh.faces))
        optimal = layout.vertex_count == used + face_count - best
        print(f"{name:42} {vertex_count:8d} {face_count:8d} {layout.vertex_count:8d} "
              f"{layout.vertex_count / max(vertex_count, face_count):9.4f} {3 * face_count:8d} "
              f"{'yes' if optimal else 'NO':>7} {first * 1e3:9.1f} {median * 1e3:9.1f}")


def against_vertex_normals(repeats: int) -> None:
    shape = trimesh.creation.icosphere(subdivisions=8)
    vertices, faces = np.array(shape.vertices), np.array(shape.faces)

    def vertex_normals():  # a fresh Trimesh each time: its caches must not answer
        return trimesh.Trimesh(vertices, faces, process=False).vertex_normals

    mesh = arrays_prepared(shape, "icosphere 8")
    _, normals_s, _ = timed(vertex_normals, repeats)
    _, layout_s, _ = timed(lambda: build_layout(mesh), repeats)
    print(f"\nicosphere 8 ({len(faces)} faces), median of {repeats}:")
    print(f"  trimesh vertex_normals    {normals_s * 1e3:8.1f} ms")
    print(f"  build_layout              {layout_s * 1e3:8.1f} ms   "
          f"({layout_s / normals_s:.2f}x vertex_normals)")
    from app import meshes

    loaded = meshes.mesh_from_arrays(vertices, faces, name="icosphere 8")
    _, prepare_s, prepared = timed(lambda: meshes.with_normals(loaded), repeats)
    _, layout_app_s, _ = timed(lambda: build_layout(prepared), repeats)
    total = prepare_s + layout_app_s
    print(f"  with_normals              {prepare_s * 1e3:8.1f} ms")
    print(f"  with_normals + layout     {total * 1e3:8.1f} ms   "
          f"({total / normals_s:.2f}x vertex_normals; target <= 2x)")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="warm repeats (default 5)")
    args = parser.parse_args()
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores ({affinity} usable), "
          f"Python {platform.python_version()}, NumPy {np.__version__}, "
          f"trimesh {trimesh.__version__}")
    layout_table("welded by trimesh, no crease splits:", welded_meshes(), args.repeats)
    layout_table("through app.meshes (with_normals defaults):", app_meshes(), args.repeats)
    against_vertex_normals(args.repeats)
    return 0


if __name__ == "__main__":
    sys.exit(main())
