"""A mesh placed by a scene-graph node: positions, faces and normals through its transform."""

from __future__ import annotations

import numpy as np


def placed(positions: np.ndarray, faces: np.ndarray, normals: np.ndarray | None,
           world: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(positions, faces, normals) in the file's world coordinates.

    Normals go through the inverse transpose; a singular transform has none (NaN rows: they
    are recomputed). A mirroring transform (negative determinant) reverses each face's
    winding, so faces that were counter-clockwise from outside stay so.
    """
    world = np.asarray(world, dtype=np.float64)
    linear = world[:3, :3]
    positions = np.asarray(positions, dtype=np.float64) @ linear.T + world[:3, 3]
    faces = np.asarray(faces, dtype=np.int64)
    determinant = np.linalg.det(linear)
    if determinant < 0:
        faces = faces[:, [0, 2, 1]]
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float64)
        if abs(determinant) < 1e-300 or not np.isfinite(determinant):
            normals = np.full(normals.shape, np.nan)
        else:
            normals = normals @ np.linalg.inv(linear)  # (n @ inv(M)) = (inv(M).T @ n.T).T
    return positions, faces, normals
