"""OrbitCamera: yaw, pitch and distance about a target, as a pure object (no GL, no window).

Angles are measured in the frame of the scene camera's own up vector, so a scene whose up is
+z orbits about z. Pitch is clamped short of ±90° so the view direction never becomes
parallel to up (look_at would be NaN). At its home pose the camera hands back the scene's
camera object itself, so the first viewer frame is bit for bit what ``shadelab render``
draws (recomputing the eye from angles would differ in the last bits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from app.scene import Camera

PITCH_LIMIT = 89.0  # degrees: the view never reaches the up axis
ORBIT_DEGREES_PER_PIXEL = 0.4
ZOOM_FACTOR_PER_STEP = 0.9  # one scroll step in brings the eye 10 % closer
ZOOM_RANGE = (1e-3, 1e3)  # distance limits, relative to the home distance


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


@dataclass(frozen=True)
class _Pose:
    yaw: float  # degrees about up, 0 at the home azimuth
    pitch: float  # degrees above the plane normal to up
    distance: float
    target: tuple[float, float, float]


class OrbitCamera:
    """Drag to orbit, scroll to zoom, pan in the view plane; reset() returns to the scene camera."""

    def __init__(self, home: Camera):
        self.home_camera = home
        self.up = _unit(np.asarray(home.up, np.float64))
        offset = np.asarray(home.eye, np.float64) - np.asarray(home.target, np.float64)
        distance = float(np.linalg.norm(offset))
        along_up = float(offset @ self.up)
        level = offset - along_up * self.up  # the home azimuth: yaw 0
        if np.linalg.norm(level) < 1e-12 * distance:  # looking along up: any azimuth will do
            level = np.cross(self.up, [1.0, 0.0, 0.0])
            if np.linalg.norm(level) < 1e-6:
                level = np.cross(self.up, [0.0, 0.0, 1.0])
        self.axis_a = _unit(level)
        self.axis_b = np.cross(self.up, self.axis_a)  # yaw +90°: right-handed about up
        pitch = math.degrees(math.asin(max(-1.0, min(1.0, along_up / distance))))
        self.home = _Pose(0.0, pitch, distance, tuple(float(c) for c in home.target))
        self.pose = self.home

    # ------------------------------------------------------------------ moves
    def orbit(self, dx: float, dy: float) -> None:
        """Drag by (dx, dy) pixels (y down): right turns the object right, down tilts it
        towards the viewer (the eye rises)."""
        pose = self.pose
        pitch = max(-PITCH_LIMIT, min(PITCH_LIMIT, pose.pitch + dy * ORBIT_DEGREES_PER_PIXEL))
        self.pose = replace(pose, yaw=(pose.yaw - dx * ORBIT_DEGREES_PER_PIXEL) % 360.0,
                            pitch=pitch)

    def zoom(self, steps: float) -> None:
        """Positive steps (scroll up) move the eye closer."""
        lo, hi = (r * self.home.distance for r in ZOOM_RANGE)
        # In log space: a huge step count (a runaway scroll event) must not overflow.
        log_distance = math.log(self.pose.distance) + steps * math.log(ZOOM_FACTOR_PER_STEP)
        log_distance = max(math.log(lo), min(math.log(hi), log_distance))
        self.pose = replace(self.pose, distance=math.exp(log_distance))

    def pan(self, dx: float, dy: float, viewport_height: int) -> None:
        """Move target and eye in the view plane so the target follows the cursor
        (dx, dy pixels, y down) at the target's depth."""
        eye = self._eye(self.pose)
        forward = _unit(np.asarray(self.pose.target) - eye)
        right = _unit(np.cross(forward, self.up))
        up = np.cross(right, forward)
        fov = math.radians(self.home_camera.fov_y)
        per_pixel = 2.0 * self.pose.distance * math.tan(fov / 2) / max(1, viewport_height)
        shift = (-dx * right + dy * up) * per_pixel
        self.pose = replace(self.pose, target=tuple(float(c) for c in
                                                    np.asarray(self.pose.target) + shift))

    def reset(self) -> None:
        self.pose = self.home

    @property
    def at_home(self) -> bool:
        return self.pose == self.home

    # ------------------------------------------------------------------ result
    def _eye(self, pose: _Pose) -> np.ndarray:
        yaw, pitch = math.radians(pose.yaw), math.radians(pose.pitch)
        direction = (math.cos(pitch) * (math.cos(yaw) * self.axis_a + math.sin(yaw) * self.axis_b)
                     + math.sin(pitch) * self.up)
        return np.asarray(pose.target) + pose.distance * direction

    def camera(self) -> Camera:
        """The scene camera at home; otherwise the moved camera, with near/far fitted to the
        scene (a scene's fixed far plane would clip the object when zooming out)."""
        if self.at_home:
            return self.home_camera
        eye = tuple(float(c) for c in self._eye(self.pose))
        return Camera(eye=eye, target=self.pose.target, up=tuple(float(c) for c in self.up),
                      fov_y=self.home_camera.fov_y, near=None, far=None)
