"""The viewer without its window: scene, state, camera, drawing and screenshots for one context.

The window (app/viewer/window.py) only turns events into calls here and shows `present()`'s image;
everything else runs the same under a headless context, which is how the tests drive it.
The 3D image is drawn into an offscreen 8-bit target of the window's size, exactly as
``shadelab render`` draws a PNG, then copied to the window; the HUD and panel are drawn on
the window afterwards, so a screenshot (a read of the target) never contains them.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

from app.errors import ShadelabError
from app.gpu.limits import DriverLimits, check_target
from app.gpu.offscreen import OffscreenTarget, parking_framebuffer, renderer_string
from app.gpu.renderer import Renderer
from app.loading import load
from app.png_metadata import metadata
from app.prepared import MeshCache, PreparedScene, prepare_scene
from app.render_options import check_samples
from app.scene import Camera, Scene
from app.shading import CLASSIC, MODES
from app.uniforms import frame_uniforms
from app.viewer.cull import CullPolicy
from app.viewer.error_text import screenshot_record, status
from app.viewer.error_view import ErrorView, Panel
from app.viewer.hud import listed
from app.viewer.orbit import OrbitCamera
from app.viewer.shot import save_new_png, screenshot_stem
from app.viewer.state import Effect, ViewerState, prune, restage
from app.viewer.timing import FrameTimer
from app.viewer.views import View, comparison_viewports, panel_camera

MESSAGE_SECONDS = 6.0  # how long the HUD shows a message
ERROR_SECONDS = 12.0


@dataclass(frozen=True)
class Message:
    text: str
    error: bool
    until: float  # time.monotonic() after which the HUD drops it


@dataclass(frozen=True)
class Loaded:
    path: str | None
    prepared: PreparedScene
    cache: MeshCache  # the viewer's own: dropped whole on reload, pruned on edits


def load_for_view(path) -> Loaded:
    """The CPU half of opening a scene (no GL): load and prepare, or raise ShadelabError.
    A fresh cache each time, so a reload reads the files again."""
    cache = MeshCache()
    scene = load(path, cache)
    return Loaded(None if path is None else str(path), prepare_scene(scene, cache), cache)


def scene_name(scene: Scene) -> str:
    return Path(scene.source).name if scene.source else "default scene"


class ViewerCore:
    """One viewer session on a moderngl context: load, act, frame, present, screenshot."""

    def __init__(self, ctx, *, samples: int = 0, screenshot_dir: str | Path = "screenshots"):
        self.ctx = ctx
        self.samples = check_samples(samples)
        check_target(DriverLimits.of(ctx), (1, 1), self.samples, analysis=False)
        self.screenshot_dir = Path(screenshot_dir)
        self.renderer = Renderer(ctx)
        self.renderer_string = renderer_string(ctx)
        self.timer = FrameTimer(ctx, self.renderer_string)
        self.cull = CullPolicy()
        self.culled = False  # whether the last frame skipped back faces (app/viewer/cull.py)
        self.cache = MeshCache()
        self.path: str | None = None
        self.state: ViewerState | None = None
        self.orbit: OrbitCamera | None = None
        self.prepared: PreparedScene | None = None
        self.size = (0, 0)
        self.target: OffscreenTarget | None = None
        self._resolved_fbo = None  # with MSAA: the resolved 8-bit image, copied to the window
        self.message: Message | None = None
        self.last_views: list[View] = []
        self.quit_requested = False
        self.screenshots: list[Path] = []
        self._screenshots_pending = 0
        self._staged_scene: Scene | None = None  # the last edited scene that staged cleanly
        self.error_view = ErrorView(ctx, self.renderer)
        self.panels: list[Panel] = []  # the error view's, one per view (empty when it is off)
        self._display: OffscreenTarget | None = None  # the image with heat maps written in
        self._shown: OffscreenTarget | None = None  # _display when this frame shows one
        self._last_frame_at: float | None = None

    # ------------------------------------------------------------------ scenes
    def open(self, path, mode: str | None = None) -> None:
        """Load a scene file, mesh file or builtin (None: the bundled scene) and show it.
        Raises ShadelabError; the display state (mode, toggles) carries over."""
        self.show(load_for_view(path), mode)

    def show(self, loaded: Loaded, mode: str | None = None) -> None:
        scene = loaded.prepared.scene
        self.state = (ViewerState.for_scene(scene, mode) if self.state is None
                      else replace(self.state, scene=scene))
        if self.orbit is None or self.orbit.home_camera != scene.camera:
            self.orbit = OrbitCamera(scene.camera)  # a reload of the same camera keeps the view
        self.cache, self.path, self.prepared = loaded.cache, loaded.path, None
        self._stage(loaded.prepared)

    def drop(self, path) -> bool:
        """A file dropped on the window: shown if it loads, else its error goes to the HUD."""
        if not self._try_open(path, "cannot load"):
            return False
        self.say(f"loaded {path}")
        return True

    def _try_open(self, path, failure: str) -> bool:
        """open(path), or the error in the HUD and the last good scene kept. Whatever the
        loaders raise (a ShadelabError, or a bug's exception), the viewer goes on."""
        try:
            self.open(path)
        except Exception as exc:  # noqa: BLE001 - a bad file must never close the viewer
            # A ShadelabError names the file it blames (maybe a mesh the scene refers to).
            text = (f"{failure}: {exc}" if isinstance(exc, ShadelabError)
                    else f"{failure} {path or 'the default scene'}: {type(exc).__name__}: "
                         f"{exc}")
            self.say(text, error=True)
            return False
        return True

    def _stage(self, prepared: PreparedScene) -> None:
        """Make `prepared` current: upload (old buffers released), drop unused meshes."""
        if self.state.light_angle:
            prepared = restage(prepared, self.state.displayed_scene(prepared.center), self.cache)
        self.renderer.set_scene(prepared)
        self.cull.update(prepared)
        self.prepared = prepared
        self._staged_scene = self.state.scene
        prune(self.cache, prepared.scene)

    def restage(self) -> None:
        """After a scene edit: restage, or keep the last good scene and say why not."""
        try:
            self._stage(restage(self.prepared, self.state.scene, self.cache))
        except ShadelabError as exc:
            self.state.scene = self._staged_scene
            self.say(str(exc), error=True)

    # ------------------------------------------------------------------ actions
    def act(self, action: str) -> Effect:
        """One key-map action, carried out."""
        return self.handle(self.state.apply(action))

    def handle(self, effect: Effect) -> Effect:
        if effect & (Effect.SCENE | Effect.MESH):
            self.restage()
        if effect & Effect.MESH:
            drawn = self.prepared.vertex_count(self.state.mode)
            self.say(f"crease angle {listed(self.state.crease_angles, '°')}, normals "
                     f"{listed(self.state.normals)}: {drawn:,} vertices drawn")
        if effect & Effect.RESET_CAMERA:
            self.orbit.reset()
        if effect & Effect.RELOAD:
            self.reload()
        if effect & Effect.SCREENSHOT:
            self._screenshots_pending += 1  # taken after the next frame: one file per press
        if effect & Effect.QUIT:
            self.quit_requested = True
        return effect

    def reload(self) -> None:
        if self._try_open(self.path, "reload failed"):
            self.say("reloaded from disk")

    def say(self, text: str, error: bool = False) -> None:
        """A HUD message (also printed, so a log shows what happened)."""
        seconds = ERROR_SECONDS if error else MESSAGE_SECONDS
        self.message = Message(text, error, time.monotonic() + seconds)
        print(f"shadelab: {'error: ' if error else ''}{text}", file=sys.stderr, flush=True)

    def current_message(self) -> Message | None:
        if self.message and time.monotonic() > self.message.until:
            self.message = None
        return self.message

    # ------------------------------------------------------------------ frames
    def resize(self, size: tuple[int, int]) -> None:
        """The window's framebuffer size; 0 on a side (minimised) means nothing is drawn."""
        size = (max(0, int(size[0])), max(0, int(size[1])))
        if size == self.size and (self.target is not None or 0 in size):
            return
        self._release_target()
        self.size = size
        if 0 in size:
            return
        try:
            self.target = OffscreenTarget(self.ctx, size, self.samples, analysis=False)
        except ShadelabError as exc:  # beyond the driver's limits: say so, draw nothing
            self.say(f"cannot draw at {size[0]}x{size[1]}: {exc}", error=True)
            return
        if self.samples:
            self._resolved_fbo = self.ctx.framebuffer([self.target.resolved_color8])

    @property
    def drawable(self) -> bool:
        return self.target is not None and self.prepared is not None

    def camera(self) -> Camera:
        return self.orbit.camera()

    def views(self) -> list[View]:
        """What is drawn: one mode full size, or the classic methods side by side (same
        camera)."""
        state = self.state
        modes = CLASSIC if state.compare else (state.mode,)
        camera = self.camera()
        viewports = comparison_viewports(self.size, len(modes))
        if state.compare:  # one camera for every panel (the widest: a 1-px window has 0s)
            camera = panel_camera(camera, self.size, max(v[2:] for v in viewports))
        return [View(mode, viewport, frame_uniforms(
                    self.prepared, camera, viewport[2:], term_view=state.term_view,
                    show_normals=state.show_normals))
                for mode, viewport in zip(modes, viewports, strict=True)
                if viewport[2] > 0 and viewport[3] > 0]  # a 1-px window: panels of width 0

    def frame(self, seconds: float = 0.0) -> bool:
        """Advance the animation by `seconds` and draw the 3D image; False if nothing could
        be drawn (minimised, no scene)."""
        if not self.drawable:
            return False
        if self.state.advance(seconds):
            self.restage()
        views = self.last_views = self.views()
        self.timer.measure_parts([(view.mode, lambda v=view: self._draw_view(v))
                                  for view in views])
        self._error_view(views)
        if self._screenshots_pending:
            count, self._screenshots_pending = self._screenshots_pending, 0
            self._screenshot(views, count)
        return True

    def _draw_view(self, view: View) -> None:
        fbo = self.target.msaa_fbo or self.target.fbo
        if view is self.last_views[0]:
            self.culled = False
        cull = self.cull.may_cull(self.prepared, view.uniforms)
        self.culled |= cull
        self.renderer.draw(fbo, view.uniforms, view.mode, viewport=view.viewport,
                           background=self.prepared.scene.render.background,
                           cull_back_faces=cull)
        if self.state.wireframe:
            self.renderer.draw_wireframe(fbo, view.uniforms, viewport=view.viewport)

    # ------------------------------------------------------------------ error view
    def _error_view(self, views: list[View]) -> None:
        """With the error view on (E): the views' error against the best truth, computed off
        the frame loop; each view whose heat map is ready shows it instead of its image."""
        now = time.monotonic()
        if self._last_frame_at is not None:
            self.error_view.note_frame(now - self._last_frame_at)
        self._last_frame_at = now
        self._shown = None
        if not self.state.error_view:
            self.panels = []
            return
        self.panels = self.error_view.update(self.prepared, views, now, self.state.term_view,
                                             self.state.show_normals)
        ready = [(view, panel.error_map) for view, panel in zip(views, self.panels,
                                                                 strict=True)
                 if panel.error_map is not None]
        if not ready:
            return
        if self._display is None:
            self._display = OffscreenTarget(self.ctx, self.size, 0, analysis=False)
        source = self.target.fbo
        if self.samples:
            self.ctx.copy_framebuffer(self._resolved_fbo, self.target.msaa_fbo)
            source = self._resolved_fbo
        self.ctx.copy_framebuffer(self._display.fbo, source)
        for view, item in ready:
            self._display.color8.write(self.error_view.texture_rows(item),
                                       viewport=view.viewport)
        self._shown = self._display

    def draw_ms(self, view: View) -> float | None:
        """The running median of this view's own draw time."""
        return self.timer.part_median_ms(view.mode)

    def present(self, window_fbo) -> None:
        """Copy the last drawn 3D image to the window's framebuffer (HUD goes on top)."""
        if not self.drawable:
            return
        if self._shown is not None:
            self.ctx.copy_framebuffer(window_fbo, self._shown.fbo)
            return
        source = self.target.fbo
        if self.samples:
            self.ctx.copy_framebuffer(self._resolved_fbo, self.target.msaa_fbo)
            source = self._resolved_fbo
        self.ctx.copy_framebuffer(window_fbo, source)

    def image(self):
        """The displayed 3D image (with the error view's heat maps where shown), (H, W, 3)
        uint8, row 0 at the top."""
        return (self._shown or self.target).read()["color8"]

    # ------------------------------------------------------------------ screenshots
    def _screenshot(self, views: list[View], count: int = 1) -> None:
        """`count` files of the frame just drawn (presses faster than frames each get one)."""
        modes = ",".join(view.mode for view in views)
        meta = metadata(self.prepared, views[0].uniforms, modes, "gl", self.renderer_string)
        meta["size"] = "{}x{}".format(*self.size)
        meta["viewer"] = json.dumps({
            "viewports": [list(view.viewport) for view in views],
            "term_view": self.state.term_view, "normals_as_colour": self.state.show_normals,
            "wireframe": self.state.wireframe, "light_angle": self.state.light_angle,
            "samples": self.samples, "back_faces_skipped": self.culled,
            "error_view": self.state.error_view})
        what = "compare" if self.state.compare else views[0].mode
        if self.panels:
            meta["error_view"] = json.dumps(screenshot_record(self))
            what += "-error"
        image = self.image()
        for _ in range(count):
            stem = screenshot_stem(Path(scene_name(self.prepared.scene)).stem, what,
                                   len(self.screenshots) + 1)
            try:
                path = save_new_png(self.screenshot_dir, stem, image, meta)
            except ShadelabError as exc:
                self.say(f"screenshot failed: {exc}", error=True)
                return
            self.screenshots.append(path)
            self.say(f"screenshot {path}")

    # ------------------------------------------------------------------ HUD facts
    def mode_label(self) -> str:
        if self.state.compare:
            return "Comparison: " + " | ".join(MODES[m].label for m in CLASSIC)
        return MODES[self.state.mode].label

    def title(self) -> str:
        errors = status(self)
        shown = "" if errors is None else f", error view ({errors})"
        return f"shadelab: {self.mode_label()}{shown} - {scene_name(self.prepared.scene)}"

    # ------------------------------------------------------------------ cleanup
    def _release_target(self) -> None:
        self._shown = None
        if self._display is not None:
            self._display.release()
            self._display = None
        if self._resolved_fbo is not None:
            parking_framebuffer(self.ctx).use()
            self._resolved_fbo.release()
            self._resolved_fbo = None
        if self.target is not None:
            self.target.release()
            self.target = None

    def release(self) -> None:
        self._release_target()
        self.error_view.release()
        self.renderer.release()
        self.timer.release()
        self.prepared = None
