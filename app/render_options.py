"""The checks on what a render is asked for (size, samples, engine), shared by every front end.

The command line, the Python API and the viewer refuse the same requests with the same words;
the driver's own limits are checked where targets are made (app/gpu/limits.py). The NumPy
reference's memory grows with the image: REFERENCE_BYTES_PER_PIXEL is measured in
docs/limits.md#the-reference-renderer, and a size whose estimate passes REFERENCE_MAX_BYTES
is refused before anything is allocated.
"""

from __future__ import annotations

import numbers

from app.errors import ShadelabError
from app.limits import (
    MAX_IMAGE_SIDE,
    MAX_SAMPLES,
    REFERENCE_BYTES_PER_PIXEL,
    REFERENCE_MAX_BYTES,
)


def check_size(size) -> tuple[int, int]:
    """(width, height) as ints, each 1..MAX_IMAGE_SIDE, or a ShadelabError saying what is wrong."""
    try:
        width, height = size
    except (TypeError, ValueError):
        raise ShadelabError(f"size must be (width, height), got {size!r}") from None
    if not all(isinstance(v, numbers.Integral) and not isinstance(v, bool)
               for v in (width, height)):
        raise ShadelabError(f"size must be two whole numbers (width, height), got {size!r}")
    width, height = int(width), int(height)
    if not (0 < width <= MAX_IMAGE_SIDE and 0 < height <= MAX_IMAGE_SIDE):
        raise ShadelabError(f"size must be 1..{MAX_IMAGE_SIDE} pixels on each side, got "
                            f"{width}x{height}")
    return width, height


def check_samples(samples, engine_name: str = "gl") -> int:
    """0 (no MSAA) or a power of two up to MAX_SAMPLES, with the GL engine only."""
    if not isinstance(samples, numbers.Integral) or isinstance(samples, bool):
        raise ShadelabError(f"samples must be a whole number, got {samples!r}")
    n = int(samples)
    if n < 0 or n > MAX_SAMPLES or (n & (n - 1)):
        raise ShadelabError(f"samples must be 0 or a power of two up to {MAX_SAMPLES}, "
                            f"got {n}")
    if n and engine_name != "gl":
        raise ShadelabError("samples need the gl engine: the NumPy reference renders no "
                            "MSAA (--samples needs --engine gl)")
    return n


def check_request(mode, size, samples, engine_name: str, camera) -> tuple:
    """A render request checked as the command line checks it, before anything is loaded or
    allocated: (size or None, samples). The mode None means the scene's own."""
    from app.engines import ENGINE_NAMES
    from app.scene import Camera
    from app.shading import MODE_NAMES

    if engine_name not in ENGINE_NAMES:
        raise ShadelabError(f"unknown engine {engine_name!r}; use {' or '.join(ENGINE_NAMES)}")
    samples = check_samples(samples, engine_name)
    size = None if size is None else check_size(size)
    if camera is not None and not isinstance(camera, Camera):
        raise ShadelabError(f"camera must be an app.scene.Camera, got {type(camera).__name__}")
    if mode is not None and mode not in MODE_NAMES:
        raise ShadelabError(f"unknown mode {mode!r}; use one of {', '.join(MODE_NAMES)}")
    return size, samples


def check_reference_size(size: tuple[int, int]) -> None:
    """Refuse a reference render whose estimated peak memory passes REFERENCE_MAX_BYTES."""
    width, height = size
    needed = width * height * REFERENCE_BYTES_PER_PIXEL
    if needed > REFERENCE_MAX_BYTES:
        largest = int((REFERENCE_MAX_BYTES / REFERENCE_BYTES_PER_PIXEL) ** 0.5)
        raise ShadelabError(
            f"size {width}x{height} is too large for the NumPy reference: it would need about "
            f"{needed / (1 << 30):.1f} GB (the limit is {REFERENCE_MAX_BYTES / (1 << 30):g} "
            f"GB, about {largest}x{largest})")
