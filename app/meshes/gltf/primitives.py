"""glTF primitive modes to triangles (glTF 2.0 specification, "Primitive Topologies").

For vertex indices v_0 .. v_{n-1} (the `indices` accessor, or 0 .. n-1 without one):
  TRIANGLES (4)       p_i = {v_3i, v_3i+1, v_3i+2}
  TRIANGLE_STRIP (5)  p_i = {v_i, v_i+(1+i%2), v_i+(2-i%2)}   (the winding alternates, so
                                                             every triangle faces one way)
  TRIANGLE_FAN (6)    p_i = {v_i+1, v_i+2, v_0}
POINTS (0), LINES (1), LINE_LOOP (2) and LINE_STRIP (3) have no faces to shade. A strip's
degenerate joining triangles (two equal indices) are kept here, as in the file: they have
zero area, and mesh validation drops and counts them.
"""

from __future__ import annotations

import numpy as np

TRIANGLES, TRIANGLE_STRIP, TRIANGLE_FAN = 4, 5, 6
MODE_NAMES = {0: "POINTS", 1: "LINES", 2: "LINE_LOOP", 3: "LINE_STRIP", 4: "TRIANGLES",
              5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}


def triangles(mode: int, vertex_indices: np.ndarray) -> tuple[np.ndarray, int]:
    """(F, 3) int64 faces for a triangle mode, and how many trailing indices were left over
    (TRIANGLES whose index count is not a multiple of 3)."""
    v = np.asarray(vertex_indices, dtype=np.int64).reshape(-1)
    n = len(v)
    if mode == TRIANGLES:
        whole = n - n % 3
        return v[:whole].reshape(-1, 3), n % 3
    if n < 3:
        return np.zeros((0, 3), np.int64), n
    i = np.arange(n - 2)
    if mode == TRIANGLE_STRIP:
        odd = i % 2
        return np.stack([v[i], v[i + 1 + odd], v[i + 2 - odd]], axis=1), 0
    if mode == TRIANGLE_FAN:
        return np.stack([v[i + 1], v[i + 2], np.full(n - 2, v[0])], axis=1), 0
    raise ValueError(f"mode {mode} has no triangles")
