"""Which way a mesh faces: closed and consistently wound, and the sign of its volume.

A closed mesh (every edge of the position-welded mesh shared by exactly two faces, in
opposite directions) encloses a volume; its sign says whether the faces wind
counter-clockwise seen from outside (positive) or from inside (negative). shadelab lights
front faces, so a closed mesh wound inwards would show only its unlit back; with
winding = "outward" (the default) it is drawn reversed instead (docs/model.md#winding).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.meshes.normals import triangle_vector_blocks, triangle_vectors
from app.meshes.topology import edge_pairs


@dataclass(frozen=True)
class Orientation:
    watertight: bool  # every edge shared by exactly two faces
    closed: bool  # watertight and consistently wound: encloses a volume
    signed_volume: float  # the enclosed volume, negative when wound inwards (0 unless closed)
    pairs: tuple  # edge_pairs's (first, second) of the faces as given


def orientation(welded_positions: np.ndarray, welded_faces: np.ndarray) -> Orientation:
    """The faces' topology and, when closed, their volume (block by block: no whole-mesh
    cross products held)."""
    first, second, watertight = edge_pairs(welded_faces, len(welded_positions))
    closed = bool(watertight and 2 * len(first) == welded_faces.size)
    volume = signed_volume(welded_positions, welded_faces) if closed else 0.0
    return Orientation(bool(watertight), closed, volume, (first, second))


def signed_volume(positions: np.ndarray, faces: np.ndarray) -> float:
    """Σ p0·(p1 × p2) / 6 about the bounding-box centre (small terms: no cancellation of
    large coordinates)."""
    # (p0 - c)·((p1 - p0) × (p2 - p0)) = (p0 - c)·((p1 - c) × (p2 - c)): the same sum
    center = (positions.min(axis=0) + positions.max(axis=0)) / 2
    total = 0.0
    for block, cross, _ in triangle_vector_blocks(positions, faces):
        p0 = np.take(positions, faces[block, 0], axis=0) - center
        total += float(np.einsum("ij,ij->", p0, cross))
    return total / 6.0


def reversed_winding(faces: np.ndarray) -> np.ndarray:
    """Each triangle's winding reversed, corner 0 kept: (a, b, c) -> (a, c, b)."""
    return faces[:, [0, 2, 1]]


def normals_follow_winding(positions: np.ndarray, faces: np.ndarray,
                           normals: np.ndarray, valid: np.ndarray) -> bool:
    """Whether the (unit, valid where `valid`) vertex normals mostly point the way the
    faces wind: Σ over corners of area-weighted face normal · corner normal > 0."""
    cross, _, _, _ = triangle_vectors(positions, faces)
    corner_normals = np.where(valid[faces][..., None], normals[faces], 0.0)
    return bool(np.einsum("ij,ikj->", cross, corner_normals) > 0)
