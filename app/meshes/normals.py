"""Vertex normals: face normals, areas and corner angles, corner weights, and the weighted
average of face normals over each crease group (the groups: app/meshes/topology.py)."""

from __future__ import annotations

import numpy as np

from app.meshes.topology import first_occurrence
from app.native import passes

# A summed normal this short against the total weight behind it has cancelled (to rounding).
CANCELLED = 1e-12


def unit_rows(vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit vectors, valid mask): rows that are zero or not finite come back as zeros."""
    scale = np.abs(vectors).max(axis=1)  # pre-scaled, so tiny or huge rows normalise cleanly
    valid = np.isfinite(scale) & (scale > 0)
    scaled = np.where(valid[:, None], vectors, 0.0) / np.where(valid, scale, 1.0)[:, None]
    length = np.sqrt(np.einsum("ij,ij->i", scaled, scaled))
    return scaled / np.where(valid, length, 1.0)[:, None], valid


BLOCK = 1 << 15  # faces per block: each block's temporaries stay in cache


def triangle_vectors(positions: np.ndarray, faces: np.ndarray):
    """(cross (F, 3), |a|^2, |b|^2, a.b) for the edges a = p1 - p0 and b = p2 - p0."""
    cross = np.empty((len(faces), 3))
    aa, bb, ab = np.empty(len(faces)), np.empty(len(faces)), np.empty(len(faces))
    for block, _, vectors in triangle_vector_blocks(positions, faces, cross):
        aa[block], bb[block], ab[block] = vectors
    return cross, aa, bb, ab


def triangle_vector_blocks(positions: np.ndarray, faces: np.ndarray,
                           cross: np.ndarray | None = None):
    """Yield (block, cross products, (|a|^2, |b|^2, a.b)) per block of faces; the cross
    products are written into `cross[block]` ((F, 3) rows), or into a scratch array reused
    from block to block when `cross` is None. Columns and 1-D gathers are several times
    faster than (N, 3) rows and np.cross, and in blocks the temporaries stay in cache."""
    x, y, z = (np.ascontiguousarray(positions[:, axis]) for axis in range(3))
    scratch = np.empty((min(BLOCK, len(faces)), 3)) if cross is None else None
    for lo in range(0, len(faces), BLOCK):
        block = slice(lo, lo + BLOCK)
        corners = faces[block].astype(np.intp)  # intp: gathers cast any other index type
        corner = [np.ascontiguousarray(corners[:, slot]) for slot in range(3)]
        ax, ay, az = (np.take(c, corner[1]) - np.take(c, corner[0]) for c in (x, y, z))
        bx, by, bz = (np.take(c, corner[2]) - np.take(c, corner[0]) for c in (x, y, z))
        out = cross[block] if scratch is None else scratch[:len(corners)]
        np.subtract(ay * bz, az * by, out=out[:, 0])
        np.subtract(az * bx, ax * bz, out=out[:, 1])
        np.subtract(ax * by, ay * bx, out=out[:, 2])
        yield block, out, (ax * ax + ay * ay + az * az, bx * bx + by * by + bz * bz,
                           ax * bx + ay * by + az * bz)


def double_areas(cross: np.ndarray) -> np.ndarray:
    """|cross| per row: twice each triangle's area."""
    return np.sqrt(np.einsum("ij,ij->i", cross, cross))


def face_geometry(positions: np.ndarray, faces: np.ndarray):
    """(unit face normals (F, 3), twice the areas (F,), corner angles (F, 3)).

    Computed block by block; every value is what the whole-array formulas give, bit for
    bit (the same operations in the same order, row by row)."""
    normals = np.empty((len(faces), 3))
    double_area = np.empty(len(faces))
    angles = np.empty((len(faces), 3))
    for block, cross, (aa, _, ab) in triangle_vector_blocks(positions, faces, normals):
        # `cross` is normals[block]: it holds the cross products until divided below
        length = double_areas(cross)
        double_area[block] = length
        cross /= np.where(length > 0, length, 1.0)[:, None]
        angles[block] = _corner_angles(length, aa, ab)
    return normals, double_area, angles


def _corner_angles(double_area, aa, ab) -> np.ndarray:
    # all pairs of a triangle's edges have the same |cross|, so atan2(|cross|, dot) gives
    # each angle (accurate for any shape); dots a.b at corner 0 and (-a).(b - a) at corner 1;
    # the third is what remains of pi (to a few ulps of pi)
    angles = np.empty((len(double_area), 3))
    angles[:, 0] = corner_angle(double_area, ab)
    angles[:, 1] = corner_angle(double_area, aa - ab)
    angles[:, 2] = np.maximum(np.pi - angles[:, 0] - angles[:, 1], 0.0)
    return angles


# Cephes' arctangent: atan(u) = u + u z P(z) / Q(z), z = u^2, for |u| <= 0.66 (a 4/5 rational)
_ATAN_P = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
           -1.228866684490136173410e2, -6.485021904942025371773e1)
_ATAN_Q = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
           4.853903996359136964868e2, 1.945506571482613964425e2)
_MOREBITS = 6.123233995736765886130e-17  # pi / 2 - (the double nearest pi / 2)


def corner_angle(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """atan2(y, x) for y >= 0 (twice a triangle's area, and a dot product of its edges),
    within 2 ulp of np.arctan2 and 1.6 times as fast compiled (docs/scale.md#corner-angles);
    the compiled pass computes the same, bit for bit. With y = 0 it is exactly arctan2's
    (0, or pi where x is negative or -0.0)."""
    ax = np.abs(x)
    low, high = np.minimum(ax, y), np.maximum(ax, y)
    a = _atan_unit(low / np.where(high > 0, high, 1.0))
    wide, forward = ax >= y, ~np.signbit(x)  # wide: within pi/4 of 0 or of pi
    base = np.where(wide, np.where(forward, 0.0, np.pi), np.pi / 2)
    extra = np.where(wide, np.where(forward, 0.0, 2 * _MOREBITS), _MOREBITS)
    return base + (extra + np.where(wide == forward, a, -a))


def _atan_unit(t: np.ndarray) -> np.ndarray:
    """atan(t) for 0 <= t <= 1: above 0.66 through atan((t - 1) / (1 + t)) + pi/4."""
    k = (t > 0.66).astype(np.float64)
    u = (t - k) / (1.0 + k * t)  # t itself where k = 0
    z = u * u
    p, q = _ATAN_P[0], z + _ATAN_Q[0]
    for p_next, q_next in zip(_ATAN_P[1:], _ATAN_Q[1:], strict=True):
        p = p * z + p_next
        q = q * z + q_next
    r = u * (z * p / q) + u
    return k * (np.pi / 4) + (r + k * (0.5 * _MOREBITS))


def corner_weights(weighting: str, double_area: np.ndarray, angles: np.ndarray | None):
    """(F, 3) weight of each corner's face normal in its vertex normal (angles: only needed
    for "angle")."""
    if weighting == "angle":
        return angles
    if weighting == "area":
        return np.repeat(double_area[:, None] / 2, 3, axis=1)
    return np.ones((len(double_area), 3))  # "uniform": Gouraud's plain average of unit normals


def vertex_sums(positions: np.ndarray, faces: np.ndarray, weighting: str, volume=None):
    """One pass over the faces, block by block: (unit face normals (F, 3), the weighted sum
    of face normals over each vertex's corners (3, V), the total weight per vertex (V,)).
    `volume` (an app.meshes.orientation.VolumeSum, or None) is given each block's cross
    products before they are normalised, so a closed mesh's volume costs no second pass.

    The face normals are column-major here (each axis contiguous, for the crease test's
    gathers). The sums add each vertex's corners in corner order starting from zero, as
    np.bincount over the corners does: they are, bit for bit, the group sums of
    group_normals for a vertex whose corners are one group. Corner angles and areas are
    used block by block and never held for the whole mesh. Big meshes take the compiled
    pass (app/native/): the same sums; the face normals in float32 rows, rounded from these
    (its own crease test reads a face's three components at once, and makes the float64
    ones again for the few pairs near its limit: docs/scale.md#face-normals-in-float32)."""
    native = passes(len(faces))
    if native is not None:
        center = None if volume is None else volume.center
        normals, summed, total, volume_sum = native.vertex_sums(positions, faces, weighting,
                                                                center)
        if volume is not None:
            volume.total += volume_sum
        return normals, summed, total
    vertex_count = len(positions)
    normals = np.empty((3, len(faces))).T  # (F, 3), column-major
    summed = np.zeros((3, vertex_count))
    total = np.zeros(vertex_count)
    for block, cross, (aa, _, ab) in triangle_vector_blocks(positions, faces):
        if volume is not None:
            volume.add(faces[block], cross)
        length = double_areas(cross)  # (on the C-ordered scratch rows, as face_geometry)
        cross /= np.where(length > 0, length, 1.0)[:, None]
        normals[block] = cross
        angles = _corner_angles(length, aa, ab) if weighting == "angle" else None
        weights = corner_weights(weighting, length, angles)
        corner_vertex = faces[block].astype(np.intp).ravel()
        for axis in range(3):
            np.add.at(summed[axis], corner_vertex, (weights * cross[:, axis:axis + 1]).ravel())
        np.add.at(total, corner_vertex, weights.ravel())
    return normals, summed, total


def group_normals(group, group_count, positions, faces, weighting, vertex_summed,
                  vertex_total):
    """Weighted average of face normals per crease group, from vertex_sums' per-vertex sums;
    a cancelled sum falls back to the face normal of the group's first corner (finite,
    never NaN; made again from the positions, as vertex_sums makes it), and the count of
    those is returned with the unit normals.

    A vertex whose corners are all in its own group keeps its sum; the groups of split
    vertices are summed again over those vertices' corners only (in corner order, their
    faces' weights recomputed exactly). Every group's sum is thus its corners' weighted face
    normals added in corner order from zero, as np.bincount over all corners would add them."""
    corner_vertex = faces.ravel()
    vertex_count = len(vertex_total)
    moved = group != corner_vertex
    if not moved.any():  # every vertex one group: its sum as it is
        summed, total = vertex_summed, vertex_total
    else:
        summed = np.zeros((3, group_count))
        summed[:, :vertex_count] = vertex_summed
        total = np.zeros(group_count)
        total[:vertex_count] = vertex_total
        split = np.zeros(vertex_count, dtype=bool)
        split[corner_vertex[moved]] = True
        corners = np.flatnonzero(split[corner_vertex])  # all their corners, ascending
        groups = np.asarray(group[corners], dtype=np.intp)
        summed[:, groups] = 0.0
        total[groups] = 0.0
        own_faces, row = np.unique(corners // 3, return_inverse=True)
        normals, double_area, angles = face_geometry(positions, faces[own_faces])
        weights = corner_weights(weighting, double_area, angles)[row, corners % 3]
        for axis in range(3):
            np.add.at(summed[axis], groups, weights * normals[row, axis])
        np.add.at(total, groups, weights)
    native = passes(len(faces))
    if native is not None:  # the same division, compiled, reading the sums where they are
        unit, cancelled, count = native.unit_sums(summed.T, total, CANCELLED)
    else:
        unit = np.ascontiguousarray(summed.T)
        cancelled, count = _unit_sums(unit, total)
    if count:  # cancelled sums take the face normal of their group's first corner
        first = first_occurrence(np.asarray(group).ravel(), len(unit))
        unit[cancelled] = face_geometry(positions, faces[first[cancelled] // 3])[0]
    return unit, count


def _unit_sums(summed, total):
    """Normalise (G, 3) C-ordered sums in place: (cancelled (G,) bool, how many). Cancelled
    ones are divided by 1."""
    # sums of unit vectors times weights bounded by the coordinate limit: no overflow here
    length = np.sqrt(np.einsum("ij,ij->i", summed, summed))
    cancelled = ~(length > CANCELLED * total)
    summed /= np.where(cancelled, 1.0, length)[:, None]
    return cancelled, int(cancelled.sum())
