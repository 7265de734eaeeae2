"""`shadelab render A B C --out-dir DIR`: batch capture in worker processes.

Each CLI run here costs ~1-3 s (a fresh interpreter, EGL, and for --jobs 2 two forked
workers, each with its own context), so the batch runs are few and each checks several things.
"""

from __future__ import annotations

import os
import pty
import signal
import subprocess
import sys
from subprocess import CompletedProcess

import pytest

from app.batch import _worker_signals, expand_inputs, output_names, plan, usable_cores
from app.cli import main as cli_main
from app.meshes.builtins import builtin_arrays
from tests.cli_util import assert_clean_error, run_cli
from tests.paths import REPO

SIZE = "48x32"


def write_obj(path, spec="builtin:icosphere?subdivisions=1"):
    positions, faces = builtin_arrays(spec)
    lines = [f"v {x:.17g} {y:.17g} {z:.17g}" for x, y, z in positions]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines) + "\n")
    return path


def summary_and_errors(stderr: str) -> tuple[str, list[str]]:
    lines = stderr.strip().splitlines()
    assert "Traceback" not in stderr
    return lines[-1], lines[:-1]


def test_batch_images_equal_single_renders_byte_for_byte(tmp_path):
    meshes = tmp_path / "in"
    inputs = [write_obj(meshes / "ball.obj"),
              write_obj(meshes / "ring.obj", "builtin:torus?sections=12&tube_sections=6"),
              "builtin:cube", REPO / "assets" / "scenes" / "two_lights.toml"]
    out = tmp_path / "out"
    result = run_cli("render", *inputs, "--out-dir", out, "--size", SIZE, "--jobs", "2")
    assert result.returncode == 0, result.stderr
    summary, errors = summary_and_errors(result.stderr)
    assert errors == [] and summary.startswith("shadelab: wrote 4 of 4 images into")
    assert "2 workers" in summary
    # the scene file's own mode names its image; the others get the fitted scene's (phong)
    names = {"ball": "ball.phong.png", "ring": "ring.phong.png", "cube": "cube.phong.png",
             "two_lights": "two_lights.phong.png"}
    assert sorted(p.name for p in out.iterdir()) == sorted(names.values())
    for source, name in zip(inputs, names.values(), strict=True):
        single = tmp_path / f"single-{name}"
        assert cli_main(["render", str(source), "-o", str(single), "--size", SIZE]) == 0
        assert (out / name).read_bytes() == single.read_bytes(), name


def test_batch_goes_on_past_bad_inputs_and_exits_1(tmp_path):
    good = write_obj(tmp_path / "good.obj")
    corrupt = tmp_path / "corrupt.ply"
    corrupt.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 99\n")
    missing = tmp_path / "missing.obj"
    pattern = str(tmp_path / "nothing*.stl")
    out = tmp_path / "out"
    result = run_cli("render", corrupt, good, missing, pattern, "builtin:knot", "--out-dir",
                     out, "--size", SIZE, "--mode", "flat", "--jobs", "1")
    assert result.returncode == 1, result.stderr
    summary, errors = summary_and_errors(result.stderr)
    assert summary.startswith(f"shadelab: wrote 1 of 5 images into {out} (4 failed")
    assert len(errors) == 4 and all(e.startswith("shadelab: error: ") for e in errors)
    for name in (corrupt, missing, pattern, "builtin:knot"):
        assert sum(str(name) in e for e in errors) == 1, (name, errors)
    assert "no file matches" in next(e for e in errors if pattern in e)
    assert sorted(p.name for p in out.iterdir()) == ["good.flat.png"]  # nothing partial


def test_glob_patterns_are_expanded_by_shadelab_and_mode_all_is_the_triptych(tmp_path):
    for name in ("b", "a", "c"):
        write_obj(tmp_path / "in" / f"{name}.obj")
    (tmp_path / "in" / "notes.txt").write_text("not a mesh")
    out = tmp_path / "out"
    result = run_cli("render", str(tmp_path / "in" / "*.obj"), "--out-dir", out, "--size",
                     SIZE, "--mode", "all", "--jobs", "1")
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["a.all.png", "b.all.png", "c.all.png"]
    from PIL import Image

    assert Image.open(out / "a.all.png").size[0] == 3 * 48


@pytest.mark.parametrize("args, fragments", [
    (["render", "a.obj", "b.obj", "-o", "{tmp}/x.png"], ["2 inputs need --out-dir"]),
    (["render", "a.obj", "-o", "{tmp}/x.png", "--out-dir", "{tmp}/d"], ["not both"]),
    (["render", "a.obj"], ["needs -o OUT", "--out-dir DIR"]),
    (["render", "a.obj", "-o", "{tmp}/x.png", "--jobs", "2"], ["--jobs needs --out-dir"]),
    (["render", "a.obj", "--out-dir", "{tmp}/d", "--jobs", "0"], ["jobs must be 1..256"]),
    (["render", "a.obj", "--out-dir", "{tmp}/file.txt"], ["file.txt", "is not a folder"]),
])
def test_bad_batch_arguments_are_one_clean_line_with_status_2(tmp_path, capsys, args,
                                                               fragments):
    (tmp_path / "file.txt").write_text("x")
    try:
        status = cli_main([a.format(tmp=tmp_path) for a in args])
    except SystemExit as exc:  # argparse's own refusals exit from inside the parser
        status = exc.code
    assert_clean_error(CompletedProcess(args, status, "", capsys.readouterr().err), *fragments)
    assert not (tmp_path / "d").exists() and not (tmp_path / "x.png").exists()


def test_output_names_tell_colliding_inputs_apart(tmp_path):
    assert output_names(["x/bunny.ply", "builtin:torus?sections=8"]) == [
        "bunny", "torus-sections-8"]
    # same stem, different formats: the extension tells them apart
    assert output_names(["m/bunny.ply", "m/bunny.obj"]) == ["bunny.ply", "bunny.obj"]
    # same file name in different folders: the folder does; unrelated names stay short
    assert output_names(["a/mesh.ply", "b/mesh.ply", "c/cube.obj"]) == [
        "a_mesh.ply", "b_mesh.ply", "cube"]
    # a case-only difference would collide on a case-insensitive file system
    names = output_names(["d/Mesh.ply", "d/mesh.ply"])
    assert len({n.lower() for n in names}) == 2
    # the same file given twice (here once through a symlink) is rendered once
    real = write_obj(tmp_path / "real.obj")
    (tmp_path / "link.obj").symlink_to(real)
    jobs = plan([str(real), str(tmp_path / "link.obj"), str(real)])
    assert [job.source for job in jobs] == [str(real)]


def test_expand_inputs_keeps_literal_paths_and_builtins(tmp_path):
    odd = tmp_path / "odd[1].obj"  # glob characters, but the file exists: taken literally
    odd.write_text("")
    inputs, errors = expand_inputs([str(odd), "builtin:icosphere?subdivisions=1",
                                    str(tmp_path / "*.obj")])
    assert inputs == [str(odd), "builtin:icosphere?subdivisions=1", str(odd)] and not errors


def test_default_jobs_are_the_usable_cores(monkeypatch):
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 3, 5}, raising=False)
    assert usable_cores() == 3


def test_a_worker_ends_on_sigterm_as_a_fresh_process_does():
    """Workers are forked from the command, whose SIGTERM handler raises an exception that a
    pool worker would report as a job's result and then carry on; each worker resets it."""
    previous = signal.signal(signal.SIGTERM, lambda signum, frame: None)
    try:
        _worker_signals()
        assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL
    finally:
        signal.signal(signal.SIGTERM, previous)


@pytest.mark.parametrize("jobs", ["1", "2"])  # 2: the bar's thread starts after the fork
def test_progress_bar_only_on_a_terminal(tmp_path, jobs):
    """With stderr a terminal (a pty), rich draws a progress bar; piped, only plain lines."""
    write_obj(tmp_path / "a.obj")
    primary, secondary = pty.openpty()
    env = {**os.environ, "PYTHONPATH": str(REPO), "COLUMNS": "100"}
    process = subprocess.Popen(
        [sys.executable, "-m", "app", "render", str(tmp_path / "a.obj"), "builtin:cube",
         "--out-dir", str(tmp_path / "out"), "--size", SIZE, "--jobs", jobs],
        stderr=secondary, stdout=subprocess.DEVNULL, env=env, cwd=REPO)
    os.close(secondary)
    seen = b""
    while True:
        try:
            chunk = os.read(primary, 4096)
        except OSError:  # the child closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    os.close(primary)
    assert process.wait(timeout=120) == 0, seen
    text = seen.decode(errors="replace")
    assert "rendering" in text and "\x1b[" in text  # the bar, drawn with terminal codes
    piped = run_cli("render", tmp_path / "a.obj", "--out-dir", tmp_path / "out2", "--size",
                    SIZE)
    assert "\x1b[" not in piped.stderr and piped.stderr.count("\n") == 1
