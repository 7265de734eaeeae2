"""Vertex normals: face normals, areas and corner angles, corner weights, and the weighted
average of face normals over each crease group (the groups: app/meshes/topology.py)."""

from __future__ import annotations

import numpy as np

from app.meshes.topology import first_occurrence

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
        # all pairs of a triangle's edges have the same |cross|, so arctan2(|cross|, dot)
        # gives each angle (accurate for any shape); dots a.b at corner 0 and (-a).(b - a)
        # at corner 1; the third is what remains of pi (to a few ulps of pi)
        corner = angles[block]
        corner[:, 0] = np.arctan2(length, ab)
        corner[:, 1] = np.arctan2(length, aa - ab)
        corner[:, 2] = np.maximum(np.pi - corner[:, 0] - corner[:, 1], 0.0)
    return normals, double_area, angles


def corner_weights(weighting: str, double_area: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(F, 3) weight of each corner's face normal in its vertex normal."""
    if weighting == "angle":
        return angles
    if weighting == "area":
        return np.repeat(double_area[:, None] / 2, 3, axis=1)
    return np.ones_like(angles)  # "uniform": Gouraud's plain average of unit face normals


def group_normals(group, group_count, face_normals, weights):
    """Weighted average of face normals per group; a cancelled sum falls back to the face
    normal of the group's first corner (finite, never NaN)."""
    group = np.asarray(group, dtype=np.intp).ravel()  # bincount would cast it on every call
    product = np.empty(weights.shape)  # one axis of weight * face normal at a time
    summed = np.empty((group_count, 3))
    for axis in range(3):
        np.multiply(weights, face_normals[:, axis:axis + 1], out=product)
        summed[:, axis] = np.bincount(group, weights=product.ravel(), minlength=group_count)
    del product
    total = np.bincount(group, weights=weights.ravel(), minlength=group_count)
    # sums of unit vectors times weights bounded by the coordinate limit: no overflow here
    length = np.sqrt(np.einsum("ij,ij->i", summed, summed))
    cancelled = ~(length > CANCELLED * total)
    summed /= np.where(cancelled, 1.0, length)[:, None]
    if cancelled.any():
        summed[cancelled] = face_normals[first_occurrence(group, group_count)[cancelled] // 3]
    return summed, int(cancelled.sum())
