"""Which way a mesh faces: closed and consistently wound, and the sign of its volume.

A closed mesh (every edge of the position-welded mesh shared by exactly two faces, in
opposite directions) encloses a volume; its sign says whether the faces wind
counter-clockwise seen from outside (positive) or from inside (negative). shadelab lights
front faces, so a closed mesh wound inwards would show only its unlit back; with
winding = "outward" (the default) it is drawn reversed instead (docs/model.md#winding).
"""

from __future__ import annotations

import numpy as np

from app.meshes.normals import triangle_vector_blocks, triangle_vectors
from app.meshes.topology import EdgePairing, edge_pairing
from app.native import passes


def orientation(welded_positions: np.ndarray, welded_faces: np.ndarray) -> EdgePairing:
    """The faces' topology: the edge pairing, which says whether they are watertight and
    closed, handed on to crease grouping. The volume of a closed mesh is summed by
    VolumeSum."""
    return edge_pairing(welded_faces, len(welded_positions))


class VolumeSum:
    """Σ p0·(p1 × p2) / 6 about the bounding-box centre (small terms: no cancellation of
    large coordinates), added block by block from cross products a pass over the faces
    computes anyway (app/meshes/normals.py vertex_sums), or from its own pass."""

    def __init__(self, positions: np.ndarray, center: np.ndarray | None = None):
        """`center`: the positions' bounding-box centre where the caller has it already."""
        self.positions = positions
        self.center = box_center(positions) if center is None else center
        self.total = 0.0

    def add(self, faces: np.ndarray, cross: np.ndarray) -> None:
        """Faces' rows and their (not normalised) cross products (p1 - p0) × (p2 - p0)."""
        # (p0 - c)·((p1 - p0) × (p2 - p0)) = (p0 - c)·((p1 - c) × (p2 - c)): the same sum
        p0 = np.take(self.positions, faces[:, 0], axis=0) - self.center
        self.total += float(np.einsum("ij,ij->", p0, cross))

    @property
    def value(self) -> float:
        return self.total / 6.0


def bounds(positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(low, high): the per-axis minimum and maximum of (V, 3) finite positions."""
    native = passes(len(positions))
    if native is not None:
        return native.bounds(positions)
    # column by column: min(axis=0) over (V, 3) rows is several times slower
    low = np.array([positions[:, axis].min() for axis in range(3)])
    high = np.array([positions[:, axis].max() for axis in range(3)])
    return low, high


def box_center(positions: np.ndarray) -> np.ndarray:
    low, high = bounds(positions)
    return (low + high) / 2


def signed_volume(positions: np.ndarray, faces: np.ndarray,
                  center: np.ndarray | None = None) -> float:
    """The enclosed volume of closed faces, negative when they wind inwards."""
    volume = VolumeSum(positions, center)
    for block, cross, _ in triangle_vector_blocks(positions, faces):
        volume.add(faces[block], cross)
    return volume.value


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
