"""Headless rendering: an EGL standalone context and float/int/8-bit render targets."""

from __future__ import annotations

import numpy as np

from app.driver_output import held_stderr
from app.errors import ShadelabError
from app.gpu.limits import DriverLimits, check_target

_INSTALL_HINT = ("install Mesa's EGL and OpenGL drivers (Debian/Ubuntu: apt-get install "
                 "libegl1 libgl1-mesa-dri libegl-mesa0), or use --engine numpy")


def create_context(require: int = 330):
    """A standalone OpenGL context through EGL (no window, no display)."""
    try:
        import moderngl
    except ImportError as exc:  # the wheel or its libGL dependency is missing
        raise ShadelabError(f"cannot import moderngl ({exc}); {_INSTALL_HINT}") from None
    with held_stderr() as held:  # Mesa's loader warnings: after our error line, not before
        try:
            ctx = moderngl.create_standalone_context(backend="egl", require=require)
        except Exception as exc:  # glcontext raises plain Exceptions with the EGL error
            failure = exc
        else:
            failure = None
    if failure is not None:
        said = f"; {held.first()}" if held.first() else ""
        raise ShadelabError(f"cannot create an OpenGL {require // 100}.{require % 100 // 10} "
                            f"context through EGL ({failure}{said}); {_INSTALL_HINT}")
    held.release()
    return ctx


_SHARED: dict[str, object] = {}


def shared_context():
    """The process's one standalone context. moderngl does not switch contexts for you, so
    everything headless in a process (API, tests, benchmarks) draws through this one."""
    if "ctx" not in _SHARED:
        _SHARED["ctx"] = create_context()
    return _SHARED["ctx"]


def parking_framebuffer(ctx):
    """A 1x1 framebuffer kept for the context's life, bound before any target is released."""
    fbo = getattr(ctx, "_shadelab_parking", None)
    if fbo is None:
        fbo = ctx._shadelab_parking = ctx.simple_framebuffer((1, 1))
    return fbo


def renderer_string(ctx) -> str:
    info = ctx.info
    return f"{info['GL_RENDERER']} ({info['GL_VERSION']})"


class OffscreenTarget:
    """Render targets of one size, in GL orientation; read() flips to row 0 at the top.

    analysis=True: float32 colour (location 0), face id (1), GL's 8-bit colour (2) and a depth
    texture. analysis=False: the 8-bit colour alone (location 0) and a depth renderbuffer,
    the lean target for PNG output and timing. With samples > 0 the colour is also rendered
    multisampled and resolved; face ids and depth come from the single-sample pass (integer
    ids cannot be averaged).
    """

    def __init__(self, ctx, size: tuple[int, int], samples: int = 0, analysis: bool = True):
        self.ctx, self.size, self.samples, self.analysis = ctx, tuple(size), samples, analysis
        self._owned: list = []
        check_target(DriverLimits.of(ctx), self.size, samples, analysis)  # before allocating
        try:
            self._allocate()
        except BaseException as exc:
            self.release()  # what was allocated before the failure is not kept
            _ = ctx.error  # and the GL error it left is cleared (read = reset)
            if isinstance(exc, MemoryError):
                raise ShadelabError(f"out of memory allocating a {self._described()} render "
                                    "target") from None
            if type(exc).__module__.lstrip("_") == "moderngl":  # moderngl.Error: refused
                raise ShadelabError(f"the OpenGL driver cannot allocate a {self._described()} "
                                    f"render target ({exc})") from None
            raise

    def _described(self) -> str:
        w, h = self.size
        return f"{w}x{h}" + (f", {self.samples}-sample" if self.samples else "") + \
            (" float" if self.analysis else " 8-bit")

    def _allocate(self) -> None:
        ctx, samples, analysis = self.ctx, self.samples, self.analysis
        own = self._own
        size = self.size
        self.color8 = own(ctx.texture(size, 4))
        if analysis:
            self.color = own(ctx.texture(size, 4, dtype="f4"))
            self.face = own(ctx.texture(size, 1, dtype="i4"))
            self.depth = own(ctx.depth_texture(size))
            self.fbo = own(ctx.framebuffer([self.color, self.face, self.color8], self.depth))
            self._no_face = np.full(size[0] * size[1], -1, np.int32).tobytes()
        else:
            self.color = self.face = self.depth = None
            self.fbo = own(ctx.framebuffer([self.color8], own(ctx.depth_renderbuffer(size))))
        self.msaa_fbo = None
        self._resolves: list[tuple] = []  # (multisampled view, single-sample destination)
        if samples:
            formats = ["f4", "i4", "f1"] if analysis else ["f1"]
            buffers = [own(ctx.renderbuffer(size, 1 if dtype == "i4" else 4, samples=samples,
                                            dtype=dtype)) for dtype in formats]
            self.msaa_fbo = own(ctx.framebuffer(
                buffers, own(ctx.depth_renderbuffer(size, samples=samples))))
            self.resolved_color8 = own(ctx.texture(size, 4))
            pairs = [(buffers[-1], self.resolved_color8)]
            if analysis:
                self.resolved_color = own(ctx.texture(size, 4, dtype="f4"))
                pairs.append((buffers[0], self.resolved_color))
            # one attachment per blit: the face-id buffer is never resolved
            self._resolves = [(own(ctx.framebuffer([src])), own(ctx.framebuffer([dst])))
                              for src, dst in pairs]

    def _own(self, obj):
        self._owned.append(obj)
        return obj

    def clear(self, background) -> None:
        self.fbo.clear(*background, 1.0, depth=1.0)
        if self.analysis:
            self.face.write(self._no_face)  # glClear on an integer attachment is undefined
        if self.msaa_fbo is not None:
            self.msaa_fbo.clear(*background, 1.0, depth=1.0)

    def read(self) -> dict[str, np.ndarray | None]:
        """color8 (H,W,3) u8; with analysis also color (H,W,3) f32, face (H,W) i32 and
        depth (H,W) f32; row 0 at the top."""
        w, h = self.size
        color8_source = (self.fbo, 2 if self.analysis else 0)
        color_source = (self.fbo, 0)
        if self.msaa_fbo is not None:
            for src, dst in self._resolves:
                self.ctx.copy_framebuffer(dst, src)
            color8_source = (self._resolves[0][1], 0)
            if self.analysis:
                color_source = (self._resolves[1][1], 0)

        def image(source, dtype, components):
            # glReadPixels packs exactly the components asked for (RGB, not RGBA), straight
            # into a fresh array; the flip to row 0 at the top is a view, not a copy
            fbo, attachment = source
            data = np.empty((h, w, components), dtype)
            fbo.read_into(data, components=components, attachment=attachment, alignment=1,
                          dtype={np.uint8: "f1", np.float32: "f4", np.int32: "i4"}[dtype])
            return (data if components > 1 else data[..., 0])[::-1]  # GL row 0: bottom

        out = {"color8": image(color8_source, np.uint8, 3),
               "color": None, "face": None, "depth": None}
        if self.analysis:
            out.update(color=image(color_source, np.float32, 3),
                       face=image((self.fbo, 1), np.int32, 1),
                       depth=image((self.fbo, -1), np.float32, 1))
        return out

    def release(self) -> None:
        # moderngl re-binds its current framebuffer around later calls; binding a deleted
        # one is GL_INVALID_OPERATION, so park the context on a live framebuffer first.
        parking_framebuffer(self.ctx).use()
        for obj in reversed(self._owned):
            obj.release()
        self._owned.clear()
