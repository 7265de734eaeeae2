"""Speed of the reference rasteriser (app/reference/raster.py) alone, without shading.

    python benchmarks/bench_raster.py [--repeats N] [--quick]

Sphere-like meshes (trimesh icospheres, subdivisions 4..7: 5k..328k faces) and the bunny from
../shared/meshes, seen through a perspective camera that fits them in the view, rasterised
with the varyings a Phong draw carries (position and normal, smooth; face normal, flat).
Per case: faces, pixels, visible fragments, the median of N warm runs of RasterTarget.draw
and its split into assembly (clip + project), setup (snap + edges) and the rest (coverage,
depth, interpolation). Then how the time grows with faces (fixed pixels) and with pixels
(fixed faces), as a power-law exponent between the extreme cases.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh
from timing import machine_line, median_time

from app.reference.clip import assemble
from app.reference.coverage import triangle_setup
from app.reference.raster import RasterTarget
from app.reference.vertex import mat_vec_f32
from app.transforms import look_at, perspective

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"


def camera_clip(positions: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """gl_Position and view-space positions for a unit-radius camera fit, float32 as the GPU."""
    center = (positions.max(axis=0) + positions.min(axis=0)) / 2
    radius = np.linalg.norm(positions - center, axis=1).max()
    local = ((positions - center) / radius).astype(np.float32)
    direction = np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0])
    view = look_at(2.8 * direction, np.zeros(3), [0.0, 1.0, 0.0])
    projection = perspective(45.0, 1.0, 1.6, 4.0)
    homogeneous = np.c_[local, np.ones(len(local), np.float32)]
    p_view = mat_vec_f32(view.astype(np.float32), homogeneous)
    return mat_vec_f32(projection.astype(np.float32), p_view), p_view[:, :3]


def case(name: str, mesh: trimesh.Trimesh, size: int, repeats: int) -> dict:
    faces = np.asarray(mesh.faces, np.int64)
    clip, p_view = camera_clip(np.asarray(mesh.vertices, np.float64), size)
    normals = np.asarray(mesh.vertex_normals, np.float32)
    smooth = {"v_position_view": p_view, "v_normal_view": normals}
    flat = {"v_face_normal_view": normals}
    target = RasterTarget(size, size)
    no_varyings = np.zeros((len(clip), 0), np.float32)

    def draw():
        target.clear()
        return target.draw(clip, faces, smooth=smooth, flat=flat)

    def assembly():
        return assemble(clip, faces, no_varyings, size, size)

    prims = assembly()
    total = median_time(draw, repeats)
    t_assemble = median_time(assembly, repeats)
    t_setup = median_time(lambda: triangle_setup(prims.window, prims.corners, size, size, None),
                          repeats)
    fragments = len(draw())
    return {"name": name, "faces": len(faces), "size": size, "fragments": fragments,
            "total": total, "assemble": t_assemble, "setup": t_setup,
            "rest": total - t_assemble - t_setup}


def growth(rows, key, fixed, fixed_value):
    """Exponent k in time ~ key^k between the smallest and largest case at fixed `fixed`."""
    chosen = sorted((r for r in rows if r[fixed] == fixed_value), key=lambda r: r[key])
    if len(chosen) < 2:
        return None
    lo, hi = chosen[0], chosen[-1]
    scale = (lambda r: r[key] ** 2) if key == "size" else (lambda r: r[key])
    return np.log(hi["total"] / lo["total"]) / np.log(scale(hi) / scale(lo))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="skip the largest cases")
    args = parser.parse_args()

    print(machine_line())
    print(f"median of {args.repeats} warm runs; times in seconds; no GL involved\n")

    plan = [(4, 256), (5, 256), (6, 256), (7, 256), (7, 128), (7, 512)]
    if not args.quick:
        plan += [(7, 1024), (5, 1024)]
    rows = []
    bunny = SHARED_MESHES / "bunny.ply"
    if bunny.is_file():
        rows.append(case("bunny", trimesh.load(bunny, force="mesh"), 256, args.repeats))
    else:
        print(f"({bunny} absent: bunny case skipped)")
    for subdivisions, size in plan:
        sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
        rows.append(case(f"icosphere({subdivisions})", sphere, size, args.repeats))

    header = (f"{'mesh':15s} {'faces':>8s} {'pixels':>9s} {'frags':>8s} {'total':>7s} "
              f"{'assemble':>8s} {'setup':>7s} {'rest':>7s} {'us/face':>8s} {'ns/px':>7s}")
    print(header)
    for r in rows:
        print(f"{r['name']:15s} {r['faces']:8d} {r['size']:4d}^2   {r['fragments']:8d} "
              f"{r['total']:7.3f} {r['assemble']:8.3f} {r['setup']:7.3f} {r['rest']:7.3f} "
              f"{1e6 * r['total'] / r['faces']:8.2f} {1e9 * r['total'] / r['size'] ** 2:7.0f}")
    spheres = [r for r in rows if r["name"].startswith("icosphere")]
    by_faces = growth(spheres, "faces", "size", 256)
    by_pixels = growth(spheres, "size", "faces", max(r["faces"] for r in spheres))
    if by_faces is not None:
        print(f"\ngrowth at 256^2: time ~ faces^{by_faces:.2f}")
    if by_pixels is not None:
        print(f"growth at {max(r['faces'] for r in spheres)} faces: time ~ pixels^{by_pixels:.2f}")


if __name__ == "__main__":
    main()
