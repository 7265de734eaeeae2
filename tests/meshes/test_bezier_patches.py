"""Newell's Bezier teapot (.patches): tessellated surface, welded seams, outward faces."""

from __future__ import annotations

import numpy as np
import pytest

from app.errors import ShadelabError
from app.meshes import load_mesh, with_normals
from app.meshes.bezier_patches import STEPS, PatchError, read_patches
from app.meshes.normals import face_geometry
from app.meshes.topology import edge_pairs, weld_rows
from tests.paths import SHARED_MESHES

# A single flat bicubic patch on the unit square, control points on a 3x3-spaced grid
FLAT = "1\n" + ",".join(str(i) for i in range(1, 17)) + "\n16\n" + "".join(
    f"{x / 3},{y / 3},0\n" for x in range(4) for y in range(4))


def teapot_bytes() -> bytes:
    path = SHARED_MESHES / "newell_teapot.patches"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    return path.read_bytes()


def control_indices(data: bytes) -> np.ndarray:
    lines = data.decode().split()
    count = int(lines[0])
    return np.array([line.split(",") for line in lines[1:1 + count]], int).reshape(-1, 4, 4)


def control_points(data: bytes) -> np.ndarray:
    lines = data.decode().split()
    at = int(lines[0]) + 1
    return np.array([line.split(",") for line in lines[at + 1:at + 1 + int(lines[at])]], float)


def patch_edges(indices: np.ndarray) -> list[tuple]:
    """Each patch's four boundary curves as control-index tuples."""
    return [tuple(edge) for grid in indices
            for edge in (grid[0], grid[3], grid[:, 0], grid[:, 3])]


def test_a_flat_patch_is_the_unit_square_exactly():
    positions, faces = read_patches(FLAT.encode(), steps=4)
    assert positions.shape == (25, 3) and faces.shape == (32, 3)
    assert face_geometry(positions, faces)[1].sum() / 2 == pytest.approx(1.0, rel=1e-14)
    # linear precision: control points evenly spaced give x = u exactly, up to rounding
    np.testing.assert_allclose(positions[:, 0].reshape(5, 5), np.repeat(np.arange(5)[:, None] / 4,
                                                                        5, axis=1), atol=1e-15)


def test_teapot_seams_weld_shut_and_only_open_curves_stay_open():
    data = teapot_bytes()
    positions, faces = read_patches(data)
    points = control_points(data)
    edges = [tuple(map(tuple, points[list(edge)])) for edge in
             patch_edges(control_indices(data) - 1)]
    collapsed = sum(len(set(edge)) == 1 for edge in edges)
    assert len(faces) == 32 * STEPS * STEPS * 2 - collapsed * STEPS
    # a boundary curve is open unless another patch has the same control points (either way
    # round; the data repeats some points under other indices, hence positions, not indices)
    seen = {}
    for edge in edges:
        key = min(edge, edge[::-1])
        seen[key] = seen.get(key, 0) + 1
    open_curves = sum(1 for key, n in seen.items() if n == 1 and len(set(key)) > 1)
    group, first = weld_rows(positions)
    welded = group[faces]
    start, end = welded.ravel(), welded[:, [1, 2, 0]].ravel()
    _, uses = np.unique(np.minimum(start, end) * len(first) + np.maximum(start, end),
                        return_counts=True)
    assert (uses <= 2).all()
    assert int((uses == 1).sum()) == open_curves * STEPS
    # every shared edge runs opposite ways in its two faces: consistently wound
    assert len(edge_pairs(welded, len(first))[0]) == int((uses == 2).sum())


def test_teapot_faces_point_outwards_and_the_surface_interpolates_its_corners():
    data = teapot_bytes()
    mesh = load_mesh(str(SHARED_MESHES / "newell_teapot.patches"))
    smoothed = with_normals(mesh, normals="angle")
    corners = smoothed.positions[smoothed.faces] + smoothed.center
    volume = np.einsum("ij,ij->", corners[:, 0], np.cross(corners[:, 1], corners[:, 2])) / 6
    assert volume > 0
    # on the body's sides, away from the handle and spout (which lie along the x axis),
    # every normal points away from the teapot's axis
    x, y, z = mesh.positions.T
    ring = (np.hypot(x, y) > 1.5) & (z > 0.3) & (z < 2.2) & (np.abs(y) > 1.0)
    assert ring.sum() > 100
    vertex_normal = np.zeros_like(mesh.positions)
    vertex_normal[mesh.faces.ravel()] = smoothed.normals[smoothed.faces.ravel()]
    radial = np.einsum("ij,ij->i", vertex_normal[ring][:, :2], mesh.positions[ring][:, :2])
    assert (radial > 0).all()
    # a Bezier patch passes through its four corner control points, exactly
    points = control_points(data)
    corner_points = points[control_indices(data)[:, [0, 0, 3, 3], [0, 3, 0, 3]] - 1]
    known = {tuple(p) for p in mesh.positions}
    assert all(tuple(p) in known for p in corner_points.reshape(-1, 3))
    # and stays inside its control points' bounding box (the convex hull property)
    assert (mesh.positions >= points.min(axis=0) - 1e-12).all()
    assert (mesh.positions <= points.max(axis=0) + 1e-12).all()


def test_teapot_area_converges_as_the_grid_refines():
    data = teapot_bytes()
    area = {steps: face_geometry(*read_patches(data, steps))[1].sum() / 2
            for steps in (6, 12, 24)}
    # inscribed triangles: the area error falls ~4x per halving of the cell size
    assert abs(area[12] - area[24]) < abs(area[6] - area[12]) / 3
    assert abs(area[12] - area[24]) / area[24] < 5e-3


@pytest.mark.parametrize("text, message", [
    ("", "patch count on line 1"),
    ("0\n", "declares 0 as its patch count"),
    ("99999999\n1,2\n", "declares 99999999 patches"),
    (FLAT.replace("\n16\n", "\n17\n"), "truncated"),
    (FLAT.replace("1,2,3,4,", "1,2,3,99,"), "outside 1..16"),
    (FLAT.replace("1,2,3,4,", "1,2,3.5,4,"), "non-integer index"),
    (FLAT.replace("\n0.0,0.0,0\n", "\n0.0,zero,0\n"), "point line is not 3 comma-separated"),
    (FLAT.replace("\n0.0,0.0,0\n", "\n0.0,nan,0\n"), "point line is not 3 comma-separated"),
])
def test_bad_patches_files(text, message):
    with pytest.raises(PatchError, match=message):
        read_patches(text.encode())


def test_bad_patches_through_load_mesh_name_the_file(tmp_path):
    path = tmp_path / "broken.patches"
    path.write_bytes(b"\xff\xfe32\n")
    with pytest.raises(ShadelabError, match="not a readable PATCHES file: not ASCII") as caught:
        load_mesh(str(path))
    assert str(caught.value).startswith(f"{path}: ")
