"""The bad-input property, and how the fuzz tests reach it: in process and as a real process.

The property (docs/numerics.md#fuzzing), for `shadelab render PATH -o OUT.npz`: either exit 0 with a
valid .npz whose every float is finite, or exit 2 with exactly one stderr line `shadelab: error:
...`; never a traceback, never `shadelab: internal error`, never a hang, never a partial output (the
output folder holds only OUT, which on failure is the untouched sentinel written before the run),
never memory beyond what the input's size justifies (real processes only).

Budget: FUZZ_EXAMPLES hypothesis examples per strategy and FUZZ_SCALE variants per corrupted
file, from SHADELAB_FUZZ_SCALE (default 1); the long run is documented in docs/numerics.md.
"""

from __future__ import annotations

import contextlib
import io
import os
import signal
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
FUZZ_SCALE = max(1, int(os.environ.get("SHADELAB_FUZZ_SCALE", "1")))
FUZZ_EXAMPLES = 100 * FUZZ_SCALE
HANG_SECONDS = 30.0  # "a few seconds": a render here takes ~1 s on a loaded 2-core machine
SENTINEL = b"sentinel: an existing output file that a failed run must not touch\n"
RENDER_SIZE = "16x16"  # the document's own size is still validated; renders stay cheap
# Address-space caps: a runaway allocation fails instead of paging the shared machine out. A
# child needs < 2 GiB (llvmpipe included); in process, what is mapped already plus 3 GiB.
CHILD_ADDRESS_SPACE = 4 << 30
GUARD_HEADROOM = 3 << 30


def hypothesis_settings():
    """The fuzz strategies' budget: FUZZ_EXAMPLES examples, reproducible, no deadline."""
    from hypothesis import HealthCheck, settings

    return settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize=True,
                    database=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


class Hang(BaseException):
    """Raised by the alarm in an in-process run; BaseException, so main() cannot swallow it."""


@dataclass
class Outcome:
    status: int
    stderr: str
    seconds: float
    peak_rss_mb: float | None = None  # real processes only


@contextlib.contextmanager
def memory_guard(headroom: int = GUARD_HEADROOM):
    """Cap this process's address space at what it maps now plus `headroom` (RLIMIT_AS), so a
    runaway allocation is a MemoryError (which the property rejects), not the OOM killer."""
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as statm:
        mapped = int(statm.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    cap = mapped + headroom if hard == resource.RLIM_INFINITY else min(hard, mapped + headroom)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


# Runs `python -m app ARGS` as its own child and reports that child's peak RSS. A child's
# ru_maxrss includes the high-water mark of every address space it had, the one it was forked
# with included: a process forked straight from pytest (hundreds of MB after the in-process
# fuzz) would report pytest's size. Forked from this small wrapper, it reports its own.
_WRAPPER = """
import os, resource, sys
limit = int(sys.argv[1])
resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
pid = os.fork()
if pid == 0:
    os.execv(sys.executable, [sys.executable, "-m", "app", *sys.argv[2:]])
_, status, usage = os.wait4(pid, 0)
print(usage.ru_maxrss)
code = os.waitstatus_to_exitcode(status)
sys.exit(code if code >= 0 else 128 - code)
"""


@contextlib.contextmanager
def hang_alarm(seconds: float):
    """Raise Hang in this process if the block runs longer than `seconds`."""
    def alarm(signum, frame):
        raise Hang(f"no result after {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def prepare_output(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    out = folder / "out.npz"
    out.write_bytes(SENTINEL)
    return out


def render_args(path, out: Path, extra=()) -> list[str]:
    return ["render", str(path), "-o", str(out), "--size", RENDER_SIZE, *extra]


def run_in_process(args: list[str]) -> Outcome:
    """app.cli.main with stderr captured and an alarm against hangs."""
    from app.cli import main

    def alarm(signum, frame):
        raise Hang(f"no result after {HANG_SECONDS} s: {args}")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, HANG_SECONDS)
    stderr = io.StringIO()
    start = time.perf_counter()
    try:
        # A RuntimeWarning (NaN or inf arithmetic) outside the loaders' own captured blocks
        # is an error here: it is how a NaN projection rendered an empty image, silently.
        with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()), \
                warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            status = main(args)
    except SystemExit as exc:  # argparse usage errors exit through SystemExit
        status = exc.code if isinstance(exc.code, int) else 1
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    return Outcome(status, stderr.getvalue(), time.perf_counter() - start)


def run_process(args: list[str], cwd: Path | None = None) -> Outcome:
    """`python -m app ...` as a user runs it, under CHILD_ADDRESS_SPACE; its own peak RSS;
    killed (with its wrapper) on a hang."""
    import tempfile

    env = {**os.environ, "PYTHONPATH": str(REPO)}
    env.pop("SHADELAB_DEBUG", None)
    command = [sys.executable, "-c", _WRAPPER, str(CHILD_ADDRESS_SPACE), *args]
    with tempfile.TemporaryFile() as stdout, tempfile.TemporaryFile() as stderr:
        start = time.perf_counter()  # files, not pipes: a full pipe could block the child
        wrapper = subprocess.Popen(command, cwd=cwd or REPO, stdout=stdout, stderr=stderr,
                                   env=env, start_new_session=True)
        try:
            status = wrapper.wait(timeout=HANG_SECONDS)
        except subprocess.TimeoutExpired:
            os.killpg(wrapper.pid, signal.SIGKILL)  # the wrapper and the app it runs
            wrapper.wait()
            raise AssertionError(f"hang: no exit after {HANG_SECONDS} s: {args}") from None
        seconds = time.perf_counter() - start
        stdout.seek(0)
        stderr.seek(0)
        peak_kib = stdout.read().decode().split()[-1]  # the app's stdout is unused by render
        return Outcome(status, stderr.read().decode("utf-8", "replace"), seconds,
                       int(peak_kib) / 1024)


def check(outcome: Outcome, out: Path, what: str = "") -> bool:
    """Assert the property; returns True for a successful render, False for a clean error."""
    label = f"{what}: " if what else ""
    lines = outcome.stderr.strip().splitlines()
    assert "Traceback" not in outcome.stderr, f"{label}traceback:\n{outcome.stderr}"
    assert "internal error" not in outcome.stderr, f"{label}{outcome.stderr}"
    # every fuzz input is small: running out of memory means something allocated what the
    # input's size does not justify (in process, under memory_guard's cap)
    assert "out of memory" not in outcome.stderr, f"{label}{outcome.stderr}"
    assert sorted(p.name for p in out.parent.iterdir()) == [out.name], \
        f"{label}output folder holds {sorted(p.name for p in out.parent.iterdir())}"
    if outcome.status == 0:
        with np.load(out) as data:
            for name in ("color", "depth"):
                assert np.isfinite(data[name]).all(), f"{label}non-finite {name}"
            face = data["face"]
            assert face.dtype == np.int32 and face.min() >= -1, label
            assert data["color"].shape[-3:] == (16, 16, 3), label
        return True
    assert outcome.status == 2, f"{label}exit {outcome.status}: {outcome.stderr}"
    assert len(lines) == 1 and lines[0].startswith("shadelab: error: "), \
        f"{label}stderr is not one error line:\n{outcome.stderr}"
    assert out.read_bytes() == SENTINEL, f"{label}a failed run touched the existing output"
    return False
