"""GLEngine: one EGL context, one Renderer, offscreen targets; renders Frames headlessly."""

from __future__ import annotations

from app.frame import Frame
from app.gpu.offscreen import OffscreenTarget, renderer_string, shared_context
from app.gpu.renderer import Renderer
from app.prepared import PreparedScene
from app.uniforms import FrameUniforms

TARGET_CACHE = 4  # render targets kept: the bench alternates a few sizes and kinds


class GLEngine:
    name = "gl"

    def __init__(self, ctx=None, target_limit: int = TARGET_CACHE, renderer=None):
        """`renderer`: draw through an existing Renderer (the viewer's, whose scene is already
        uploaded) instead of one of its own; release() then leaves it alone."""
        self.ctx = ctx or shared_context()
        self._owns_renderer = renderer is None
        self.renderer = renderer or Renderer(self.ctx)
        self._targets: dict[tuple, OffscreenTarget] = {}  # least recently used first
        self.target_limit = target_limit
        self.renderer_string = renderer_string(self.ctx)

    def target(self, size, samples: int = 0, analysis: bool = True) -> OffscreenTarget:
        """The target for this size and kind: kept for reuse, at most target_limit of them
        (a long-lived process rendering many sizes must not keep one per size forever)."""
        key = (tuple(size), samples, analysis)
        target = self._targets.pop(key, None)
        if target is None:
            while len(self._targets) >= self.target_limit:  # room first: peak memory
                self._targets.pop(next(iter(self._targets))).release()
            target = OffscreenTarget(self.ctx, size, samples, analysis)  # releases on failure
        self._targets[key] = target
        return target

    def upload(self, prepared: PreparedScene, mode: str) -> None:
        """What drawing `mode` of `prepared` needs, on the GPU now (Renderer.upload)."""
        if self.renderer.prepared is not prepared:
            self.renderer.set_scene(prepared)
        self.renderer.upload(mode)

    def draw(self, prepared: PreparedScene, uniforms: FrameUniforms, mode: str,
             samples: int = 0, general: bool = False, analysis: bool = True) -> OffscreenTarget:
        """Draw into the offscreen target for this size (no readback): benchmarks use this."""
        if self.renderer.prepared is not prepared:
            self.renderer.set_scene(prepared)
        target = self.target(uniforms.size, samples, analysis)
        target.clear(prepared.scene.render.background)
        self.renderer.draw(target.fbo, uniforms, mode, clear=False, general=general)
        if samples:  # colour multisampled; ids and depth from the single-sample pass above
            self.renderer.draw(target.msaa_fbo, uniforms, mode, clear=False, general=general)
        return target

    def render(self, prepared: PreparedScene, uniforms: FrameUniforms, mode: str,
               samples: int = 0, analysis: bool = True) -> Frame:
        """analysis=False renders and reads only the 8-bit image (color, depth, face None)."""
        arrays = self.draw(prepared, uniforms, mode, samples, analysis=analysis).read()
        error = self.ctx.error
        if error != "GL_NO_ERROR":
            raise RuntimeError(f"OpenGL error after rendering: {error}")
        return Frame(mode=mode, engine=self.name,
                     info={"renderer": self.renderer_string, "samples": samples}, **arrays)

    def release(self) -> None:
        for target in self._targets.values():
            target.release()
        self._targets.clear()
        if self._owns_renderer:
            self.renderer.release()
