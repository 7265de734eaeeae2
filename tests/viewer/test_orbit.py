"""OrbitCamera: a pure object: home pose exact, orbit/zoom/pan arithmetic, pitch clamp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from app.camera_checks import check_camera
from app.scene import Camera
from app.transforms import look_at, perspective
from app.viewer.orbit import ORBIT_DEGREES_PER_PIXEL, PITCH_LIMIT, ZOOM_FACTOR_PER_STEP, OrbitCamera

HOME = Camera(eye=(1.0, 2.0, 5.0), target=(0.5, 0.2, -0.3), up=(0.0, 1.0, 0.0), fov_y=40.0,
              near=0.5, far=20.0)
Z_UP = Camera(eye=(4.0, -3.0, 1.0), target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), fov_y=50.0)


def offset(camera: Camera) -> np.ndarray:
    return np.subtract(camera.eye, camera.target)


def test_home_pose_is_the_scene_camera_itself():
    # The first viewer frame must be bit for bit `shadelab render`: the same object, not a
    # recomputation of it from angles.
    orbit = OrbitCamera(HOME)
    assert orbit.camera() is HOME
    orbit.orbit(37, -12)
    orbit.zoom(3)
    orbit.pan(5, 7, 480)
    assert orbit.camera() is not HOME
    orbit.reset()
    assert orbit.camera() is HOME


def test_the_angles_reproduce_the_home_eye():
    # Yaw 0 / the home pitch / the home distance rebuild the eye to float64 rounding.
    orbit = OrbitCamera(HOME)
    np.testing.assert_allclose(orbit._eye(orbit.home), HOME.eye, rtol=0, atol=1e-12)


def test_orbit_keeps_target_and_distance_and_fits_near_far():
    orbit = OrbitCamera(HOME)
    orbit.orbit(100, 40)
    camera = orbit.camera()
    assert camera.target == HOME.target
    assert np.linalg.norm(offset(camera)) == pytest.approx(np.linalg.norm(offset(HOME)),
                                                           rel=1e-12)
    assert camera.near is None and camera.far is None  # refitted to the scene once moved
    assert camera.fov_y == HOME.fov_y and camera.up == HOME.up


def test_drag_right_moves_the_eye_to_the_left_about_up():
    # Turning the object right = the eye moving left (towards -right of the home view).
    orbit = OrbitCamera(HOME)
    forward = -offset(HOME) / np.linalg.norm(offset(HOME))
    right = np.cross(forward, HOME.up)
    orbit.orbit(10, 0)
    moved = offset(orbit.camera())
    assert moved @ right < offset(HOME) @ right
    # A pure yaw keeps the height along up and turns by exactly dx * rate about up.
    assert moved[1] == pytest.approx(offset(HOME)[1], abs=1e-12)
    level_home = offset(HOME) * [1, 0, 1]
    level_moved = moved * [1, 0, 1]
    cos = level_home @ level_moved / np.linalg.norm(level_home) / np.linalg.norm(level_moved)
    assert math.degrees(math.acos(min(1.0, cos))) == pytest.approx(10 * ORBIT_DEGREES_PER_PIXEL,
                                                                   abs=1e-9)


def test_drag_down_raises_the_eye():
    orbit = OrbitCamera(HOME)
    orbit.orbit(0, 20)
    assert offset(orbit.camera())[1] > offset(HOME)[1]


@pytest.mark.parametrize("dy", [1e6, -1e6])
def test_pitch_is_clamped_so_the_view_never_meets_up(dy):
    orbit = OrbitCamera(HOME)
    orbit.orbit(0, dy)
    assert abs(orbit.pose.pitch) == PITCH_LIMIT
    camera = orbit.camera()
    check_camera(camera)  # raises if up is parallel to the view direction
    view = look_at(camera.eye, camera.target, camera.up)
    assert np.isfinite(view).all()
    d = offset(camera) / np.linalg.norm(offset(camera))
    assert math.degrees(math.acos(abs(d @ np.array(HOME.up)))) == pytest.approx(
        90 - PITCH_LIMIT, abs=1e-9)


def test_orbit_about_a_z_up_scene_keeps_z():
    orbit = OrbitCamera(Z_UP)
    orbit.orbit(123, 0)
    assert offset(orbit.camera())[2] == pytest.approx(offset(Z_UP)[2], abs=1e-12)


def test_zoom_scales_the_distance_and_is_bounded():
    orbit = OrbitCamera(HOME)
    d0 = np.linalg.norm(offset(HOME))
    orbit.zoom(2)
    assert np.linalg.norm(offset(orbit.camera())) == pytest.approx(d0 * ZOOM_FACTOR_PER_STEP ** 2,
                                                                   rel=1e-12)
    orbit.zoom(-2)
    assert np.linalg.norm(offset(orbit.camera())) == pytest.approx(d0, rel=1e-12)
    orbit.zoom(10_000)
    assert np.linalg.norm(offset(orbit.camera())) == pytest.approx(d0 * 1e-3, rel=1e-9)
    orbit.zoom(-100_000)
    assert np.linalg.norm(offset(orbit.camera())) == pytest.approx(d0 * 1e3, rel=1e-9)


def test_pan_makes_the_old_target_follow_the_cursor():
    # After pan(dx, dy) the point that was at the centre projects dx right and dy down of it.
    width, height, dx, dy = 640, 480, 37.0, -21.0
    orbit = OrbitCamera(HOME)
    orbit.pan(dx, dy, height)
    camera = orbit.camera()
    np.testing.assert_allclose(offset(camera), offset(HOME), atol=1e-12)  # a translation
    clip = perspective(camera.fov_y, width / height, 0.1, 100.0) @ look_at(
        camera.eye, camera.target, camera.up) @ np.r_[HOME.target, 1.0]
    ndc = clip[:2] / clip[3]
    pixel_right, pixel_down = ndc[0] * width / 2, -ndc[1] * height / 2
    assert pixel_right == pytest.approx(dx, abs=1e-9)
    assert pixel_down == pytest.approx(dy, abs=1e-9)
