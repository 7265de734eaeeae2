"""Rasterisation hard cases (docs/numerics.md#rasterisation), end to end through shading.

tests/reference/ checks the reference rasteriser alone on hand-made clip coordinates; here the
same cases go through the whole pipeline (scene -> uniforms -> vertex stage -> raster ->
shading) on the GPU and on the reference, which must both show the documented behaviour and
agree with each other. Window coordinates are GL's (y up); see tests/hard_cases/scenes.py for
the exact camera that makes the ties real.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app.scene import Camera, Material
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms
from tests.analytic import equation, pixel_rays, ray_barycentrics, unit
from tests.hard_cases.both import render_both, render_modes
from tests.hard_cases.scenes import (
    EXACT_CAMERA,
    PLAIN,
    box,
    gl_pixels,
    window_mesh,
)
from tests.helpers import array_scene, directional, mesh_with_normals, point

pytestmark = pytest.mark.gl

SIZE = 16
LIGHT = directional((0.3, 0.4, 1.0))


def window_scene(window_xy, faces, size=SIZE, material=PLAIN, lights=(LIGHT,), **kwargs):
    mesh = window_mesh(window_xy, faces, size)
    return array_scene([(mesh, material)], lights=list(lights), camera=EXACT_CAMERA,
                       size=(size, size), ambient=(0.3, 0.3, 0.3), **kwargs)


def both_pixels(pair, face=None):
    """The covered pixels, asserted equal on both engines (face ids pixel for pixel)."""
    np.testing.assert_array_equal(pair.gl.face, pair.ref.face)
    return gl_pixels(pair.gl, face)


SQUARE = [(2.5, 2.5), (8.5, 2.5), (8.5, 8.5), (2.5, 8.5)]


@pytest.mark.parametrize("faces", [[(0, 1, 2), (0, 2, 3)], [(0, 2, 1), (0, 3, 2)]],
                         ids=["ccw", "cw"])
def test_quad_on_pixel_centres_covers_36_pixels_and_the_diagonal_goes_to_its_left_edge(
        engines, faces):
    # Case 2: left and bottom edges in, right and top out. Case 3: the diagonal through
    # centres belongs to the triangle it is a left edge of: triangle 0 (below-right) when the
    # quad is counter-clockwise; with the winding reversed the tie rule is unchanged.
    prepared = window_scene(SQUARE, faces)
    for mode, pair in render_modes(engines, prepared, MODE_NAMES).items():
        assert both_pixels(pair) == box(range(2, 8), range(2, 8)), mode
        below_right = {(x, y) for x in range(2, 8) for y in range(2, 8) if x >= y}
        assert both_pixels(pair, face=0) == below_right, mode


def test_fan_around_a_vertex_on_a_pixel_centre_covers_each_pixel_exactly_once(engines):
    # Case 1: eight triangles sharing a centre vertex on a pixel centre and edges through
    # pixel centres. Each is rendered alone (the depth test would hide a double hit) and the
    # coverage counted: 1 on every pixel of the ring's square, 0 elsewhere, on both engines.
    ring = [(2.5, 2.5), (8.5, 2.5), (14.5, 2.5), (14.5, 8.5),
            (14.5, 14.5), (8.5, 14.5), (2.5, 14.5), (2.5, 8.5)]
    points = [(8.5, 8.5), *ring]
    faces = [(0, 1 + k, 1 + (k + 1) % 8) for k in range(8)]
    counts = np.zeros((2, SIZE, SIZE), int)
    for face in faces:
        pair = render_both(engines, window_scene(points, [face]), "phong")
        counts += [np.flipud(frame.face) >= 0 for frame in pair.frames]
    expected = np.zeros((SIZE, SIZE), int)
    expected[2:14, 2:14] = 1  # y, x in 2..13
    np.testing.assert_array_equal(counts[0], expected)
    np.testing.assert_array_equal(counts[1], expected)
    whole = render_both(engines, window_scene(points, faces), "gouraud")
    assert both_pixels(whole) == box(range(2, 14), range(2, 14))


@pytest.mark.parametrize("delta, covered", [
    (0.0019, True),  # 1024.49 subpixels -> 1024: the edge is on the centres, a left edge: in
    (0.00196, False),  # 1024.50.. -> 1025: right of the centres
    (0.5 / 256, True),  # exactly 1024.5 -> 1024 (half to even)
    (1.5 / 256, False),  # exactly 1025.5 -> 1026 (half to even)
])
def test_subpixel_snapping_decides_column_4(engines, delta, covered):
    # Case 4: a vertical left edge at x = 4.5 + delta. The model x is (4.5 + delta - 8)/8;
    # its float32 rounding moves the window x by < 8·2^-25 px = 0.00006 subpixel, far from
    # every boundary here (the nearest, 0.00196 vs 0.5/256, is 0.0018 subpixel away).
    x = 4.5 + delta
    pair = render_both(engines, window_scene([(x, 1.5), (12.5, 8.5), (x, 13.5)], [(0, 1, 2)]),
                       "phong")
    column4 = {y for x_, y in both_pixels(pair) if x_ == 4}
    assert column4 == (set(range(2, 13)) if covered else set())


def test_sliver_with_zero_snapped_area_draws_nothing_and_one_subpixel_more_draws_a_row(engines):
    # Case 5: positive float area, apex 0.256 subpixel up: snapped area 0, no fragments.
    for mode in MODE_NAMES:
        pair = render_both(engines, window_scene(
            [(2.5, 2.5), (12.5, 2.5), (7.5, 2.501)], [(0, 1, 2)]), mode)
        assert both_pixels(pair) == set(), mode
        pair = render_both(engines, window_scene(
            [(2.5, 2.5), (12.5, 2.5), (7.5, 2.5 + 1 / 256)], [(0, 1, 2)]), mode)
        assert both_pixels(pair) == box(range(2, 12), [2]), mode


def test_a_sliver_that_snaps_clockwise_is_back_facing_and_two_sided_lights_it_from_behind(
        engines):
    # Case 5: orientation comes from the snapped area. Counter-clockwise in float, the apex
    # (0.4 subpixel up) snaps below the snapped base: clockwise, so back-facing. Two-sided
    # lighting uses -N there: the light in front of the plane does not reach it, and only
    # the ambient term is left, on both engines (gl_FrontFacing and the reference's sign).
    sliver = [(2.5, 2.5), (10.5, 2.5 + 0.6 / 256), (6.5, 2.5 + 0.4 / 256)]
    prepared = window_scene(sliver, [(0, 1, 2)], two_sided=True)
    ambient = np.float32(0.2) * np.float32(0.3)
    for mode in MODE_NAMES:
        pair = render_both(engines, prepared, mode)
        assert both_pixels(pair) == box(range(2, 6), [2]), mode
        for frame in pair.frames:
            lit = frame.color[frame.face >= 0]
            np.testing.assert_allclose(lit, ambient, rtol=1e-6, err_msg=f"{mode} {frame.engine}")


def test_triangle_crossing_the_near_plane_is_clipped_not_wrapped(engines, measure):
    # Case 6: a floor running from in front of the eye to behind it. Clipping in homogeneous
    # space keeps exactly the part in front: the covered pixels are those whose ray meets the
    # floor rectangle in front of the near plane. Tolerance: coverage may differ only within
    # one pixel of the analytic boundary (the clipped vertices are re-snapped; a ray through
    # a pixel centre near an edge is decided by float32 rounding on both engines).
    size = (64, 48)
    camera = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, -0.3, -1.0), up=(0.0, 1.0, 0.0),
                    fov_y=60.0, near=0.05, far=50.0)
    floor = np.array([[-3.0, -0.5, 4.0], [3.0, -0.5, 4.0], [3.0, -0.5, -9.0], [-3.0, -0.5, -9.0]])
    mesh = mesh_with_normals(floor, [[0, 1, 2], [0, 2, 3]], np.tile([0.0, 1.0, 0.0], (4, 1)))
    prepared = array_scene([(mesh, PLAIN)], lights=[point((0.5, 1.5, -2.0))], camera=camera,
                           size=size, ambient=(0.2, 0.2, 0.2))
    uniforms = frame_uniforms(prepared)
    expected = _ray_cast_coverage(uniforms, floor[[0, 1, 2]], floor[[0, 2, 3]], size=size,
                                  camera=camera)
    band = _boundary_band(expected)
    for mode, pair in render_modes(engines, prepared, MODE_NAMES, uniforms).items():
        for frame in pair.frames:
            wrong = (frame.face >= 0) != expected
            assert not (wrong & ~band).any(), f"{mode} {frame.engine}: {wrong.sum()} pixels"
            measure(f"{mode} {frame.engine} pixels off the ray-cast coverage (in the band)",
                    wrong.sum())
        # the vertices behind the eye project above the horizon if divided by w unclipped:
        # nothing may be drawn in the top rows
        assert not (pair.gl.face[: size[1] // 4] >= 0).any()


def _ray_cast_coverage(uniforms, *triangles_world, size, camera):
    view = uniforms.view
    rays = pixel_rays(size, camera.fov_y)
    covered = np.zeros(rays.shape[:2], bool)
    for tri in triangles_world:
        tri_view = (np.c_[tri, np.ones(3)] @ view.T)[:, :3]
        with np.errstate(divide="ignore", invalid="ignore"):
            P, bary = ray_barycentrics(rays, tri_view)
        covered |= (bary >= 0).all(axis=-1) & (-P[..., 2] > uniforms.near) & \
            (-P[..., 2] < uniforms.far)
    return covered


def _boundary_band(mask: np.ndarray) -> np.ndarray:
    """Pixels within one pixel (8-neighbourhood) of a change in `mask`."""
    padded = np.pad(mask, 1, mode="edge")
    h, w = mask.shape
    neighbours = [padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]
                  for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    return np.any([n != mask for n in neighbours], axis=0)


def _colours_at(points_view, normals_view, light_view, material, ambient):
    return equation(points_view, normals_view, ka=material.ka, kd=material.kd, ks=material.ks,
                    alpha=material.shininess, ambient=ambient,
                    lights=[("point", light_view, (1, 1, 1), (1, 1, 1))])


def test_huge_off_screen_triangle_covers_everything_with_exact_interior_attributes(engines,
                                                                                    measure):
    # Case 7: corners 10^4 units (1.6·10^5 px) outside a 32 px view. Every pixel is covered;
    # Gouraud colours (smooth, |C| <= 1) equal the true barycentric mix of the corner colours.
    # Tolerance 2e-6: clipping lerps each colour to the new corners in float32 (|C| <= 1: a
    # few 2^-24) and the plane equations across 32 px add ~1e-7; the corner colours
    # themselves are the float32 equation (~1e-7 from float64). Measured: see numerics.md.
    size = 32
    big = np.array([[-1e4, -1e4, 0.0], [1e4, -1e4, 0.0], [0.0, 1e4, 0.0]])
    mesh = mesh_with_normals(big, [[0, 1, 2]], unit(np.array([[-0.4, 0, 1], [0.4, -0.2, 1],
                                                           [0, 0.5, 1]])))
    material = Material(ka=(0.1, 0.1, 0.1), kd=(0.6, 0.6, 0.6), ks=(0.3, 0.3, 0.3),
                        shininess=2.0)
    light = point((0.2, 0.3, 3.0))
    # near/far given: fitted to this triangle's bounding sphere, near would pass the plane
    camera = replace(EXACT_CAMERA, near=0.5, far=4.0)
    prepared = array_scene([(mesh, material)], lights=[light], camera=camera,
                           size=(size, size), ambient=(0.2, 0.2, 0.2))
    uniforms = frame_uniforms(prepared)
    view = uniforms.view
    tri_view = (np.c_[big, np.ones(3)] @ view.T)[:, :3]
    light_view = (view @ np.r_[light.position, 1.0])[:3]
    corner_colours = _colours_at(tri_view, mesh.normals @ view[:3, :3].T, light_view, material,
                                 prepared.scene.ambient)
    _, bary = ray_barycentrics(pixel_rays((size, size), 90.0), tri_view)
    expected = bary @ corner_colours
    pair = render_both(engines, prepared, "gouraud", uniforms)
    for frame in pair.frames:
        assert (frame.face == 0).all()
        error = np.abs(frame.color - expected).max()
        measure(f"{frame.engine} Gouraud error", error)
        assert error <= 2e-6, f"{frame.engine}: {error:.2e}"
    render_modes(engines, prepared, ("flat", "phong"), uniforms)  # finite, agreeing


def test_perspective_correct_interpolation_on_a_grazing_floor(engines, measure):
    # Case 8: a floor seen from 0.25 above it, w from ~0.3 to ~8 (ratio ~25). Gouraud colours
    # follow the perspective-correct (3D barycentric) mix of the corner colours to 2e-4
    # (docs/llvmpipe.md#attribute-interpolation: measured to 1.1e-4 with w in [0.2, 5]); an affine
    # (window-space) mix misses by far more, so the check can tell the two apart.
    size = (64, 64)
    camera = Camera(eye=(0.0, 0.25, 0.0), target=(0.0, 0.0, -4.0), up=(0.0, 1.0, 0.0),
                    fov_y=50.0, near=0.05, far=20.0)
    floor = np.array([[-0.6, 0.0, -0.3], [0.6, 0.0, -0.3], [3.0, 0.0, -8.0], [-3.0, 0.0, -8.0]])
    mesh = mesh_with_normals(floor, [[0, 1, 2], [0, 2, 3]], np.tile([0.0, 1.0, 0.0], (4, 1)))
    material = Material(ka=(0.0, 0.0, 0.0), kd=(1.0, 1.0, 1.0), ks=(0.0, 0.0, 0.0),
                        shininess=1.0)
    light = point((0.0, 0.4, -0.3))  # bright at the near corners, dim far away
    prepared = array_scene([(mesh, material)], lights=[light], camera=camera, size=size)
    uniforms = frame_uniforms(prepared)
    view, projection = uniforms.view, uniforms.projection
    p_view = (np.c_[floor, np.ones(4)] @ view.T)[:, :3]
    light_view = (view @ np.r_[light.position, 1])[:3]
    corner = _colours_at(p_view, np.tile(view[:3, 1], (4, 1)), light_view, material, (0, 0, 0))
    rays = pixel_rays(size, camera.fov_y)
    correct = np.full((*rays.shape[:2], 3), np.nan)
    affine = np.full_like(correct, np.nan)
    for tri in ([0, 1, 2], [0, 2, 3]):
        _, bary = ray_barycentrics(rays, p_view[tri])
        inside = (bary > 1e-3).all(axis=-1)  # interior pixels: no edge ambiguity
        correct[inside] = bary[inside] @ corner[tri]
        affine[inside] = _window_barycentrics(p_view[tri], projection, size)[inside] @ corner[tri]
    interior = ~np.isnan(correct[..., 0])
    assert interior.sum() > 1000
    assert np.abs(affine - correct)[interior].max() > 0.05  # the check detects affine bugs
    measure("affine interpolation error", np.abs(affine - correct)[interior].max())
    pair = render_both(engines, prepared, "gouraud", uniforms)
    for frame in pair.frames:
        error = np.abs(frame.color - correct)[interior].max()
        measure(f"{frame.engine} perspective-correct error", error)
        assert error <= 2e-4, f"{frame.engine}: {error:.2e}"


def _window_barycentrics(tri_view, projection, size):
    """Affine barycentrics of each pixel centre in the projected triangle, (H, W, 3)."""
    clip = np.c_[tri_view, np.ones(3)] @ projection.T
    xy = clip[:, :2] / clip[:, 3:]
    w, h = size
    px, py = np.meshgrid((np.arange(w) + 0.5) / w * 2 - 1, ((np.arange(h) + 0.5) / h * 2 - 1)[::-1])
    a, b, c = xy
    area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    l1 = ((px - a[0]) * (c[1] - a[1]) - (py - a[1]) * (c[0] - a[0])) / area
    l2 = ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])) / area
    return np.stack([1 - l1 - l2, l1, l2], axis=-1)


def test_coplanar_second_object_loses_under_gl_less_and_a_nearer_one_wins(engines):
    # Case 9: two identical objects drawn in order: GL_LESS (set explicitly: moderngl records
    # '<=' but never applies it) keeps the first everywhere; moved 0.01 towards the eye (far
    # more than the 2e-5 depth tolerance) the second wins everywhere. Both engines.
    mesh = window_mesh(SQUARE, [(0, 1, 2), (0, 2, 3)], SIZE)
    faces = mesh.faces.shape[0]
    for offset_z, winner in ((0.0, 0), (0.01, 1)):
        prepared = array_scene([(mesh, PLAIN), (mesh, PLAIN, {"translate": (0, 0, offset_z)})],
                               lights=[LIGHT], camera=EXACT_CAMERA, size=(SIZE, SIZE))
        for mode, pair in render_modes(engines, prepared, MODE_NAMES).items():
            for frame in pair.frames:
                ids = frame.face[frame.face >= 0]
                assert ids.size >= 36, mode
                assert ((ids // faces) == winner).all(), (mode, frame.engine, offset_z)


def test_8_bit_output_rounds_midpoints_half_to_even(engines, measure):
    # Case 18: ambient-only colours (k + 0.5)/255, k = 0..254, one per channel of 85 small
    # squares. GL's unorm8 conversion is rint(float32(x)·255) with ties to even; the
    # reference's to_unorm8 must give the same bytes. floor(x·255 + 0.5) rounds ties up and
    # would differ on many of them (the check can fail).
    values = (np.arange(255) + 0.5) / 255
    materials = [Material(ka=tuple(values[3 * i:3 * i + 3]), kd=(0, 0, 0), ks=(0, 0, 0),
                          shininess=1.0) for i in range(85)]
    size = (40, 36)  # a 10 x 9 grid of 4 x 4 px cells (on pixel boundaries: no ties)
    objects = []
    for i, material in enumerate(materials):
        cx, cy = 4 * (i % 10) + 0.0, 4 * (i // 10) + 0.0
        cell = [(cx + 0.75, cy + 0.75), (cx + 3.25, cy + 0.75), (cx + 3.25, cy + 3.25),
                (cx + 0.75, cy + 3.25)]
        objects.append((_cell_mesh(cell, size), material))
    camera = Camera(eye=(0.0, 0.0, 1.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                    fov_y=90.0)
    prepared = array_scene(objects, lights=[LIGHT], camera=camera, size=size,
                           ambient=(1.0, 1.0, 1.0))
    expected = np.rint(np.float32(values) * np.float32(255)).astype(np.uint8)
    rounded_up = np.floor(np.float32(values) * np.float32(255) + np.float32(0.5))
    assert (rounded_up != expected).sum() > 50
    measure("midpoints where floor(x*255 + 0.5) differs", (rounded_up != expected).sum())
    for mode in ("flat", "phong"):
        pair = render_both(engines, prepared, mode)
        for frame in pair.frames:
            got = np.full(255, -1)
            for i in range(85):
                pixels = frame.color8[frame.face // 2 == i]
                assert len(pixels) > 0 and (pixels == pixels[0]).all()
                got[3 * i:3 * i + 3] = pixels[0]
            np.testing.assert_array_equal(got, expected, err_msg=f"{mode} {frame.engine}")


def _cell_mesh(window_xy, size):
    """A square in window coordinates of a (w, h) image seen by a fov-90 camera at z = 1."""
    w, h = size
    xy = np.asarray(window_xy, np.float64)
    positions = np.c_[(xy[:, 0] - w / 2) / (h / 2), (xy[:, 1] - h / 2) / (h / 2),
                      np.zeros(len(xy))]
    return mesh_with_normals(positions, [[0, 1, 2], [0, 2, 3]], np.tile([0.0, 0.0, 1.0], (4, 1)))
