"""Shared by the benchmark scripts: a warmed-up median timer and the machine description."""

from __future__ import annotations

import os
import platform
import statistics
import time

import numpy as np

from app.machine import cpu_name, usable_cores
from app.native import status as native_status


def median_time(run, repeats: int, warmup: int = 1) -> float:
    """Median wall time of `repeats` calls after `warmup` untimed ones (JIT, first touch)."""
    for _ in range(warmup):
        run()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def machine_line() -> str:
    return (f"machine: {cpu_name()}; {os.cpu_count()} cores, {usable_cores()} usable; "
            f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', '(default)')}; Python "
            f"{platform.python_version()}, NumPy {np.__version__}; preparation: "
            f"{native_status()}")
