"""with_normals: welding, normal weightings, crease splitting, file normals, recentring.

The vectorised code is checked against a plain, loop-per-face statement of the same rules
(union-find over corners), on random meshes with creases, boundaries, flipped faces,
non-manifold edges and split seams.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from app.errors import ShadelabError
from app.meshes import load_mesh, mesh_from_arrays, with_normals


def face_normals_of(positions, faces):
    p = positions[faces]
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def reference_normals(positions, faces, weighting="angle", crease=30.0):
    """Corner -> (group key, unit normal), by union-find over corners, one face at a time."""
    _, weld = np.unique(positions, axis=0, return_inverse=True)
    welded = weld.ravel()[faces]
    fn = face_normals_of(positions, faces)
    parent = list(range(faces.size))

    def root(c):
        while parent[c] != c:
            parent[c] = parent[parent[c]]
            c = parent[c]
        return c

    def join(a, b):
        parent[root(a)] = root(b)

    uses = {}
    for f, tri in enumerate(welded):
        for slot in range(3):
            u, v = tri[slot], tri[(slot + 1) % 3]
            uses.setdefault((min(u, v), max(u, v)), []).append((f, slot, u, v))
    for (f1, s1, u1, v1), *rest in (group for group in uses.values() if len(group) == 2):
        (f2, s2, u2, v2), = rest
        dihedral = np.degrees(np.arccos(np.clip(fn[f1] @ fn[f2], -1, 1)))
        if u1 == v2 and v1 == u2 and (crease >= 180 or dihedral <= crease + 1e-7):
            join(3 * f1 + s1, 3 * f2 + (s2 + 1) % 3)  # both corners at u1
            join(3 * f1 + (s1 + 1) % 3, 3 * f2 + s2)  # both corners at v1
    if crease >= 180:  # never split: every corner of a welded vertex together
        first = {}
        for c, w in enumerate(welded.ravel()):
            join(c, first.setdefault(w, c))
    sums, weights = {}, {}
    for c in range(faces.size):
        f, slot = divmod(c, 3)
        p = positions[faces[f]]
        a, b = p[(slot + 1) % 3] - p[slot], p[(slot + 2) % 3] - p[slot]
        w = {"angle": np.arccos(np.clip(a @ b / np.linalg.norm(a) / np.linalg.norm(b), -1, 1)),
             "area": np.linalg.norm(np.cross(a, b)) / 2, "uniform": 1.0}[weighting]
        r = root(c)
        sums[r] = sums.get(r, 0) + w * fn[f]
        weights[r] = weights.get(r, 0) + w
    keys = np.array([root(c) for c in range(faces.size)])
    normals = np.array([sums[k] / np.linalg.norm(sums[k]) for k in keys])
    return keys, normals


def random_mesh(seed: int):
    """A bumpy sphere with creases, a hole, some flipped faces, a non-manifold fin, and
    split (unwelded) vertices along a seam."""
    rng = np.random.default_rng(seed)
    sphere = trimesh.creation.icosphere(subdivisions=1)
    positions = sphere.vertices * rng.uniform(0.7, 1.3, (len(sphere.vertices), 1))
    faces = np.array(sphere.faces)
    faces = faces[rng.random(len(faces)) > 0.08]  # holes
    flip = rng.random(len(faces)) < 0.15
    faces[flip] = faces[flip][:, ::-1]
    fin_edge = faces[0, :2]
    positions = np.vstack([positions, [[2.0, 2.0, 2.0]]])
    faces = np.vstack([faces, [[fin_edge[0], fin_edge[1], len(positions) - 1]]])
    seam = rng.choice(len(positions), 8, replace=False)  # duplicate some, use them in places
    copies = np.arange(len(positions), len(positions) + len(seam))
    positions = np.vstack([positions, positions[seam]])
    for vertex, copy in zip(seam, copies, strict=True):
        hit = (faces == vertex) & (rng.random(faces.shape) < 0.5)
        faces[hit] = copy
    return positions, faces


def assert_matches_reference(positions, faces, weighting, crease):
    mesh = mesh_from_arrays(positions, faces)
    smoothed = with_normals(mesh, normals=weighting, crease_angle=crease)
    keys, expected = reference_normals(mesh.positions, mesh.faces, weighting, crease)
    corner_vertex = smoothed.faces.ravel()
    # the same partition of corners into vertices
    pairs = np.unique(np.stack([corner_vertex, keys], axis=1), axis=0)
    assert len(pairs) == len(np.unique(keys)) == len(np.unique(corner_vertex))
    # normals to float64 rounding of sums of a few terms
    np.testing.assert_allclose(smoothed.normals[corner_vertex], expected, atol=1e-12)
    # (p - c) + c rounds twice: within 2 eps (|p| + |c|)
    scale = np.abs(mesh.positions).max() + np.abs(smoothed.center).max()
    np.testing.assert_allclose(smoothed.positions[corner_vertex] + smoothed.center,
                               mesh.positions[mesh.faces.ravel()], rtol=0,
                               atol=2 * np.finfo(float).eps * scale)
    assert smoothed.crease_splits == len(smoothed.positions) - smoothed.welded_vertices
    assert smoothed.normal_source == weighting


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("weighting, crease", [("angle", 30.0), ("area", 12.0),
                                               ("uniform", 60.0), ("angle", 180.0),
                                               ("area", 0.0)])
def test_normals_and_creases_match_the_loop_reference(seed, weighting, crease):
    positions, faces = random_mesh(seed)
    assert_matches_reference(positions, faces, weighting, crease)


def test_cube_stays_a_cube_and_crease_180_never_splits():
    cube = load_mesh("builtin:cube")
    creased = with_normals(cube)
    assert (len(creased.positions), creased.crease_splits, creased.welded_vertices) == (24, 16, 8)
    corner_normals = creased.normals[creased.faces]
    np.testing.assert_allclose(corner_normals,
                               np.repeat(face_normals_of(cube.positions, cube.faces)[:, None],
                                         3, axis=1), atol=1e-15)
    smooth = with_normals(cube, crease_angle=180)
    assert len(smooth.positions) == 8 and smooth.crease_splits == 0
    # angle weighting: each of a corner's three squares contributes 90 degrees
    np.testing.assert_allclose(np.abs(smooth.normals), 1 / np.sqrt(3), rtol=1e-14)


def test_crease_zero_splits_every_non_coplanar_edge_and_no_coplanar_one():
    sphere = load_mesh("builtin:icosphere?subdivisions=2")
    flat = with_normals(sphere, normals="angle", crease_angle=0)
    assert len(flat.positions) == 3 * len(sphere.faces)
    # a tilted plane: its computed face normals differ by rounding, which must not split it
    plane = load_mesh("builtin:plane?divisions=8")
    tilt = trimesh.transformations.rotation_matrix(0.7, [1, 2, 3])[:3, :3]
    tilted = mesh_from_arrays(plane.positions @ tilt.T + 1e3, plane.faces)
    smoothed = with_normals(tilted, normals="angle", crease_angle=0)
    assert smoothed.crease_splits == 0 and len(smoothed.positions) == 81


def test_a_cone_apex_is_one_vertex_until_the_crease_angle_is_below_the_side_angle():
    cone = load_mesh("builtin:cone?sections=32")  # adjacent sides differ by ~8.4 degrees
    apex = int(np.argmax(cone.positions[:, 2]))
    smooth = with_normals(cone, crease_angle=30)
    apex_vertices = np.unique(smooth.faces[(cone.faces == apex)])
    assert len(apex_vertices) == 1
    np.testing.assert_allclose(smooth.normals[apex_vertices[0]], [0, 0, 1], atol=1e-12)
    faceted = with_normals(cone, crease_angle=5)
    assert len(np.unique(faceted.faces[(cone.faces == apex)])) == 32
    for prepared in (smooth, faceted):
        assert np.isfinite(prepared.normals).all()
        np.testing.assert_allclose(np.linalg.norm(prepared.normals, axis=1), 1, rtol=1e-14)


def test_two_fans_meeting_at_one_vertex_are_split_apart():
    """Two tetrahedra touching at a single vertex: every edge is manifold, yet the vertex's
    corners form two separate fans (cycles), which must become two vertices."""
    tet = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    tet_faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    positions = np.vstack([tet, -tet[1:]])
    other = np.array([0, 4, 5, 6])[tet_faces][:, ::-1]  # mirrored: flip to stay outward
    mesh = mesh_from_arrays(positions, np.vstack([tet_faces, other]))
    split = with_normals(mesh, crease_angle=179)
    shared = np.unique(split.faces[mesh.faces == 0])
    assert len(shared) == 2
    assert with_normals(mesh, crease_angle=180).crease_splits == 0
    assert split.watertight


def test_welding_removes_seams_so_a_triangle_soup_shades_like_the_indexed_mesh():
    sphere = load_mesh("builtin:icosphere?subdivisions=2")
    soup_positions = sphere.positions[sphere.faces.ravel()]
    soup = mesh_from_arrays(soup_positions, np.arange(soup_positions.shape[0]).reshape(-1, 3))
    indexed, welded = with_normals(sphere), with_normals(soup)
    assert welded.welded_vertices == len(sphere.positions)
    assert len(welded.positions) == len(indexed.positions) and welded.watertight
    np.testing.assert_allclose(welded.normals[welded.faces], indexed.normals[indexed.faces],
                               atol=1e-15)


def test_valid_file_normals_are_adopted_with_their_hard_edges():
    cube = load_mesh("builtin:cube")
    soup = cube.positions[cube.faces.ravel()]
    per_face = np.repeat(face_normals_of(cube.positions, cube.faces), 3, axis=0) * 5.0
    mesh = mesh_from_arrays(soup, np.arange(36).reshape(-1, 3), normals=per_face)
    smoothed = with_normals(mesh, normals="file", crease_angle=180)  # no crease splitting
    assert smoothed.normal_source == "file" and len(smoothed.positions) == 24
    assert smoothed.crease_splits == 0 and smoothed.welded_vertices == 8
    np.testing.assert_allclose(smoothed.normals[smoothed.faces.ravel()], per_face / 5.0,
                               atol=1e-15)
    computed = with_normals(mesh, normals="area", crease_angle=180)
    assert computed.normal_source == "area" and len(computed.positions) == 8


def test_bad_file_normals_are_recomputed_with_a_warning():
    sphere = load_mesh("builtin:icosphere?subdivisions=1")
    reference = with_normals(sphere, normals="angle")
    good = np.empty_like(sphere.positions)  # per file vertex (a sphere has no creases)
    good[sphere.faces.ravel()] = reference.normals[reference.faces.ravel()]
    bad = good.copy()
    bad[:3] = 0.0
    bad[3] = np.nan
    mesh = mesh_from_arrays(sphere.positions, sphere.faces, normals=bad)
    smoothed = with_normals(mesh)
    assert smoothed.normal_source == "file"
    assert any("4 of 42 file normals are zero-length or not finite" in w
               for w in smoothed.warnings)
    np.testing.assert_allclose(smoothed.normals[smoothed.faces], good[sphere.faces], atol=1e-15)
    all_bad = mesh_from_arrays(sphere.positions, sphere.faces, normals=np.zeros((42, 3)))
    recomputed = with_normals(all_bad)
    assert recomputed.normal_source == "angle"
    np.testing.assert_allclose(recomputed.normals[recomputed.faces], good[sphere.faces],
                               atol=1e-15)


def test_normals_that_cancel_fall_back_to_a_face_normal_never_nan():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    mesh = mesh_from_arrays(positions, [[0, 1, 2], [0, 2, 1]])  # back to back
    smoothed = with_normals(mesh, normals="uniform", crease_angle=180)
    assert np.isfinite(smoothed.normals).all()
    np.testing.assert_array_equal(smoothed.normals, np.tile([0, 0, 1.0], (3, 1)))
    assert any("cancelled" in w for w in smoothed.warnings)


def test_output_is_recentred_and_deterministic():
    torus = load_mesh("builtin:torus?sections=16&tube_sections=8")
    moved = mesh_from_arrays(torus.positions + [1e6, -3.0, 0.5], torus.faces)
    first, second = with_normals(moved), with_normals(moved)
    np.testing.assert_array_equal(first.center, [1e6, -3.0, 0.5])
    assert np.allclose(first.positions.min(axis=0), -first.positions.max(axis=0))
    for name in ("positions", "normals", "faces", "center"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name))


@pytest.mark.parametrize("kwargs, message", [
    ({"normals": "smooth"}, "normals must be one of"),
    ({"crease_angle": -1}, "crease_angle must be 0..180"),
    ({"crease_angle": 180.5}, "crease_angle must be 0..180"),
    ({"crease_angle": float("nan")}, "crease_angle must be 0..180"),
    ({"crease_angle": "sharp"}, "crease_angle must be 0..180"),
])
def test_bad_prepare_arguments_name_the_mesh(kwargs, message):
    with pytest.raises(ShadelabError, match=message) as caught:
        with_normals(load_mesh("builtin:cube"), **kwargs)
    assert str(caught.value).startswith("builtin:cube: ")


def test_watertightness():
    assert with_normals(load_mesh("builtin:icosphere")).watertight
    assert not with_normals(load_mesh("builtin:plane")).watertight
    positions, faces = random_mesh(0)
    assert not with_normals(mesh_from_arrays(positions, faces)).watertight


# --- winding: closed meshes wound inwards (app/meshes/orientation.py) -----------------------

def _cube(reverse=False, normals=None, winding="outward"):
    from app.meshes.builtins import builtin_arrays

    positions, faces = builtin_arrays("builtin:cube?size=2")
    if reverse:
        faces = faces[:, ::-1]
    return with_normals(mesh_from_arrays(positions, faces, normals), winding=winding)


def _volume(mesh):
    from app.meshes.orientation import signed_volume

    return signed_volume(mesh.positions, mesh.faces)


def test_a_closed_mesh_wound_inwards_is_reversed_and_says_so():
    outward, inward = _cube(), _cube(reverse=True)
    assert outward.closed and not outward.winding_reversed
    assert outward.signed_volume == pytest.approx(8.0) and _volume(outward) > 0
    assert inward.closed and inward.winding_reversed
    assert inward.signed_volume == pytest.approx(-8.0)  # as read
    assert _volume(inward) == pytest.approx(8.0)  # as drawn: outwards
    assert any("closed and wound inwards (signed volume -8)" in w for w in inward.warnings)
    np.testing.assert_allclose(inward.normals, outward.normals[_matching(inward, outward)])
    kept = _cube(reverse=True, winding="file")
    assert kept.closed and not kept.winding_reversed and _volume(kept) < 0


def _matching(a, b):
    """For each vertex of a, the vertex of b at the same position with the nearest normal."""
    d = np.linalg.norm(a.positions[:, None] - b.positions[None], axis=2)
    n = np.einsum("ik,jk->ij", a.normals, b.normals)
    return np.argmax(np.where(d < 1e-9, n, -np.inf), axis=1)


def test_file_normals_turn_with_the_winding_only_where_they_followed_it():
    from app.meshes.builtins import builtin_arrays

    positions, faces = builtin_arrays("builtin:cube?size=2")
    out = positions / np.linalg.norm(positions, axis=1, keepdims=True)
    followed = _cube(reverse=True, normals=-out)  # inward faces, inward normals
    assert followed.winding_reversed and followed.normal_source == "file"
    assert (np.einsum("ij,ij->i", followed.normals, followed.positions) > 0).all()
    outward = _cube(reverse=True, normals=out)  # inward faces, normals already outward
    assert outward.winding_reversed
    assert (np.einsum("ij,ij->i", outward.normals, outward.positions) > 0).all()


def test_open_or_inconsistently_wound_meshes_are_not_closed_and_kept():
    from app.meshes.builtins import builtin_arrays

    plane = with_normals(load_mesh("builtin:plane?divisions=3"))
    assert not plane.closed and not plane.winding_reversed and plane.signed_volume == 0.0
    positions, faces = builtin_arrays("builtin:cube")
    faces = faces.copy()
    faces[0] = faces[0, ::-1]  # one face the other way: watertight, not consistent
    mixed = with_normals(mesh_from_arrays(positions, faces))
    assert mixed.watertight and not mixed.closed and not mixed.winding_reversed


# --- vertex colours ---------------------------------------------------------------------------

def test_colours_follow_their_vertices_and_without_seams_change_nothing():
    sphere = load_mesh("builtin:icosphere?subdivisions=2")
    colors = np.random.default_rng(1).random((len(sphere.positions), 3))
    plain = with_normals(sphere)
    painted = with_normals(mesh_from_arrays(sphere.positions, sphere.faces, colors=colors))
    np.testing.assert_array_equal(painted.positions, plain.positions)
    np.testing.assert_array_equal(painted.normals, plain.normals)
    np.testing.assert_array_equal(painted.faces, plain.faces)
    assert painted.colour_splits == 0 and plain.colors is None
    np.testing.assert_array_equal(painted.colors, colors)  # numbered as the mesh's vertices


def test_a_colour_seam_splits_vertices_but_not_the_shading():
    # two triangles sharing an edge through duplicated vertices of different colours
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.2]],
                         float)
    faces = np.array([[0, 1, 2], [3, 5, 4]])
    red, green = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]
    colors = np.array([red, red, red, green, green, green])
    painted = with_normals(mesh_from_arrays(positions, faces, colors=colors), crease_angle=180)
    assert painted.colour_splits == 2 and len(painted.positions) == 6
    corner_colors = painted.colors[painted.faces]
    np.testing.assert_array_equal(corner_colors[0], [red] * 3)
    np.testing.assert_array_equal(corner_colors[1], [green] * 3)
    # the shared edge's two copies have one normal each side: the seam is smooth
    plain = with_normals(mesh_from_arrays(positions, faces), crease_angle=180)
    for vertex in (1, 2):
        at = np.flatnonzero((painted.positions == plain.positions[vertex]).all(axis=1))
        assert len(at) == 2
        np.testing.assert_array_equal(painted.normals[at[0]], painted.normals[at[1]])
        np.testing.assert_array_equal(painted.normals[at[0]], plain.normals[vertex])
