"""What the OpenGL driver can allocate, checked before a render target is created.

A target the driver refuses fails only when its framebuffer is assembled, after the other
buffers were allocated (a 5800x5800 float target with 4 samples: 20 s and 5 GB, then
INCOMPLETE_ATTACHMENT). So the driver's limits are queried once per context and every
target is checked against them first (docs/limits.md#render-targets):

- samples: GL_MAX_SAMPLES, and GL_MAX_INTEGER_SAMPLES for the face-id buffer of an analysis
  target;
- width and height: GL_MAX_TEXTURE_SIZE, GL_MAX_RENDERBUFFER_SIZE and GL_MAX_VIEWPORT_DIMS;
- on llvmpipe, each buffer's storage: at most LLVMPIPE_MAX_BUFFER bytes (its
  LP_MAX_TEXTURE_SIZE), with rows and columns padded to 4 pixels, a texture's full mipmap
  chain reserved, and a multisampled buffer stored with 4 samples whatever 1..4 asks.
"""

from __future__ import annotations

from dataclasses import dataclass

from app.errors import ShadelabError

LLVMPIPE_MAX_BUFFER = 1 << 31  # bytes per resource; measured in docs/limits.md
LLVMPIPE_SAMPLES = 4  # the one multisample count llvmpipe stores
_BLOCK = 4  # llvmpipe pads width and height to 4x4 raster blocks
_CACHE_LINE = 64  # and each row to a cache line


@dataclass(frozen=True)
class DriverLimits:
    max_samples: int
    max_integer_samples: int
    max_size: int  # the least of texture, renderbuffer and viewport limits
    llvmpipe: bool

    @classmethod
    def of(cls, ctx) -> DriverLimits:
        """Queried once per context (the numbers do not change)."""
        cached = getattr(ctx, "_shadelab_limits", None)
        if cached is None:
            info = ctx.info
            viewport = info.get("GL_MAX_VIEWPORT_DIMS", (1 << 30, 1 << 30))
            cached = cls(
                max_samples=int(info.get("GL_MAX_SAMPLES", 0)),
                max_integer_samples=int(info.get("GL_MAX_INTEGER_SAMPLES", 0)),
                max_size=int(min(info.get("GL_MAX_TEXTURE_SIZE", 1 << 30),
                                 info.get("GL_MAX_RENDERBUFFER_SIZE", 1 << 30), *viewport)),
                llvmpipe="llvmpipe" in str(info.get("GL_RENDERER", "")).lower())
            ctx._shadelab_limits = cached
        return cached


# (name, bytes per pixel, kind) of each buffer OffscreenTarget allocates
def target_buffers(samples: int, analysis: bool) -> list[tuple[str, int, str, int]]:
    """(what, bytes per pixel, "texture" | "renderbuffer", samples) per buffer of a target."""
    buffers = [("8-bit colour", 4, "texture", 0)]
    if analysis:
        buffers += [("float colour", 16, "texture", 0), ("face id", 4, "texture", 0),
                    ("depth", 4, "texture", 0)]
    else:
        buffers.append(("depth", 4, "renderbuffer", 0))
    if samples:
        formats = [("float colour", 16), ("face id", 4), ("8-bit colour", 4)] if analysis \
            else [("8-bit colour", 4)]
        buffers += [(f"multisampled {what}", size, "renderbuffer", samples)
                    for what, size in formats]
        buffers.append(("multisampled depth", 4, "renderbuffer", samples))
        buffers.append(("resolved 8-bit colour", 4, "texture", 0))
        if analysis:
            buffers.append(("resolved float colour", 16, "texture", 0))
    return buffers


def llvmpipe_bytes(size: tuple[int, int], pixel_bytes: int, kind: str, samples: int) -> int:
    """The storage llvmpipe reserves for one buffer (see the module docstring)."""
    width, height = size
    total = 0
    while True:  # a texture reserves every mipmap level; a renderbuffer has one
        row = -(-(-(-width // _BLOCK) * _BLOCK * pixel_bytes) // _CACHE_LINE) * _CACHE_LINE
        total += row * (-(-height // _BLOCK) * _BLOCK)
        if kind != "texture" or (width == 1 and height == 1):
            break
        width, height = max(1, width // 2), max(1, height // 2)
    return total * (LLVMPIPE_SAMPLES if samples else 1)


def check_target(limits: DriverLimits, size: tuple[int, int], samples: int,
                 analysis: bool) -> None:
    """Raise ShadelabError if the driver would refuse this target; allocate nothing."""
    width, height = size
    if samples > limits.max_samples:
        raise ShadelabError(f"samples = {samples} is more than this OpenGL driver allows (at "
                            f"most {limits.max_samples}, GL_MAX_SAMPLES)")
    if analysis and samples > limits.max_integer_samples:
        raise ShadelabError(f"samples = {samples} is more than this OpenGL driver allows for "
                            f"the face-id buffer of float output (at most "
                            f"{limits.max_integer_samples}, GL_MAX_INTEGER_SAMPLES); use .png "
                            "output or fewer samples")
    if max(width, height) > limits.max_size:
        raise ShadelabError(f"size {width}x{height} is larger than this OpenGL driver's "
                            f"largest render target ({limits.max_size} pixels a side)")
    if not limits.llvmpipe:
        return
    for what, pixel_bytes, kind, buffer_samples in target_buffers(samples, analysis):
        needed = llvmpipe_bytes(size, pixel_bytes, kind, buffer_samples)
        if needed > LLVMPIPE_MAX_BUFFER:
            extra = f" with {samples} samples" if samples else ""
            raise ShadelabError(
                f"size {width}x{height}{extra} needs a {needed / (1 << 20):,.0f} MB {what} "
                f"buffer; llvmpipe allocates at most {LLVMPIPE_MAX_BUFFER >> 20:,} MB per "
                "buffer (use a smaller size, fewer samples" + (", or .png output)" if analysis
                                                               else ")"))
