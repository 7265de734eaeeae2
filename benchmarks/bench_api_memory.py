"""Host memory of the Python API over many renders of varying sizes (the target cache's bound).

    python benchmarks/bench_api_memory.py [--renders 500] [--sizes 50] [--unbounded]

app.render keeps a few render targets for reuse (app/gpu/engine.py TARGET_CACHE, least
recently used out first); one target per distinct size, kept for ever, grew RSS from 156 to
1,520 MB over 40 renders of about 1000². This renders a cube `--renders` times at `--sizes`
distinct sizes between about 256² and 1024², float (analysis) and 8-bit targets alternating,
and prints the resident set size every 50 renders. `--unbounded` lifts the cache's limit,
to show what it prevents. The numbers are memory, not speed: the machine's load does not
move them much.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import app
from app import api
from app.gpu.engine import TARGET_CACHE

sys.path.insert(0, os.path.dirname(__file__))
from timing import machine_line  # noqa: E402


def rss_mb() -> float:
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2 ** 20


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--renders", type=int, default=500)
    parser.add_argument("--sizes", type=int, default=50)
    parser.add_argument("--unbounded", action="store_true")
    args = parser.parse_args()
    prepared = api.prepare(app.load("builtin:cube"))
    engine = api.engine("gl")
    if args.unbounded:
        engine.target_limit = 10 ** 9
    step = 768 / max(1, args.sizes - 1)
    sizes = [(256 + round(k * step), 1024 - round(k * step * 0.5)) for k in range(args.sizes)]
    print(machine_line())
    print(f"renderer: {engine.renderer_string}; load average {os.getloadavg()[0]:.1f}")
    print(f"{args.renders} renders at {len(sizes)} sizes from {sizes[0][0]}x{sizes[0][1]} to "
          f"{sizes[-1][0]}x{sizes[-1][1]}; target cache "
          f"{'unbounded' if args.unbounded else f'LRU of {TARGET_CACHE}'}")
    start, baseline = time.perf_counter(), rss_mb()
    print(f"{'renders':>8} {'RSS MB':>8} {'targets':>8}")
    print(f"{0:>8} {baseline:>8.0f} {len(engine._targets):>8}")
    peak, at_fifty = baseline, None
    for k in range(args.renders):
        app.render(prepared, size=sizes[(k * 7) % len(sizes)], analysis=k % 2 == 0)
        peak = max(peak, rss_mb())
        if (k + 1) % 50 == 0 or k + 1 == args.renders:
            print(f"{k + 1:>8} {rss_mb():>8.0f} {len(engine._targets):>8}", flush=True)
            at_fifty = rss_mb() if at_fifty is None else at_fifty
    print(f"peak {peak:.0f} MB; from render 50 to the last the RSS moved by "
          f"{rss_mb() - at_fifty:+.0f} MB; {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
