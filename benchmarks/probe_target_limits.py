"""Which render targets the driver really allocates, against app/gpu/limits.py's prediction.

    python benchmarks/probe_target_limits.py

Allocates single buffers at the edge of llvmpipe's per-buffer limit (each up to 2 GB of host
memory, briefly: run it on a machine with 4 GB free) and prints, per case, whether a
framebuffer with that one attachment is complete, next to what check_target predicts. The
table in docs/limits.md#render-targets came from this script.
"""

from __future__ import annotations

import os
import sys

from app.gpu.limits import LLVMPIPE_MAX_BUFFER, DriverLimits, llvmpipe_bytes
from app.gpu.offscreen import shared_context

sys.path.insert(0, os.path.dirname(__file__))
from timing import machine_line  # noqa: E402

# (width, height, samples, dtype, components)
CASES = [(5792, 5792, 4, "f4", 4), (5793, 5793, 4, "f4", 4), (8192, 8192, 0, "f4", 4),
         (11580, 11584, 0, "f4", 4), (11584, 11585, 0, "f4", 4), (16384, 16384, 0, "f1", 4),
         (16384, 8192, 4, "f1", 4), (16384, 16380, 2, "f1", 4), (16384, 16384, 1, "f1", 4),
         (8192, 8192, 4, "f4", 4)]
BYTES = {"f1": 1, "f4": 4, "i4": 4}


def allocates(ctx, kind: str, size, samples: int, dtype: str, components: int) -> bool:
    try:
        if kind == "texture":
            buffer = ctx.texture(size, components, dtype=dtype, samples=samples)
        else:
            buffer = ctx.renderbuffer(size, components, samples=samples, dtype=dtype)
        fbo = ctx.framebuffer([buffer])
    except Exception:  # noqa: BLE001 - moderngl.Error: incomplete or refused
        _ = ctx.error
        return False
    fbo.release()
    buffer.release()
    return True


def main() -> int:
    ctx = shared_context()
    limits = DriverLimits.of(ctx)
    print(machine_line())
    print(f"renderer: {ctx.info['GL_RENDERER']}; GL_MAX_SAMPLES {limits.max_samples}, "
          f"largest side {limits.max_size}; llvmpipe model: {limits.llvmpipe}")
    print(f"{'size':>12} {'samples':>7} {'format':>6} {'kind':>12} {'model MB':>9} "
          f"{'predicted':>9} {'driver':>6}")
    wrong = 0
    for width, height, samples, dtype, components in CASES:
        for kind in ("renderbuffer", "texture"):
            if kind == "texture" and samples:
                predicted_bytes = llvmpipe_bytes((width, height), BYTES[dtype] * components,
                                                 "renderbuffer", samples)  # no mipmaps
            else:
                predicted_bytes = llvmpipe_bytes((width, height), BYTES[dtype] * components,
                                                 kind, samples)
            predicted = predicted_bytes <= LLVMPIPE_MAX_BUFFER
            actual = allocates(ctx, kind, (width, height), samples, dtype, components)
            wrong += predicted != actual
            print(f"{f'{width}x{height}':>12} {samples:>7} {dtype:>6} {kind:>12} "
                  f"{predicted_bytes / 2 ** 20:>9.0f} {'ok' if predicted else 'refuse':>9} "
                  f"{'ok' if actual else 'FAIL':>6}", flush=True)
    print(f"{wrong} predictions differ from the driver")
    return 1 if wrong else 0


if __name__ == "__main__":
    raise SystemExit(main())
