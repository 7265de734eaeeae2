"""keep_freed_memory: a capture's freed big arrays stay in the heap for the next ones, instead
of being unmapped (and faulted in again). Run in child processes: the policy is per process."""

from __future__ import annotations

import platform
import subprocess
import sys

import pytest

from tests.paths import REPO

PROBE = """
import sys
import numpy as np
from app.heap import keep_freed_memory

def resident_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20

if sys.argv[1] == "keep":
    assert keep_freed_memory()
before = resident_mb()
block = np.ones(100 * 2**20 // 8)  # 100 MB, every page touched
del block
kept = resident_mb() - before
again = np.ones(100 * 2**20 // 8)  # served from the kept pages: no growth beyond them
print(f"{kept:.0f} {resident_mb() - before:.0f}")
"""


def _probe(mode: str) -> tuple[float, float]:
    result = subprocess.run([sys.executable, "-c", PROBE, mode], cwd=REPO, check=True,
                            capture_output=True, text=True)
    kept, after = result.stdout.split()
    return float(kept), float(after)


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="the policy is glibc's mallopt")
def test_freed_arrays_stay_for_the_next_ones():
    kept, after = _probe("keep")
    assert kept > 90  # the 100 MB freed stayed resident, ready for reuse
    assert after < kept + 10  # and the next 100 MB reused them
    default_kept, _ = _probe("default")
    assert default_kept < 10  # without it, glibc unmaps a freed 100 MB array at once
