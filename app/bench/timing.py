"""Per-frame cost of a draw: warm-up, then the median of repeated runs, and buffer sizes.

Each run is GLEngine.draw (target clear + every object, no readback) followed by ctx.finish()
before the clock is read. Wall time is the measure on software rasterisers (llvmpipe's
GL_TIME_ELAPSED reads ~27x low: it counts per-tile work); on hardware GL timer queries are
recorded as well and become the measure.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np

from app.gpu.drivers import is_software
from app.limits import MAX_LIGHTS
from app.uniforms import FrameUniforms


def general_uniforms(uniforms: FrameUniforms) -> FrameUniforms:
    """The general program declares every light array with MAX_LIGHTS entries (counts at run
    time) and moderngl writes only whole arrays, so pad the per-light arrays with zeros.
    (Renderer.draw(general=True) does not pad them itself.)"""
    values = {}
    for name, value in uniforms.values.items():
        if name.startswith(("u_point_", "u_dir_")) and np.ndim(value) == 2:
            padded = np.zeros((MAX_LIGHTS, value.shape[1]), value.dtype)
            padded[:len(value)] = value
            value = padded
        values[name] = value
    return replace(uniforms, values=values)


@dataclass(frozen=True)
class Draw:
    """One thing to time: a prepared scene, its uniforms, a mode, which program."""

    key: object
    prepared: object
    uniforms: FrameUniforms
    mode: str
    general: bool = False


def sample_draws(engine, draws: list[Draw], *, warmup: int, repeats: int) -> dict:
    """Raw per-run milliseconds {key: (measure, wall)} for each draw, after `warmup` runs
    each. The draws are timed round-robin, so a burst of load from other processes on shared
    cores falls on all of them alike rather than on one."""
    ctx = engine.ctx
    use_queries = not is_software(engine.renderer_string)
    draws = [replace(d, uniforms=general_uniforms(d.uniforms)) if d.general else d
             for d in draws]
    for d in draws:  # compiles and caches the program, uploads buffers, warms caches
        for _ in range(warmup):
            engine.draw(d.prepared, d.uniforms, d.mode, general=d.general)
    ctx.finish()
    samples = {d.key: ([], []) for d in draws}
    for _ in range(repeats):
        for d in draws:
            query = ctx.query(time=True) if use_queries else None
            start = time.perf_counter()
            if query is not None:
                with query:
                    engine.draw(d.prepared, d.uniforms, d.mode, general=d.general)
            else:
                engine.draw(d.prepared, d.uniforms, d.mode, general=d.general)
            ctx.finish()
            wall = (time.perf_counter() - start) * 1e3
            samples[d.key][0].append(query.elapsed / 1e6 if query is not None else wall)
            samples[d.key][1].append(wall)
    return samples


def time_blocks(engine, blocks: list[list[Draw]], *, warmup: int, repeats: int,
                passes: int, on_block=lambda: None) -> dict:
    """Timing summaries for every draw of every block. Each block (draws sharing GPU buffers)
    is timed round-robin; all blocks are visited `passes` times, `repeats` runs per pass, and
    the median is over the pooled runs, so a slow spell of the machine spoils one pass of
    some blocks instead of all runs of one block."""
    pooled: dict = {}
    for _ in range(passes):
        for block in blocks:
            for key, (measure, wall) in sample_draws(engine, block, warmup=warmup,
                                                     repeats=repeats).items():
                pooled.setdefault(key, ([], []))
                pooled[key][0].extend(measure)
                pooled[key][1].extend(wall)
            on_block()
    source = "wall" if is_software(engine.renderer_string) else "gpu-timer"
    return {key: _summary(measure, wall, source) for key, (measure, wall) in pooled.items()}


def _summary(measure, wall, source) -> dict:
    measure = np.asarray(measure)
    return {"median": float(np.median(measure)), "min": float(measure.min()),
            "max": float(measure.max()), "wall_median": float(np.median(wall)),
            "source": source, "repeats": int(measure.size)}


def buffer_bytes(layout) -> int:
    """Vertex buffer (interleaved float32 attributes) plus index buffer (uint32)."""
    components = sum(n for _, n, _ in layout.attributes)
    return int(layout.vertex_count * components * 4 + layout.indices.size * 4)


def geometry_cost(prepared, mode: str) -> dict:
    """Faces, vertices drawn and GPU buffer bytes of a prepared scene in `mode` (each mode
    draws its own layout: app/layout/per_mode.py)."""
    return {"faces": prepared.face_count, "vertices": prepared.vertex_count(mode),
            "buffer_bytes": sum(buffer_bytes(obj.layout_for(mode))
                                for obj in prepared.objects)}
