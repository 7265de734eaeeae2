"""The viewer's error view (E): each view's signed error against the best available truth,
as the heat map `shadelab render --error-map` writes (docs/error-view.md#viewer).

The main thread notices when the views rest (the camera, lights, materials and size
unchanged for REST_SECONDS) and then renders what only GL can, one render a frame (all at
once would stall the frame they fall in): each view's analysis frame (float colour and face
ids, exactly the frame `shadelab render` reads) and, for a stand-in truth, the finer mesh
under Phong. The worker (app/viewer/truth_worker.py) does the rest:
the analytic ray cast, the stand-in mesh, the statistics and the heat maps. A heat map is
shown only for the view as drawn now; until it is ready the view shows the shaded image and
its status says "computing".
"""

from __future__ import annotations

import hashlib
import statistics
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from app.error_map import ErrorMap, error_map
from app.errors import ShadelabError
from app.frame import assert_finite
from app.gpu.engine import GLEngine
from app.prepared import PreparedScene
from app.truth.analytic import TruthImage, shade_hits, surface_hits
from app.truth.choice import (
    ANALYTIC_LABEL,
    STAND_IN_LEVELS,
    has_analytic_truth,
    stand_in_label,
)
from app.truth.stand_in import (
    STAND_IN_MODE,
    restaged,
    subdivided_scene,
    truth_from_renders,
    truth_views,
)
from app.viewer.truth_worker import Worker

REST_SECONDS = 0.2  # the views must stay unchanged this long before a truth is computed
TRUTH, STAND_IN = "truth", "stand-in"  # the worker's slots


@dataclass(frozen=True)
class Panel:
    """What the error view has for one view now."""

    status: str  # "ready", "computing" or "unavailable"
    error_map: ErrorMap | None = None
    reason: str = ""  # why unavailable
    truth_label: str = ""

    def text(self) -> str:
        if self.status == "ready":
            return self.truth_label
        if self.status == "unavailable":
            return f"no truth: {self.reason}"
        return f"{self.truth_label}, computing..." if self.truth_label else "computing..."


@dataclass
class Staging:
    """The GL renders one truth job needs, done on the main thread one a frame: the views'
    analysis frames, then (a stand-in truth not yet had) the finer mesh's two renders."""

    key: str
    modes: tuple
    label: str
    prepared: PreparedScene
    uniforms: object  # the views' (they share them: one key)
    views: int  # how many of `steps` are analysis frames
    known: TruthImage | None  # this key's truth, already had (only the frames are new)
    steps: list  # callables, one GL render each
    done: list = field(default_factory=list)  # their results, in order


def uniforms_digest(uniforms) -> str:
    """Everything a view's truth and frame depend on besides the meshes: camera, size,
    placement, lights, materials and the specialisation (terms shown, models, forms)."""
    h = hashlib.sha1()
    h.update(repr((uniforms.size, uniforms.specialisation)).encode())
    for array in (uniforms.view, uniforms.projection):
        h.update(np.ascontiguousarray(array).tobytes())
    for values in (uniforms.values, *(o.values for o in uniforms.objects)):
        for name in sorted(values):
            h.update(name.encode())
            h.update(np.ascontiguousarray(values[name]).tobytes())
    for obj in uniforms.objects:
        h.update(np.ascontiguousarray(obj.model_view).tobytes())
    return h.hexdigest()


def _meshes(prepared: PreparedScene) -> tuple:
    return tuple(obj.mesh for obj in prepared.objects)


def _same_meshes(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))


class ErrorView:
    def __init__(self, ctx, renderer):
        self.ctx = ctx
        self.analysis = GLEngine(ctx, renderer=renderer)  # the viewer's uploaded scene
        self._stand_in_engine: GLEngine | None = None  # its own renderer: the finer mesh
        self.worker = Worker()
        self._rest: tuple = ()
        self._rest_since = 0.0
        self._meshes: tuple = ()  # of the current scene: keys name meshes by identity
        self._analytic: tuple | None = None  # (meshes, bool)
        self._fine: tuple | None = None  # (meshes, PreparedScene | None, failure text)
        self._truth: tuple | None = None  # (key, TruthImage, label)
        self._maps: dict[tuple, ErrorMap] = {}  # (key, mode) -> ErrorMap
        self._failures: dict[str, str] = {}  # key -> why its truth failed
        self._hits = None  # (geometry, SurfaceHits): the worker thread's alone
        self._busy_frames: list[float] = []
        self.last_jobs: dict[str, dict] = {}  # slot -> timing of its last job
        self._rows: dict[int, tuple[ErrorMap, bytes]] = {}
        self._staging: Staging | None = None

    # ------------------------------------------------------------------ per frame
    def update(self, prepared: PreparedScene, views, now: float, term_view: str = "full",
               show_normals: bool = False) -> list[Panel]:
        """Collect finished work, start what the resting views need; one Panel per view."""
        meshes = _meshes(prepared)
        if not _same_meshes(meshes, self._meshes):
            self._meshes = meshes
            self._maps.clear()
            self._failures.clear()
            self._truth = None
            self._staging = None
        keys = [uniforms_digest(view.uniforms) for view in views]
        if self._staging is not None and self._staging.key not in keys:
            self._staging = None  # the views it was for have gone
        self._collect()
        if tuple(keys) != self._rest:
            self._rest, self._rest_since = tuple(keys), now
        analytic = self._is_analytic(prepared)
        if now - self._rest_since >= REST_SECONDS:
            self._advance(prepared, views, keys, analytic, term_view, show_normals)
        return [self._panel(view, key, analytic, prepared) for view, key in
                zip(views, keys, strict=True)]

    def note_frame(self, seconds: float) -> None:
        """The time since the previous frame, recorded while the worker is busy."""
        if self.worker.busy:
            self._busy_frames.append(seconds)

    def _panel(self, view, key, analytic: bool, prepared) -> Panel:
        found = self._maps.get((key, view.mode))
        if found is not None:
            return Panel("ready", found, truth_label=found.truth_label)
        if key in self._failures:
            return Panel("unavailable", reason=self._failures[key])
        if analytic:
            return Panel("computing", truth_label=ANALYTIC_LABEL)
        if self._fine is not None and _same_meshes(self._fine[0], self._meshes):
            if self._fine[1] is None:
                return Panel("unavailable", reason=self._fine[2])
            return Panel("computing", truth_label=stand_in_label(prepared, self._fine[1]))
        return Panel("computing", truth_label="truth: a finer stand-in")

    # ------------------------------------------------------------------ starting work
    def _is_analytic(self, prepared) -> bool:
        if self._analytic is None or not _same_meshes(self._analytic[0], self._meshes):
            self._analytic = (self._meshes, has_analytic_truth(prepared))
        return self._analytic[1]

    def _advance(self, prepared, views, keys, analytic, term_view, show_normals) -> None:
        """One GL render towards the next truth job; the job goes to the worker once its
        renders are done."""
        if self._staging is None:
            self._staging = self._next_staging(prepared, views, keys, analytic, term_view,
                                               show_normals)
            if self._staging is None:
                return
        staging = self._staging
        try:
            staging.done.append(staging.steps[len(staging.done)]())
        except ShadelabError as exc:  # a float target this driver cannot allocate
            self._failures[staging.key] = str(exc)
            self._staging = None
            return
        if len(staging.done) == len(staging.steps):
            self._staging = None
            self.worker.submit(TRUTH, (staging.key, staging.modes), self._job(staging))

    def _next_staging(self, prepared, views, keys, analytic, term_view, show_normals
                      ) -> Staging | None:
        for key in dict.fromkeys(keys):
            missing = [view for view, k in zip(views, keys, strict=True)
                       if k == key and (key, view.mode) not in self._maps]
            modes = tuple(view.mode for view in missing)
            if not missing or key in self._failures or self.worker.wanted(TRUTH, (key, modes)):
                continue
            known = self._truth[1] if self._truth and self._truth[0] == key else None
            if analytic:
                label = ANALYTIC_LABEL
            else:
                fine = self._fine_scene(prepared)
                if fine is None:
                    continue  # being built (or failed: the panel says why)
                label = stand_in_label(prepared, fine)
            uniforms = missing[0].uniforms
            steps = [partial(self._analysis_frame, prepared, view) for view in missing]
            if known is None and not analytic:
                staged = restaged(fine, prepared)
                render = self._stand_in().render
                steps += [partial(render, staged, view, STAND_IN_MODE) for view in
                          truth_views(staged, uniforms.camera, uniforms.size,
                                      term_view=term_view, show_normals=show_normals)]
            return Staging(key, modes, label, prepared, uniforms, len(missing), known, steps)
        return None

    def _analysis_frame(self, prepared, view):
        frame = self.analysis.render(prepared, view.uniforms, view.mode)
        assert_finite(frame)
        return frame

    def _job(self, staging: Staging):
        frames, renders = staging.done[:staging.views], staging.done[staging.views:]

        def job():
            if staging.known is not None:
                truth = staging.known
            elif renders:
                truth = truth_from_renders(*renders)
            else:
                truth = self._cast(staging.prepared, staging.uniforms)
            maps = {}
            for frame in frames:
                item = error_map(frame, truth, staging.label)
                _ = item.image  # the heat map too, here and not on the frame loop
                maps[frame.mode] = item
            return truth, staging.label, maps
        return job

    def _cast(self, prepared, uniforms):
        """The analytic truth; the ray hits are kept while only lights and materials change
        (a shininess step re-shades, it does not re-cast). Runs on the worker thread."""
        geometry = (uniforms.size, uniforms.view.tobytes(), uniforms.projection.tobytes(),
                    tuple(o.model_view.tobytes() for o in uniforms.objects))
        if self._hits is None or self._hits[0] != geometry:
            self._hits = (geometry, surface_hits(prepared, uniforms))
        return shade_hits(self._hits[1], prepared, uniforms)

    def _fine_scene(self, prepared) -> PreparedScene | None:
        """The stand-in mesh for the current geometry, or None while it is built."""
        if self._fine is not None and _same_meshes(self._fine[0], self._meshes):
            return self._fine[1]
        meshes = self._meshes
        if not self.worker.wanted(STAND_IN, meshes):
            self.worker.submit(STAND_IN, meshes,
                               lambda: subdivided_scene(prepared, STAND_IN_LEVELS))
        return None

    def _stand_in(self) -> GLEngine:
        if self._stand_in_engine is None:
            self._stand_in_engine = GLEngine(self.ctx)
        return self._stand_in_engine

    # ------------------------------------------------------------------ finished work
    def _collect(self) -> None:
        for result in self.worker.results():
            frames = self._busy_frames
            self._busy_frames = []
            self.last_jobs[result.slot] = {
                "seconds": result.seconds, "frames_meanwhile": len(frames),
                "longest_frame_ms": 1e3 * max(frames) if frames else None,
                "median_frame_ms": 1e3 * statistics.median(frames) if frames else None}
            if result.slot == STAND_IN:
                failure = "" if result.error is None else _reason(result.error)
                self._fine = (result.key, result.value, failure)
                continue
            key, _modes = result.key
            if result.error is not None:
                self._failures[key] = _reason(result.error)
                continue
            truth, label, maps = result.value
            self._truth = (key, truth, label)
            for mode, item in maps.items():
                self._maps[key, mode] = item
            live = set(self._rest) | {key}
            for stale in [k for k in self._maps if k[0] not in live]:
                del self._maps[stale]

    # ------------------------------------------------------------------ display
    def texture_rows(self, item: ErrorMap) -> bytes:
        """The heat map as RGBA rows bottom-up, what a GL texture write takes."""
        cached = self._rows.get(id(item))
        if cached is None or cached[0] is not item:
            rgb = item.image[::-1]
            rgba = np.concatenate([rgb, np.full((*rgb.shape[:2], 1), 255, np.uint8)], axis=2)
            if len(self._rows) > 8:
                self._rows.clear()
            cached = self._rows[id(item)] = (item, np.ascontiguousarray(rgba).tobytes())
        return cached[1]

    def release(self) -> None:
        self.worker.close()
        self.analysis.release()
        if self._stand_in_engine is not None:
            self._stand_in_engine.release()
            self._stand_in_engine = None


def _reason(error: BaseException) -> str:
    if isinstance(error, ShadelabError):
        return str(error)
    return f"{type(error).__name__}: {error}"
