"""The compiled preparation passes (app/native/) against the NumPy code they stand in for,
bit for bit, on the meshes of test_fast_paths (every branch: creases, holes, flips, a fin,
seams, bow-ties, a 40-corner apex, soup) and on hard random geometry; and the build: cached,
rebuilt for another source, optional (SHADELAB_NATIVE=0, no compiler, an unwritable cache).

The one value not compared bit for bit is the signed volume's sum: NumPy's einsum picks its
own summation order. Its terms are bounded by |p - c| |a x b| each, so the two sums differ by
at most ~F ulps of the sum of their magnitudes (a few 1e-16 relative per face; 1e-10 allows
meshes of a million faces with room to spare).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import app.native.kernels as kernels
import app.native.library as library
from app.layout.shared import build_shared_layout, normals_never_vanish
from app.meshes import load_mesh, mesh_from_arrays, orientation, topology, with_normals
from app.meshes import normals as normals_module
from app.meshes.mesh_data import ZERO_AREA_SINE, _nonzero_area
from app.meshes.orientation import VolumeSum
from app.meshes.vertex_order import first_use_order
from tests.meshes.test_fast_paths import CREASES, MESHES, _hard_geometry, _shuffled, _welded

NEVER = 1 << 62  # MIN_FACES that keeps every mesh on the NumPy code


@pytest.fixture(scope="module")
def native():
    passes = kernels.loaded()
    if passes is None:
        pytest.skip("the compiled passes are not available here (no C compiler?): "
                    "test_the_library_is_built_where_there_is_a_compiler says why")
    return passes


@pytest.fixture
def switch(native, monkeypatch):
    """switch(True): every mesh takes the compiled passes; switch(False): none does."""
    def use(on: bool):
        monkeypatch.setattr(kernels, "MIN_FACES", 0 if on else NEVER)
    return use


def test_the_library_is_built_where_there_is_a_compiler():
    if library.compiler() is None:
        pytest.skip("no C compiler (cc, gcc or $CC) on this machine: the NumPy code runs")
    assert kernels.loaded() is not None, "a compiler is here, yet the library did not build"


@pytest.mark.parametrize("numbering", ["shuffled", "first use"])
@pytest.mark.parametrize("threads, chunk", [(2, 1 << 17), (2, 1), (3, 2048), (16, 1000)])
def test_the_thread_count_and_the_chunk_change_nothing(native, monkeypatch, threads, chunk,
                                                       numbering):
    """Threads split faces, pairs and vertex ranges; the sums into a vertex stay in corner
    order whatever the split, and the volume is summed in fixed blocks of faces, so every
    result is the one-thread result bit for bit. Numbered in first use, each chunk's faces
    use a narrow range of vertices, which the threads split between them; shuffled, every
    chunk spans nearly all of them."""
    # 9,216 faces: nine chunks of 1,024 (a chunk is rounded up to whole volume blocks)
    positions, faces, vertex_count = _welded(
        *_shuffled("builtin:torus?sections=96&tube_sections=48", 5))
    if numbering == "first use":
        order, faces = first_use_order(faces, vertex_count)
        positions = positions[order]
    one = native.with_threads(1)
    many = native.with_threads(threads)
    for passes, chunk_size in ((one, kernels.CHUNK), (many, chunk)):  # and hard geometry
        monkeypatch.setattr(kernels, "CHUNK", chunk_size)
        hard, hard_faces = _hard_geometry(threads, np.int32)
        passes.result = [passes.solid_faces(hard, hard_faces, ZERO_AREA_SINE),
                         passes.vertex_sums(positions, faces, "angle", np.zeros(3)),
                         passes.edge_pairs(faces, vertex_count)]
        first, second, _ = passes.result[2]
        passes.result.append(passes.fans(positions, faces, first, second,
                                         passes.result[1][0], 0.3, topology.WALK_LIMIT))
        rotation = passes.edge_rotation(faces, vertex_count)
        passes.result.append(rotation[1:])
        passes.result.append(passes.fans(positions, faces, None, None, passes.result[1][0],
                                         0.3, topology.WALK_LIMIT, rotation[0]))
    for old, new in zip(one.result, many.result, strict=True):
        for old_value, new_value in zip(old, new, strict=True):
            np.testing.assert_array_equal(new_value, old_value)  # the volume's sum too


def test_small_meshes_stay_on_numpy(monkeypatch):
    assert kernels.passes(kernels.MIN_FACES - 1) is None


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("faces_dtype", [np.int32, np.int64])
def test_zero_area_faces_and_used_vertices(native, seed, faces_dtype):
    positions, faces = _hard_geometry(seed, faces_dtype)
    solid, used = native.solid_faces(positions, faces, ZERO_AREA_SINE)
    np.testing.assert_array_equal(solid, _nonzero_area(positions, faces))
    expected = np.zeros(len(positions), dtype=bool)
    expected[faces[solid]] = True
    np.testing.assert_array_equal(used, expected)


@pytest.mark.parametrize("name", MESHES)
@pytest.mark.parametrize("weighting", ["angle", "area", "uniform"])
def test_vertex_sums(switch, name, weighting):
    positions, faces, _ = _welded(*MESHES[name]())
    results = []
    for on in (False, True):
        switch(on)
        volume = VolumeSum(positions)
        results.append((normals_module.vertex_sums(positions, faces, weighting, volume),
                        volume.value))
    (old, old_volume), (new, new_volume) = results
    _same_sums(old, new)
    scale = np.abs(positions - volume.center).max() ** 3 * len(faces)
    assert abs(new_volume - old_volume) <= 1e-10 * scale


@pytest.mark.parametrize("seed", range(4))
def test_vertex_sums_on_hard_geometry(switch, seed):
    positions, faces = _hard_geometry(seed, np.int32)
    faces = faces[_nonzero_area(positions, faces)]
    for weighting in ("angle", "area", "uniform"):
        switch(False)
        old = normals_module.vertex_sums(positions, faces, weighting)
        switch(True)
        new = normals_module.vertex_sums(positions, faces, weighting)
        _same_sums(old, new)


def _same_sums(numpy_result, compiled_result):
    """The compiled vertex_sums: the same sums bit for bit, and the face normals NumPy's
    float64 ones rounded to float32."""
    (normals, *sums), (compiled_normals, *compiled_sums) = numpy_result, compiled_result
    assert compiled_normals.dtype == np.float32
    np.testing.assert_array_equal(compiled_normals, normals.astype(np.float32))
    for old_array, new_array in zip(sums, compiled_sums, strict=True):
        np.testing.assert_array_equal(new_array, old_array)


def _pairs(first, second):
    order = np.lexsort((second, first))
    return np.stack([first[order], second[order]])


@pytest.mark.parametrize("name", MESHES)
def test_edge_pairs(switch, name):
    _, faces, vertex_count = _welded(*MESHES[name]())
    switch(False)
    old_first, old_second, old_watertight = topology.edge_pairs(faces, vertex_count)
    switch(True)
    first, second, watertight = topology.edge_pairs(faces, vertex_count)
    assert watertight == old_watertight
    assert first.dtype == second.dtype == np.int32
    assert (first < second).all()
    np.testing.assert_array_equal(_pairs(first, second), _pairs(old_first, old_second))


@pytest.mark.parametrize("name", MESHES)
def test_the_pairing_writes_the_rotation_of_its_pairs(switch, name):
    """edge_rotation: the successor topology._rotation makes of NumPy's pairs, bit for bit,
    with their count and watertightness (the pairs' own order does not matter to it)."""
    _, faces, vertex_count = _welded(*MESHES[name]())
    switch(False)
    first, second, watertight = topology.edge_pairs(faces, vertex_count)
    expected = topology._rotation(first, second, faces.size)
    switch(True)
    pairing = topology.edge_pairing(faces, vertex_count)
    assert pairing.first is None and pairing.rotation.dtype == np.int32
    np.testing.assert_array_equal(pairing.rotation, expected)
    assert (pairing.count, pairing.watertight) == (len(first), watertight)
    assert pairing.closed == (watertight and 2 * len(first) == faces.size)


@pytest.mark.parametrize("name", MESHES)
def test_the_fans_are_the_same_from_pairs_or_from_the_rotation(native, name):
    """The chord test made per corner on the pairing's rotation (in place) gives the fans the
    test per pair gives, for every crease limit (below 0: every pair joined)."""
    positions, faces, vertex_count = _welded(*MESHES[name]())
    face_normals = normals_module.vertex_sums(positions, faces, "angle")[0]
    first, second, _ = native.edge_pairs(faces, vertex_count)
    for limit in (-1.0, 0.0, 1e-12, 0.3, 2.0, 4.0):
        rotation = native.edge_rotation(faces, vertex_count)[0]
        by_pairs = native.fans(positions, faces, first, second, face_normals, limit,
                               topology.WALK_LIMIT)
        by_rotation = native.fans(positions, faces, None, None, face_normals, limit,
                                  topology.WALK_LIMIT, rotation)
        assert by_rotation[0] is rotation  # tested where it lies
        for old, new in zip(by_pairs, by_rotation, strict=True):
            np.testing.assert_array_equal(new, old)


@pytest.mark.parametrize("name", MESHES)
def test_crease_groups(switch, name):
    positions, faces, vertex_count = _welded(*MESHES[name]())
    face_normals = normals_module.vertex_sums(positions, faces, "angle")[0]
    for crease in CREASES:
        switch(False)
        old = topology.crease_groups(positions, faces, face_normals, crease)
        switch(True)
        new = topology.crease_groups(positions, faces, face_normals, crease)
        np.testing.assert_array_equal(new[0], old[0])
        assert new[1:3] == old[1:3]
        np.testing.assert_array_equal(new[3], old[3])


def _hinges(crease_angle: float, count: int = 2000):
    """`count` separate pairs of triangles, each hinged on an edge along x, the second turned
    from the first by angles packed within a few 1e-6 (relative) of the crease limit: where
    the float32 face normals alone would decide some pairs wrongly."""
    limit_angle = np.radians(crease_angle) + topology.ANGLE_TOLERANCE
    angles = limit_angle * (1 + np.linspace(-3e-6, 3e-6, count))
    hinge = np.zeros((count, 4, 3))
    hinge[:, 1, 0] = 1.0
    hinge[:, 2] = [0.5, 1.0, 0.0]
    hinge[:, 3, 0], hinge[:, 3, 1], hinge[:, 3, 2] = 0.5, -np.cos(angles), np.sin(angles)
    hinge[:, :, 0] += 2.0 * np.arange(count)[:, None]  # apart: no shared positions
    faces = np.array([[0, 1, 2], [1, 0, 3]]) + 4 * np.arange(count)[:, None, None]
    return hinge.reshape(-1, 3), faces.reshape(-1, 3).astype(np.int32)


@pytest.mark.parametrize("crease", [0.0, 12.0, 30.0, 179.0])
def test_the_crease_test_near_its_limit_is_the_float64_test(switch, crease):
    """The compiled crease test reads float32 face normals and makes the float64 ones again
    for pairs within CHORD_SLACK of the limit: on hinges packed about the limit, where the
    float32 normals alone would misjudge some, its groups are NumPy's float64 groups."""
    positions, faces = _hinges(crease)
    face_normals = normals_module.face_geometry(positions, faces)[0]
    limit = topology._chord_limit_squared(crease)
    first, second = np.arange(0, faces.size, 6), np.arange(3, faces.size, 6)  # the hinges
    exact = topology._within_chord(first, second, face_normals, limit)
    rounded = topology._within_chord(first, second,
                                     face_normals.astype(np.float32).astype(np.float64), limit)
    assert (rounded != exact).any(), "no hinge near enough the limit to test the recheck"
    assert exact.any() and not exact.all()
    results = []
    for on in (False, True):
        switch(on)
        normals = normals_module.vertex_sums(positions, faces, "angle")[0]
        results.append(topology.crease_groups(positions, faces, normals, crease))
    (old_group, *old_rest), (new_group, *new_rest) = results
    np.testing.assert_array_equal(new_group, old_group)
    assert new_rest[:2] == old_rest[:2]
    np.testing.assert_array_equal(new_rest[2], old_rest[2])


def _outward_inward():
    """A closed mesh wound inwards (drawn reversed) with file normals pointing inwards."""
    positions, faces = MESHES["icosphere"]()
    return positions, faces[:, ::-1], -positions / np.linalg.norm(positions, axis=1)[:, None]


@pytest.mark.parametrize("name", [*MESHES, "inward"])
@pytest.mark.parametrize("normals, crease, winding", [
    ("angle", 30.0, "outward"), ("area", 0.0, "outward"), ("uniform", 180.0, "file"),
    ("angle", 179.0, "file"), ("file", 60.0, "outward")])
def test_with_normals_and_the_layout(switch, name, normals, crease, winding):
    """The whole step, and the shared layout's vanish check, with and without the passes."""
    if name == "inward":
        positions, faces, file_normals = _outward_inward()
    else:
        (positions, faces), file_normals = MESHES[name](), None
    results = []
    for on in (False, True):
        switch(on)
        mesh = mesh_from_arrays(positions, faces, file_normals)
        prepared = with_normals(mesh, normals=normals, crease_angle=crease, winding=winding)
        results.append((mesh, prepared, normals_never_vanish(build_shared_layout(prepared))))
    (old_mesh, old, old_safe), (new_mesh, new, new_safe) = results
    np.testing.assert_array_equal(new_mesh.faces, old_mesh.faces)
    np.testing.assert_array_equal(new_mesh.positions, old_mesh.positions)
    for field in ("positions", "normals", "faces", "center"):
        np.testing.assert_array_equal(getattr(new, field), getattr(old, field))
    for field in ("normal_source", "welded_vertices", "crease_splits", "watertight", "closed",
                  "winding_reversed", "warnings"):
        assert getattr(new, field) == getattr(old, field), field
    assert new_safe == old_safe


def test_the_vanish_check_finds_a_vanishing_normal(switch):
    """Two faces on one triangle, wound against each other: their vertex normals cancel."""
    positions = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    layout = build_shared_layout(with_normals(mesh_from_arrays(
        positions, np.array([[0, 1, 2], [0, 2, 1]]))))
    normal = layout.normal.copy()
    normal[1] = -normal[1]  # one corner opposes the others: s . n1 < 0
    verdicts = []
    for on in (False, True):
        switch(on)
        verdicts.append(normals_never_vanish(layout))
        verdicts.append(normals_never_vanish(SimpleNamespace(  # what the check reads
            normal=normal, indices=layout.indices, face_count=layout.face_count)))
    assert verdicts[2:] == verdicts[:2]
    assert verdicts[1] is False


class TestTheBuild:
    @pytest.fixture(autouse=True)
    def fresh(self, monkeypatch, tmp_path):
        """Each test builds into its own cache folder, from nothing loaded."""
        monkeypatch.setenv("SHADELAB_CACHE_DIR", str(tmp_path / "cache"))
        monkeypatch.delenv(library.DISABLE, raising=False)
        library.library.cache_clear()
        yield
        library.library.cache_clear()

    def test_it_is_built_once_into_the_cache_and_loaded_from_there(self, tmp_path):
        if library.compiler() is None:
            pytest.skip("no C compiler on this machine")
        assert library.library() is not None
        built = list((tmp_path / "cache").iterdir())
        assert [p.name for p in built] == [library.library_path(library.compiler()).name]
        modified = built[0].stat().st_mtime_ns
        library.library.cache_clear()
        assert library.library() is not None
        assert built[0].stat().st_mtime_ns == modified  # loaded, not built again

    def test_another_source_is_another_file(self, monkeypatch, tmp_path):
        cc = library.compiler() or "cc"
        edited = tmp_path / "prep.c"
        edited.write_bytes(library.SOURCE.read_bytes() + b"\n/* edited */\n")
        before = library.library_path(cc)
        monkeypatch.setattr(library, "SOURCE", edited)
        assert library.library_path(cc) != before

    def test_switched_off_it_is_neither_built_nor_loaded(self, monkeypatch, tmp_path):
        monkeypatch.setenv(library.DISABLE, "0")
        assert library.library() is None
        assert not (tmp_path / "cache").exists()

    def test_without_a_compiler_or_a_cache_folder_numpy_runs(self, monkeypatch, tmp_path):
        monkeypatch.setattr(library, "compiler", lambda: None)
        assert library.library() is None
        library.library.cache_clear()
        monkeypatch.undo()
        blocker = tmp_path / "file"
        blocker.write_text("a file where the cache folder would be")
        monkeypatch.setenv("SHADELAB_CACHE_DIR", str(blocker / "cache"))
        monkeypatch.delenv(library.DISABLE, raising=False)
        assert library.library() is None

    def test_a_failing_compiler_leaves_nothing_behind(self, monkeypatch, tmp_path):
        monkeypatch.setattr(library, "compiler", lambda: "false")  # exits 1, writes nothing
        assert library.library() is None
        assert list((tmp_path / "cache").iterdir()) == []


def test_big_meshes_take_the_compiled_passes(switch, monkeypatch):
    """Every pass is called on the render path once the mesh is big enough (here: always)."""
    called = []
    for name in ("solid_faces", "vertex_sums", "edge_rotation", "fans",
                 "normals_never_vanish"):
        original = getattr(kernels.Passes, name)
        monkeypatch.setattr(kernels.Passes, name, lambda self, *args, _name=name,
                            _original=original: called.append(_name) or _original(self, *args))
    switch(True)
    positions, faces = MESHES["uv sphere"]()
    normals_never_vanish(build_shared_layout(with_normals(mesh_from_arrays(positions, faces),
                                                          crease_angle=30.0)))
    assert sorted(set(called)) == sorted(["solid_faces", "vertex_sums", "edge_rotation",
                                          "fans", "normals_never_vanish"])


def test_cancelled_normals_fall_back_the_same(switch):
    """Each face drawn twice, wound both ways: every vertex sum cancels, and falls back to
    the face normal of its first corner."""
    positions, faces = MESHES["icosphere"]()
    faces = np.vstack([faces, faces[:, ::-1]])
    results = []
    for on in (False, True):
        switch(on)
        prepared = with_normals(mesh_from_arrays(positions, faces), normals="uniform",
                                crease_angle=180.0)
        results.append(prepared)
    np.testing.assert_array_equal(results[1].normals, results[0].normals)
    assert results[1].warnings == results[0].warnings
    assert any("cancelled" in warning for warning in results[1].warnings)


@pytest.mark.parametrize("columns", [3, 6])
def test_row_hashes_are_the_numpy_hashes(native, columns):
    """The weld's proof that no two rows are equal: the same 64-bit hashes, -0.0 as +0.0."""
    rng = np.random.default_rng(columns)
    rows = rng.standard_normal((5000, columns))
    rows[::7, 0] = -0.0
    rows[1::7, 0] = 0.0
    rows[:50] = np.round(rows[:50])  # some repeats
    hashed = native.row_hashes(rows)
    bits = np.ascontiguousarray(rows + 0.0).view(np.uint64)
    expected = np.zeros(len(rows), dtype=np.uint64)
    for column in bits.T:
        expected = (expected ^ column) * np.uint64(0x100000001B3)
        expected ^= expected >> np.uint64(29)
    np.testing.assert_array_equal(hashed, expected)
    signed_zero = np.array([[0.0, 1.0, 2.0], [-0.0, 1.0, 2.0], [3.0, 4.0, 5.0]])
    assert native.row_hashes(signed_zero)[0] == native.row_hashes(signed_zero)[1]


def _numpy_then_compiled(switch, function, *args):
    """function(*args) on the NumPy code, then on the compiled passes; each array the same."""
    results = []
    for on in (False, True):
        switch(on)
        results.append(function(*args))
    for old, new in zip(*results, strict=True):
        np.testing.assert_array_equal(new, old)
    return results[1]


@pytest.mark.parametrize("name", ["shuffled torus", "soup", "random 3"])
def test_welds(switch, name):
    positions, _ = MESHES[name]()
    _numpy_then_compiled(switch, topology.weld_rows, positions)


def test_bounds(switch):
    positions = np.random.default_rng(5).standard_normal((1000, 3)) * [1.0, 1e-20, 1e20]
    low, _ = _numpy_then_compiled(switch, orientation.bounds, positions)
    np.testing.assert_array_equal(low, positions.min(axis=0))


def test_largest_norm(switch):
    """The bounding-sphere radius: the same largest x^2 + y^2 + z^2, whatever the scales."""
    from app.prepared import _largest_norm

    rng = np.random.default_rng(6)
    positions = rng.standard_normal((5000, 3)) * 10.0 ** rng.integers(-150, 150, (5000, 1))
    results = []
    for on in (False, True):
        switch(on)
        results.append(_largest_norm(positions))
    assert results[1] == results[0] > 0


def test_the_status_says_which_code_prepares(monkeypatch):
    monkeypatch.setattr(kernels, "_LOADED", [None])
    monkeypatch.setenv(library.DISABLE, "0")
    assert kernels.status() == "NumPy (SHADELAB_NATIVE=0)"
    monkeypatch.delenv(library.DISABLE)
    monkeypatch.setattr(kernels, "compiler", lambda: None)
    assert kernels.status() == "NumPy (no C compiler)"
    monkeypatch.setattr(kernels, "compiler", lambda: "cc")
    assert "did not build" in kernels.status()
    monkeypatch.setattr(kernels, "_LOADED", [kernels.Passes.__new__(kernels.Passes)])
    kernels._LOADED[0].threads = 3
    assert kernels.status() == "compiled passes, 3 threads"


def test_the_layout_buffer_is_numpy_s_rounding(switch):
    """float64 -> float32 by round to nearest even, ties and subnormals included."""
    rng = np.random.default_rng(9)
    positions, faces = MESHES["uv sphere"]()
    mesh = with_normals(mesh_from_arrays(positions * 1e-3, faces))
    tiny = rng.standard_normal((len(mesh.positions), 3)) * 1e-40  # float32 subnormals
    half_way = (np.float64(np.float32(1.0)) + 2.0**-24) * np.ones((len(mesh.positions), 3))
    layouts = []
    for on in (False, True):
        switch(on)
        layouts.append([build_shared_layout(mesh).interleaved()])
        for rows in (tiny, half_way):
            buffer = np.zeros((len(rows), 6), np.float32)
            if on:
                kernels.loaded().interleave(rows, buffer, 3)
            else:
                buffer[:, 3:6] = rows
            layouts[-1].append(buffer)
    for old, new in zip(*layouts, strict=True):
        np.testing.assert_array_equal(new.view(np.uint32), old.view(np.uint32))


@pytest.mark.parametrize("order", ["<", ">"])
def test_record_fields_are_copied_byte_for_byte(native, order):
    """A PLY face's index list inside 13-byte records (a count byte, three int32), either
    byte order: the same values and dtype as NumPy's copy."""
    records = np.zeros(5000, np.dtype([("n", "u1"), ("p", order + "i4", (3,))]))
    records["p"] = np.random.default_rng(1).integers(-2**31, 2**31, (5000, 3))
    view = np.frombuffer(records.tobytes(), records.dtype)["p"]
    copied = native.copied_rows(view)
    assert copied.dtype == view.dtype and copied.flags.c_contiguous
    np.testing.assert_array_equal(copied, view)


def test_a_big_binary_ply_reads_the_same(switch, tmp_path):
    positions, faces = MESHES["shuffled torus"]()
    path = tmp_path / "torus.ply"
    header = (f"ply\nformat binary_little_endian 1.0\nelement vertex {len(positions)}\n"
              "property float x\nproperty float y\nproperty float z\n"
              f"element face {len(faces)}\nproperty list uchar int vertex_indices\n"
              "end_header\n")
    rows = np.zeros(len(faces), np.dtype([("n", "u1"), ("p", "<i4", (3,))]))
    rows["n"], rows["p"] = 3, faces
    path.write_bytes(header.encode() + positions.astype("<f4").tobytes() + rows.tobytes())
    _numpy_then_compiled(switch, lambda: load_mesh(str(path)).faces)
