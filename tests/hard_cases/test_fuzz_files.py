"""Corrupted copies of every file in ../shared/meshes through `shadelab render`.

Each file is truncated at several points (1 byte, a third, two thirds, all but the last byte)
and copied with random bytes replaced, all seeded by the file's name; SHADELAB_FUZZ_SCALE
adds truncation points and flip copies. Most runs call app.cli.main in this process; a
sample (and the declared-size attacks) run as real processes, whose peak memory is bounded
by what the file's size justifies. tests/meshes/test_mesh_files.py keeps a small sample of its own
at the loader level.
"""

from __future__ import annotations

import random
import shutil
import struct
import zlib
from pathlib import Path

import pytest

from tests.hard_cases.fuzz import (
    FUZZ_SCALE,
    check,
    memory_guard,
    prepare_output,
    render_args,
    run_in_process,
    run_process,
)
from tests.paths import SHARED_MESHES

pytestmark = pytest.mark.gl

SHARED_FILES = sorted(p.name for p in SHARED_MESHES.iterdir()) if SHARED_MESHES.is_dir() else []
# Files another one refers to: a corrupted copy is loaded with its companions beside it.
COMPANIONS = {"2CylinderEngine_draco.gltf": ["2CylinderEngine.bin"]}


def corrupted_copies(name: str, data: bytes) -> list[tuple[str, bytes]]:
    rng = random.Random(zlib.crc32(name.encode()))
    size = len(data)
    cuts = {1, size // 3, 2 * size // 3, size - 1}
    cuts |= {rng.randrange(1, size) for _ in range(2 * (FUZZ_SCALE - 1))}
    copies = [(f"cut at {cut}", data[:cut]) for cut in sorted(c for c in cuts if 0 < c < size)]
    for k in range(2 * FUZZ_SCALE):
        flipped = bytearray(data)
        for _ in range(rng.choice([1, 4, 16])):
            flipped[rng.randrange(size)] = rng.randrange(256)
        copies.append((f"flips #{k}", bytes(flipped)))
    return copies


def write_copy(folder: Path, name: str, data: bytes) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for companion in COMPANIONS.get(name, []):
        shutil.copy(SHARED_MESHES / companion, folder / companion)
    path = folder / name
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("name", SHARED_FILES or ["(absent)"])
def test_corrupted_copies_end_in_a_render_or_one_clean_error(name, shared_meshes, tmp_path):
    data = (shared_meshes / name).read_bytes()
    outcomes = []
    with memory_guard():
        for k, (what, corrupt) in enumerate(corrupted_copies(name, data)):
            path = write_copy(tmp_path / f"in{k}", name, corrupt)
            out = prepare_output(tmp_path / f"out{k}")
            outcomes.append(check(run_in_process(render_args(path, out)), out,
                                  f"{name} {what}"))
    assert len(outcomes) >= 5


# ------------------------------------------------------------------------- real processes

RSS_PER_FILE_BYTE = 100  # bytes of peak RSS per byte of input: 4x the worst intact mesh
RSS_SLACK_MB = 40  # allocator and import noise between two runs of the same program


@pytest.fixture(scope="module")
def baseline_rss(tmp_path_factory, shared_meshes):
    """Peak RSS (MiB) of rendering a 1 KB mesh file: the interpreter, NumPy, trimesh, GL."""
    folder = tmp_path_factory.mktemp("baseline")
    path = write_copy(folder / "in", "box.obj", (shared_meshes / "box.obj").read_bytes())
    out = prepare_output(folder / "out")
    outcome = run_process(render_args(path, out))
    assert check(outcome, out, "baseline")
    return outcome.peak_rss_mb


def rss_bound(baseline_mb: float, file_bytes: int) -> float:
    return baseline_mb + RSS_SLACK_MB + RSS_PER_FILE_BYTE * file_bytes / 2 ** 20


def test_intact_meshes_stay_within_the_memory_per_byte_the_bound_assumes(baseline_rss,
                                                                         shared_meshes,
                                                                         tmp_path, measure):
    # Where RSS_PER_FILE_BYTE comes from: the largest intact shared meshes, rendered.
    for name in ("cycloidal.ply", "bob_tri.obj", "rear_case.stl"):
        size = (shared_meshes / name).stat().st_size
        out = prepare_output(tmp_path / name)
        outcome = run_process(render_args(shared_meshes / name, out))
        assert check(outcome, out, name)
        per_byte = (outcome.peak_rss_mb - baseline_rss) * 2 ** 20 / size
        measure(f"{name} RSS growth per file byte", per_byte)
        measure(f"{name} seconds", outcome.seconds)
        assert per_byte <= RSS_PER_FILE_BYTE / 2, (name, per_byte)


SAMPLED = ["bunny.ply", "cycloidal.ply", "Spider_binary.stl", "bob_tri.obj", "Duck.glb",
           "2CylinderEngine_draco.gltf", "Cube_quads.off", "newell_teapot.patches"]


def test_a_sample_of_corrupted_copies_as_real_processes(baseline_rss, shared_meshes, tmp_path,
                                                        measure):
    # The same property seen from outside: exit status, stderr, files, and peak memory.
    worst = 0.0
    for name in SAMPLED:
        data = (shared_meshes / name).read_bytes()
        copies = corrupted_copies(name, data)
        for k in (1, len(copies) - 1):  # a truncation and a flip copy
            what, corrupt = copies[k]
            path = write_copy(tmp_path / f"{name}-{k}", name, corrupt)
            out = prepare_output(tmp_path / f"{name}-{k}-out")
            outcome = run_process(render_args(path, out))
            check(outcome, out, f"{name} {what}")
            assert outcome.peak_rss_mb <= rss_bound(baseline_rss, len(corrupt)), \
                (name, what, outcome.peak_rss_mb)
            worst = max(worst, outcome.seconds)
    measure("slowest run (s)", worst)


def declared_huge(count: int) -> dict[str, bytes]:
    """Tiny files whose headers declare `count` elements."""
    facet = struct.pack("<12fH", 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0)
    return {
        "huge.stl": b"\0" * 80 + struct.pack("<I", count) + facet * 2,
        "huge.off": f"OFF\n{count} {count} 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n".encode(),
        "huge.ply": (f"ply\nformat binary_little_endian 1.0\nelement vertex {count}\n"
                     "property float x\nproperty float y\nproperty float z\n"
                     f"element face {count}\nproperty list uchar int vertex_indices\n"
                     "end_header\n").encode() + struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0),
        "huge.obj": b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" + f"f 1 2 {count}\n".encode(),
    }


@pytest.mark.parametrize("count", [10 ** 9, 10 ** 7])
def test_a_header_declaring_huge_counts_is_refused_before_allocating(baseline_rss, tmp_path,
                                                                     count, measure):
    # A billion faces in ~200 bytes, and ten million (which, unlike a billion, would fit in
    # memory: allocating them would show in the peak RSS): refused with one clean error, the
    # process's memory no larger than for any tiny file.
    for name, data in declared_huge(count).items():
        path = write_copy(tmp_path / name, name, data)
        out = prepare_output(tmp_path / f"{name}-out")
        outcome = run_process(render_args(path, out))
        assert not check(outcome, out, name), f"{name} declaring {count} rendered"
        assert outcome.peak_rss_mb <= rss_bound(baseline_rss, len(data)), \
            (name, outcome.peak_rss_mb, baseline_rss)
        measure(f"{name} peak RSS - baseline (MiB)", outcome.peak_rss_mb - baseline_rss)
