"""The viewer's frames while the error view's truth is computed, against frames without it.

    python benchmarks/bench_error_view.py [--size 640x480] [--cycles 4] [--scenes PATH ...]

The viewer's frame loop as its window runs it (ViewerCore.frame() and present() into a
window-sized framebuffer, paced at 60 frames a second like the window's frame cap), minus
imgui, on the process's EGL context. Each cycle, side by side: frames with the error view off
("shaded"); then the camera moves one step and rests, so a new truth is computed while
frames go on ("computing": every frame from the move until the heat map shows: the rest
wait, the frames that each do one of the truth's GL renders on the main thread, and those
drawn while the worker thread computes); then frames showing the ready heat map ("heat
map"). Reported per phase: the median frame() + present() time with a
bootstrap interval over the cycles, the 95th percentile and the longest; and the truth's own
time. Wall clock (llvmpipe's GPU timers read ~27x low).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from timing import machine_line

from app.bench.uncertainty import median_interval
from app.gpu.offscreen import renderer_string, shared_context
from app.resources import scenes_dir
from app.viewer.core import ViewerCore

FRAME_SECONDS = 1 / 60  # the window's frame cap
STEADY_FRAMES = 40
WARMUP = 10
TRUTH_LIMIT_SECONDS = 120


def timed_frame(core, window_fbo) -> float:
    start = time.perf_counter()
    core.frame(FRAME_SECONDS)
    core.present(window_fbo)
    core.ctx.finish()
    elapsed = time.perf_counter() - start
    time.sleep(max(0.0, FRAME_SECONDS - elapsed))
    return elapsed * 1e3


def cycle(core, window_fbo, phases: dict, truths: list) -> None:
    core.state.error_view = False
    phases["shaded"].append([timed_frame(core, window_fbo) for _ in range(STEADY_FRAMES)])
    core.state.error_view = True
    core.orbit.orbit(3, 0)  # a new view: its truth must be computed
    computing = []
    deadline = time.monotonic() + TRUTH_LIMIT_SECONDS
    while time.monotonic() < deadline:
        elapsed = timed_frame(core, window_fbo)
        if core.panels and all(p.status == "ready" for p in core.panels):
            break
        computing.append(elapsed)
    else:
        raise SystemExit("the truth took longer than the limit")
    phases["computing"].append(computing)
    truths.append(core.error_view.last_jobs["truth"]["seconds"])
    phases["heat map"].append([timed_frame(core, window_fbo) for _ in range(STEADY_FRAMES)])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--cycles", type=int, default=4)
    parser.add_argument("--scenes", nargs="+", default=[str(scenes_dir() / "torus.toml"),
                                                        str(scenes_dir() / "default.toml")])
    args = parser.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))
    ctx = shared_context()
    window_fbo = ctx.simple_framebuffer(size)
    print(f"renderer: {renderer_string(ctx)}")
    print(machine_line())
    print(f"size {size[0]}x{size[1]}, {args.cycles} cycles, paced at {1 / FRAME_SECONDS:.0f} "
          f"fps; load average {os.getloadavg()[0]:.2f} at the start (shared cores)")
    for path in args.scenes:
        core = ViewerCore(ctx)
        core.open(path)
        core.resize(size)
        for _ in range(WARMUP):
            timed_frame(core, window_fbo)
        phases = {"shaded": [], "computing": [], "heat map": []}
        truths: list[float] = []
        for _ in range(args.cycles):
            cycle(core, window_fbo, phases, truths)
        label = core.panels[0].truth_label
        print(f"\n{Path(path).name}: {core.prepared.face_count:,} faces, {label}; truth "
              f"(worker) median {statistics.median(truths):.2f} s over {len(truths)} views")
        print(f"  {'phase':10} {'frames':>6} {'median ms':>10} {'95% CI':>15} {'p95 ms':>7} "
              f"{'max ms':>7}")
        for name, visits in phases.items():
            pooled = np.concatenate([np.asarray(v) for v in visits if v] or [np.zeros(0)])
            if not len(pooled):
                print(f"  {name:10} no frames")
                continue
            interval = median_interval(visits)
            print(f"  {name:10} {len(pooled):>6} {interval.median:>10.1f} "
                  f"{f'[{interval.low:.1f}, {interval.high:.1f}]':>15} "
                  f"{np.percentile(pooled, 95):>7.1f} {pooled.max():>7.1f}")
        core.release()
    print(f"\nload average at the end: {os.getloadavg()[0]:.2f}")
    window_fbo.release()
    return 0


if __name__ == "__main__":
    sys.exit(main())
