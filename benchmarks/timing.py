"""Shared by the benchmark scripts: a warmed-up median timer and the machine description."""

from __future__ import annotations

import os
import platform
import statistics
import time

import numpy as np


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


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            return next(line.split(":", 1)[1].strip() for line in cpuinfo
                        if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or platform.machine()


def machine_line() -> str:
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else "?"
    return (f"machine: {cpu_name()}; {os.cpu_count()} cores, {usable} usable; "
            f"LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', '(default)')}; Python "
            f"{platform.python_version()}, NumPy {np.__version__}")
