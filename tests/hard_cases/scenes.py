"""Scenes for the hard cases, built so that the arithmetic along the whole pipeline is exact.

The "exact camera" looks down -z from (0, 0, 1) at the z = 0 plane with fov_y = 90° on a
square power-of-two image: the view matrix is a translation by -1, the projection's x and y
scale round to exactly 1.0 in float32 (pyrr's 1/tan(45°) = 1 + 2^-52), and w = 1 on the plane.
So a model point (x, y, 0) lands at window (S/2·(x + 1), S/2·(y + 1)) with no rounding when
x, y are dyadic: ties, zero interpolated normals and coincident points are real, not
approximate, on the GPU and in the reference alike.
"""

from __future__ import annotations

import numpy as np

from app.scene import Camera, Material
from tests.helpers import mesh_with_normals

EXACT_CAMERA = Camera(eye=(0.0, 0.0, 1.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                      fov_y=90.0)
UP_Z = (0.0, 0.0, 1.0)
PLAIN = Material(ka=(0.2, 0.2, 0.2), kd=(0.7, 0.6, 0.5), ks=(0.4, 0.4, 0.4), shininess=4.0)


def model_from_window(window_xy, size: int) -> np.ndarray:
    """Model points on z = 0 that the exact camera puts at these window coordinates."""
    xy = np.asarray(window_xy, np.float64)
    return np.c_[(xy - size / 2) / (size / 2), np.zeros(len(xy))]


def window_mesh(window_xy, faces, size: int, normals=None):
    """A MeshWithNormals on z = 0 placed in window coordinates; normals default to +z."""
    positions = model_from_window(window_xy, size)
    if normals is None:
        normals = np.tile(UP_Z, (len(positions), 1))
    return mesh_with_normals(positions, faces, normals)


def gl_pixels(frame, face=None) -> set[tuple[int, int]]:
    """Covered pixels (x, y) in GL window coordinates (y up), optionally of one face id."""
    ids = np.flipud(frame.face)  # Frame row 0 is the top; GL's row 0 is the bottom
    mask = ids >= 0 if face is None else ids == face
    y, x = np.nonzero(mask)
    return set(zip(x.tolist(), y.tolist(), strict=True))


def box(xs, ys) -> set[tuple[int, int]]:
    return {(x, y) for x in xs for y in ys}
