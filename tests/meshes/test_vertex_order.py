"""A file's vertices renumbered in the order its faces first use them (app/meshes/vertex_order.py):
the compiled pass is the NumPy code's numbering exactly; only the numbering changes (every
face keeps its corners' positions, normals and colours, in order); any numbering of the same
faces gives the same prepared mesh; and what validation must refuse is left for it."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

import app.native.kernels as kernels
from app.errors import ShadelabError
from app.meshes import load_mesh, with_normals
from app.meshes.load import read_mesh_parts
from app.meshes.parts import RawMesh, RawPart
from app.meshes.vertex_order import first_use_order, in_first_use_order
from app.shading import CLASSIC

NEVER = 1 << 62  # MIN_FACES that keeps every mesh on the NumPy code


@pytest.fixture(params=["numpy", "compiled"])
def code(request, monkeypatch):
    """Each test once on the NumPy code and once on the compiled pass (where it is built)."""
    if request.param == "compiled":
        if kernels.loaded() is None:
            pytest.skip("the compiled passes are not available here (no C compiler?)")
        monkeypatch.setattr(kernels, "MIN_FACES", 0)
    else:
        monkeypatch.setattr(kernels, "MIN_FACES", NEVER)
    return request.param


def _sphere(subdivisions=3, seed=0):
    """An ico-sphere with its vertices numbered at random, and two unused vertices."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    rng = np.random.default_rng(seed)
    count = len(sphere.vertices) + 2
    number = rng.permutation(count)  # the file's number of each vertex (the last two unused)
    positions = np.empty((count, 3))
    positions[number[:len(sphere.vertices)]] = sphere.vertices
    positions[number[len(sphere.vertices):]] = [[5.0, 5.0, 5.0], [6.0, 6.0, 6.0]]
    return positions, number[sphere.faces]


def _expected_order(faces, vertex_count):
    """First uses by a plain loop over the corners, then the unused in their order."""
    order, seen = [], set()
    for vertex in np.asarray(faces).ravel().tolist():
        if vertex not in seen:
            seen.add(vertex)
            order.append(vertex)
    return order + [v for v in range(vertex_count) if v not in seen]


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("dtype", [np.int32, np.int64, np.uint32])
def test_the_order_is_each_vertex_s_first_use(code, seed, dtype):
    positions, faces = _sphere(2, seed)
    order, renumbered = first_use_order(faces.astype(dtype), len(positions))
    assert order.tolist() == _expected_order(faces, len(positions))
    assert renumbered.dtype == np.int32
    np.testing.assert_array_equal(order[renumbered], faces)  # the same corners, renamed
    assert renumbered.max() == len(positions) - 3  # the unused two come last


def test_a_numbering_that_is_already_first_use_is_left_alone(code):
    positions, faces = _sphere(2)
    order, renumbered = first_use_order(faces, len(positions))
    assert first_use_order(renumbered, len(positions)) is None
    raw = RawMesh([RawPart("", positions[order], renumbered)])
    assert in_first_use_order(raw) is raw


def test_a_numbering_that_departs_part_way(code):
    """Identity for a while, then a vertex out of turn: the corners before it are copied."""
    faces = np.array([[0, 1, 2], [2, 1, 3], [5, 4, 0]], dtype=np.int32)
    order, renumbered = first_use_order(faces, 7)
    assert order.tolist() == [0, 1, 2, 3, 5, 4, 6]
    assert renumbered.tolist() == [[0, 1, 2], [2, 1, 3], [4, 5, 0]]


@pytest.mark.parametrize("faces", [
    np.array([[0, 1, 2], [2, 1, 9]]),  # beyond the last vertex
    np.array([[0, 1, 2], [2, -1, 3]]),  # negative
    np.array([[0.0, 1.0, 2.0], [2.0, 1.0, 3.0]]),  # not whole numbers' dtype
    np.array([[0, 1, 2], [2, 1, 2 ** 40]]),  # beyond 32 bits
], ids=["beyond", "negative", "float", "wide"])
def test_faces_validation_refuses_are_left_for_it(code, faces):
    assert first_use_order(faces, 4) is None
    raw = RawMesh([RawPart("", np.zeros((4, 3)), faces)])
    assert in_first_use_order(raw) is raw


def test_only_the_numbering_changes(code):
    """Each face's corners keep their positions, file normals and colours, in order; the
    unused vertices keep theirs after the used ones."""
    positions, faces = _sphere(2, 7)
    rng = np.random.default_rng(1)
    normals, colors = rng.normal(size=positions.shape), rng.random(positions.shape)
    raw = RawMesh([RawPart("a", positions, faces, normals, colors)], ["a warning"])
    new = in_first_use_order(raw)
    part = new.parts[0]
    assert new.warnings == ["a warning"] and part.name == "a"
    for new_values, old_values in ((part.positions, positions), (part.normals, normals),
                                   (part.colors, colors)):
        np.testing.assert_array_equal(new_values[part.faces], old_values[faces])
        np.testing.assert_array_equal(new_values[-2:], old_values[np.sort(
            np.setdiff1d(np.arange(len(positions)), faces))])


def test_per_vertex_values_of_another_length_are_left_for_validation(code):
    positions, faces = _sphere(1)
    raw = RawMesh([RawPart("", positions, faces, normals=np.ones((3, 3)))])
    assert in_first_use_order(raw).parts[0].normals.shape == (3, 3)


def _ply(path, positions, faces):
    trimesh.Trimesh(positions, faces, process=False).export(path, encoding="binary")
    return str(path)


def test_any_numbering_of_the_same_faces_prepares_the_same_mesh(code, tmp_path):
    """Two files of one sphere, numbered differently: the same prepared arrays, bit for bit
    (the numbering is the faces' own, whatever the file's)."""
    first = _ply(tmp_path / "a.ply", *_sphere(3, 1))
    second = _ply(tmp_path / "b.ply", *_sphere(3, 2))
    one, two = (with_normals(load_mesh(path)) for path in (first, second))
    for name in ("positions", "normals", "faces"):
        np.testing.assert_array_equal(getattr(one, name), getattr(two, name))
    assert one.source.file_vertices == two.source.file_vertices == len(_sphere(3)[0])
    assert one.welded_vertices == len(_sphere(3)[0]) - 2  # the two unused dropped


@pytest.mark.parametrize("mode", CLASSIC)
def test_a_renumbered_file_draws_the_same_image(code, tmp_path, monkeypatch, mode):
    """The image of a file renumbered is its image in the file's own numbering, every 8-bit
    channel and every float (GL: the faces are drawn in the same order with the same
    corners, so no pixel can move)."""
    from app import api
    from app.meshes import vertex_order

    positions, faces = _sphere(3, 4)
    renumbered, as_given = (_ply(tmp_path / f"{name}.ply", positions, faces)
                            for name in ("renumbered", "as_given"))
    drawn = api.render(api.load(renumbered), mode, size=(64, 64))
    monkeypatch.setattr(vertex_order, "in_first_use_order", lambda raw, in_place: raw)
    unchanged = api.render(api.load(as_given), mode, size=(64, 64))
    np.testing.assert_array_equal(drawn.color8, unchanged.color8)
    np.testing.assert_array_equal(drawn.color, unchanged.color)
    assert (drawn.face >= 0).sum() > 1000  # the sphere covers the image's middle


def test_each_part_of_a_file_is_renumbered_on_its_own(code):
    one, two = _sphere(1, 3), _sphere(1, 4)
    raw = RawMesh([RawPart("one", *one), RawPart("two", *two)])
    new = in_first_use_order(raw)
    for part, (positions, faces) in zip(new.parts, (one, two), strict=True):
        assert part.faces.max() < len(positions)
        np.testing.assert_array_equal(part.positions[part.faces], positions[faces])


def test_a_file_with_an_index_out_of_range_is_still_refused(tmp_path):
    path = tmp_path / "bad.off"
    path.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    with pytest.raises(ShadelabError, match="outside 0..2"):
        read_mesh_parts(str(path)).mesh((1,))


def test_in_place_the_faces_are_renumbered_where_they_lie(code):
    positions, faces = _sphere(2, 5)
    expected_order, expected = first_use_order(faces, len(positions))
    given = faces.astype(np.int32)
    order, renumbered = first_use_order(given, len(positions), in_place=True)
    assert renumbered is given
    np.testing.assert_array_equal(renumbered, expected)
    np.testing.assert_array_equal(order, expected_order)


def test_in_place_a_bad_index_leaves_the_faces_as_given(code):
    """The index out of range comes after the numbering has left the file's: every corner
    renumbered so far is put back, so validation sees and reports the file's faces."""
    positions, faces = _sphere(2, 6)
    faces = faces.astype(np.int32)
    faces[-1, 2] = len(positions) + 5
    given = faces.copy()
    assert first_use_order(faces, len(positions), in_place=True) is None
    np.testing.assert_array_equal(faces, given)


def test_parts_that_share_an_index_array_are_not_renumbered_in_place(code):
    """Two parts drawing one index array (a glTF mesh under two nodes): each part is
    renumbered into its own faces, and the shared array is left as it was."""
    positions, faces = _sphere(1, 8)
    shared = faces.astype(np.int32)
    given = shared.copy()
    raw = RawMesh([RawPart("a", positions, shared), RawPart("b", positions + 3.0, shared)])
    new = in_first_use_order(raw, in_place=True)
    np.testing.assert_array_equal(shared, given)
    for part, offset in zip(new.parts, (0.0, 3.0), strict=True):
        np.testing.assert_array_equal(part.positions[part.faces], positions[given] + offset)


def test_in_place_a_single_part_s_positions_come_back_in_the_reader_s_array(code):
    """The same part as renumbered into new arrays, its positions back in the reader's own
    array (the gathered copy freed at once)."""
    positions, faces = _sphere(2, 9)
    expected = in_first_use_order(RawMesh([RawPart("", positions.copy(), faces.copy())]))
    given_positions, given_faces = positions.copy(), faces.astype(np.int32)
    new = in_first_use_order(RawMesh([RawPart("", given_positions, given_faces)]),
                             in_place=True).parts[0]
    np.testing.assert_array_equal(new.positions, expected.parts[0].positions)
    np.testing.assert_array_equal(new.faces, expected.parts[0].faces)
    assert new.faces is given_faces
    assert new.positions is given_positions


@pytest.mark.parametrize("in_place", [False, True])
def test_a_part_with_a_coordinate_not_finite_keeps_the_file_s_numbering(code, in_place):
    """Validation names the first vertex that is not finite: the file's number for it."""
    positions, faces = _sphere(2, 10)
    positions[17, 1] = np.nan
    given_positions, given_faces = positions.copy(), faces.astype(np.int32)
    raw = RawMesh([RawPart("", given_positions, given_faces)])
    assert in_first_use_order(raw, in_place=in_place) is raw
    np.testing.assert_array_equal(given_positions, positions)
    np.testing.assert_array_equal(given_faces, faces)


def test_the_message_names_the_file_s_vertex(code, tmp_path):
    positions, faces = _sphere(3, 11)
    positions[123] = [np.inf, 0.0, 0.0]
    path = tmp_path / "bad.off"
    path.write_text("OFF\n" + f"{len(positions)} {len(faces)} 0\n"
                    + "".join(f"{x} {y} {z}\n" for x, y, z in positions)
                    + "".join(f"3 {a} {b} {c}\n" for a, b, c in faces))
    with pytest.raises(ShadelabError, match="the first is vertex 123"):
        load_mesh(str(path))
