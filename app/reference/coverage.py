"""Triangle setup on llvmpipe's 1/256-px grid and the exact integer coverage test.

Vertices are snapped with round-half-even; orientation, culling and coverage come from the
snapped positions with 64-bit edge functions; a pixel centre exactly on an edge belongs to the
triangle for which it is a left edge or a bottom horizontal edge, in GL window coordinates
(docs/llvmpipe.md#coverage-and-the-tie-rule). Candidate pixels are each piece's bounding box,
enumerated in chunks of a bounded size so that a screen-sized triangle costs memory in
proportion to the chunk.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

SUBPIXEL_BITS = 8  # llvmpipe FIXED_ORDER == GL_SUBPIXEL_BITS
SUBPIXEL = 1 << SUBPIXEL_BITS
CHUNK_CANDIDATES = 1 << 18  # bounding-box pixels per batch: ~50 MB of temporaries


def snap(window_coord: np.ndarray) -> np.ndarray:
    """Window coordinate (float32) -> int64 subpixels relative to the pixel-centre grid."""
    coord = np.asarray(window_coord, dtype=np.float32)
    return np.rint((coord - np.float32(0.5)) * np.float32(SUBPIXEL)).astype(np.int64)


@dataclass(frozen=True)
class Setup:
    """Per-piece coverage state for the pieces that can produce fragments."""

    piece: np.ndarray  # (S,) int64 row in Primitives.corners, ascending (primitive order)
    front: np.ndarray  # (S,) bool: snapped area > 0, counter-clockwise in window coordinates
    origin_x: np.ndarray  # (S,) int64 first bounding-box pixel column
    origin_y: np.ndarray  # (S,) int64 first bounding-box pixel row (row 0 = bottom)
    size_x: np.ndarray  # (S,) int64 bounding-box width in pixels
    size_y: np.ndarray  # (S,) int64 bounding-box height in pixels
    edges: np.ndarray  # (S, 9) int64: edge value + tie bias at the origin, x step, y step


def triangle_setup(window: np.ndarray, corners: np.ndarray, width: int, height: int,
                   cull: str | None) -> Setup:
    """Snap, orient and cull pieces; build edge functions over their clamped bounding boxes."""
    x_sub = snap(window[corners, 0])  # (P, 3); only corners in use are finite
    y_sub = snap(window[corners, 1])
    area = ((x_sub[:, 1] - x_sub[:, 0]) * (y_sub[:, 2] - y_sub[:, 0])
            - (y_sub[:, 1] - y_sub[:, 0]) * (x_sub[:, 2] - x_sub[:, 0]))
    keep = (area != 0) & _float_area_usable(window[corners, :2])
    if cull == "back":
        keep &= area > 0
    elif cull == "front":
        keep &= area < 0
    elif cull is not None:
        raise ValueError(f"cull must be None, 'back' or 'front', got {cull!r}")

    x_min = _ceil_div(x_sub.min(axis=1), SUBPIXEL).clip(0, None)  # pixel i has centre 256*i
    y_min = _ceil_div(y_sub.min(axis=1), SUBPIXEL).clip(0, None)
    x_max = (x_sub.max(axis=1) // SUBPIXEL).clip(None, width - 1)
    y_max = (y_sub.max(axis=1) // SUBPIXEL).clip(None, height - 1)
    keep &= (x_max >= x_min) & (y_max >= y_min)
    piece = np.nonzero(keep)[0]
    x_sub, y_sub, area = x_sub[piece], y_sub[piece], area[piece]
    x_min, y_min, x_max, y_max = x_min[piece], y_min[piece], x_max[piece], y_max[piece]

    clockwise = area < 0  # swap two corners so that the interior is left of every edge
    x_sub[clockwise] = x_sub[clockwise][:, [1, 0, 2]]
    y_sub[clockwise] = y_sub[clockwise][:, [1, 0, 2]]
    dx = np.roll(x_sub, -1, axis=1) - x_sub  # edge i runs from corner i to corner i+1
    dy = np.roll(y_sub, -1, axis=1) - y_sub
    tie_wins = (dy < 0) | ((dy == 0) & (dx > 0))  # left edges, bottom horizontal edges
    origin_value = (dx * (SUBPIXEL * y_min[:, None] - y_sub)
                    - dy * (SUBPIXEL * x_min[:, None] - x_sub))
    edges = np.hstack([origin_value + tie_wins, -SUBPIXEL * dy, SUBPIXEL * dx])
    return Setup(piece, area > 0, x_min, y_min, x_max - x_min + 1, y_max - y_min + 1, edges)


def covered_pixels(setup: Setup, chunk: int = CHUNK_CANDIDATES
                   ) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Yield (setup row, x, y) of covered pixel centres, in bounded batches of candidates."""
    counts = setup.size_x * setup.size_y
    end = np.cumsum(counts)
    start = end - counts
    total = int(end[-1]) if len(end) else 0
    for first in range(0, total, chunk):
        last = min(first + chunk, total)
        rows = np.arange(np.searchsorted(end, first, side="right"),
                         np.searchsorted(end, last - 1, side="right") + 1)
        taken = np.minimum(end[rows], last) - np.maximum(start[rows], first)
        row = np.repeat(rows, taken)
        local = np.arange(first, last) - np.repeat(start[rows], taken)
        local_y, local_x = np.divmod(local, np.repeat(setup.size_x[rows], taken))
        edges = np.repeat(setup.edges[rows], taken, axis=0)
        inside = np.ones(len(row), dtype=bool)
        for k in range(3):
            inside &= (edges[:, k] + local_x * edges[:, 3 + k] + local_y * edges[:, 6 + k]) > 0
        row = row[inside]
        yield row, setup.origin_x[row] + local_x[inside], setup.origin_y[row] + local_y[inside]


def _float_area_usable(corner_xy: np.ndarray) -> np.ndarray:
    """(P,) whether llvmpipe's plane setup gets a finite 1/area (lp_state_setup.c init_args).

    The setup divides by the float32 area of the unsnapped corners (less the pixel-centre
    offset, flushed to zero when subnormal); at 0 every plane is NaN, and a NaN depth fails
    every depth test, so the piece draws nothing even where its snapped area is not zero.
    The float64 area the reference interpolates with must not be 0 either.
    """
    centred = corner_xy - np.float32(0.5)  # (P, 3, 2) float32
    d01 = centred[:, 0] - centred[:, 1]
    d20 = centred[:, 2] - centred[:, 0]
    area32 = d01[:, 0] * d20[:, 1] - d20[:, 0] * d01[:, 1]
    wide = corner_xy.astype(np.float64)
    e1, e2 = wide[:, 1] - wide[:, 0], wide[:, 2] - wide[:, 0]
    area64 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    return (np.abs(area32) >= np.finfo(np.float32).tiny) & (area64 != 0)


def _ceil_div(value: np.ndarray, divisor: int) -> np.ndarray:
    return -((-value) // divisor)
