"""Viewer frame time at 1280x720, per mode and in the comparison view, against its target.

    python benchmarks/bench_viewer.py [--size 1280x720] [--repeats 30] [--meshes SPEC ...]

Each frame is what the viewer's window does per frame, minus imgui: ViewerCore.frame()
(uniforms, the draw into the window-sized offscreen 8-bit target, ctx.finish() for the wall
clock) plus present() (the copy to a window-sized framebuffer), on the process's EGL context.
Warm-up frames first (llvmpipe JIT-compiles each program on first use), then the median and
the 90th percentile of the repeats, wall clock (llvmpipe's GPU timers read ~27x low). Each
view twice: back faces skipped where the viewer does so (closed meshes, app/viewer/cull.py),
then with every face drawn, as `shadelab render` does. The target: >= 30 fps (<= 33.3 ms)
for the 20k-face mesh in every mode.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

from app.gpu.offscreen import shared_context
from app.shading import MODE_NAMES
from app.viewer.core import ViewerCore

MESHES = ("builtin:icosphere?subdivisions=5", "builtin:icosphere?subdivisions=7")  # 20k, 330k
TARGET_MS = 1000.0 / 30
WARMUP = 5


def frame_times(core: ViewerCore, window_fbo, repeats: int) -> list[float]:
    for _ in range(WARMUP):
        core.frame(0.0)
        core.present(window_fbo)
    core.ctx.finish()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        core.frame(0.0)
        core.present(window_fbo)
        core.ctx.finish()
        times.append((time.perf_counter() - start) * 1e3)
    return times


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="1280x720")
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--meshes", nargs="+", default=list(MESHES))
    args = parser.parse_args(argv)
    size = tuple(int(v) for v in args.size.lower().split("x"))

    ctx = shared_context()
    window_fbo = ctx.simple_framebuffer(size)  # stands in for the window's framebuffer
    print(f"renderer: {ctx.info['GL_RENDERER']} ({ctx.info['GL_VERSION']})")
    print(f"cores: {os.cpu_count()}, LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', 'unset')}"
          f", python {sys.version.split()[0]}, size {size[0]}x{size[1]}, "
          f"{args.repeats} frames after {WARMUP} warm-up frames, load average "
          f"{os.getloadavg()[0]:.2f} (other processes share these cores)")
    print(f"{'mesh':36} {'faces':>7} {'view':>8} {'back faces':>10} {'median ms':>10} "
          f"{'p90 ms':>7} {'fps':>6}  >= 30 fps")
    for spec in args.meshes:
        core = ViewerCore(ctx)
        core.open(spec)
        core.resize(size)
        may_cull = core.cull.may_cull
        for view in (*MODE_NAMES, "compare"):
            if view == "compare":
                core.state.compare = True
            else:
                core.act(f"mode:{view}")
            for skip in (True, False):  # the viewer's choice, then every face drawn
                core.cull.may_cull = may_cull if skip else (lambda *_: False)
                times = frame_times(core, window_fbo, args.repeats)
                median = statistics.median(times)
                p90 = statistics.quantiles(times, n=10)[-1]
                faces = "skipped" if core.culled else "drawn"
                print(f"{spec:36} {core.prepared.face_count:>7} {view:>8} {faces:>10} "
                      f"{median:>10.1f} {p90:>7.1f} {1000 / median:>6.1f}  "
                      f"{'yes' if median <= TARGET_MS else 'NO'}")
        core.release()
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
    window_fbo.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
