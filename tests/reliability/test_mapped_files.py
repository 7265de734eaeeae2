"""Big PLY and STL files mapped, not copied, under a read lease (app/mapped_file.py): a file
changed while it is read never reaches the mapping, and where no lease is granted the file is
read as before. (The readers give the same meshes either way: tests/meshes/test_readers.py
runs its PLY and STL cases both ways.)"""

from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import app.inputs as inputs
from app.errors import ShadelabError
from app.meshes.files import read_mesh_file
from app.meshes.parts import RawMesh, RawPart
from tests.mappings import recorded_mappings
from tests.meshes.test_readers import ply_bytes

WRITER_SECONDS = 20  # a writer that waits on the lease is let through well within this


@pytest.fixture
def mappings(monkeypatch):
    """Every file is a big one; for each file read, its mapping, or None where not mapped."""
    return recorded_mappings(monkeypatch, 1)


def grid_ply(tmp_path, name="grid.ply", n=40):
    """A binary PLY of an n x n grid of triangles, and its positions."""
    xs, ys = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    vertices = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    corner = (np.arange(n)[:, None] * (n + 1) + np.arange(n)).ravel()
    faces = [([int(a), int(a + 1), int(a + n + 2)],) for a in corner]
    faces += [([int(a), int(a + n + 2), int(a + n + 1)],) for a in corner]
    path = tmp_path / name
    path.write_bytes(ply_bytes("binary_little_endian", [("float", c) for c in "xyz"],
                               [tuple(v) for v in vertices], ["list uchar int vertex_indices"],
                               faces))
    return path, vertices


def writer(path, action: str) -> subprocess.Popen:
    """Another process that opens `path` for writing and truncates it ("truncate") or writes
    zeros over it ("overwrite"), then prints how long its open and change took."""
    code = (f"import time; t = time.perf_counter(); f = open({str(path)!r}, 'r+b'); "
            + ("f.truncate(10)" if action == "truncate" else
               "n = len(f.read()); f.seek(0); f.write(bytes(n)); f.flush()")
            + "; print(time.perf_counter() - t)")
    return subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)


def slowed_reader(monkeypatch, during):
    """The PLY reader with `during()` run after its parse, while the mapping is still held."""
    from app.meshes import files

    real = files._READERS["ply"]

    def slowed(data, path, kind):
        raw = real(data, path, kind)
        during()
        return raw

    monkeypatch.setitem(files._READERS, "ply", slowed)


@pytest.mark.parametrize("action", ["truncate", "overwrite"])
def test_a_writer_waits_until_the_mapped_file_is_read(tmp_path, mappings, monkeypatch, action):
    """A process that truncates or rewrites the file while it is mapped is held by the lease
    until the read is done: the mesh is the file as it was, and no SIGBUS can come."""
    path, vertices = grid_ply(tmp_path)
    started = []

    def during():
        started.append(writer(path, action))
        time.sleep(1.0)
        assert started[0].poll() is None  # still waiting on the lease

    slowed_reader(monkeypatch, during)
    raw = read_mesh_file(str(path))
    assert mappings and mappings[0] is not None
    np.testing.assert_array_equal(raw.parts[0].positions, vertices)
    assert len(raw.parts[0].faces) == 2 * 40 * 40
    out, _ = started[0].communicate(timeout=WRITER_SECONDS)
    assert started[0].returncode == 0 and float(out) > 0.5  # it waited for the read
    if action == "truncate":
        assert path.stat().st_size == 10
    else:
        assert path.read_bytes() == bytes(path.stat().st_size)


def test_a_file_open_for_writing_elsewhere_is_read_not_mapped(tmp_path, mappings):
    path, vertices = grid_ply(tmp_path)
    with open(path, "r+b"):  # a writer holds it open: no lease is granted
        raw = read_mesh_file(str(path))
    assert mappings == [None]
    np.testing.assert_array_equal(raw.parts[0].positions, vertices)


def test_the_lease_is_let_go_after_a_read_and_after_an_error(tmp_path, mappings):
    """A writer opening the file afterwards is not held: the lease ended with the read. The
    mapping is gone too, after the error as well (the failed parse's frames let it go)."""
    path, _ = grid_ply(tmp_path)
    read_mesh_file(str(path))
    bad = tmp_path / "bad.ply"
    bad.write_bytes(path.read_bytes()[:-7])  # truncated: its faces end beyond the file
    with pytest.raises(ShadelabError, match="bad.ply: not a readable PLY file.*corrupt"):
        read_mesh_file(str(bad))
    assert len(mappings) == 2 and all(m is not None and m.closed for m in mappings)
    for name in (path, bad):
        process = writer(name, "truncate")
        out, _ = process.communicate(timeout=WRITER_SECONDS)
        assert float(out) < 5.0  # not held (a held writer waits for the read, or 45 s)


def test_a_reader_that_keeps_a_view_of_the_mapping_gets_the_file_read(tmp_path, mappings,
                                                                      monkeypatch):
    """A result that still views the mapping is not handed on: the file is read again."""
    from app.meshes import files

    path, _ = grid_ply(tmp_path)

    def viewing(data, path, kind):  # its positions a view of the file's first 9 bytes
        return RawMesh([RawPart("", np.frombuffer(data, np.uint8, 9, 0).reshape(3, 3),
                                np.array([[0, 1, 2]], np.int32))])

    monkeypatch.setitem(files._READERS, "ply", viewing)
    raw = read_mesh_file(str(path))
    assert mappings[0] is not None  # mapped first
    base = raw.parts[0].positions
    while isinstance(base, np.ndarray):
        base = base.base
    assert isinstance(base, bytes)  # the second read's bytes, not the mapping
    np.testing.assert_array_equal(raw.parts[0].positions.ravel(),
                                  np.frombuffer(path.read_bytes()[:9], np.uint8))


def test_a_thread_maps_too(tmp_path, mappings):
    path, vertices = grid_ply(tmp_path)
    result = []
    thread = threading.Thread(target=lambda: result.append(read_mesh_file(str(path))))
    thread.start()
    thread.join(WRITER_SECONDS)
    assert mappings[0] is not None
    np.testing.assert_array_equal(result[0].parts[0].positions, vertices)


def test_no_mapping_where_sigurg_is_handled(tmp_path, mappings):
    """A lease's break notice is SIGURG: a process that handles it is not given one."""
    path, vertices = grid_ply(tmp_path)
    previous = signal.signal(signal.SIGURG, lambda *_: None)
    try:
        raw = read_mesh_file(str(path))
    finally:
        signal.signal(signal.SIGURG, previous)
    assert mappings == [None]
    np.testing.assert_array_equal(raw.parts[0].positions, vertices)


def test_a_big_file_is_mapped_and_small_ones_are_read(tmp_path, monkeypatch):
    """The default threshold: a PLY of MAP_MIN_BYTES is mapped, a smaller one read."""
    made = recorded_mappings(monkeypatch)
    small, _ = grid_ply(tmp_path, "small.ply", 8)
    read_mesh_file(str(small))
    assert made == []  # not even tried
    big = tmp_path / "big.ply"
    data = small.read_bytes()
    big.write_bytes(data + bytes(inputs.MAP_MIN_BYTES - len(data)))  # trailing bytes
    raw = read_mesh_file(str(big))
    assert len(made) == 1 and made[0] is not None and made[0].closed
    assert any("bytes after the last element are ignored" in w for w in raw.warnings)


def test_a_big_blank_or_sparse_file_through_a_mapping(tmp_path, mappings):
    blank = tmp_path / "blank.stl"
    blank.write_bytes(b" \n" * (1 << 20))
    with pytest.raises(ShadelabError, match="blank.stl: is empty"):
        read_mesh_file(str(blank))
    sparse = tmp_path / "sparse.ply"
    with sparse.open("wb") as f:
        f.truncate(32 << 20)  # 32 MB of holes: mapped as zero pages, nothing written
    with pytest.raises(ShadelabError, match="sparse.ply.*not a PLY file"):
        read_mesh_file(str(sparse))
    assert len(mappings) == 2 and all(m is not None for m in mappings)
