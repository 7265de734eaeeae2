"""The provoking-vertex layout: its invariants on builtins, real meshes and random meshes."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

from app.errors import ShadelabError
from app.layout import ATTRIBUTES, COLOR_ATTRIBUTES, PROVOKING_CORNER, build_layout, vertex_format
from app.meshes import MeshData, MeshWithNormals

TARGET_RATIO = 1.05  # the layout's target: vertices <= 1.05 * max(V, F) on closed meshes


def make_prepared(positions, faces, name="arrays") -> MeshWithNormals:
    """A MeshWithNormals straight from arrays; normals: normalised sums of face normals."""
    positions = np.asarray(positions, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    p0, p1, p2 = positions[faces[:, 0]], positions[faces[:, 1]], positions[faces[:, 2]]
    normals = np.zeros_like(positions)
    for corner in range(3):
        np.add.at(normals, faces[:, corner], np.cross(p1 - p0, p2 - p0))
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(length > 0, normals / np.where(length > 0, length, 1.0), [0.0, 0.0, 1.0])
    source = MeshData(positions, faces, None, name, len(positions), len(faces), 0)
    return MeshWithNormals(positions, normals, faces, np.zeros(3), "area", len(positions), 0,
                        False, source)


def maximum_matching_size(faces: np.ndarray, vertex_count: int) -> int:
    """Triangles that can get distinct corners at best (scipy's Hopcroft-Karp), the oracle."""
    rows = np.repeat(np.arange(len(faces)), 3)
    graph = csr_matrix((np.ones(rows.size), (rows, faces.ravel())),
                       shape=(len(faces), vertex_count))
    return int((maximum_bipartite_matching(graph, perm_type="column") >= 0).sum())


def expected_face_frames(positions, faces):
    """The contract's float64 face normal (right-handed, original winding) and centroid."""
    p0, p1, p2 = positions[faces[:, 0]], positions[faces[:, 1]], positions[faces[:, 2]]
    normal = np.cross(p1 - p0, p2 - p0)
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    return normal, (p0 + p1 + p2) / 3.0


def check_invariants(mesh: MeshWithNormals, layout) -> None:
    """Every property the layout promises (app/layout/build.py), checked from the outside."""
    faces, positions = mesh.faces, mesh.positions
    face_count = len(faces)
    used_count = len(np.unique(faces))
    indices = layout.indices.astype(np.int64)
    n = layout.vertex_count
    assert layout.indices.dtype == np.uint32 and layout.indices.shape == (face_count, 3)
    assert indices.max() < n
    for name in ("position", "normal", "face_normal", "face_centroid"):
        array = getattr(layout, name)
        assert array.dtype == np.float32 and array.shape == (n, 3), name
    assert layout.source_vertex.shape == (n,)

    # Each layout vertex copies its source vertex, bit for bit.
    np.testing.assert_array_equal(layout.position, positions.astype(np.float32)[
        layout.source_vertex])
    np.testing.assert_array_equal(layout.normal, mesh.normals.astype(np.float32)[
        layout.source_vertex])

    # Row i is face i, rotated cyclically (winding kept): one of its three cyclic shifts.
    corners = layout.source_vertex[indices]
    shifts = [np.roll(faces, -k, axis=1) for k in range(3)]
    is_shift = np.stack([(corners == s).all(axis=1) for s in shifts])
    assert is_shift.any(axis=0).all(), "a row is not a cyclic rotation of its face"
    # ... so every corner's position and smooth normal are the original ones, bit for bit.
    np.testing.assert_array_equal(layout.position[indices],
                                  positions.astype(np.float32)[corners])

    # No vertex provokes two triangles.
    provoking = indices[:, PROVOKING_CORNER]
    assert len(np.unique(provoking)) == face_count

    # The provoking vertex carries exactly the float32 of its own float64 face frame.
    normal_expected, centroid_expected = expected_face_frames(positions, faces)
    np.testing.assert_array_equal(layout.face_normal[provoking],
                                  normal_expected.astype(np.float32))
    np.testing.assert_array_equal(layout.face_centroid[provoking],
                                  centroid_expected.astype(np.float32))
    other = np.ones(n, dtype=bool)
    other[provoking] = False
    assert not layout.face_normal[other].any() and not layout.face_centroid[other].any()

    # Vertex count: one copy of each used vertex, more only where several triangles provoke
    # from copies of it; never fewer than max(V, F).
    provoking_source = layout.source_vertex[provoking]
    provokes = np.bincount(provoking_source, minlength=len(positions))
    copies = np.bincount(layout.source_vertex, minlength=len(positions))
    used = np.bincount(faces.ravel(), minlength=len(positions)) > 0
    np.testing.assert_array_equal(copies, np.where(used, np.maximum(provokes, 1), 0))
    assert n >= max(used_count, face_count)
    # A duplicate only where no corner was free: a triangle provoking from a shared source
    # has every corner provoking somewhere (else that free corner would have saved a vertex).
    shared = provokes[provoking_source] > 1
    assert (provokes[faces[shared]] > 0).all()


def assert_optimal(mesh: MeshWithNormals, layout) -> None:
    """Duplicates are exactly the triangles a maximum matching leaves without a corner."""
    best = maximum_matching_size(mesh.faces, len(mesh.positions))
    assert layout.vertex_count == len(np.unique(mesh.faces)) + len(mesh.faces) - best


# --- builtins --------------------------------------------------------------------------------

BUILTINS = {
    "icosphere-1": lambda: trimesh.creation.icosphere(subdivisions=1),
    "icosphere-4": lambda: trimesh.creation.icosphere(subdivisions=4),
    "uv_sphere": lambda: trimesh.creation.uv_sphere(count=[16, 16]),
    "torus": lambda: trimesh.creation.torus(major_radius=1.0, minor_radius=0.3),
    "box": lambda: trimesh.creation.box(),
    "cylinder": lambda: trimesh.creation.cylinder(radius=1.0, height=2.0, sections=24),
}


@pytest.mark.parametrize("name", sorted(BUILTINS))
def test_builtin_invariants_and_optimal_count(name):
    shape = BUILTINS[name]()
    mesh = make_prepared(shape.vertices, shape.faces, name)
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert_optimal(mesh, layout)


@pytest.mark.parametrize("name", ["icosphere-1", "icosphere-4", "torus", "box", "cylinder"])
def test_closed_builtins_reach_the_minimum(name):
    # On a closed triangle mesh every vertex has >= 3 triangles and every triangle 3 corners,
    # so any k vertices touch >= k triangles (Hall): all vertices can provoke, count = F.
    shape = BUILTINS[name]()
    assert shape.is_watertight
    layout = build_layout(make_prepared(shape.vertices, shape.faces, name))
    assert layout.vertex_count == max(len(shape.vertices), len(shape.faces))


def test_single_triangle():
    mesh = make_prepared([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert layout.vertex_count == 3
    np.testing.assert_array_equal(layout.face_normal[layout.indices[0, PROVOKING_CORNER]],
                                  [0, 0, 1])


def test_more_triangles_than_vertices_needs_duplicates():
    # Twelve triangles over the four vertices of a tetrahedron: only 4 can provoke in place.
    tetra = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    mesh = make_prepared(positions, np.tile(tetra, (3, 1)))
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert layout.vertex_count == 12  # 4 in place + 8 duplicates = F


def test_fan_uses_no_duplicates():
    # An open fan of k triangles around one centre: V = k + 2 > F, every rim vertex is free.
    k = 9
    angle = np.linspace(0, np.pi, k + 1)
    positions = np.vstack([[0, 0, 0], np.column_stack([np.cos(angle), np.sin(angle),
                                                       np.zeros(k + 1)])])
    faces = np.column_stack([np.zeros(k, int), np.arange(1, k + 1), np.arange(2, k + 2)])
    mesh = make_prepared(positions, faces)
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert layout.vertex_count == k + 2


def test_unused_vertices_are_dropped():
    positions = [[9, 9, 9], [0, 0, 0], [1, 0, 0], [7, 7, 7], [0, 1, 0]]
    mesh = make_prepared(positions, [[1, 2, 4]])
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert sorted(layout.source_vertex) == [1, 2, 4]


def test_zero_area_triangle_gets_a_finite_zero_normal():
    mesh = make_prepared([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 1, 3]])
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert np.isfinite(layout.face_normal).all()
    np.testing.assert_array_equal(layout.face_normal[layout.indices[0, PROVOKING_CORNER]], 0)


def test_deterministic():
    shape = trimesh.creation.icosphere(subdivisions=3)
    first = build_layout(make_prepared(shape.vertices, shape.faces))
    second = build_layout(make_prepared(shape.vertices.copy(), shape.faces.copy()))
    for name in ("position", "normal", "face_normal", "face_centroid", "indices",
                 "source_vertex"):
        np.testing.assert_array_equal(getattr(first, name), getattr(second, name), name)


def test_interleaved_follows_attributes():
    shape = trimesh.creation.icosphere(subdivisions=1)
    layout = build_layout(make_prepared(shape.vertices, shape.faces))
    packed = layout.interleaved()
    assert [name for name, _, _ in ATTRIBUTES] == [
        "in_position", "in_normal", "in_face_normal", "in_face_centroid", "in_color",
        "in_face_color"]
    # a mesh without colours has no colour attributes: it pays nothing for them
    assert layout.attributes == tuple(a for a in ATTRIBUTES if a[0] not in COLOR_ATTRIBUTES)
    widths = [width for _, width, _ in layout.attributes]
    assert packed.dtype == np.float32 and packed.flags.c_contiguous
    assert packed.shape == (layout.vertex_count, sum(widths))
    assert vertex_format(layout.attributes) == " ".join(f"{w}f" for w in widths)
    columns = np.split(packed, np.cumsum(widths)[:-1], axis=1)
    for column, array in zip(columns, (layout.position, layout.normal, layout.face_normal,
                                       layout.face_centroid), strict=True):
        np.testing.assert_array_equal(column, array)


def test_vertex_colours_follow_their_vertices_and_flat_gets_the_centroid_colour():
    shape = trimesh.creation.icosphere(subdivisions=1)
    mesh = make_prepared(shape.vertices, shape.faces)
    colors = np.random.default_rng(3).random((len(mesh.positions), 3))
    layout = build_layout(replace(mesh, colors=colors))
    assert layout.attributes == ATTRIBUTES
    np.testing.assert_array_equal(layout.color,
                                  colors[layout.source_vertex].astype(np.float32))
    provoking = layout.indices[:, PROVOKING_CORNER]
    centroid = colors[mesh.faces].mean(axis=1)  # the colour at the centroid: 1/3 each
    np.testing.assert_allclose(layout.face_color[provoking], centroid, rtol=1e-7, atol=0)
    others = np.setdiff1d(np.arange(layout.vertex_count), provoking)
    assert not layout.face_color[others].any()  # the face slot, as for the normal
    packed = layout.interleaved()
    assert packed.shape == (layout.vertex_count, 18)
    np.testing.assert_array_equal(packed[:, 12:15], layout.color)
    np.testing.assert_array_equal(packed[:, 15:18], layout.face_color)


@pytest.mark.parametrize("faces, message", [
    (np.zeros((0, 3), np.int64), "shape"),
    (np.array([[0, 1, 3]]), "out of range"),
    (np.array([[0, -1, 2]]), "out of range"),
])
def test_bad_faces_are_shadelab_errors(faces, message):
    positions = np.eye(3)
    source = MeshData(positions, faces, None, "bad.obj", 3, len(faces), 0)
    mesh = MeshWithNormals(positions, positions, faces, np.zeros(3), "area", 3, 0, False, source)
    with pytest.raises(ShadelabError, match=message) as info:
        build_layout(mesh)
    assert "bad.obj" in str(info.value)


# --- real meshes (../shared/meshes) ----------------------------------------------------------

CLOSED_REAL = ["bunny.off", "bunny.ply", "spot_triangulated.obj"]
OTHER_REAL = ["fandisk.obj", "cycloidal.ply", "teapot.obj", "suzanne.obj", "Spider_binary.stl"]


def load_real(shared_meshes, name):
    """(MeshWithNormals, watertight) welded by position across UV and normal seams, as
    with_normals welds (Spot is closed only once its UV seams are merged)."""
    shape = trimesh.load(shared_meshes / name, force="mesh")
    shape.merge_vertices(merge_tex=True, merge_norm=True)
    return make_prepared(shape.vertices, shape.faces, name), shape.is_watertight


@pytest.mark.parametrize("name", CLOSED_REAL + OTHER_REAL)
def test_real_mesh_invariants_and_optimal_count(shared_meshes, name):
    mesh, _ = load_real(shared_meshes, name)
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert_optimal(mesh, layout)


@pytest.mark.parametrize("name", CLOSED_REAL)
def test_real_mesh_meets_the_target(shared_meshes, name):
    mesh, watertight = load_real(shared_meshes, name)
    layout = build_layout(mesh)
    minimum = max(len(mesh.positions), len(mesh.faces))
    assert layout.vertex_count <= TARGET_RATIO * minimum
    if watertight:  # Hall's argument (test_closed_builtins_reach_the_minimum): exactly F
        assert layout.vertex_count == minimum


# --- through app.meshes: load_mesh -> with_normals (weld, normals, creases) -> layout ---------

def prepared_through_app(spec, **options) -> MeshWithNormals:
    from app.meshes import load_mesh, with_normals

    return with_normals(load_mesh(spec), **options)


APP_BUILTINS = ["builtin:icosphere", "builtin:torus", "builtin:cube", "builtin:uvsphere",
                "builtin:cylinder", "builtin:plane"]


@pytest.mark.parametrize("spec", APP_BUILTINS)
def test_app_builtins(spec):
    mesh = prepared_through_app(spec)
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert_optimal(mesh, layout)


@pytest.mark.parametrize("name", CLOSED_REAL + OTHER_REAL)
def test_app_prepared_real_meshes(shared_meshes, name):
    # Default normals and crease angle: crease splits add vertices with few triangles each,
    # so some duplicates are unavoidable; the count must still be the optimum.
    mesh = prepared_through_app(str(shared_meshes / name))
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert_optimal(mesh, layout)
    if name in CLOSED_REAL:
        assert layout.vertex_count <= TARGET_RATIO * max(len(mesh.positions), len(mesh.faces))


@pytest.mark.parametrize("name", ["bunny.off", "spot_triangulated.obj"])
def test_app_prepared_closed_without_creases_reach_the_minimum(shared_meshes, name):
    mesh = prepared_through_app(str(shared_meshes / name), crease_angle=180.0)
    assert mesh.watertight and mesh.crease_splits == 0
    layout = build_layout(mesh)
    assert layout.vertex_count == max(len(mesh.positions), len(mesh.faces))  # Hall, as above


# --- random meshes ---------------------------------------------------------------------------

@st.composite
def random_meshes(draw):
    """Random triangles over few or many vertices: heavy sharing, fans, F >> V, single faces."""
    vertex_count = draw(st.integers(3, 40))
    kind = draw(st.sampled_from(["any", "fan", "few_vertices"]))
    if kind == "fan":
        rim = draw(st.integers(2, vertex_count - 1))
        centre = draw(st.integers(0, vertex_count - 1))
        others = [v for v in range(vertex_count) if v != centre][:rim]
        faces = [[centre, others[i], others[i + 1]] for i in range(rim - 1)]
        faces += draw(st.lists(st.permutations(range(vertex_count)).map(lambda p: p[:3]),
                               max_size=5))
    else:
        if kind == "few_vertices":
            vertex_count = draw(st.integers(3, 6))
        triangle = st.lists(st.integers(0, vertex_count - 1), min_size=3, max_size=3,
                            unique=True)
        faces = draw(st.lists(triangle, min_size=1, max_size=80))
    positions = draw(hnp.arrays(np.float64, (vertex_count, 3),
                                elements=st.floats(-1e3, 1e3, allow_subnormal=False)))
    return make_prepared(positions, faces, "random")


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_meshes())
def test_random_meshes(mesh):
    layout = build_layout(mesh)
    check_invariants(mesh, layout)
    assert_optimal(mesh, layout)
    again = build_layout(mesh)
    np.testing.assert_array_equal(layout.indices, again.indices)
    np.testing.assert_array_equal(layout.source_vertex, again.source_vertex)
