"""Shared by the rasteriser tests: window positions as exact gl_Position values, a sliver
with zero float area, and the one-pixel band around a coverage boundary."""

from __future__ import annotations

import numpy as np

SIZE = 16


def clip_at(window_xy, z_ndc=0.0, w=1.0, size=SIZE):
    """gl_Position (N,4) float32 whose window position is `window_xy` (exact when dyadic)."""
    xy = np.asarray(window_xy, np.float64)
    ndc = xy / size * 2 - 1
    z = np.broadcast_to(np.asarray(z_ndc, np.float64), len(xy))
    w = np.broadcast_to(np.asarray(w, np.float64), len(xy))
    return np.c_[ndc * w[:, None], z * w, w].astype(np.float32)


# Collinear in float (zero float area), not after snapping: llvmpipe draws nothing
# (docs/llvmpipe.md#zero-area-triangles).
FLOAT_COLLINEAR = [(2.5, 2.5), (3.5, 2.5 + 2 / 1024), (4.5, 2.5 + 4 / 1024)]


def within_one_pixel_of_boundary(coverage: np.ndarray, x: int, y: int) -> bool:
    """Whether (x, y) is within 1 px (8-neighbourhood) of a pixel on the coverage boundary."""
    padded = np.pad(coverage, 2)
    window = padded[y:y + 5, x:x + 5]  # (x, y) +- 2: the 3x3 block around it and its rim
    for dy in range(3):
        for dx in range(3):
            block = window[dy:dy + 3, dx:dx + 3]
            if block[1, 1] and not block.all():  # a covered pixel with an uncovered neighbour
                return True
    return False
