"""Every shared mesh file loads correctly (counts from ../shared/meshes/SOURCES.md) or fails
with a clear error; bad files of every kind end as one ShadelabError naming the file."""

from __future__ import annotations

import importlib.util
import logging
import random
import struct
import time

import numpy as np
import pytest
import trimesh

from app.errors import ShadelabError
from app.meshes import load_mesh, with_normals
from app.meshes.normals import face_geometry
from app.meshes.topology import edge_pairs, weld_rows
from tests.paths import SHARED_MESHES

MESH_SUFFIXES = {".obj", ".ply", ".stl", ".off", ".glb", ".gltf", ".patches"}
HAS_DRACO = importlib.util.find_spec("DracoPy") is not None

# file: (triangles in the file, zero-area dropped, vertices after welding by position,
#        watertight once welded), from SOURCES.md ("closed after merge" counts as watertight)
EXPECTED = {
    "spot_triangulated.obj": (5856, 0, 2930, True),
    "bob_tri.obj": (10688, 0, 5344, True),
    "bunny.ply": (16301, 0, 8146, False),
    "bunny.off": (6966, 0, 3485, True),
    "teapot.obj": (6320, 0, 3241, False),
    "fandisk.obj": (5750, 0, 2877, True),
    "suzanne.obj": (968, 0, None, False),
    "quadknot.obj": (2880, 0, 1440, True),
    "Duck.glb": (4212, 0, 2108, True),
    "BoxInterleaved.glb": (12, 0, 8, True),
    "cube_no_normals.glb": (12, 0, 8, True),
    "BoxBadNormals.glb": (12, 0, 8, True),
    "Spider_ascii.stl": (1368, 56, 722, False),
    "Spider_binary.stl": (1368, 56, 722, False),
    "rear_case.stl": (18808, 0, 9404, True),
    "moon_utf8_name.stl": (116, 0, 60, True),
    "triangle_with_two_solids.stl": (2, 0, 6, False),
    "cycloidal.ply": (43368, 0, 21384, False),
    "fuze.ply": (1000, 0, 502, None),
    "negative_indices.obj": (12, 0, 8, True),
    "box.obj": (12, 0, 8, True),
    "two_objects.obj": (16, 0, 8, False),
    "groups.obj": (2308, 0, 1156, True),
    "polygonfaces.obj": (3, 0, 5, False),
    "jacked.obj": (12, 0, 8, True),
    "face_in_group_name_mid_file.obj": (2, 0, 5, False),
    "cube_with_vertexcolors.obj": (12, 0, 8, True),
    "nancolor.obj": (12, 0, 8, True),
    "concave_polygon.obj": (64, 0, 64, False),
    "box_UTF16BE.obj": (12, 0, 8, True),
    "comments.off": (12, 0, 8, True),
    "Cube_quads.off": (12, 0, 8, True),
    # Bezier patches, tessellated here (tests/meshes/test_bezier_patches.py checks the surface)
    "newell_teapot.patches": (32 * 12 * 12 * 2 - 8 * 12, 0, 4657, False),
}
# file: the clear error it must give instead
REFUSED = {}
if not HAS_DRACO:
    REFUSED["2CylinderEngine_draco.gltf"] = "KHR_draco_mesh_compression"
else:
    EXPECTED["2CylinderEngine_draco.gltf"] = (65311, None, None, None)


def shared(name: str):
    if not SHARED_MESHES.is_dir():
        pytest.skip(f"{SHARED_MESHES} is absent (a fresh clone has no ../shared/meshes)")
    return SHARED_MESHES / name


def total_area(positions, faces) -> float:
    return float(face_geometry(positions, faces)[1].sum()) / 2


def test_every_shared_mesh_file_has_an_expectation():
    shared("SOURCES.md")
    files = {p.name for p in SHARED_MESHES.iterdir() if p.suffix.lower() in MESH_SUFFIXES}
    assert files == set(EXPECTED) | set(REFUSED)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_shared_mesh_loads_with_the_documented_counts(name):
    path = shared(name)
    faces, dropped, welded, watertight = EXPECTED[name]
    mesh = load_mesh(str(path))
    assert mesh.file_faces == faces
    if dropped is not None:
        assert mesh.dropped_faces == dropped
        assert len(mesh.faces) == faces - dropped
    smoothed = with_normals(mesh)
    if welded is not None:
        assert smoothed.welded_vertices == welded
    if watertight is not None:
        assert smoothed.watertight == watertight
    assert np.isfinite(smoothed.normals).all()
    np.testing.assert_allclose(np.linalg.norm(smoothed.normals, axis=1), 1.0, rtol=1e-12)


@pytest.mark.parametrize("name", sorted(set(EXPECTED) - {"concave_polygon.obj",
                                                        "2CylinderEngine_draco.gltf",
                                                        "newell_teapot.patches"}))
def test_shared_mesh_area_and_bounds_agree_with_trimesh_own_merge(name):
    """trimesh's own scene flattening (node transforms and all) as a second route to the
    same surface; its fan is right for every polygon in these files but the concave one."""
    path = shared(name)
    mesh = load_mesh(str(path))
    theirs = trimesh.load(str(path), force="mesh", process=False)
    # areas: float64 sums over <= 43k triangles, relative error far below 1e-9
    assert total_area(mesh.positions, mesh.faces) == pytest.approx(theirs.area, rel=1e-9)
    np.testing.assert_allclose([mesh.positions.min(axis=0), mesh.positions.max(axis=0)],
                               theirs.bounds, rtol=1e-12, atol=1e-12)


def test_concave_polygon_gets_its_true_area_not_trimesh_fan():
    mesh = load_mesh(str(shared("concave_polygon.obj")))
    # SOURCES.md: true area 0.2455, naive fan 3.22; the polygon is planar (x = -1.146), so
    # its exact area is the Newell area of its outline, computed here from the file itself
    text = shared("concave_polygon.obj").read_text()
    vertices = np.array([line.split()[1:4] for line in text.splitlines()
                         if line.startswith("v ")], float)
    outline = [int(t.split("/")[0]) - 1 for t in
               next(line for line in text.splitlines() if line.startswith("f ")).split()[1:]]
    corners = vertices[outline]
    newell = np.linalg.norm(np.cross(corners, np.roll(corners, -1, axis=0)).sum(axis=0)) / 2
    assert total_area(mesh.positions, mesh.faces) == pytest.approx(newell, rel=1e-12)
    assert newell == pytest.approx(0.2455, abs=5e-5)


def test_ascii_and_binary_spider_are_the_same_mesh():
    ascii_mesh = load_mesh(str(shared("Spider_ascii.stl")))
    binary_mesh = load_mesh(str(shared("Spider_binary.stl")))
    np.testing.assert_array_equal(ascii_mesh.faces, binary_mesh.faces)
    # ASCII decimals against binary float32: equal to float32 precision
    np.testing.assert_allclose(ascii_mesh.positions, binary_mesh.positions, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("name, over_30", [("fandisk.obj", 480), ("rear_case.stl", 2748),
                                           ("cycloidal.ply", 17838)])
def test_crease_edge_counts_match_sources(name, over_30):
    """SOURCES.md counts the edges whose dihedral angle exceeds 30 degrees."""
    mesh = load_mesh(str(shared(name)))
    group, first = weld_rows(mesh.positions)
    faces = group[mesh.faces]
    normals = face_geometry(mesh.positions[first], faces)[0]
    a, b, _ = edge_pairs(faces, len(first))
    cosine = np.einsum("ij,ij->i", normals[a // 3], normals[b // 3])
    assert int((cosine < np.cos(np.radians(30))).sum()) == over_30
    splits = with_normals(mesh, normals="angle").crease_splits
    assert splits > 0


def test_box_bad_normals_recomputed_so_the_box_stays_a_box():
    smoothed = with_normals(load_mesh(str(shared("BoxBadNormals.glb"))))
    assert any("file normals are zero-length" in w for w in smoothed.warnings)
    p = smoothed.positions[smoothed.faces]
    face_normals = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    face_normals /= np.linalg.norm(face_normals, axis=1, keepdims=True)
    np.testing.assert_allclose(smoothed.normals[smoothed.faces],
                               np.repeat(face_normals[:, None], 3, axis=1), atol=1e-6)


def test_file_normals_are_adopted_where_valid():
    smoothed = with_normals(load_mesh(str(shared("fandisk.obj"))))
    assert smoothed.normal_source == "file" and smoothed.crease_splits == 0
    computed = with_normals(load_mesh(str(shared("fandisk.obj"))), normals="angle")
    assert computed.normal_source == "angle" and computed.crease_splits > 0


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_shared_files_that_cannot_load_say_why(name):
    path = shared(name)
    with pytest.raises(ShadelabError, match=REFUSED[name]) as caught:
        load_mesh(str(path))
    assert str(caught.value).startswith(f"{path}: ")
    if "draco" in name:
        assert "DracoPy" in str(caught.value)


def test_trimesh_log_stays_off_the_terminal(capfd, caplog):
    caplog.set_level(logging.DEBUG)
    with pytest.raises(ShadelabError):
        load_mesh(str(shared("2CylinderEngine_draco.gltf")))  # trimesh logs 34 warnings here
    load_mesh(str(shared("fuze.ply")))
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert not [r for r in caplog.records if r.name.startswith("trimesh")]


# --- bad files written here ---------------------------------------------------------------

def write(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return str(path)


def binary_stl(facets: int, declared: int | None = None) -> bytes:
    triangles = np.zeros(facets, dtype=[("n", "<3f4"), ("v", "<9f4"), ("a", "<u2")])
    triangles["v"] = [0, 0, 0, 1, 0, 0, 0, 1, 0]
    return b"solid but binary".ljust(80, b" ") + struct.pack("<I", declared or facets) \
        + triangles.tobytes()


PLY_HEADER = ("ply\nformat {fmt} 1.0\nelement vertex {v}\nproperty float x\nproperty float y\n"
              "property float z\nelement face {f}\nproperty list uchar int vertex_indices\n"
              "end_header\n")


@pytest.mark.parametrize("name, data, message", [
    ("garbage.obj", bytes(range(256)) * 8, "has no faces"),
    ("garbage.stl", bytes(range(256)) * 8, "binary STL header declares"),
    ("garbage.ply", bytes(range(256)) * 8, "not a PLY file"),
    ("garbage.off", bytes(range(256)) * 8, "OFF header"),
    ("garbage.glb", b"glTF" + bytes(range(200)), "not a readable GLB file"),
    ("garbage.gltf", b"{ not json", "not a readable GLTF file"),
    ("lost_buffer.gltf", '{"asset": {"version": "2.0"}, "buffers": [{"uri": "gone.bin", '
     '"byteLength": 36}], "bufferViews": [{"buffer": 0, "byteLength": 36}], "accessors": '
     '[{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}], "meshes": '
     '[{"primitives": [{"attributes": {"POSITION": 0}}]}]}',
     "refers to a file that is not there: gone.bin"),
    ("truncated.stl", binary_stl(10)[:-7], "declares 10 facets"),
    ("billion.stl", binary_stl(2, declared=10**9), "declares 1000000000 facets"),
    ("billion.ply", PLY_HEADER.format(fmt="binary_little_endian", v=3, f=10**9)
     + "\0" * 60, "declares elements needing at least"),
    ("billion_ascii.ply", PLY_HEADER.format(fmt="ascii", v=3, f=10**9)
     + "0 0 0\n" * 3 + "3 0 1 2\n", "declares elements needing"),
    ("billion.off", "OFF\n3 1000000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "declares 3 vertices"),
    ("short.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n", "truncated"),
    ("points.ply", PLY_HEADER.format(fmt="ascii", v=3, f=0) + "0 0 0\n1 0 0\n0 1 0\n",
     "no faces"),
    ("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"),
    ("points.off", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "no faces"),
    ("flat.obj", "v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n", "zero area"),
    ("nan.obj", "v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "1 of 3 vertices have non-finite"),
    ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
     "line 4: a face refers to vertex 9, but the file has 3 vertices"),
    ("range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", "outside 0..2"),
    ("star.obj", "v 1 0 0\nv -0.809 0.588 0\nv 0.309 -0.951 0\nv 0.309 0.951 0\n"
     "v -0.809 -0.588 0\nf 1 2 3 4 5\n", "line 6: polygon is self-intersecting"),
    ("empty.obj", "  \n", "is empty"),
    ("model.zip", b"PK\x03\x04" + bytes(40), "is an archive"),
    ("model.patches", "1\n1,2,3\n", "declares 1 patches, more than 8 bytes hold"),
    ("model.mesh3d", "1\n", "'.mesh3d' is not a mesh format shadelab reads"),
    ("noext", "v 0 0 0\n", "a file without an extension"),
    ("cloud.xyz", "0 0 0\n1 0 0\n", "hold points or 2D lines, not faces"),
])
def test_bad_files_raise_one_error_naming_the_file(tmp_path, name, data, message):
    path = write(tmp_path, name, data)
    start = time.perf_counter()
    with pytest.raises(ShadelabError, match=message) as caught:
        load_mesh(path)
    assert str(caught.value).startswith(f"{path}: ")
    assert "\n" not in str(caught.value)
    assert time.perf_counter() - start < 5


def test_missing_files_and_directories(tmp_path):
    with pytest.raises(ShadelabError, match="no such file"):
        load_mesh(str(tmp_path / "absent.obj"))
    with pytest.raises(ShadelabError, match="is a directory"):
        load_mesh(str(tmp_path))


def test_an_unreadable_file(tmp_path, monkeypatch):
    """(Through the OS where possible; root reads anything, so the error is also simulated.)"""
    path = write(tmp_path, "locked.obj", "v 0 0 0\n")
    (tmp_path / "locked.obj").chmod(0)
    import os

    real_open = os.open

    def denied(name, *args, **kwargs):
        if str(name) == str(path):
            raise PermissionError(13, "Permission denied", str(name))
        return real_open(name, *args, **kwargs)

    monkeypatch.setattr(os, "open", denied)
    with pytest.raises(ShadelabError, match="permission denied") as caught:
        load_mesh(path)
    assert str(caught.value).startswith(f"{path}: ")


SQUARE_OUTLINE = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"  # an L: area 3


@pytest.mark.parametrize("name, text", [
    ("mixed.obj", SQUARE_OUTLINE + "v 5 5 0\nv 6 5 0\nv 5 6 0\nf 7 8 9\nf 1 2 3 4 5 6\n"),
    ("uniform.obj", SQUARE_OUTLINE + "f 1 2 3 4 5 6\n"),
    ("concave.off", "OFF\n9 2 0\n" + SQUARE_OUTLINE.replace("v ", "")
     + "5 5 0\n6 5 0\n5 6 0\n3 6 7 8\n6 0 1 2 3 4 5\n"),
    ("concave.ply", PLY_HEADER.format(fmt="ascii", v=9, f=2)
     + SQUARE_OUTLINE.replace("v ", "") + "5 5 0\n6 5 0\n5 6 0\n3 6 7 8\n6 0 1 2 3 4 5\n"),
    ("quads.ply", PLY_HEADER.format(fmt="ascii", v=9, f=2)
     + "0 0 0\n2 0 0\n0.5 0.5 0\n0 2 0\n5 5 0\n6 5 0\n6 6 0\n5 6 0\n9 9 9\n"
     + "4 1 2 3 0\n4 4 5 6 7\n"),  # the first quad is concave at its corner 1 (vertex 2)
])
def test_concave_polygons_in_every_polygon_format_keep_their_area(tmp_path, name, text):
    mesh = load_mesh(write(tmp_path, name, text))
    # the L has area 3 and the extra triangle 0.5; the dart quad has area 1, the square 1
    expected = {"mixed.obj": 3.5, "uniform.obj": 3.0, "concave.off": 3.5, "concave.ply": 3.5,
                "quads.ply": 2.0}[name]
    assert total_area(mesh.positions, mesh.faces) == pytest.approx(expected, rel=1e-12)


def test_obj_relative_indices_count_back_from_where_they_are(tmp_path):
    """`f -3 -2 -1` means the three latest vertices *at that line*; trimesh counts from the
    end of the file, which is wrong when more vertices follow."""
    text = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
            "v 0 0 5\nv 3 0 5\nv 0 3 5\nf -3 -2 -1\n")
    mesh = load_mesh(write(tmp_path, "relative.obj", text))
    np.testing.assert_array_equal(mesh.faces, [[0, 1, 2], [3, 4, 5]])
    assert total_area(mesh.positions, mesh.faces) == pytest.approx(0.5 + 4.5)


def test_gltf_node_transforms_are_applied_and_mirroring_keeps_faces_outward(tmp_path):
    box = trimesh.creation.box()
    scene = trimesh.Scene()
    scene.add_geometry(box, node_name="plain", transform=np.eye(4))
    moved = trimesh.transformations.translation_matrix([10, 0, 0]) @ np.diag([2, 2, 2, 1.0])
    scene.add_geometry(box, node_name="moved", transform=moved)
    scene.add_geometry(box, node_name="mirrored", transform=np.diag([-1, 1, 1, 1.0])
                       @ trimesh.transformations.translation_matrix([5, 0, 0]))
    path = tmp_path / "three.glb"
    path.write_bytes(scene.export(file_type="glb"))
    mesh = load_mesh(str(path))
    assert len(mesh.faces) == 36
    assert total_area(mesh.positions, mesh.faces) == pytest.approx(6 + 24 + 6, rel=1e-9)
    np.testing.assert_allclose(mesh.positions.min(axis=0), [-5.5, -1, -1])
    np.testing.assert_allclose(mesh.positions.max(axis=0), [11, 1, 1])
    smoothed = with_normals(mesh, normals="angle")
    # every normal points away from its own box's centre, mirrored box included
    centres = np.array([[0, 0, 0], [10, 0, 0], [-5, 0, 0]])
    corner = smoothed.positions[smoothed.faces] + smoothed.center
    part = np.argmin(np.linalg.norm(corner.mean(axis=1)[:, None] - centres, axis=2), axis=1)
    outward = corner - centres[part][:, None]
    assert (np.einsum("fcj,fcj->fc", smoothed.normals[smoothed.faces], outward) > 0).all()


def test_corrupted_shared_files_end_in_a_mesh_or_a_clear_error(tmp_path):
    """A small seeded sample of what the fuzz suite does at scale: truncations and flips."""
    rng = random.Random(1234)
    names = ["bunny.off", "fuze.ply", "Spider_binary.stl", "box.obj", "Duck.glb",
             "cube_no_normals.glb", "moon_utf8_name.stl"]
    for name in names:
        data = shared(name).read_bytes()
        for trial in range(6):
            corrupt = bytearray(data[:rng.randrange(1, len(data))] if trial % 2 else data)
            for _ in range(rng.choice([1, 8])):
                corrupt[rng.randrange(len(corrupt))] = rng.randrange(256)
            path = write(tmp_path, name, bytes(corrupt))
            start = time.perf_counter()
            try:
                smoothed = with_normals(load_mesh(path))
                assert np.isfinite(smoothed.positions).all()
                assert np.isfinite(smoothed.normals).all()
            except ShadelabError as exc:
                assert str(exc).startswith(f"{path}: ") and "\n" not in str(exc)
            assert time.perf_counter() - start < 5, (name, trial)
