"""Outputs under hostile conditions: odd names, signals during a write, stale temporaries, the
umask and existing modes, report folders published whole, a reader that goes away.

Every case runs under a hang alarm and an address-space cap (tests/reliability/bounded.py).
"""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from app.driver_output import held_stderr
from app.errors import ShadelabError
from app.io import (
    STALE_SECONDS,
    discard_folder,
    publish_folder,
    remove_stale_temporaries,
    staging_folder,
    temporary_name,
)
from tests.hard_cases.fuzz import REPO
from tests.reliability.bounded import assert_clean_error, bounded, in_process, run_cli

pytestmark = pytest.mark.gl

LONG = "o" * 300


def dead_pid() -> int:
    child = subprocess.Popen(["true"])
    child.wait()
    return child.pid


def mode_of(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_names_too_long_for_the_file_system(tmp_path):
    for args in (["render", "builtin:cube", "-o", tmp_path / f"{LONG}.png"],
                 ["demo", "-o", tmp_path / f"{LONG}.png"],
                 ["compare", "builtin:cube", "--size", "8x8", "--out", tmp_path / LONG],
                 ["bench", "--quick", "--out", tmp_path / LONG]):
        assert_clean_error(in_process(*args), "too long for the file system")
    assert list(tmp_path.iterdir()) == []


def test_an_output_folder_behind_a_link_loop_or_a_file(tmp_path):
    (tmp_path / "loop").symlink_to("loop")
    assert_clean_error(in_process("render", "builtin:cube", "-o", tmp_path / "loop" / "x.png"),
                       "symbolic link loop")
    (tmp_path / "file").write_text("not a folder")
    assert_clean_error(in_process("render", "builtin:cube", "-o", tmp_path / "file" / "x.png"),
                       "not a folder")
    assert_clean_error(in_process("bench", "--quick", "--out", tmp_path / "file"),
                       "exists and is not a folder")


def test_a_new_file_gets_the_mode_the_umask_allows(tmp_path):
    out = tmp_path / "new.png"  # a real process, as a user's shell sets the umask
    result = run_cli("render", "builtin:cube", "-o", out, "--size", "8x8", umask=0o077)
    assert result.status == 0, result.stderr
    assert mode_of(out) == 0o600
    for umask, expected in ((0o022, 0o644), (0o002, 0o664)):  # in process: cheaper
        saved = os.umask(umask)
        try:
            out = tmp_path / f"new-{umask:o}.png"
            assert in_process("render", "builtin:cube", "-o", out, "--size", "8x8").status == 0
        finally:
            os.umask(saved)
        assert mode_of(out) == expected


@pytest.mark.parametrize("existing", [0o600, 0o640, 0o604])
def test_a_replaced_file_keeps_its_mode(tmp_path, existing):
    out = tmp_path / "kept.npy"
    out.write_bytes(b"old")
    out.chmod(existing)
    assert in_process("render", "builtin:cube", "-o", out, "--size", "8x8").status == 0
    assert mode_of(out) == existing and out.read_bytes() != b"old"


# A render whose .npz writer stalls half way, as a real process, to be signalled mid-write.
STALLED_WRITE = textwrap.dedent("""
    import signal, sys, time
    import numpy as np
    signal.signal(signal.SIGINT, signal.default_int_handler)  # even if started ignoring it
    def stalled(f, **arrays):
        f.write(b"half a file")
        f.flush()
        time.sleep(60)
    np.savez = stalled
    from app.cli import main
    sys.exit(main(sys.argv[1:]))
""")


@pytest.mark.parametrize("sig, status, said", [(signal.SIGTERM, 143, "terminated"),
                                               (signal.SIGINT, 130, "interrupted")])
def test_a_signal_during_a_write_removes_the_temporary(tmp_path, sig, status, said):
    out = tmp_path / "out.npz"
    out.write_bytes(b"sentinel")
    child = subprocess.Popen([sys.executable, "-c", STALLED_WRITE, "render", "builtin:cube",
                              "-o", str(out), "--size", "8x8"], cwd=REPO,
                             env={**os.environ, "PYTHONPATH": str(REPO)},
                             stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]:
            assert child.poll() is None and time.monotonic() < deadline, "no temporary appeared"
            time.sleep(0.05)
        child.send_signal(sig)
        _, stderr = child.communicate(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == status, stderr
    assert stderr.strip() == f"shadelab: {said}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.npz"]
    assert out.read_bytes() == b"sentinel"  # the existing file was not touched


def test_stale_temporaries_of_our_own_naming_are_removed_by_a_later_write(tmp_path):
    gone, old = dead_pid(), time.time() - 2 * STALE_SECONDS
    stale = tmp_path / f".x.png.shadelab-{gone}-0123abcd.tmp"
    stale_folder = tmp_path / f".bench-out.shadelab-{gone}-4567cdef.tmp"
    young = tmp_path / f".y.png.shadelab-{gone}-89abcdef.tmp"
    alive = tmp_path / f".z.png.shadelab-{os.getppid()}-01234567.tmp"
    others = [tmp_path / ".x.png.1234.tmp", tmp_path / ".notes.tmp"]
    for path in (stale, young, alive, *others):
        path.write_bytes(b"partial")
    stale_folder.mkdir()
    (stale_folder / "report.md").write_text("half")
    for path in (stale, stale_folder, alive, *others):
        os.utime(path, (old, old))
    assert in_process("render", "builtin:cube", "-o", tmp_path / "new.png", "--size",
                      "8x8").status == 0
    left = {p.name for p in tmp_path.iterdir()}
    assert stale.name not in left and stale_folder.name not in left
    assert {young.name, alive.name, "new.png", *(p.name for p in others)} == left


def test_temporary_names_stay_within_the_name_limit(tmp_path):
    name = temporary_name(tmp_path / ("n" * 250 + ".png"))
    assert len(os.fsencode(name)) <= 255 and name.endswith(".tmp")
    (tmp_path / name).write_bytes(b"x")  # the file system takes it
    assert remove_stale_temporaries(tmp_path, now=time.time() + 2 * STALE_SECONDS) == []


def test_a_report_folder_is_published_whole_or_not_at_all(tmp_path):
    final = tmp_path / "report"
    staging = staging_folder(final)
    (staging / "report.md").write_text("new")
    assert not final.exists()  # nothing under the final name while the run goes on
    assert publish_folder(staging, final) == final and (final / "report.md").read_text() == "new"
    assert not staging.exists()

    (final / "mine.txt").write_text("the user's own file")
    staging = staging_folder(final)
    (staging / "report.md").write_text("newer")
    (staging / "extra.png").write_bytes(b"png")
    publish_folder(staging, final)
    assert {p.name: p.read_bytes() for p in final.iterdir()} == {
        "report.md": b"newer", "extra.png": b"png", "mine.txt": b"the user's own file"}

    staging = staging_folder(final)  # a run that fails (a full disk, an exception, SIGTERM)
    (staging / "report.md").write_text("half")
    discard_folder(staging)
    assert (final / "report.md").read_text() == "newer"
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    with pytest.raises(ShadelabError, match="exists and is not a folder"):
        staging_folder(final / "mine.txt")


@pytest.mark.parametrize("args, status", [
    (["info", "builtin:cube", "--json"], 141),
    (["compare", "builtin:cube", "--size", "8x8"], 141),
    (["--help"], 0),  # argparse itself ignores a failed write of its help
])
def test_a_reader_that_goes_away_ends_the_command_quietly(args, status):
    child = subprocess.Popen([sys.executable, "-m", "app", *args], cwd=REPO,
                             env={**os.environ, "PYTHONPATH": str(REPO)},
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    child.stdout.close()  # `| head -0`: the reader is gone before the first line
    with bounded():
        stderr = child.stderr.read().decode()
        child.wait()
    assert stderr == ""
    assert child.returncode == status  # 141 = 128 + SIGPIPE, what a shell reports for a C tool


def test_what_a_driver_prints_is_held_back(capfd, monkeypatch):
    with held_stderr() as held:
        os.write(2, b"libEGL warning: something the driver says\n")
    assert capfd.readouterr().err == ""
    assert held.first() == "libEGL warning: something the driver says"
    monkeypatch.delenv("SHADELAB_DEBUG", raising=False)
    held.release()  # a context that works: its chatter is dropped ...
    assert capfd.readouterr().err == ""
    monkeypatch.setenv("SHADELAB_DEBUG", "1")
    held.release()  # ... unless asked for
    assert "libEGL warning" in capfd.readouterr().err
