"""Frame time for the HUD: GPU timer queries where the driver's are real, wall time otherwise.

On llvmpipe (and other software rasterisers, app/gpu/drivers.py) GL_TIME_ELAPSED reads ~27x
below the wall time (docs/llvmpipe.md#timer-queries), so there the draw is timed with
perf_counter around the draw and ctx.finish(). On a GPU a timer query is used, read one frame
late so reading it never stalls the pipeline.
"""

from __future__ import annotations

import statistics
import time
from collections import deque

from app.gpu.drivers import is_software

WINDOW = 30  # frames in the HUD's running median


class FrameTimer:
    """Times one draw per frame; `median_ms` is the running median over the last frames."""

    def __init__(self, ctx, renderer: str):
        self.ctx = ctx
        self.use_queries = not is_software(renderer)
        self.source = "GPU timer" if self.use_queries else "wall clock"
        self._samples: deque[float] = deque(maxlen=WINDOW)
        self._queries = [ctx.query(time=True), ctx.query(time=True)] if self.use_queries else []
        self._pending = [False, False]
        self._frame = 0

    def measure(self, draw) -> None:
        """Run draw() and record how long the GPU (or the whole draw) took."""
        if not self.use_queries:
            start = time.perf_counter()
            draw()
            self.ctx.finish()
            self._samples.append((time.perf_counter() - start) * 1e3)
            return
        slot = self._frame % 2
        self._frame += 1
        query = self._queries[slot]
        if self._pending[slot]:  # this slot's query is a frame old: read it before reuse
            self._samples.append(query.elapsed / 1e6)
        with query:
            draw()
        self._pending[slot] = True

    @property
    def median_ms(self) -> float | None:
        return statistics.median(self._samples) if self._samples else None

    def reset(self) -> None:
        self._samples.clear()

    def release(self) -> None:
        self._queries = []  # moderngl queries have no release(); they go with their context
