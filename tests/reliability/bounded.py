"""Each reliability case runs bounded: a hang alarm and an address-space cap, in process or as
a real `python -m app` process (whose own peak RSS is reported), as the fuzz tests do.

The contract every bad input is held to: exit status 2 and exactly one stderr line
`shadelab: error: <file>: <what is wrong>`, no traceback, no "internal error".
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from tests.hard_cases.fuzz import (
    _WRAPPER,
    CHILD_ADDRESS_SPACE,
    HANG_SECONDS,
    REPO,
    hang_alarm,
    memory_guard,
)


@dataclass
class Result:
    status: int
    stdout: str
    stderr: str
    seconds: float
    peak_rss_mb: float | None = None  # real processes only

    @property
    def lines(self) -> list[str]:
        return self.stderr.strip().splitlines()


@contextlib.contextmanager
def bounded(seconds: float = HANG_SECONDS):
    """A hang alarm and an address-space cap around an in-process case."""
    with hang_alarm(seconds), memory_guard():
        yield


def in_process(*args, seconds: float = HANG_SECONDS) -> Result:
    """app.cli.main(args) under `bounded`, with stdout and stderr captured."""
    from app.cli import main

    out, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    with bounded(seconds), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main([str(a) for a in args])
        except SystemExit as exc:  # argparse usage errors
            status = exc.code if isinstance(exc.code, int) else 1
    return Result(status, out.getvalue(), err.getvalue(), time.perf_counter() - start)


def run_cli(*args, env: dict | None = None, cwd: Path | None = None, umask: int | None = None,
            seconds: float = HANG_SECONDS) -> Result:
    """`python -m app ARGS` as a user runs it, under CHILD_ADDRESS_SPACE, killed on a hang;
    reports the app's own peak RSS (through the fuzz tests' wrapper)."""
    full_env = {**os.environ, "PYTHONPATH": str(REPO), **(env or {})}
    full_env.pop("SHADELAB_DEBUG", None)
    command = [sys.executable, "-c", _WRAPPER, str(CHILD_ADDRESS_SPACE), *map(str, args)]
    with tempfile.TemporaryFile() as stdout, tempfile.TemporaryFile() as stderr:
        start = time.perf_counter()
        child = subprocess.Popen(command, cwd=cwd or REPO, stdout=stdout, stderr=stderr,
                                 stdin=subprocess.DEVNULL, env=full_env,
                                 start_new_session=True,
                                 preexec_fn=None if umask is None else lambda: os.umask(umask))
        try:
            status = child.wait(timeout=seconds)
        except subprocess.TimeoutExpired:
            os.killpg(child.pid, signal.SIGKILL)
            child.wait()
            raise AssertionError(f"hang: no exit after {seconds} s: {args}") from None
        seconds_taken = time.perf_counter() - start
        stdout.seek(0)
        stderr.seek(0)
        text = stdout.read().decode("utf-8", "replace")
        body, _, peak = text.rstrip("\n").rpartition("\n")
        if not peak.strip().isdigit():  # the wrapper died before printing
            body, peak = text, "0"
        return Result(status, body, stderr.read().decode("utf-8", "replace"), seconds_taken,
                      int(peak) / 1024)


def assert_clean_error(result: Result, *fragments: str) -> str:
    """Exit 2, one line `shadelab: error: ...` holding every fragment, nothing else."""
    assert "Traceback" not in result.stderr, result.stderr
    assert "internal error" not in result.stderr, result.stderr
    assert result.status == 2, (result.status, result.stderr)
    assert len(result.lines) == 1, result.stderr
    line = result.lines[0]
    assert line.startswith("shadelab: error: "), line
    for fragment in fragments:
        assert fragment in line, (fragment, line)
    return line
