"""mesh_from_arrays validation and the builtin shapes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.errors import ShadelabError
from app.meshes import load_mesh, mesh_from_arrays

SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
SQUARE_FACES = np.array([[0, 1, 2], [0, 2, 3]])


def areas(positions, faces):
    p = positions[faces]
    return np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1) / 2


# --- mesh_from_arrays ----------------------------------------------------------------------

def test_valid_arrays_pass_through_as_float64_and_int32():
    mesh = mesh_from_arrays(SQUARE.astype(np.float32), SQUARE_FACES.astype(np.uint16), name="sq")
    assert mesh.positions.dtype == np.float64 and mesh.faces.dtype == np.int32
    np.testing.assert_array_equal(mesh.faces, SQUARE_FACES)
    assert (mesh.file_vertices, mesh.file_faces, mesh.dropped_faces) == (4, 2, 0)
    assert mesh.normals is None and mesh.warnings == () and mesh.name == "sq"


@pytest.mark.parametrize("bad, count", [(np.nan, 1), (np.inf, 1), (-np.inf, 2)])
def test_non_finite_coordinates_are_refused_with_the_count(bad, count):
    positions = SQUARE.copy()
    positions[:count, 1] = bad
    with pytest.raises(ShadelabError, match=f"{count} of 4 vertices have non-finite") as caught:
        mesh_from_arrays(positions, SQUARE_FACES, name="nan.obj")
    assert str(caught.value).startswith("nan.obj: ")


@pytest.mark.parametrize("positions, faces, message", [
    (np.zeros((0, 3)), SQUARE_FACES, "non-empty"),
    (SQUARE[:, :2], SQUARE_FACES, "shape"),
    (SQUARE.astype(str), SQUARE_FACES, "numbers"),
    (SQUARE, np.zeros((0, 3), int), "non-empty"),
    (SQUARE, SQUARE_FACES.ravel(), "shape"),
    (SQUARE, SQUARE_FACES > 0, "numbers"),
    (SQUARE, [[0, 1, 2], [0, 2, 4]], "1 faces refer to vertices outside 0..3"),
    (SQUARE, [[0, 1, 2], [-1, 2, 3]], "outside 0..3"),
    (SQUARE, [[0, 1, 2.5]], "whole numbers"),
    (SQUARE * 1e19, SQUARE_FACES, r"at most 1e\+18"),
    ([[0, 0, 0], [1, 0]], SQUARE_FACES, "not an array"),
])
def test_bad_arrays_are_refused_naming_the_mesh(positions, faces, message):
    with pytest.raises(ShadelabError, match=message) as caught:
        mesh_from_arrays(positions, faces, name="m.obj")
    assert str(caught.value).startswith("m.obj: ")


def test_integral_float_indices_are_accepted():
    mesh = mesh_from_arrays(SQUARE, SQUARE_FACES.astype(float))
    np.testing.assert_array_equal(mesh.faces, SQUARE_FACES)


def test_zero_area_faces_are_dropped_counted_and_warned_about():
    positions = np.vstack([SQUARE, [[2, 0, 0], [3, 0, 0]]])
    faces = np.array([[0, 1, 2], [0, 2, 3], [1, 4, 5], [0, 0, 2], [2, 2, 2]])
    mesh = mesh_from_arrays(positions, faces)
    assert (mesh.file_faces, mesh.dropped_faces, len(mesh.faces)) == (5, 3, 2)
    assert mesh.warnings == ("dropped 3 zero-area triangles of 5",)
    # vertices 4 and 5 were only used by the dropped collinear face: removed, order kept
    np.testing.assert_array_equal(mesh.positions, SQUARE)
    assert mesh.file_vertices == 6


def test_a_sliver_beyond_rounding_is_kept_but_rounding_level_collinear_is_dropped():
    eps = np.finfo(float).eps
    positions = np.array([[0, 0, 0], [1, 0, 0], [0.5, 1e-9, 0], [0.5, eps / 4, 0]])
    mesh = mesh_from_arrays(positions, [[0, 1, 2], [0, 1, 3]])
    assert mesh.dropped_faces == 1 and mesh.faces.tolist() == [[0, 1, 2]]


def test_all_zero_area_is_an_error():
    positions = np.zeros((3, 3))
    with pytest.raises(ShadelabError, match="zero area"):
        mesh_from_arrays(positions, [[0, 1, 2]], name="flat.stl")


def test_file_normals_of_the_wrong_shape_are_ignored_with_a_warning():
    mesh = mesh_from_arrays(SQUARE, SQUARE_FACES, normals=np.ones((3, 3)))
    assert mesh.normals is None
    assert "ignored file normals of shape (3, 3)" in mesh.warnings[0]
    kept = mesh_from_arrays(SQUARE, SQUARE_FACES, normals=np.tile([0, 0, 1.0], (4, 1)))
    np.testing.assert_array_equal(kept.normals, np.tile([0, 0, 1.0], (4, 1)))


# --- builtins ------------------------------------------------------------------------------

@pytest.mark.parametrize("subdivisions, faces", [(0, 20), (3, 1280), (5, 20480)])
def test_icosphere_face_counts(subdivisions, faces):
    mesh = load_mesh(f"builtin:icosphere?subdivisions={subdivisions}&radius=2")
    assert len(mesh.faces) == faces
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), 2.0, rtol=1e-12)


def test_default_builtins_are_closed_and_the_plane_faces_plus_z():
    from app.meshes import with_normals

    for name in ("icosphere", "uvsphere", "torus", "cube", "cylinder", "cone"):
        assert with_normals(load_mesh(f"builtin:{name}")).watertight, name
    plane = load_mesh("builtin:plane?size=3&divisions=4")
    assert len(plane.faces) == 2 * 4 * 4
    p = plane.positions[plane.faces]
    normals = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (normals[:, 2] > 0).all() and np.allclose(normals[:, :2], 0)
    assert areas(plane.positions, plane.faces).sum() == pytest.approx(9.0, rel=1e-12)
    assert np.allclose(plane.positions.min(axis=0), [-1.5, -1.5, 0])


def test_uvsphere_segments_and_rings_mean_what_they_say():
    mesh = load_mesh("builtin:uvsphere?segments=12&rings=5&radius=3")
    assert len(mesh.faces) == 2 * 12 * (5 - 1)
    assert len(mesh.positions) == 12 * (5 - 1) + 2  # one vertex per pole
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), 3.0, rtol=1e-12)
    # outward winding: every face normal points away from the centre
    p = mesh.positions[mesh.faces]
    normals = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    assert (np.einsum("ij,ij->i", normals, p.mean(axis=1)) > 0).all()


def test_torus_cylinder_cube_and_cone_sizes():
    torus = load_mesh("builtin:torus?major=2&minor=0.5&sections=24&tube_sections=10")
    assert len(torus.faces) == 2 * 24 * 10
    ring_distance = np.hypot(np.hypot(torus.positions[:, 0], torus.positions[:, 1]) - 2,
                             torus.positions[:, 2])
    np.testing.assert_allclose(ring_distance, 0.5, rtol=1e-9)
    cube = load_mesh("builtin:cube?size=2")
    assert areas(cube.positions, cube.faces).sum() == pytest.approx(24.0, rel=1e-12)
    cylinder = load_mesh("builtin:cylinder?radius=1&height=3&sections=16")
    assert np.ptp(cylinder.positions[:, 2]) == pytest.approx(3.0)
    cone = load_mesh("builtin:cone?radius=1&height=2&sections=16")
    apex = np.flatnonzero(np.isclose(cone.positions[:, 2], cone.positions[:, 2].max()))
    assert len(apex) == 1  # a pointed apex: one vertex shared by every side face
    assert (cone.faces == apex[0]).any(axis=1).sum() == 16


def signed_volume(positions, faces):
    p = positions[faces]
    return np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6


@pytest.mark.parametrize("spec, volume", [
    ("builtin:cube?size=2", 8.0),
    ("builtin:cylinder?radius=1&height=2&sections=64", 2 * 64 / 2 * np.sin(2 * np.pi / 64)),
    ("builtin:cone?radius=1&height=3&sections=64", 64 / 2 * np.sin(2 * np.pi / 64)),
    ("builtin:torus?major=2&minor=0.5&sections=256&tube_sections=256", 2 * np.pi ** 2 * 2 * 0.25),
    ("builtin:icosphere?subdivisions=5", 4 / 3 * np.pi),
])
def test_closed_builtins_wind_outwards(spec, volume):
    # The signed volume is positive only when every face winds counter-clockwise seen from
    # outside (an inward face subtracts its cone); the values are the shapes' own volumes
    # (polygonal for the cylinder and cone, converging for the torus and sphere).
    mesh = load_mesh(spec)
    assert signed_volume(mesh.positions, mesh.faces) == pytest.approx(volume, rel=2e-3)


def test_icosphere_is_trimeshs_construction():
    trimesh = pytest.importorskip("trimesh")
    ours = load_mesh("builtin:icosphere?subdivisions=4").positions
    theirs = trimesh.creation.icosphere(subdivisions=4).vertices
    assert len(ours) == len(theirs) == 10 * 4 ** 4 + 2
    np.testing.assert_allclose(np.unique(ours.round(9), axis=0),
                               np.unique(theirs.round(9), axis=0), atol=1e-12)


def test_tube_is_an_open_outward_surface_and_sweeps():
    from app.meshes import with_normals

    tube = load_mesh("builtin:tube?radius=1&height=2&sections=12")
    assert len(tube.faces) == 24 and not with_normals(tube).watertight
    p = tube.positions[tube.faces]
    normals = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    radial = p.mean(axis=1) * [1, 1, 0]
    assert (np.einsum("ij,ij->i", normals, radial) > 0).all()  # outward
    half = load_mesh("builtin:tube?sections=12&sweep=180")
    assert len(half.positions) == 2 * 13 and (half.positions[:, 1] >= -1e-12).all()


@pytest.mark.parametrize("spec, message", [
    ("builtin:teapot", "unknown builtin 'teapot'"),
    ("builtin:", "unknown builtin ''"),
    ("builtin:icosphere?subdivisions=9", "subdivisions must be in 0..8"),
    ("builtin:icosphere?subdivisions=1.5", "subdivisions must be an integer"),
    ("builtin:icosphere?level=2", "icosphere has no parameter 'level'"),
    ("builtin:icosphere?radius=0", "radius must be > 0"),
    ("builtin:icosphere?radius=nan", "radius must be > 0"),
    ("builtin:icosphere?radius=inf", "radius must be > 0"),
    ("builtin:icosphere?radius=big", "radius must be a number"),
    ("builtin:cube?size=1&size=2", "given twice"),
    ("builtin:cube?size", "not key=value"),
    ("builtin:torus?major=1&minor=1", "must be smaller than its major"),
    ("builtin:plane?divisions=0", "divisions must be in 1..1024"),
    ("builtin:uvsphere?segments=4096&rings=4096", "the limit is"),
])
def test_bad_builtin_specs_name_the_spec(spec, message):
    with pytest.raises(ShadelabError, match=message) as caught:
        load_mesh(spec)
    assert str(caught.value).startswith(f"{spec}: ")


def test_builtin_parameters_accept_spaces_and_signs():
    mesh = load_mesh("builtin:cylinder? radius = 0.25 & sections=+8")
    assert len(mesh.faces) == 4 * 8
    assert np.hypot(mesh.positions[:, 0], mesh.positions[:, 1]).max() == pytest.approx(0.25)
    assert math.isclose(mesh.positions[:, 2].max(), 0.5)
