"""float64 matrices in math convention (column vectors, ``p' = M @ p``).

pyrr builds them in its row-vector convention; we transpose once here so every other module
reads ``M @ v``. Upload to GLSL as ``M.T.astype('f4').tobytes()`` (column-major).
"""

from __future__ import annotations

import math

import numpy as np
from pyrr import matrix44

MIN_NEAR_RATIO = 1e-4  # near >= far * this when the eye is inside the scene's bounds


def look_at(eye, target, up) -> np.ndarray:
    """View matrix. The scene loader refuses eye == target and up parallel to the view."""
    m = matrix44.create_look_at(np.asarray(eye, np.float64), np.asarray(target, np.float64),
                                np.asarray(up, np.float64), dtype=np.float64)
    return np.ascontiguousarray(m.T)


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """The standard OpenGL projection (z_ndc in [-1, 1])."""
    m = matrix44.create_perspective_projection(fov_y_degrees, aspect, near, far,
                                               dtype=np.float64)
    return np.ascontiguousarray(m.T)


def translation(offset) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = offset
    return m


def scaling(factors) -> np.ndarray:
    return np.diag([*np.broadcast_to(np.asarray(factors, np.float64), (3,)), 1.0])


def rotation_xyz(degrees) -> np.ndarray:
    """Rotate about world X, then Y, then Z: ``Rz @ Ry @ Rx``."""
    ax, ay, az = (math.radians(float(d)) for d in degrees)
    cx, sx, cy, sy, cz, sz = (math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay),
                              math.cos(az), math.sin(az))
    rx = np.array([[1, 0, 0, 0], [0, cx, -sx, 0], [0, sx, cx, 0], [0, 0, 0, 1]], np.float64)
    ry = np.array([[cy, 0, sy, 0], [0, 1, 0, 0], [-sy, 0, cy, 0], [0, 0, 0, 1]], np.float64)
    rz = np.array([[cz, -sz, 0, 0], [sz, cz, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], np.float64)
    return rz @ ry @ rx


def model_matrix(translate, rotate, scale, center) -> np.ndarray:
    """World from recentred model coordinates: T · R · S · T(center), all float64.

    Mesh positions are stored relative to their bounding-box centre; the offset lives here so
    that an object far from the origin keeps full float32 precision in its vertex buffer.
    """
    return translation(translate) @ rotation_xyz(rotate) @ scaling(scale) @ translation(center)


def normal_matrix(model_view: np.ndarray) -> np.ndarray:
    """Inverse-transpose of the upper 3x3, float64 (correct under non-uniform scale)."""
    return np.ascontiguousarray(np.linalg.inv(model_view[:3, :3]).T)


def fit_near_far(eye, center, radius: float) -> tuple[float, float]:
    """near/far enclosing a bounding sphere, with near as large as the sphere allows.

    Depth precision is governed by near (24-bit depth resolves ~(f-n)d²/(f·n·2^24) at
    distance d), so near hugs the sphere's front; when the eye is inside the sphere, near
    falls back to far·MIN_NEAR_RATIO.
    """
    distance = float(np.linalg.norm(np.asarray(center, np.float64) - np.asarray(eye, np.float64)))
    radius = max(float(radius), 1e-30)
    far = (distance + radius) * 1.01
    near = (distance - radius) * 0.99
    return max(near, far * MIN_NEAR_RATIO), far

