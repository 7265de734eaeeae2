"""The blocked, packed-key preparation pinned bit for bit to the whole-array code it replaced
(tests/meshes/prepare_before.py), on meshes that take every branch: closed and smooth (the
no-split exit), creases, holes, flipped faces, a non-manifold fin, welded seams, two fans at
one vertex, a vertex with more corners than the fan walk follows, and triangle soup. Blocks
are made tiny so that every loop crosses block boundaries, and the packed sort key is made
narrow so that the hashed keys collide and their runs must be re-sorted.
"""

from __future__ import annotations

import numpy as np
import pytest

import app.meshes.normals as normals_module
import app.meshes.topology as topology
from app.meshes import load_mesh, mesh_from_arrays, with_normals
from app.meshes.mesh_data import _nonzero_area
from app.meshes.topology import weld_rows
from tests.meshes import prepare_before as before
from tests.meshes.test_with_normals import random_mesh


def _bowtie():
    tet = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    tet_faces = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    other = np.array([0, 4, 5, 6])[tet_faces][:, ::-1]
    return np.vstack([tet, -tet[1:]]), np.vstack([tet_faces, other])


def _shuffled(spec: str, seed: int):
    """A builtin with its vertices renumbered at random (far-apart ids: hash collisions)."""
    mesh = load_mesh(spec)
    permutation = np.random.default_rng(seed).permutation(len(mesh.positions))
    positions = np.empty_like(mesh.positions)
    positions[permutation] = mesh.positions
    return positions, permutation[mesh.faces]


def _with_fin_and_flip(spec: str):
    mesh = load_mesh(spec)
    faces = mesh.faces.copy()
    faces[3] = faces[3, ::-1]  # one inconsistently wound face in a closed mesh
    positions = np.vstack([mesh.positions, [[3.0, 3.0, 3.0]]])
    fin = [[faces[0, 0], faces[0, 1], len(positions) - 1]]  # a third face on an edge
    return positions, np.vstack([faces, fin])


def _soup(spec: str):
    mesh = load_mesh(spec)
    soup = mesh.positions[mesh.faces.ravel()]
    return soup, np.arange(len(soup)).reshape(-1, 3)


MESHES = {
    **{f"random {seed}": (lambda seed=seed: random_mesh(seed)) for seed in range(6)},
    "icosphere": lambda: _arrays("builtin:icosphere?subdivisions=2"),
    "cube": lambda: _arrays("builtin:cube"),
    "cone 40": lambda: _arrays("builtin:cone?sections=40"),  # apex: 40 corners
    "uv sphere": lambda: _arrays("builtin:uvsphere?segments=24&rings=12"),
    "bowtie": _bowtie,
    "fin and flip": lambda: _with_fin_and_flip("builtin:icosphere?subdivisions=1"),
    "shuffled torus": lambda: _shuffled("builtin:torus?sections=24&tube_sections=12", 3),
    "shuffled cylinder": lambda: _shuffled("builtin:cylinder?sections=30", 4),
    "soup": lambda: _soup("builtin:cube"),
}


def _arrays(spec):
    mesh = load_mesh(spec)
    return mesh.positions, mesh.faces


@pytest.fixture
def tiny_blocks(monkeypatch):
    for module in (topology, normals_module):
        monkeypatch.setattr(module, "BLOCK", 7)
    monkeypatch.setattr(topology, "COUNT_BLOCK", 5)


def _welded(positions, faces):
    mesh = mesh_from_arrays(positions, faces)
    group, first = weld_rows(mesh.positions)
    return mesh.positions[first], group[mesh.faces], len(first)


def _narrow_keys(monkeypatch, faces, vertex_count, spare_bits):
    """Make the sort key just wide enough for the smaller vertex and the edge id, plus
    `spare_bits` of the larger vertex (all of it where that is enough)."""
    index_bits = int(faces.size - 1).bit_length() + 1
    vertex_bits = int(vertex_count - 1).bit_length()
    monkeypatch.setattr(topology, "PACKED_BITS", vertex_bits + index_bits + spare_bits)


def _pairs(first, second):
    order = np.lexsort((second, first))
    return np.stack([first[order], second[order]])


SPARE_BITS = [None, 0, 1, 3]  # None: the real 63-bit key


@pytest.mark.parametrize("name", MESHES)
@pytest.mark.parametrize("spare_bits", SPARE_BITS)
def test_edge_pairs_are_those_of_the_full_key_sort(name, spare_bits, tiny_blocks, monkeypatch):
    _, faces, vertex_count = _welded(*MESHES[name]())
    if spare_bits is not None:
        _narrow_keys(monkeypatch, faces, vertex_count, spare_bits)
    first, second, watertight = topology.edge_pairs(faces, vertex_count)
    old_first, old_second, old_watertight = before.edge_pairs(faces, vertex_count)
    assert watertight == old_watertight
    assert (first < second).all()
    np.testing.assert_array_equal(_pairs(first, second), _pairs(old_first, old_second))


def test_narrow_keys_do_collide_and_runs_stay_whole(tiny_blocks, monkeypatch):
    """With no spare bit every edge of a vertex to a larger one shares a packed key: the
    re-sort must run, and each run must then be exactly one undirected edge, forward edges
    first, each direction in ascending id."""
    calls = []
    resort = topology._resort_collisions
    monkeypatch.setattr(topology, "_resort_collisions",
                        lambda *args: calls.append(1) or resort(*args))
    _, faces, vertex_count = _welded(*MESHES["shuffled torus"]())
    _narrow_keys(monkeypatch, faces, vertex_count, 0)
    start, end = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    order, same, backward = topology.sorted_edges(faces, vertex_count)
    assert calls
    np.testing.assert_array_equal(backward, start[order] > end[order])
    small = np.minimum(start, end)[order]
    large = np.maximum(start, end)[order]
    key = small.astype(np.int64) * vertex_count + large
    np.testing.assert_array_equal(same, key[1:] == key[:-1])
    run_start = np.flatnonzero(np.concatenate([[True], ~same]))
    assert len(np.unique(key[run_start])) == len(run_start)  # each edge in one run
    within = same & ~(backward[:-1] & ~backward[1:])  # (a forward after a backward: no)
    assert within[same].all()
    same_direction = same & (backward[:-1] == backward[1:])
    assert (order[1:][same_direction] > order[:-1][same_direction]).all()


CREASES = [0.0, 12.0, 30.0, 179.0, 180.0]


@pytest.mark.parametrize("name", MESHES)
@pytest.mark.parametrize("spare_bits", [None, 1])
def test_crease_groups_bit_for_bit(name, spare_bits, tiny_blocks, monkeypatch):
    positions, faces, vertex_count = _welded(*MESHES[name]())
    if spare_bits is not None:
        _narrow_keys(monkeypatch, faces, vertex_count, spare_bits)
    face_normals = before.face_geometry(positions, faces)[0]
    for crease in CREASES:
        group, count, watertight, group_vertex = topology.crease_groups(
            positions, faces, face_normals, crease)
        old = before.crease_groups(faces, face_normals, crease, vertex_count)
        np.testing.assert_array_equal(group, old[0])
        assert (count, watertight) == old[1:3]
        np.testing.assert_array_equal(group_vertex, old[3])


def _hard_geometry(seed: int, faces_dtype):
    """Positions over many magnitudes, with repeated and collinear corners."""
    rng = np.random.default_rng(seed)
    vertex_count = 400
    positions = rng.standard_normal((vertex_count, 3)) * 10.0 ** rng.integers(-30, 30)
    positions[rng.random(vertex_count) < 0.1] = 0.0
    positions[:20] = np.round(positions[:20] * 2) / 2
    faces = rng.integers(0, vertex_count, (1000, 3))
    faces[:50, 1] = faces[:50, 0]  # zero area
    faces[50:100, 2] = faces[50:100, 0] if seed % 2 else faces[50:100, 1]
    return positions, faces.astype(faces_dtype)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("faces_dtype", [np.int32, np.int64])
def test_face_geometry_and_zero_area_bit_for_bit(seed, faces_dtype, tiny_blocks):
    positions, faces = _hard_geometry(seed, faces_dtype)
    for new, old in zip(normals_module.face_geometry(positions, faces),
                        before.face_geometry(positions, faces), strict=True):
        np.testing.assert_array_equal(new, old)
    for new, old in zip(normals_module.triangle_vectors(positions, faces),
                        before.triangle_vectors(positions, faces), strict=True):
        np.testing.assert_array_equal(new, old)
    np.testing.assert_array_equal(_nonzero_area(positions, faces),
                                  before.nonzero_area(positions, faces))


@pytest.mark.parametrize("name", MESHES)
@pytest.mark.parametrize("weighting", ["angle", "area", "uniform"])
@pytest.mark.parametrize("crease", [30.0, 180.0])
def test_vertex_sums_and_group_normals_bit_for_bit(name, weighting, crease, tiny_blocks):
    positions, faces, vertex_count = _welded(*MESHES[name]())
    face_normals, double_area, angles = before.face_geometry(positions, faces)
    new_normals, summed, total = normals_module.vertex_sums(positions, faces, weighting)
    np.testing.assert_array_equal(new_normals, face_normals)
    group, count, _, _ = before.crease_groups(faces, face_normals, crease, vertex_count)
    weights = normals_module.corner_weights(weighting, double_area, angles)
    new, new_cancelled = normals_module.group_normals(group, count, positions, faces,
                                                      weighting, summed, total)
    old, old_cancelled = before.group_normals(group, count, face_normals, weights)
    np.testing.assert_array_equal(new, old)
    assert new_cancelled == old_cancelled


def test_cancelled_normals_bit_for_bit():
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 1]], np.int32)
    face_normals, double_area, angles = before.face_geometry(positions, faces)
    weights = normals_module.corner_weights("uniform", double_area, angles)
    sums = normals_module.vertex_sums(positions, faces, "uniform")
    new = normals_module.group_normals(faces.ravel(), 3, positions, faces, "uniform", *sums[1:])
    old = before.group_normals(faces.ravel(), 3, face_normals, weights)
    np.testing.assert_array_equal(new[0], old[0])
    assert new[1] == old[1] == 3


@pytest.mark.parametrize("name", MESHES)
@pytest.mark.parametrize("normals, crease", [("angle", 30.0), ("area", 0.0),
                                             ("uniform", 180.0), ("angle", 179.0)])
def test_with_normals_bit_for_bit(name, normals, crease, tiny_blocks):
    """The whole step against the whole-array code's."""
    mesh = mesh_from_arrays(*MESHES[name]())
    fast = with_normals(mesh, normals=normals, crease_angle=crease)
    (positions, vertex_normals, faces, center, welded, splits, watertight,
     cancelled) = before.with_computed_normals(mesh, normals, crease)
    np.testing.assert_array_equal(fast.positions, positions)
    np.testing.assert_array_equal(fast.normals, vertex_normals)
    np.testing.assert_array_equal(fast.faces, faces)
    np.testing.assert_array_equal(fast.center, center)
    assert fast.faces.dtype == np.int32
    assert (fast.welded_vertices, fast.crease_splits, fast.watertight) == \
        (welded, splits, watertight)
    assert any("cancelled" in w for w in fast.warnings) == (cancelled > 0)


@pytest.mark.parametrize("name", ["random 0", "cone 40", "bowtie"])
def test_corner_counts_are_bincounts(name, tiny_blocks):
    _, faces, vertex_count = _welded(*MESHES[name]())
    counts = topology.corner_counts(faces.ravel(), vertex_count)
    np.testing.assert_array_equal(counts, np.bincount(faces.ravel(), minlength=vertex_count))
