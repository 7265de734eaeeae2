"""Speed against error: `shadelab bench` (entry point bench_main; see app/bench/main.py)."""

from __future__ import annotations


def bench_main(args) -> int:
    from app.bench.main import bench_main as run

    return run(args)
