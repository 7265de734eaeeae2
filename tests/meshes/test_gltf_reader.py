"""glTF 2.0 reading: topologies, URIs, GLB, accessors, nodes and part names, each on a file
the test writes (tests/meshes/gltf_builder.py), checked by face count and area."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from app.errors import ShadelabError
from app.meshes import load_mesh
from app.meshes.files import read_mesh_file
from tests.meshes.gltf_builder import GltfBuilder, triangle_area

STRIP, FAN, LINES, POINTS = 5, 6, 1, 0


def strip_of_squares(n: int) -> np.ndarray:
    """2(n+1) vertices zig-zagging along x: as a strip, 2n triangles covering n unit squares,
    every one counter-clockwise seen from +z."""
    return np.array([(x, y, 0.0) for x in range(n + 1) for y in (1.0, 0.0)])


def hexagon_fan() -> np.ndarray:
    """A centre and a closed counter-clockwise ring of radius 1: 6 fan triangles."""
    ring = [(math.cos(a), math.sin(a), 0.0) for a in np.linspace(0, 2 * math.pi, 7)]
    return np.array([(0.0, 0.0, 0.0), *ring])


HEXAGON_AREA = 3 * math.sqrt(3) / 2


def face_normals_z(mesh) -> np.ndarray:
    p = mesh.positions[mesh.faces]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])[:, 2]


def single(tmp_path, primitive_of, name="model.gltf", **write):
    builder = GltfBuilder()
    builder.node(builder.mesh(primitive_of(builder)))
    return str(builder.write_gltf(tmp_path / name, **write))


# --- topologies ----------------------------------------------------------------------------

@pytest.mark.parametrize("indexed", [False, True])
def test_triangle_strip_alternates_its_winding(tmp_path, indexed):
    positions = strip_of_squares(5)
    indices = np.arange(len(positions)) if indexed else None
    mesh = load_mesh(single(tmp_path, lambda b: b.primitive(positions, indices, mode=STRIP)))
    assert mesh.file_faces == 10 and mesh.dropped_faces == 0
    assert triangle_area(mesh.positions, mesh.faces) == pytest.approx(5.0, rel=1e-12)
    assert (face_normals_z(mesh) > 0).all()  # all facing +z: the winding alternated


@pytest.mark.parametrize("indexed", [False, True])
def test_triangle_fan_turns_around_its_first_vertex(tmp_path, indexed):
    positions = hexagon_fan()
    indices = np.arange(len(positions)) if indexed else None
    mesh = load_mesh(single(tmp_path, lambda b: b.primitive(positions, indices, mode=FAN)))
    assert mesh.file_faces == 6
    assert triangle_area(mesh.positions, mesh.faces) == pytest.approx(HEXAGON_AREA, rel=1e-6)
    assert (face_normals_z(mesh) > 0).all()


def test_strip_joins_are_zero_area_triangles_dropped_and_counted(tmp_path):
    # two strips of one square each, joined by repeating the last and the first index
    positions = np.vstack([strip_of_squares(1), strip_of_squares(1) + [5, 0, 0]])
    indices = [0, 1, 2, 3, 3, 4, 4, 5, 6, 7]
    mesh = load_mesh(single(tmp_path, lambda b: b.primitive(positions, indices, mode=STRIP)))
    assert mesh.file_faces == 8 and mesh.dropped_faces == 4  # 4 joins, 4 real triangles
    assert triangle_area(mesh.positions, mesh.faces) == pytest.approx(2.0)
    assert (face_normals_z(mesh) > 0).all()


def test_points_and_lines_are_skipped_and_counted(tmp_path):
    builder = GltfBuilder()
    square = strip_of_squares(1)
    builder.node(builder.mesh(builder.primitive(square, [0, 1, 2, 2, 1, 3]),
                              builder.primitive(square, mode=LINES),
                              builder.primitive(square, mode=POINTS),
                              builder.primitive(square, mode=LINES)))
    mesh = load_mesh(str(builder.write_gltf(tmp_path / "mixed.gltf")))
    assert mesh.file_faces == 2
    assert "skipped 3 primitives without faces (2 LINES, 1 POINTS)" in mesh.warnings


def test_a_file_of_lines_only_says_so(tmp_path):
    path = single(tmp_path, lambda b: b.primitive(strip_of_squares(1), mode=LINES))
    with pytest.raises(ShadelabError, match=r"has no faces to draw: it has only 1 primitive "
                                            r"without faces \(1 LINES\)"):
        load_mesh(path)


def test_triangles_whose_index_count_is_not_a_multiple_of_three(tmp_path):
    path = single(tmp_path, lambda b: b.primitive(strip_of_squares(1), [0, 1, 2, 2, 1]))
    mesh = load_mesh(path)
    assert mesh.file_faces == 1
    assert any("5 indices are not a multiple of 3: the last 2 ignored" in w
               for w in mesh.warnings)


# --- URIs, GLB -----------------------------------------------------------------------------

def square_builder() -> GltfBuilder:
    builder = GltfBuilder()
    builder.node(builder.mesh(builder.primitive(strip_of_squares(3), mode=STRIP)))
    return builder


@pytest.mark.parametrize("uri, file_name", [
    ("Unicode%20%E2%9D%A4%E2%99%BB%20Binary.bin", "Unicode ❤♻ Binary.bin"),  # all encoded
    ("Unicode%20❤♻ Binary.bin", "Unicode ❤♻ Binary.bin"),  # as glTF-Transform's test file
    ("sub%2Fdir/a%25b.bin", "sub/dir/a%b.bin"),  # an encoded slash and an encoded percent
    ("100%.bin", "100%.bin"),  # not a valid escape: a literal '%', as some exporters write
])
def test_buffer_uris_are_percent_decoded(tmp_path, uri, file_name):
    (tmp_path / file_name).parent.mkdir(parents=True, exist_ok=True)
    path = square_builder().write_gltf(tmp_path / "model.gltf", uri=uri, file_name=file_name)
    mesh = load_mesh(str(path))
    assert mesh.file_faces == 6
    assert triangle_area(mesh.positions, mesh.faces) == pytest.approx(3.0)


def test_data_uri_buffers_and_glb_give_the_same_mesh(tmp_path):
    builder = square_builder()
    embedded = load_mesh(str(builder.write_embedded(tmp_path / "embedded.gltf")))
    binary = load_mesh(str(builder.write_glb(tmp_path / "binary.glb")))
    separate = load_mesh(str(builder.write_gltf(tmp_path / "separate.gltf")))
    for mesh in (embedded, binary):
        np.testing.assert_array_equal(mesh.positions, separate.positions)
        np.testing.assert_array_equal(mesh.faces, separate.faces)
    assert separate.file_faces == 6


def test_a_missing_buffer_file_is_named(tmp_path):
    path = square_builder().write_gltf(tmp_path / "model.gltf", uri="Lost%20Buffer.bin",
                                       file_name="elsewhere.bin")
    with pytest.raises(ShadelabError, match="refers to a file that is not there: Lost Buffer.bin"):
        load_mesh(str(path))


def test_a_buffer_by_url_is_refused(tmp_path):
    path = square_builder().write_gltf(tmp_path / "model.gltf", uri="https://example.org/b.bin",
                                       file_name="b.bin")
    with pytest.raises(ShadelabError, match="refers to its data by URL"):
        load_mesh(str(path))


def test_gltf_1_is_refused_naming_the_version(tmp_path):
    path = tmp_path / "old.gltf"
    path.write_text(json.dumps({"asset": {"version": "1.0"}, "meshes": {"box": {}}}))
    with pytest.raises(ShadelabError, match="is a glTF 1.0 file; shadelab reads glTF 2.0"):
        load_mesh(str(path))


# --- accessors -----------------------------------------------------------------------------

def test_interleaved_attributes_are_read_with_their_byte_stride(tmp_path):
    positions = strip_of_squares(2)
    normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    builder = GltfBuilder()
    position, normal = builder.interleaved(positions, normals)
    builder.node(builder.mesh({"attributes": {"POSITION": position, "NORMAL": normal},
                               "mode": STRIP}))
    mesh = load_mesh(str(builder.write_glb(tmp_path / "interleaved.glb")))
    np.testing.assert_array_equal(mesh.positions, positions)
    np.testing.assert_array_equal(mesh.normals, normals)


def test_a_padded_byte_stride_skips_the_padding(tmp_path):
    positions = strip_of_squares(2)
    path = single(tmp_path, lambda b: {"attributes": {"POSITION": b.accessor(positions,
                                                                             stride=16)},
                                       "mode": STRIP})
    np.testing.assert_array_equal(load_mesh(path).positions, positions)


def test_quantized_positions_and_normals(tmp_path):
    """KHR_mesh_quantization: int16 normalized positions undone by the node's scale, int8
    normalized normals; unsigned bytes as plain integers."""
    positions = strip_of_squares(2) / 2  # inside [-1, 1]
    quantized = np.round(positions * 32767).astype(np.int16)
    normals = np.tile(np.array([0, 0, 127], np.int8), (len(positions), 1))
    builder = GltfBuilder()
    builder.node(builder.mesh({"attributes": {
        "POSITION": builder.accessor(quantized, "int16", normalized=True),
        "NORMAL": builder.accessor(normals, "int8", normalized=True)}, "mode": STRIP}),
        scale=[2.0, 2.0, 2.0])
    builder.node(builder.mesh({"attributes": {
        "POSITION": builder.accessor(strip_of_squares(2), "uint8")}, "mode": STRIP}),
        translation=[10.0, 0.0, 0.0])
    raw = read_mesh_file(str(builder.write_glb(tmp_path / "quantized.glb")))
    np.testing.assert_allclose(raw.parts[0].positions, positions * 2, atol=2 / 32767)
    np.testing.assert_array_equal(raw.parts[0].normals[:, 2], 0.5)  # 127/127 through scale 2
    np.testing.assert_array_equal(raw.parts[1].positions, strip_of_squares(2) + [10, 0, 0])


def test_sparse_accessors_replace_elements_of_their_base(tmp_path):
    positions = strip_of_squares(2)
    builder = GltfBuilder()
    base = builder.accessor(positions)
    lifted = builder.sparse(base, len(positions), 3, [1, 4], [[0, 0, 7], [2, 1, 9]])
    zeros = builder.sparse(None, 3, 3, [1, 2], [[1, 0, 0], [0, 1, 0]])
    builder.node(builder.mesh({"attributes": {"POSITION": lifted}, "mode": STRIP},
                              {"attributes": {"POSITION": zeros}}))
    raw = read_mesh_file(str(builder.write_gltf(tmp_path / "sparse.gltf")))
    expected = positions.copy()
    expected[[1, 4]] = [[0, 0, 7], [2, 1, 9]]
    np.testing.assert_array_equal(raw.parts[0].positions, expected)
    np.testing.assert_array_equal(raw.parts[1].positions, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])


@pytest.mark.parametrize("change, message", [
    (lambda d: d["accessors"][0].update(count=1000), "accessor 0 needs 12000 bytes of "
                                                     "bufferView 0, which has 96"),
    (lambda d: d["accessors"][0].update(componentType=5124), "componentType 5124 is not"),
    (lambda d: d["accessors"][0].update(type="MAT4"), "type 'MAT4' where VEC3 is needed"),
    (lambda d: d["bufferViews"][0].update(byteLength=10 ** 30),
     "bufferView 0 .byteOffset 0, byteLength 10000000000000000"),
    (lambda d: d["meshes"][0]["primitives"][0].update(indices=7),
     "mesh 0 primitive 0: indices is 7, outside 0..0"),
    (lambda d: d["meshes"][0]["primitives"][0].update(mode="strip"), "mode must be a whole"),
    (lambda d: d["nodes"][0].update(mesh=3), "node 0: mesh is 3, outside 0..0"),
    (lambda d: d["nodes"][0].update(rotation=[0, 0, 0, 0]), "rotation is the zero quaternion"),
    (lambda d: d["nodes"][0].update(matrix=[1] * 15), "matrix must be an array of 16 numbers"),
    (lambda d: d.update(scene=4), "scene is 4, outside 0..0"),
    (lambda d: d.update(meshes={"a": 1}), "is a glTF 1.0 file"),
    (lambda d: d["accessors"][0].update(sparse={"count": 1, "indices": {
        "bufferView": 0, "byteOffset": 4, "componentType": 5125}, "values": {"bufferView": 0}}),
     "sparse: index 1065353216 is beyond the accessor's 8 elements"),
])
def test_malformed_documents_are_named_precisely(tmp_path, change, message):
    document = square_builder()
    path = document.write_gltf(tmp_path / "model.gltf")
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data))
    with pytest.raises(ShadelabError, match=message.replace("(", r"\(").replace(")", r"\)")) \
            as caught:
        load_mesh(str(path))
    assert str(caught.value).startswith(f"{path}: ") and "\n" not in str(caught.value)


def test_an_index_beyond_the_vertices_is_named(tmp_path):
    path = single(tmp_path, lambda b: b.primitive(strip_of_squares(1), [0, 1, 9]))
    with pytest.raises(ShadelabError, match="mesh 0 primitive 0: index 9 is out of range "
                                            r"\(its POSITION has 4 vertices\)"):
        load_mesh(path)


# --- nodes, instances and part names ---------------------------------------------------------

def rotation_z(degrees: float) -> list[float]:
    half = math.radians(degrees) / 2
    return [0.0, 0.0, math.sin(half), math.cos(half)]


def test_translation_rotation_scale_and_matrix_compose_as_t_r_s(tmp_path):
    builder = GltfBuilder()
    mesh = builder.mesh(builder.primitive([[1.0, 0, 0], [0, 1, 0], [0, 0, 1]]), name="tri")
    builder.node(mesh, translation=[1, 2, 3], rotation=rotation_z(90), scale=[2, 3, 4],
                 name="trs")
    matrix = np.eye(4)
    matrix[:3, 3] = [5, 0, 0]
    builder.node(mesh, matrix=matrix.T.reshape(-1).tolist(), name="moved")
    raw = read_mesh_file(str(builder.write_gltf(tmp_path / "trs.gltf")))
    # S then R (x -> y, y -> -x) then T
    np.testing.assert_allclose(raw.parts[0].positions,
                               [[1, 4, 3], [-2, 2, 3], [1, 2, 7]], atol=1e-12)
    np.testing.assert_allclose(raw.parts[1].positions, [[6, 0, 0], [5, 1, 0], [5, 0, 1]])
    assert [part.name for part in raw.parts] == ["trs/tri", "moved/tri"]


def test_instances_and_primitives_become_named_parts(tmp_path):
    builder = GltfBuilder()
    square = strip_of_squares(1)
    red, blue = builder.material(name="red"), builder.material(name="blue")
    two = builder.mesh(builder.primitive(square, mode=STRIP, material=red),
                       builder.primitive(square + [0, 0, 1], mode=STRIP, material=blue),
                       name="pair")
    unnamed = builder.mesh(builder.primitive(square, mode=STRIP))
    child = builder.node(unnamed, root=False, translation=[0, 5, 0])
    builder.node(two, children=[child], name="left")
    builder.node(two, name="dup", translation=[3, 0, 0])
    builder.node(two, name="dup", translation=[6, 0, 0])
    raw = read_mesh_file(str(builder.write_glb(tmp_path / "parts.glb")))
    assert [part.name for part in raw.parts] == [
        "left/pair.0", "left/pair.1", "node#0/mesh#1", "dup#2/pair.0", "dup#2/pair.1",
        "dup#3/pair.0", "dup#3/pair.1"]
    assert [part.material and part.material.name for part in raw.parts] == [
        "red", "blue", None, "red", "blue", "red", "blue"]
    np.testing.assert_allclose(raw.parts[2].positions, square + [0, 5, 0])
    np.testing.assert_allclose(raw.parts[6].positions, square + [6, 0, 1])
    assert len(raw.faces) == 14  # the merged mesh: 7 parts of 2 triangles


def test_a_mirroring_node_keeps_faces_counter_clockwise_from_outside(tmp_path):
    builder = GltfBuilder()
    builder.node(builder.mesh(builder.primitive(strip_of_squares(2), mode=STRIP)),
                 scale=[1, 1, -1])
    mesh = load_mesh(str(builder.write_gltf(tmp_path / "mirror.gltf")))
    assert (face_normals_z(mesh) < 0).all()  # mirrored in z, and still facing its outside


def test_meshes_without_nodes_are_drawn_once_at_the_origin(tmp_path):
    builder = square_builder()
    builder.json["nodes"].clear()
    builder.json["scenes"] = []
    del builder.json["scene"]
    raw = read_mesh_file(str(builder.write_gltf(tmp_path / "bare.gltf")))
    assert [part.name for part in raw.parts] == ["mesh#0"]
    assert any("no node places the file's 1 meshes" in w for w in raw.warnings)


def test_morph_targets_take_their_default_weights(tmp_path):
    positions = strip_of_squares(1)
    builder = GltfBuilder()
    lift = builder.accessor(np.tile([0.0, 0.0, 1.0], (4, 1)))
    primitive = builder.primitive(positions, mode=STRIP)
    primitive["targets"] = [{"POSITION": lift}]
    mesh = builder.mesh(primitive, weights=[0.5])
    builder.node(mesh)
    builder.node(mesh, weights=[2.0], translation=[5, 0, 0])
    raw = read_mesh_file(str(builder.write_gltf(tmp_path / "morph.gltf")))
    np.testing.assert_allclose(raw.parts[0].positions[:, 2], 0.5)
    np.testing.assert_allclose(raw.parts[1].positions[:, 2], 2.0)


@pytest.mark.parametrize("children, message", [
    ({0: [1], 1: [0]}, "has a cycle through node"),
    ({0: [0]}, "node 0 lists itself as its child"),
    ({0: [2], 1: [2]}, "node 2 is a child of both node 0 and node 1"),
])
def test_node_graphs_that_are_not_trees_are_refused(tmp_path, children, message):
    builder = square_builder()
    for _ in range(2):
        builder.node(0, root=False)
    for parent, kids in children.items():
        builder.json["nodes"][parent]["children"] = kids
    with pytest.raises(ShadelabError, match=message):
        load_mesh(str(builder.write_gltf(tmp_path / "graph.gltf")))


def test_a_child_listed_as_a_scene_root_is_drawn_once(tmp_path):
    builder = square_builder()
    child = builder.node(0, root=True, translation=[0, 0, 5])
    builder.json["nodes"][0]["children"] = [child]
    raw = read_mesh_file(str(builder.write_gltf(tmp_path / "twice.gltf")))
    assert len(raw.parts) == 2
    assert any("lists 1 nodes as roots that are children" in w for w in raw.warnings)


def test_gpu_instancing_is_said_to_be_unread(tmp_path):
    builder = square_builder()
    builder.json["nodes"][0]["extensions"] = {"EXT_mesh_gpu_instancing": {"attributes": {}}}
    raw = read_mesh_file(str(builder.write_gltf(tmp_path / "instanced.gltf")))
    assert "EXT_mesh_gpu_instancing is not read: 1 instanced meshes are drawn once each, at " \
           "their node" in raw.warnings
