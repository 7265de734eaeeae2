"""Headless rendering: an EGL standalone context and float/int/8-bit render targets."""

from __future__ import annotations

import numpy as np

from app.errors import ShadelabError

_INSTALL_HINT = ("install Mesa's EGL and OpenGL drivers (Debian/Ubuntu: apt-get install "
                 "libegl1 libgl1-mesa-dri libegl-mesa0), or use --engine numpy")


def create_context(require: int = 330):
    """A standalone OpenGL context through EGL (no window, no display)."""
    try:
        import moderngl
    except ImportError as exc:  # the wheel or its libGL dependency is missing
        raise ShadelabError(f"cannot import moderngl ({exc}); {_INSTALL_HINT}") from None
    try:
        return moderngl.create_standalone_context(backend="egl", require=require)
    except Exception as exc:  # glcontext raises plain Exceptions with the EGL error
        raise ShadelabError(f"cannot create an OpenGL {require // 100}.{require % 100 // 10} "
                            f"context through EGL ({exc}); {_INSTALL_HINT}") from None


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
    """Colour (float32 and GL's 8-bit), face id and depth attachments of one size.

    With samples > 0 the colour is rendered multisampled and resolved; face ids and depth
    then come from a second, single-sample pass (integer ids cannot be averaged).
    """

    def __init__(self, ctx, size: tuple[int, int], samples: int = 0):
        self.ctx = ctx
        self.size = tuple(size)
        self.samples = samples
        self.color = ctx.texture(self.size, 4, dtype="f4")
        self.face = ctx.texture(self.size, 1, dtype="i4")
        self.color8 = ctx.texture(self.size, 4)
        self.depth = ctx.depth_texture(self.size)
        self.fbo = ctx.framebuffer([self.color, self.face, self.color8], self.depth)
        self._no_face = np.full(self.size[0] * self.size[1], -1, np.int32).tobytes()
        self.msaa_fbo = None
        self.resolved_fbo = None
        if samples:
            self._msaa = [ctx.renderbuffer(self.size, 4, samples=samples, dtype="f4"),
                          ctx.renderbuffer(self.size, 4, samples=samples)]
            self._msaa_depth = ctx.depth_renderbuffer(self.size, samples=samples)
            # location 1 (face id) is left unattached in the multisampled pass
            self.msaa_fbo = ctx.framebuffer(self._msaa, self._msaa_depth)
            self._resolved = [ctx.texture(self.size, 4, dtype="f4"), ctx.texture(self.size, 4)]
            self.resolved_fbo = ctx.framebuffer(self._resolved)

    def clear(self, background) -> None:
        self.fbo.clear(*background, 1.0, depth=1.0)
        self.face.write(self._no_face)  # glClear on an integer attachment is undefined
        if self.msaa_fbo is not None:
            self.msaa_fbo.clear(*background, 1.0, depth=1.0)

    def read(self) -> dict[str, np.ndarray]:
        """color (H,W,3) f32, color8 (H,W,3) u8, face (H,W) i32, depth (H,W) f32; row 0 top."""
        w, h = self.size
        if self.msaa_fbo is not None:
            self.ctx.copy_framebuffer(self.resolved_fbo, self.msaa_fbo)
            color_tex, color8_tex = self._resolved
        else:
            color_tex, color8_tex = self.color, self.color8
        color = np.frombuffer(color_tex.read(), np.float32).reshape(h, w, 4)[..., :3]
        color8 = np.frombuffer(color8_tex.read(), np.uint8).reshape(h, w, 4)[..., :3]
        face = np.frombuffer(self.face.read(), np.int32).reshape(h, w)
        depth = np.frombuffer(self.depth.read(), np.float32).reshape(h, w)
        flip = np.flipud  # GL row 0 is the bottom row
        return {"color": flip(color).copy(), "color8": flip(color8).copy(),
                "face": flip(face).copy(), "depth": flip(depth).copy()}

    def release(self) -> None:
        # moderngl re-binds its current framebuffer around later calls; binding a deleted
        # one is GL_INVALID_OPERATION, so park the context on a live framebuffer first.
        parking_framebuffer(self.ctx).use()
        for obj in (self.fbo, self.color, self.face, self.color8, self.depth,
                    self.msaa_fbo, self.resolved_fbo, *getattr(self, "_msaa", ()),
                    getattr(self, "_msaa_depth", None), *getattr(self, "_resolved", ())):
            if obj is not None:
                obj.release()
