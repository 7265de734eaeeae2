"""Frame: what a render produces, the same from the GPU and from the reference.

Arrays have row 0 at the top (as images are shown); GL's bottom-up readback is flipped once,
at the I/O edge.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Frame:
    color: np.ndarray | None  # (H, W, 3) float32, unclamped intensities
    depth: np.ndarray | None  # (H, W) float32 window depth, 1.0 where nothing was drawn
    face: np.ndarray | None  # (H, W) int32 prepared-triangle index, -1 where nothing drawn
    color8: np.ndarray  # (H, W, 3) uint8, the 8-bit image (GL's own unorm conversion)
    # color, depth and face are None for an 8-bit-only render (GLEngine analysis=False)
    mode: str
    engine: str  # "gl" or "numpy"
    info: dict = field(default_factory=dict)  # renderer string, timings, ...

    @property
    def size(self) -> tuple[int, int]:
        return self.color8.shape[1], self.color8.shape[0]

    @property
    def covered(self) -> np.ndarray:
        return self.face >= 0

    def _repr_png_(self) -> bytes:
        """The 8-bit image as a PNG: how a notebook (IPython, Jupyter) shows a Frame."""
        from app.io import png_bytes

        return png_bytes(self.color8, {"mode": self.mode, "engine": self.engine})


def to_unorm8(color: np.ndarray) -> np.ndarray:
    """GL's float -> unorm8 conversion: rint(float32(clamp(x, 0, 1)) * 255), half to even.

    NaN becomes 0 as on llvmpipe (the reference must not produce NaN anyway)."""
    x = np.nan_to_num(np.asarray(color, np.float32), nan=0.0)
    return np.rint(np.clip(x, 0, 1).astype(np.float32) * np.float32(255)).astype(np.uint8)


def assert_finite(frame: Frame) -> None:
    """Every float readback must be finite: llvmpipe's clamp(NaN) is 0, so NaN hides in 8-bit."""
    for name in ("color", "depth"):
        values = getattr(frame, name)
        if values is None:
            raise AssertionError(f"the {frame.mode} frame has no float {name} to check")
        bad = np.count_nonzero(~np.isfinite(values))
        if bad:
            raise AssertionError(f"{bad} non-finite values in the {frame.engine} {frame.mode} "
                                 f"{name}")
