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


def triangle_vectors(positions: np.ndarray, faces: np.ndarray):
    """(cross (F, 3), |a|^2, |b|^2, a.b) for the edges a = p1 - p0 and b = p2 - p0."""
    # coordinate columns and 1-D gathers: several times faster than (N, 3) rows and np.cross
    x, y, z = (np.ascontiguousarray(positions[:, axis]) for axis in range(3))
    corner = [np.ascontiguousarray(faces[:, slot]) for slot in range(3)]
    ax, ay, az = (np.take(c, corner[1]) - np.take(c, corner[0]) for c in (x, y, z))
    bx, by, bz = (np.take(c, corner[2]) - np.take(c, corner[0]) for c in (x, y, z))
    cross = np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=1)
    return cross, ax * ax + ay * ay + az * az, bx * bx + by * by + bz * bz, \
        ax * bx + ay * by + az * bz


def face_geometry(positions: np.ndarray, faces: np.ndarray):
    """(unit face normals (F, 3), twice the areas (F,), corner angles (F, 3))."""
    cross, aa, bb, ab = triangle_vectors(positions, faces)
    double_area = np.sqrt(np.einsum("ij,ij->i", cross, cross))
    normals = cross / np.where(double_area > 0, double_area, 1.0)[:, None]
    # all pairs of a triangle's edges have the same |cross|, so arctan2(|cross|, dot) gives
    # each angle (accurate for any shape); dots a.b at corner 0 and (-a).(b - a) at corner 1;
    # the third is what remains of pi (to a few ulps of pi)
    angles = np.empty((len(faces), 3))
    angles[:, 0] = np.arctan2(double_area, ab)
    angles[:, 1] = np.arctan2(double_area, aa - ab)
    angles[:, 2] = np.maximum(np.pi - angles[:, 0] - angles[:, 1], 0.0)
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
    summed = np.stack([np.bincount(group, minlength=group_count,
                                   weights=(weights * face_normals[:, axis:axis + 1]).ravel())
                       for axis in range(3)], axis=1)
    total = np.bincount(group, weights=weights.ravel(), minlength=group_count)
    # sums of unit vectors times weights bounded by the coordinate limit: no overflow here
    length = np.sqrt(np.einsum("ij,ij->i", summed, summed))
    cancelled = ~(length > CANCELLED * total)
    unit = summed / np.where(cancelled, 1.0, length)[:, None]
    if cancelled.any():
        unit[cancelled] = face_normals[first_occurrence(group, group_count)[cancelled] // 3]
    return unit, int(cancelled.sum())
