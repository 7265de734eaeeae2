"""What a GL renderer string says about the driver: whether it rasterises in software.

On software rasterisers GL_TIME_ELAPSED does not measure the wall time a frame costs
(llvmpipe's reads ~27x low: docs/llvmpipe.md#timer-queries), so the viewer's HUD and the
bench time frames with the wall clock there, and with timer queries on GPUs.
"""

from __future__ import annotations

SOFTWARE_RENDERERS = ("llvmpipe", "softpipe", "swrast", "lavapipe", "swiftshader", "software")


def is_software(renderer: str) -> bool:
    """Whether the GL_RENDERER string names a software rasteriser."""
    return any(name in renderer.lower() for name in SOFTWARE_RENDERERS)
