"""Newell's teapot format (.patches): bicubic Bezier patches, tessellated here.

The file holds the patch count, one line of 16 comma-separated 1-based control-point indices
per patch, the point count, then one "x,y,z" line per point. Each patch is evaluated on a
(STEPS + 1) x (STEPS + 1) grid. The Bernstein weights and sums are written so that a curve
shared by two patches evaluates to bit-identical points from either side, in either direction:
welding by exact position then closes the seams.
"""

from __future__ import annotations

import numpy as np

STEPS = 12  # grid cells per patch side: 32 teapot patches -> 9216 triangles
MIN_PATCH_LINE_BYTES = 32  # 16 indices of at least one digit, each followed by a separator


class PatchError(ValueError):
    """A malformed .patches file."""


def read_patches(data: bytes, steps: int = STEPS) -> tuple[np.ndarray, np.ndarray]:
    """.patches bytes -> (positions (V, 3), triangles (F, 3)), outward by signed volume."""
    try:
        lines = [line.strip() for line in data.decode("ascii").splitlines() if line.strip()]
    except UnicodeDecodeError as exc:
        raise PatchError(f"not ASCII text (byte {exc.start})") from None
    patch_count = _count(lines, 0, "patch")
    if patch_count * MIN_PATCH_LINE_BYTES > len(data):  # refused before allocating
        raise PatchError(f"declares {patch_count} patches, more than {len(data)} bytes hold")
    indices = _table(lines[1:1 + patch_count], 16, int, "patch")
    point_count = _count(lines, 1 + patch_count, "point")
    points = _table(lines[2 + patch_count:2 + patch_count + point_count], 3, float, "point")
    if len(indices) < patch_count or len(points) < point_count:
        raise PatchError(f"declares {patch_count} patches and {point_count} points but holds "
                         f"{len(indices)} and {len(points)} (truncated?)")
    if indices.min() < 1 or indices.max() > point_count:
        raise PatchError(f"a patch refers to a point outside 1..{point_count}")
    control = points[indices - 1].reshape(patch_count, 4, 4, 3)
    positions = _evaluate(control, steps).reshape(-1, 3)
    faces = _grid_triangles(patch_count, steps)
    p = positions[faces]
    collapsed = (p[:, 0] == p[:, 1]).all(1) | (p[:, 1] == p[:, 2]).all(1) \
        | (p[:, 2] == p[:, 0]).all(1)  # at a patch edge shrunk to a point (the lid's top)
    faces = faces[~collapsed]
    p = p[~collapsed]
    if np.einsum("ij,ij->", p[:, 0], np.cross(p[:, 1], p[:, 2])) < 0:
        faces = faces[:, ::-1]  # the data's own orientation points inwards: turn it out
    return positions, np.ascontiguousarray(faces)


def _count(lines: list[str], at: int, what: str) -> int:
    try:
        count = int(lines[at])
    except (IndexError, ValueError):
        raise PatchError(f"expected the {what} count on line {at + 1}") from None
    if count < 1:
        raise PatchError(f"declares {count} as its {what} count")
    return count


def _table(lines: list[str], columns: int, kind: type, what: str) -> np.ndarray:
    try:
        rows = np.array([line.split(",") for line in lines], dtype=np.float64)
    except ValueError:
        raise PatchError(f"a {what} line is not {columns} comma-separated numbers") from None
    if rows.ndim != 2 or rows.shape[1] != columns or not np.isfinite(rows).all():
        raise PatchError(f"a {what} line is not {columns} comma-separated numbers")
    if kind is int:
        if (rows != np.round(rows)).any():
            raise PatchError(f"a {what} line holds a non-integer index")
        return rows.astype(np.int64)
    return rows


def _bernstein(steps: int) -> np.ndarray:
    """(steps + 1, 4) cubic Bernstein weights at k / steps, mirror-exact: row steps - k is row k
    reversed, bit for bit (s and t are each computed from integers, never as 1 - the other)."""
    k = np.arange(steps + 1)
    t, s = k / steps, (steps - k) / steps
    return np.stack([s * (s * s), (3 * t) * (s * s), (3 * s) * (t * t), t * (t * t)], axis=1)


def _curve(weights: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Sum over the 4 control points (axis -2 of `points`), grouped as (0 + 3) + (1 + 2) so
    that reversing the points and the parameter gives the same floating-point result."""
    w = [weights[:, i, None] for i in range(4)]
    return (w[0] * points[..., 0, None, :] + w[3] * points[..., 3, None, :]) \
        + (w[1] * points[..., 1, None, :] + w[2] * points[..., 2, None, :])


def _evaluate(control: np.ndarray, steps: int) -> np.ndarray:
    """(N, 4, 4, 3) control points -> (N, steps + 1, steps + 1, 3) surface points."""
    weights = _bernstein(steps)
    along_v = _curve(weights, control)  # (N, 4, steps + 1, 3): each row of control points
    grid = _curve(weights, along_v.transpose(0, 2, 1, 3)).transpose(0, 2, 1, 3)
    # A patch edge whose four control points coincide (the lid's top, the bottom's centre)
    # is one point; the weighted sum reproduces it only to rounding, so set it exactly.
    edges = ((control[:, 0], grid[:, 0]), (control[:, 3], grid[:, -1]),
             (control[:, :, 0], grid[:, :, 0]), (control[:, :, 3], grid[:, :, -1]))
    for points, line in edges:  # four patch edges, each vectorised over all patches
        collapsed = (points == points[:, :1]).all(axis=(1, 2))
        line[collapsed] = points[collapsed, :1]
    return grid


def _grid_triangles(patch_count: int, steps: int) -> np.ndarray:
    side = steps + 1
    a, b = np.meshgrid(np.arange(steps), np.arange(steps), indexing="ij")
    v00 = (a * side + b).ravel()
    v10, v01, v11 = v00 + side, v00 + 1, v00 + side + 1
    cell = np.concatenate([np.stack([v00, v10, v11], 1), np.stack([v00, v11, v01], 1)])
    return (cell[None] + (np.arange(patch_count) * side * side)[:, None, None]).reshape(-1, 3)
