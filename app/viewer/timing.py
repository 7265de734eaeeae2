"""Frame time for the HUD: GPU timer queries where the driver's are real, wall time otherwise.

On llvmpipe (and other software rasterisers, app/gpu/drivers.py) GL_TIME_ELAPSED reads ~27x
below the wall time (docs/llvmpipe.md#timer-queries), so there the draw is timed with
perf_counter around the draw and ctx.finish(). On a GPU a timer query is used, read one frame
late so reading it never stalls the pipeline.

Each view of a frame (the comparison view's panels) is timed on its own, so every panel
carries its own draw time; the frame's time is the sum of its views'.
"""

from __future__ import annotations

import statistics
import time
from collections import deque

from app.gpu.drivers import is_software

WINDOW = 30  # frames in the HUD's running median
FRAME = "frame"  # the key of a frame drawn as one part


class FrameTimer:
    """Times the parts of each frame; `median_ms` is the running median of whole frames,
    `part_median_ms(key)` that of one part (one panel)."""

    def __init__(self, ctx, renderer: str):
        self.ctx = ctx
        self.use_queries = not is_software(renderer)
        self.source = "GPU timer" if self.use_queries else "wall clock"
        self._samples: deque[float] = deque(maxlen=WINDOW)
        self._parts: dict[str, deque[float]] = {}
        self._queries: dict[str, list] = {}  # key -> two queries, used in turn
        self._pending: dict[str, list[bool]] = {}
        self._frame = 0
        self._keys: tuple[str, ...] = ()

    def measure(self, draw) -> None:
        """Run draw() and record how long the GPU (or the whole draw) took."""
        self.measure_parts([(FRAME, draw)])

    def measure_parts(self, parts) -> None:
        """Run each (key, draw) of one frame in turn, timing each on its own."""
        keys = tuple(key for key, _ in parts)
        if keys != self._keys:  # another set of panels: their old times mean nothing now
            self._keys = keys
            self._parts = {key: deque(maxlen=WINDOW) for key in keys}
            self._pending = {key: [False, False] for key in self._pending}
        if not self.use_queries:
            total = 0.0
            for key, draw in parts:
                start = time.perf_counter()
                draw()
                self.ctx.finish()
                elapsed = (time.perf_counter() - start) * 1e3
                self._parts[key].append(elapsed)
                total += elapsed
            self._samples.append(total)
            return
        slot = self._frame % 2
        self._frame += 1
        read = []
        for key, draw in parts:
            if key not in self._queries:
                self._queries[key] = [self.ctx.query(time=True), self.ctx.query(time=True)]
                self._pending[key] = [False, False]
            query = self._queries[key][slot]
            if self._pending[key][slot]:  # this slot's query is a frame old: read it first
                elapsed = query.elapsed / 1e6
                self._parts[key].append(elapsed)
                read.append(elapsed)
            with query:
                draw()
            self._pending[key][slot] = True
        if read and len(read) == len(parts):
            self._samples.append(sum(read))

    @property
    def median_ms(self) -> float | None:
        return statistics.median(self._samples) if self._samples else None

    def part_median_ms(self, key: str) -> float | None:
        samples = self._parts.get(key)
        return statistics.median(samples) if samples else None

    def reset(self) -> None:
        self._samples.clear()
        for samples in self._parts.values():
            samples.clear()

    def release(self) -> None:
        self._queries = {}  # moderngl queries have no release(); they go with their context
