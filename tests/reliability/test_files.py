"""Hostile input files: what is not a regular file, what is too large, odd paths (app/inputs.py).

Every case runs under a hang alarm and an address-space cap (tests/reliability/bounded.py);
the peak-memory cases run as real processes. A named pipe would block a plain open() for
ever and /dev/zero would be read until memory runs out: both must be refused at once.
"""

from __future__ import annotations

import io
import os
import socket

import pytest

from app.errors import ShadelabError
from app.inputs import (
    MAX_INPUT_ENV,
    MB,
    _bounded_read,
    read_input,
)
from app.limits import DEFAULT_MAX_INPUT_MB
from tests.reliability.bounded import assert_clean_error, bounded, in_process, run_cli

TETRA = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
# A real process that refuses before reading peaks at 31 MiB (88 with trimesh imported); one
# that read the 256 MB sparse file peaked at 335 MiB, and /dev/zero has no end.
REFUSED_BEFORE_READING_MB = 150
COMMANDS = ("info", "render", "compare", "view")


def args_for(command: str, path, tmp_path) -> list[str]:
    """The command on `path`, as cheap as possible (render: a 16x16 PNG)."""
    if command == "render":
        return ["render", str(path), "-o", str(tmp_path / "out.png"), "--size", "16x16"]
    if command == "compare":
        return ["compare", str(path), "--size", "16x16"]
    if command == "view":  # refused while loading, before any window opens
        return ["view", str(path), "--window", "headless"]
    return ["info", str(path)]


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.obj"
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("command", ["info", "render"])
def test_a_named_pipe_is_refused_without_blocking(fifo, tmp_path, command):
    result = in_process(*args_for(command, fifo, tmp_path), seconds=20)
    assert_clean_error(result, str(fifo), "named pipe (FIFO)", "not a regular file")


def test_a_named_pipe_scene_is_refused_without_blocking(tmp_path):
    scene = tmp_path / "scene.toml"
    os.mkfifo(scene)
    assert_clean_error(in_process(*args_for("render", scene, tmp_path), seconds=20),
                       "scene.toml", "named pipe")


@pytest.mark.parametrize("target, kind", [("/dev/zero", "character device"),
                                          ("/dev/urandom", "character device")])
def test_devices_and_links_to_them_are_refused(tmp_path, target, kind):
    if not os.path.exists(target):
        pytest.skip(f"{target} does not exist here")
    link = tmp_path / "device.obj"
    link.symlink_to(target)
    for path in (target, link):
        result = in_process("info", path, seconds=20)
        assert_clean_error(result, str(path), kind)
    assert f"({target})" in result.lines[0]  # the link's message names where it leads


def test_a_directory_and_a_socket_are_refused(tmp_path):
    folder = tmp_path / "folder.obj"
    folder.mkdir()
    assert_clean_error(in_process("info", folder), "is a directory, not a mesh file")
    path = tmp_path / "s.obj"
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(path))
        assert_clean_error(in_process("info", path), str(path), "is a socket")


def test_a_symlink_loop_is_a_loop_and_a_dangling_link_says_where_it_points(tmp_path):
    (tmp_path / "a.obj").symlink_to("b.obj")
    (tmp_path / "b.obj").symlink_to("a.obj")
    for command in ("info", "render"):
        assert_clean_error(in_process(*args_for(command, tmp_path / "a.obj", tmp_path)),
                           "a.obj", "symbolic link loop")
    (tmp_path / "dangling.obj").symlink_to("nothere.obj")
    assert_clean_error(in_process("info", tmp_path / "dangling.obj"),
                       "symbolic link to 'nothere.obj', which does not exist")


def test_odd_paths_are_bad_input(tmp_path):
    long_name = tmp_path / ("m" * 300 + ".obj")
    assert_clean_error(in_process("info", long_name), "too long for the file system")
    assert_clean_error(in_process(*args_for("render", long_name, tmp_path)), "too long")
    (tmp_path / "file.obj").write_text(TETRA)
    through_a_file = tmp_path / "file.obj" / "inner.obj"
    assert_clean_error(in_process("info", through_a_file), "not a folder")
    for command in ("info", "render"):
        assert_clean_error(in_process(*args_for(command, "~nosuchuser/x.obj", tmp_path)),
                           "~nosuchuser/x.obj", "no user named 'nosuchuser'")


@pytest.mark.parametrize("command", COMMANDS)
def test_a_file_over_the_limit_is_refused_from_its_size_by_every_command(tmp_path, command):
    big = tmp_path / "big.obj"
    with big.open("wb") as f:  # sparse: 3 MB stated, nothing written
        f.truncate(3 * MB)
    flag = ["--max-input-mb", "2"]
    result = in_process(*args_for(command, big, tmp_path), *flag)
    assert_clean_error(result, "big.obj", "is 3.0 MB, over the input limit of 2.0 MB",
                       "--max-input-mb", MAX_INPUT_ENV)
    assert os.environ.get(MAX_INPUT_ENV) is None  # the flag lasts for the command only


def test_the_limit_comes_from_the_environment_and_the_default_applies(tmp_path, monkeypatch):
    exact = tmp_path / "exact.obj"
    exact.write_text(TETRA + "#" * (2048 - len(TETRA) - 1) + "\n")  # 2048 bytes exactly
    limit_mb = 2048 / MB
    monkeypatch.setenv(MAX_INPUT_ENV, repr(limit_mb))
    assert in_process("info", exact).status == 0  # at the limit: read
    with exact.open("ab") as f:
        f.write(b"\n")
    assert_clean_error(in_process("info", exact), "over the input limit")
    monkeypatch.setenv(MAX_INPUT_ENV, "lots")
    assert_clean_error(in_process("info", exact), MAX_INPUT_ENV,
                       "must be a positive number of megabytes")
    monkeypatch.delenv(MAX_INPUT_ENV)
    huge = tmp_path / "huge.obj"
    with huge.open("wb") as f:
        f.truncate((DEFAULT_MAX_INPUT_MB + 1) * MB)
    assert_clean_error(in_process("info", huge),
                       f"over the input limit of {DEFAULT_MAX_INPUT_MB:.1f} MB")


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "abc"])
def test_a_bad_limit_flag_is_a_usage_error(tmp_path, value):
    assert_clean_error(in_process("info", "builtin:cube", "--max-input-mb", value),
                       "--max-input-mb", "must be a positive number of megabytes")


def test_a_proc_file_that_states_no_size_is_read_bounded(tmp_path):
    link = tmp_path / "status.obj"
    link.symlink_to("/proc/self/status")  # a regular file whose st_size is 0
    result = in_process("info", link)
    assert_clean_error(result, "status.obj")  # read (to its end) and refused as a mesh
    assert "regular file" not in result.lines[0]


def test_a_read_that_grows_past_the_limit_stops_at_the_limit():
    growing = io.BytesIO(b"x" * 5000)  # the file said 1000 bytes, then grew
    with pytest.raises(ShadelabError, match="grew past the input limit of 4096 bytes"):
        _bounded_read(growing, 1000, 4096, "f.obj")
    assert growing.tell() <= 4097  # never read beyond the limit (and one byte to know)
    assert _bounded_read(io.BytesIO(b"y" * 3000), 1000, 4096, "f.obj") == b"y" * 3000


def test_companion_files_are_read_under_the_same_rules_by_the_readers(tmp_path, monkeypatch):
    """A glTF's buffer and an OBJ's material library go through read_input too: a named pipe
    in their place is refused by name (never opened: it would block), a file over the limit
    by its size. A bad buffer is an error (no geometry without it); a bad .mtl a warning."""
    from app.meshes import load_mesh
    from tests.meshes.gltf_builder import GltfBuilder

    builder = GltfBuilder()
    builder.node(builder.mesh(builder.primitive([[0, 0, 0], [1, 0, 0], [0, 1, 0]])))
    gltf = builder.write_gltf(tmp_path / "scene.gltf", uri="pipe.bin", file_name="real.bin")
    os.mkfifo(tmp_path / "pipe.bin")
    with bounded(), pytest.raises(ShadelabError, match="pipe.bin is a named pipe"):
        load_mesh(str(gltf))
    builder.write_gltf(gltf, uri="real.bin")
    assert len(load_mesh(str(gltf)).faces) == 1
    with open(tmp_path / "real.bin", "ab") as padded:  # a buffer may be longer than declared
        padded.write(bytes(8192))
    monkeypatch.setenv(MAX_INPUT_ENV, repr(4096 / MB))  # the .gltf fits, the .bin does not
    with bounded(), pytest.raises(ShadelabError, match="real.bin is .* over the input limit"):
        load_mesh(str(gltf))
    monkeypatch.delenv(MAX_INPUT_ENV)

    obj = tmp_path / "tetra.obj"
    obj.write_text("mtllib lib.mtl\nusemtl red\n" + TETRA)
    os.mkfifo(tmp_path / "lib.mtl")
    with bounded():
        mesh = load_mesh(str(obj))
    assert len(mesh.faces) == 4
    assert any("lib.mtl" in w and "named pipe" in w for w in mesh.warnings), mesh.warnings


def test_read_input_refuses_a_file_over_the_limit_from_its_size(tmp_path):
    (tmp_path / "buffer.bin").write_bytes(b"\0" * 12)
    assert read_input(tmp_path / "buffer.bin", limit=12) == b"\0" * 12
    with pytest.raises(ShadelabError, match="over the input limit of 11 bytes"):
        read_input(tmp_path / "buffer.bin", limit=11)


def test_out_of_memory_while_loading_names_the_file(tmp_path, monkeypatch):
    mesh = tmp_path / "tetra.obj"
    mesh.write_text(TETRA)

    def exhausted(*args, **kwargs):
        raise MemoryError()

    monkeypatch.setattr("app.prepared.with_normals", exhausted)
    for command in ("info", "render"):
        if command == "info":
            monkeypatch.setattr("app.info.with_normals", exhausted)
        result = in_process(*args_for(command, mesh, tmp_path))
        assert_clean_error(result, "tetra.obj", "out of memory")
    assert "is too large to load (out of memory)" in result.lines[0]


@pytest.mark.parametrize("make", ["dev-zero link", "sparse over the limit"])
def test_refused_before_reading_in_a_real_process(tmp_path, make):
    """Peak memory: a process that read /dev/zero or the sparse file would grow by gigabytes
    (the attack run measured 3 GB in seconds, and 2.1 GB for 256 MB of zeros)."""
    path = tmp_path / "x.obj"
    if make == "dev-zero link":
        path.symlink_to("/dev/zero")
        extra = []
    else:
        with path.open("wb") as f:
            f.truncate(256 * MB)
        extra = ["--max-input-mb", "100"]
    result = run_cli("info", path, *extra)
    assert_clean_error(result, "x.obj")
    assert result.peak_rss_mb < REFUSED_BEFORE_READING_MB, result.peak_rss_mb
