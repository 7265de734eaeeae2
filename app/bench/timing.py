"""What a frame costs an application, measured so that noise cannot pick the answer.

Every timed draw goes to the *lean* target (OffscreenTarget(analysis=False): one RGBA8
colour attachment and a depth renderbuffer, the target `shadelab render` PNG capture uses;
the viewer's window framebuffer is of the same kind). No analysis target, no FACE_IDS
program variant, no float or integer attachment is touched while the clock runs. Two
measures per run: the draw alone (target clear, every object, `ctx.finish()`) and the draw
followed by the 8-bit readback a capture pays.

The configurations that compete for one answer are timed in one interleaved *schedule*:
several passes, each visiting every configuration once in a freshly shuffled (seeded) order;
a visit is `warmup` untimed draws and then `repeats` timed pairs (draw, draw + readback).
Each configuration's time is the median of all its runs with a bootstrap interval over its
visits (app/bench/uncertainty.py). docs/bench.md#timing says why.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from app.bench.uncertainty import median_interval
from app.gpu.drivers import is_software
from app.gpu.renderer import Renderer
from app.limits import MAX_LIGHTS
from app.uniforms import FrameUniforms

MEASURES = ("draw", "draw_readback")


def general_uniforms(uniforms: FrameUniforms) -> FrameUniforms:
    """The general program declares every light array with MAX_LIGHTS entries (counts at run
    time) and moderngl writes only whole arrays, so pad the per-light arrays with zeros."""
    values = {}
    for name, value in uniforms.values.items():
        if name.startswith(("u_point_", "u_dir_")) and np.ndim(value) == 2:
            padded = np.zeros((MAX_LIGHTS, value.shape[1]), value.dtype)
            padded[:len(value)] = value
            value = padded
        values[name] = value
    return replace(uniforms, values=values)


@dataclass(frozen=True)
class Config:
    """One thing to time: a prepared scene, its uniforms, a method, which program."""

    key: object
    prepared: object
    uniforms: FrameUniforms
    mode: str
    general: bool = False


@dataclass
class Samples:
    """Milliseconds per run, grouped by visit, for each measure; which schedule each visit
    belonged to."""

    visits: dict = field(default_factory=lambda: {m: [] for m in MEASURES})
    schedule: list = field(default_factory=list)

    def add(self, schedule: int, runs: dict[str, list[float]]) -> None:
        for measure in MEASURES:
            self.visits[measure].append(runs[measure])
        self.schedule.append(schedule)

    def summary(self, source: str) -> dict:
        """The schema's *timing* object."""
        out = {"source": source}
        for measure in MEASURES:
            visits = self.visits[measure]
            pooled = np.concatenate([np.asarray(v) for v in visits])
            out[measure] = {**median_interval(visits).as_dict(), "min": float(pooled.min()),
                            "max": float(pooled.max()), "samples": int(pooled.size),
                            "visits": len(visits)}
        out["schedules"] = [median_interval(self.of_schedule(s)).as_dict()
                            for s in sorted(set(self.schedule))]
        return out

    def of_schedule(self, schedule: int, measure: str = "draw") -> list[list[float]]:
        return [v for v, s in zip(self.visits[measure], self.schedule, strict=True)
                if s == schedule]


class Timer:
    """Times Configs on the lean target of `engine`'s context. Each prepared scene gets its
    own Renderer (all sharing the engine's program cache), so a schedule can switch between
    tessellations without re-uploading buffers."""

    def __init__(self, engine, *, warmup: int, repeats: int):
        self.engine = engine
        self.ctx = engine.ctx
        self.warmup, self.repeats = warmup, repeats
        self.use_queries = not is_software(engine.renderer_string)
        self.source = "gpu-timer" if self.use_queries else "wall"
        self._renderers: dict[int, Renderer] = {}
        self.framebuffers_used: set = set()  # for the test that no analysis target is timed

    def _renderer(self, prepared) -> Renderer:
        renderer = self._renderers.get(id(prepared))
        if renderer is None:
            renderer = Renderer(self.ctx, programs=self.engine.renderer.programs)
            renderer.set_scene(prepared)
            self._renderers[id(prepared)] = renderer
        return renderer

    def release(self) -> None:
        for renderer in self._renderers.values():
            renderer.release()
        self._renderers.clear()

    def _draw(self, config: Config, target) -> float | None:
        target.clear(config.prepared.scene.render.background)
        renderer = self._renderer(config.prepared)
        self.framebuffers_used.add(target.fbo)
        if self.use_queries:
            query = self.ctx.query(time=True)
            with query:
                renderer.draw(target.fbo, config.uniforms, config.mode, clear=False,
                              general=config.general)
            return query
        renderer.draw(target.fbo, config.uniforms, config.mode, clear=False,
                      general=config.general)
        return None

    def visit(self, config: Config) -> dict[str, list[float]]:
        """`warmup` untimed draws, then `repeats` timed pairs: the draw alone, then the draw
        and the readback of the 8-bit image."""
        target = self.engine.target(config.uniforms.size, 0, analysis=False)
        for _ in range(self.warmup):
            self._draw(config, target)
            self.ctx.finish()
        runs = {m: [] for m in MEASURES}
        for _ in range(self.repeats):
            start = time.perf_counter()
            query = self._draw(config, target)
            self.ctx.finish()
            wall = (time.perf_counter() - start) * 1e3
            runs["draw"].append(query.elapsed / 1e6 if query is not None else wall)
            start = time.perf_counter()
            self._draw(config, target)
            target.read()
            runs["draw_readback"].append((time.perf_counter() - start) * 1e3)
        return runs

    def schedule(self, configs: list[Config], *, passes: int, seed: int, samples: dict,
                 schedule_index: int = 0, on_visit=lambda config: None) -> dict:
        """Every config visited once per pass, in a new seeded random order each pass; the
        runs are added to `samples` (key -> Samples)."""
        general = {id(c): general_uniforms(c.uniforms) for c in configs if c.general}
        rng = np.random.default_rng(seed)
        for _ in range(passes):
            for index in rng.permutation(len(configs)):
                config = configs[index]
                if config.general:
                    config = replace(config, uniforms=general[id(configs[index])])
                samples.setdefault(config.key, Samples()).add(schedule_index,
                                                              self.visit(config))
                on_visit(config)
        return samples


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
