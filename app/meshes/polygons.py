"""Triangulating polygon faces correctly: convex ones fanned, concave ones ear-clipped.

trimesh fans every polygon from its first corner, which is wrong (with no warning) for a
concave polygon. Here each polygon is projected onto its Newell plane; a simple convex one
(every turn left, total turning 2*pi) is fanned, exactly as trimesh would, and any other is
ear-clipped and the result checked to cover the polygon exactly once (holes joined by a
bridge edge are fine). A self-intersecting polygon is an error, never a silently wrong surface.
"""

from __future__ import annotations

import numpy as np

# The overlap check compares every pair of a concave polygon's triangles; beyond this many
# corners it is refused rather than left to run for minutes.
MAX_CONCAVE_CORNERS = 1024
# A polygon this far out of its plane (relative to its size) has no one right triangulation:
# it keeps trimesh's fan, as other tools do. "Concave" is a question for flat polygons.
BENT_FRACTION = 0.01
# Cross products of centred 2D edge vectors carry rounding of ~eps * extent**2; 1e-12 * extent**2
# (thousands of ulps) absorbs it while staying far below any feature a file could mean.
_REL_TOL = 1e-12


class PolygonError(ValueError):
    """A polygon that cannot be triangulated; `index` is its position in the batch."""

    def __init__(self, index: int, reason: str):
        self.index = index
        super().__init__(reason)


def triangulate_faces(positions: np.ndarray, polygons) -> np.ndarray:
    """Polygon faces ((n, k) array, or a ragged sequence of index lists) -> (T, 3) triangles.

    PolygonError.index is the face's position in `polygons`.
    """
    uniform = isinstance(polygons, np.ndarray) and polygons.ndim == 2 \
        and polygons.dtype != object
    if uniform:
        sizes = [polygons.shape[1]] if len(polygons) else []
    else:
        lengths = np.fromiter(map(len, polygons), dtype=np.int64, count=len(polygons))
        sizes = np.unique(lengths)
    triangles = []
    index_type = np.int32 if len(positions) < 2**31 else np.int64
    for k in sizes:  # one vectorised batch per polygon size
        # (uniform: the batch is the polygons themselves; arange only when it names one)
        face_ids = _Identity() if uniform else np.flatnonzero(lengths == k)
        if k < 3:
            raise PolygonError(int(face_ids[0]), f"a face has {k} corners (at least 3 needed)")
        if uniform:
            batch = polygons if polygons.dtype.kind in "iu" else polygons.astype(np.int64)
        else:  # ragged input: one step per face of this size, as the reader that made it did
            batch = np.array([polygons[i] for i in face_ids], dtype=np.int64).reshape(-1, k)
        if len(batch) and (batch.min() < 0 or batch.max() >= len(positions)):
            outside = ((batch < 0) | (batch >= len(positions))).any(axis=1)
            raise PolygonError(int(face_ids[np.argmax(outside)]),
                               f"a face refers to a vertex outside 0..{len(positions) - 1}")
        batch = batch.astype(index_type, copy=False)  # in range, so the values fit
        if k == 3:  # triangles as they are
            triangles.append(batch)
            continue
        try:
            local, _ = triangulate_polygons(positions[batch])
        except PolygonError as exc:
            raise PolygonError(int(face_ids[exc.index]), str(exc)) from None
        rows = np.arange(len(batch))[:, None, None]
        triangles.append(batch[rows, local].reshape(-1, 3))
    if len(triangles) == 1:
        return triangles[0]
    return np.concatenate(triangles) if triangles else np.zeros((0, 3), dtype=index_type)


class _Identity:
    """face_ids of a uniform batch: position i is face i (no 5M-entry arange to look one up)."""

    def __getitem__(self, index):
        return index


def triangulate_polygons(corner_positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, k, 3) corners of n k-gons -> ((n, k-2, 3) corner indices 0..k-1, (n,) fanned mask).

    `fanned[i]` is True where polygon i got trimesh's fan (convex, degenerate or bent out of
    its plane), so a caller that lets trimesh triangulate only needs to replace the others.
    """
    corners = np.asarray(corner_positions, dtype=np.float64)
    n, k = corners.shape[:2]
    fan = np.stack([np.zeros(k - 2, np.int64), np.arange(1, k - 1), np.arange(2, k)], axis=1)
    triangles = np.broadcast_to(fan, (n, k - 2, 3)).copy()
    if k == 3 or n == 0:
        return triangles, np.ones(n, dtype=bool)
    x, y, degenerate, bent = _project_to_plane(corners)
    concave = ~degenerate & ~bent & ~_is_simple_convex(x, y)
    for i in np.flatnonzero(concave):  # the rare concave ones only; convex ones stay vectorised
        triangles[i] = _ear_clip(x[i], y[i], int(i))
    return triangles, ~concave


def _project_to_plane(corners: np.ndarray):
    """(x, y) in each polygon's Newell plane, oriented so its area is positive; which
    polygons are degenerate (no plane) and which bent (out of plane by over BENT_FRACTION)."""
    centred = corners - corners.mean(axis=1, keepdims=True)
    area_vector = np.cross(centred, np.roll(centred, -1, axis=1)).sum(axis=1)  # 2 * area * n
    length = np.linalg.norm(area_vector, axis=1)
    extent = np.abs(centred).max(axis=(1, 2))
    degenerate = ~(length > _REL_TOL * extent**2)  # no plane: fanned, zero-area parts dropped
    normal = area_vector / np.where(degenerate, 1.0, length)[:, None]
    # u: the coordinate axis least aligned with the normal, made perpendicular to it
    axis = np.eye(3)[np.argmin(np.abs(normal), axis=1)]
    u = np.cross(normal, axis)
    u /= np.maximum(np.linalg.norm(u, axis=1), 1e-300)[:, None]
    v = np.cross(normal, u)  # (u, v, normal) right-handed: the polygon runs counter-clockwise
    x = np.einsum("nkc,nc->nk", centred, u)
    y = np.einsum("nkc,nc->nk", centred, v)
    height = np.abs(np.einsum("nkc,nc->nk", centred, normal)).max(axis=1)
    return x, y, degenerate, height > BENT_FRACTION * extent


def _is_simple_convex(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Every turn left (within rounding) and total turning 2*pi: a fan is then correct."""
    ex_in, ey_in = x - np.roll(x, 1, axis=1), y - np.roll(y, 1, axis=1)
    ex_out, ey_out = np.roll(ex_in, -1, axis=1), np.roll(ey_in, -1, axis=1)
    cross = ex_in * ey_out - ey_in * ex_out
    dot = ex_in * ex_out + ey_in * ey_out
    extent = np.maximum(np.abs(x).max(axis=1), np.abs(y).max(axis=1))
    left = (cross >= -_REL_TOL * extent[:, None] ** 2).all(axis=1)
    turning = np.arctan2(cross, dot).sum(axis=1)
    return left & (np.abs(turning - 2 * np.pi) < 1e-6)  # a star polygon turns 4*pi or more


def _ear_clip(x: np.ndarray, y: np.ndarray, index: int) -> np.ndarray:
    """(k-2, 3) corner indices of one counter-clockwise polygon, by ear clipping."""
    k = len(x)
    if k > MAX_CONCAVE_CORNERS:
        raise PolygonError(index, f"a concave polygon with {k} corners is too large "
                                  f"to triangulate (limit {MAX_CONCAVE_CORNERS})")
    tol = _REL_TOL * max(np.abs(x).max(), np.abs(y).max()) ** 2
    # a corner repeating its successor adds nothing: clip on the others, pad with zero-area
    # triangles (dropped later, like every zero-area face) so each polygon gives k-2
    repeat = (x == np.roll(x, -1)) & (y == np.roll(y, -1))
    ring = np.flatnonzero(~repeat)
    repeated = np.flatnonzero(repeat)
    triangles = [np.stack([repeated, (repeated + 1) % k, (repeated + 1) % k], axis=1)]
    while len(ring) > 3:
        ears = _ears(x[ring], y[ring], tol)
        # clip non-adjacent ears together: even ring positions, else odd ones
        position = np.arange(len(ring))
        chosen = ears & (position % 2 == 0) & (position < len(ring) - len(ring) % 2)
        if not chosen.any():
            chosen = ears & (position % 2 == 1)
        if not chosen.any():
            raise PolygonError(index, "polygon has no ear to clip (degenerate)")
        at = np.flatnonzero(chosen)
        triangles.append(np.stack([ring[at - 1], ring[at], ring[(at + 1) % len(ring)]], axis=1))
        ring = np.delete(ring, at)
    if len(ring) == 3:
        triangles.append(ring[None, :])
    result = np.concatenate(triangles)
    _check_tiling(x, y, result, tol, index)
    return result


def _ears(x: np.ndarray, y: np.ndarray, tol: float) -> np.ndarray:
    """Which ring vertices are ears: convex (or collinear) and no reflex vertex in the triangle."""
    ax, ay = np.roll(x, 1), np.roll(y, 1)
    cx, cy = np.roll(x, -1), np.roll(y, -1)
    cross = (x - ax) * (cy - y) - (y - ay) * (cx - x)
    flat = np.abs(cross) <= tol  # a collinear corner: clipping it removes no area
    convex = cross > tol
    blockers = np.flatnonzero(~convex)  # only a reflex (or flat) vertex can lie inside an ear
    if not len(blockers):
        return convex | flat
    px, py = x[blockers][None, :], y[blockers][None, :]

    def side(x0, y0, x1, y1):  # > 0 where the blocker is left of the directed edge
        return (x1 - x0)[:, None] * (py - y0[:, None]) - (y1 - y0)[:, None] * (px - x0[:, None])

    inside = (side(ax, ay, x, y) >= -tol) & (side(x, y, cx, cy) >= -tol) \
        & (side(cx, cy, ax, ay) >= -tol)
    # a blocker at the same place as a corner of the ear (a bridge or repeat) does not block
    for qx, qy in ((ax, ay), (x, y), (cx, cy)):
        inside &= (px != qx[:, None]) | (py != qy[:, None])
    return (convex & ~inside.any(axis=1)) | flat


def _check_tiling(x, y, triangles, tol, index):
    """Refuse a flipped piece or two overlapping pieces.

    Ear clipping keeps, point by point, the polygon's winding number equal to the number of
    triangles covering the point (signed). So with no flipped triangle and no two overlapping,
    the triangles cover the polygon's inside exactly once: correct for simple polygons and for
    ones with a hole joined by a bridge edge, and a refusal for self-intersecting ones.
    """
    tx, ty = x[triangles], y[triangles]
    signed = (tx[:, 1] - tx[:, 0]) * (ty[:, 2] - ty[:, 0]) \
        - (ty[:, 1] - ty[:, 0]) * (tx[:, 2] - tx[:, 0])
    if (signed < -tol).any():
        raise PolygonError(index, "polygon is self-intersecting (a piece would be flipped)")
    solid = signed > tol
    tx, ty = tx[solid], ty[solid]
    i, j = np.triu_indices(len(tx), k=1)
    separated = np.zeros(len(i), dtype=bool)
    # separating-axis test: interiors are disjoint iff one triangle's edge has all three
    # corners of the other on its outer side (touching allowed)
    for first, second in ((i, j), (j, i)):
        for e in range(3):
            ax, ay = tx[first, e], ty[first, e]
            bx, by = tx[first, (e + 1) % 3], ty[first, (e + 1) % 3]
            side = (bx - ax)[:, None] * (ty[second] - ay[:, None]) \
                - (by - ay)[:, None] * (tx[second] - ax[:, None])
            separated |= (side <= tol).all(axis=1)
    if not separated.all():
        raise PolygonError(index, "polygon is self-intersecting (pieces would overlap)")
