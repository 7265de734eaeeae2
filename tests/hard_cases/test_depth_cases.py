"""Depth hard cases (docs/llvmpipe.md#depth, docs/numerics.md#depth): 24-bit depth, near/far.

A 24-bit depth buffer resolves Δd ≈ (f - n)·d² / (f·n·(2^24 - 1)) at eye distance d: with
near/far = 0.01/1000, 1.5 units at d = 500, so two surfaces 1 unit apart there z-fight. near
governs it; shadelab fits near/far to the scene's bounding sphere (app.uniforms.camera_planes)
when a scene does not give them, with near as far out as the scene allows.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app.depth import DEPTH_MAX, quantize_depth
from app.prepared import MeshCache, prepare_scene
from app.scene import Camera, Material, RenderSettings, Scene, SceneObject
from app.shading import MODE_NAMES
from app.tolerance import DEPTH_ABS
from app.uniforms import camera_planes, frame_uniforms
from tests.analytic import pixel_rays
from tests.hard_cases.both import render_both, render_modes
from tests.helpers import array_scene, directional, mesh_with_normals

pytestmark = pytest.mark.gl

MATTE = Material(ka=(0.2, 0.2, 0.2), kd=(0.6, 0.6, 0.6), ks=(0.0, 0.0, 0.0), shininess=1.0)
LIGHT = directional((0.2, 0.3, 1.0))
FACES = [[0, 1, 2], [0, 2, 3]]


def quad(half, z=0.0):
    corners = np.array([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]])
    return mesh_with_normals(corners, FACES, np.tile([0.0, 0.0, 1.0], (4, 1)))


def resolution(near, far, d):
    """The smallest depth difference a 24-bit buffer tells apart at eye distance d."""
    return (far - near) * d ** 2 / (far * near * DEPTH_MAX)


def far_share(frame, faces_per_object=2):
    """Share of the covered pixels where object 0 (the farther plane, drawn first) shows."""
    covered = frame.face >= 0
    return float(((frame.face // faces_per_object) == 0)[covered].mean())


def two_planes_500_units_away(camera):
    # Planes 1 unit apart, 500 units from the eye, tilted 25° so that their window depth
    # sweeps many 24-bit steps across the image (a head-on pair would have one depth each).
    # The farther one is drawn first: wherever the two round to the same 24-bit value, the
    # nearer one fails GL_LESS and the farther one shows through. A real Scene through
    # prepare_scene, so that the bounding sphere is the one camera_planes fits to.
    planes = tuple(SceneObject(mesh="builtin:plane?size=400", rotate=(0.0, 25.0, 0.0),
                               translate=(0.0, 0.0, z), material=MATTE) for z in (-501.0, -500.0))
    scene = Scene(camera=camera, objects=planes, lights=(LIGHT,), ambient=(0.3, 0.3, 0.3),
                  render=RenderSettings(size=(64, 64)))
    return prepare_scene(scene, MeshCache())


def test_default_near_far_z_fights_two_planes_1_unit_apart_and_fitted_near_far_resolve_them(
        engines, measure):
    # Case 20. With near/far = 0.01/1000 the buffer resolves ~1.5 units at d = 500 (more
    # where the tilt takes the planes farther): the planes z-fight on both engines (exactly
    # where, rounding decides, so the engines' ids are not compared pixel for pixel). With
    # near/far left to camera_planes, near hugs the planes' bounding sphere and the nearer
    # plane covers every pixel, identically on both engines.
    eye = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0), fov_y=40.0)
    assert resolution(0.01, 1000.0, 500.0) == pytest.approx(1.49, rel=0.01)
    default = two_planes_500_units_away(replace(eye, near=0.01, far=1000.0))
    for mode in MODE_NAMES:
        pair = render_both(engines, default, mode, agree=False)  # finite; ids differ by design
        for frame in pair.frames:
            share = far_share(frame)
            assert 0.05 < share < 0.95, (mode, frame.engine, share)
            measure(f"{frame.engine} far-plane share at 0.01/1000", share)
    fitted = two_planes_500_units_away(eye)
    uniforms = frame_uniforms(fitted)
    near, far = camera_planes(fitted, fitted.scene.camera)
    assert (near, far) == (uniforms.near, uniforms.far)
    assert resolution(near, far, 501.0 + 200.0) < 0.01  # beyond the farthest corner
    measure("fitted near", near)
    measure("fitted far", far)
    for mode, pair in render_modes(engines, fitted, MODE_NAMES, uniforms).items():
        for frame in pair.frames:
            assert far_share(frame) == 0.0, (mode, frame.engine)


def test_window_depth_is_the_projected_depth_quantised_to_24_bits(engines, measure):
    # A plane at view depth 2 seen head-on: every fragment's window depth is
    # 0.5·z_ndc + 0.5 with z_ndc = (P22·z + P23)/(-z), stored as a 24-bit value; the
    # background stays exactly 1.0. Tolerance: the depth buffer's own error (2e-5) plus one
    # 24-bit step.
    camera = Camera(eye=(0.0, 0.0, 2.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                    fov_y=60.0, near=0.5, far=10.0)
    prepared = array_scene([(quad(0.6), MATTE)], lights=[LIGHT], camera=camera, size=(32, 32))
    uniforms = frame_uniforms(prepared)
    p = uniforms.projection
    z_ndc = (p[2, 2] * -2.0 + p[2, 3]) / 2.0
    expected = float(quantize_depth(0.5 * z_ndc + 0.5)) / DEPTH_MAX
    step = 1.0 / DEPTH_MAX
    for mode, pair in render_modes(engines, prepared, MODE_NAMES, uniforms).items():
        for frame in pair.frames:
            covered = frame.face >= 0
            assert covered.sum() > 100 and (~covered).sum() > 100
            assert (frame.depth[~covered] == 1.0).all()
            error = np.abs(frame.depth[covered] - expected).max()
            assert error <= DEPTH_ABS + step, (mode, frame.engine, error)
            measure(f"{mode} {frame.engine} window depth error", error)


def test_crossing_planes_differ_between_engines_only_inside_the_depth_ambiguity_band(engines,
                                                                                   measure):
    # Case 10: two planes crossing along a line at 0.4°. Away from the line one is clearly in
    # front; near it their window depths are within both engines' depth errors of each
    # other (2·DEPTH_ABS) and rounding decides. Face ids may differ only there; at this
    # angle the band is a few pixels wide.
    size = (64, 64)
    camera = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0),
                    fov_y=50.0, near=1.0, far=6.0)
    angle = 0.2
    planes = [(quad(1.5), MATTE, {"rotate": (0.0, angle, 0.0)}),
              (quad(1.5), MATTE, {"rotate": (0.0, -angle, 0.0)})]
    prepared = array_scene(planes, lights=[LIGHT], camera=camera, size=size)
    uniforms = frame_uniforms(prepared)
    # Analytic window depth of each plane along every pixel ray (planes through the origin).
    rays = pixel_rays(size, camera.fov_y)
    depths = []
    for sign in (1, -1):
        normal = np.array([np.sin(np.radians(sign * angle)), 0.0, np.cos(np.radians(angle))])
        normal_view = uniforms.view[:3, :3] @ normal
        point_view = uniforms.view[:3, 3]  # the origin, in view space
        t = (point_view @ normal_view) / (rays @ normal_view)
        z_view = (rays * t[..., None])[..., 2]
        p = uniforms.projection
        depths.append(0.5 * (p[2, 2] * z_view + p[2, 3]) / -z_view + 0.5)
    band = np.abs(depths[0] - depths[1]) < 2 * DEPTH_ABS
    pair = render_both(engines, prepared, "flat", uniforms, agree=False)
    differ = pair.gl.face != pair.ref.face
    assert not (differ & ~band).any(), np.argwhere(differ & ~band)[:5]
    assert size[1] <= band.sum() <= 6 * size[1]  # a band 1 to 6 px wide along the line
    measure("ids differing (all inside the band)", differ.sum())
    measure("band pixels", band.sum())
    render_modes(engines, prepared, MODE_NAMES, uniforms)  # and within compare's allowance


@pytest.mark.parametrize("eye_z", [4.0, 0.5])
def test_fitted_near_far_never_clip_the_scene(engines, eye_z):
    # camera_planes encloses the bounding sphere: nothing of the scene may be clipped away.
    # The image with fitted planes must show every pixel the image with generous planes
    # (0.001 / 1000) shows. eye_z = 0.5 puts the eye inside the bounding sphere (near falls
    # back to far·1e-4), looking at the inside of a box seen two-sided.
    import trimesh

    box = trimesh.creation.box(extents=(2.0, 2.0, 2.0))
    mesh = mesh_with_normals(box.vertices, box.faces, box.vertex_normals)
    camera = Camera(eye=(0.3, 0.2, eye_z), target=(0.0, 0.0, -1.0), up=(0.0, 1.0, 0.0),
                    fov_y=70.0)
    fitted = array_scene([(mesh, MATTE)], lights=[LIGHT], camera=camera, size=(48, 48),
                         two_sided=True)
    generous = array_scene([(mesh, MATTE)], lights=[LIGHT], size=(48, 48), two_sided=True,
                           camera=replace(camera, near=1e-3, far=1e3))
    near, far = camera_planes(fitted, camera)
    distance = float(np.linalg.norm(np.array(camera.eye) - fitted.center))
    if distance > fitted.radius:  # outside: near hugs the sphere
        assert near == pytest.approx((distance - fitted.radius) * 0.99)
    else:
        assert near == pytest.approx(far * 1e-4)
    for mode in MODE_NAMES:
        a = render_both(engines, fitted, mode)
        b = render_both(engines, generous, mode)
        for frame_a, frame_b in zip(a.frames, b.frames, strict=True):
            np.testing.assert_array_equal(frame_a.face >= 0, frame_b.face >= 0)


def test_near_far_that_hide_the_whole_scene_are_refused_not_rendered_empty(engines):
    # docs/llvmpipe.md#depth: 1 - z_window ≈ near / d. Beyond d = near·2^24 the float32 window depth
    # and the 24-bit buffer round it to 1.0, the cleared value, and GL_LESS rejects every fragment:
    # a valid-looking scene (near = 1e-9, far = 1000, a sphere 3 away) rendered an empty image
    # without a word. camera_planes refuses such a near (within 4 steps of the far plane, d >
    # near·2^22); one step above that limit the sphere renders on both engines.
    from app.errors import ShadelabError
    from app.uniforms import NEAR_DEPTH_REACH

    scene = Scene(camera=Camera(eye=(0.0, 0.0, 3.0), near=1e-9, far=1000.0),
                  objects=(SceneObject(mesh="builtin:icosphere?subdivisions=2", material=MATTE),),
                  lights=(LIGHT,), render=RenderSettings(size=(32, 32)))
    prepared = prepare_scene(scene, MeshCache())
    nearest = 3.0 - prepared.radius
    window_z = np.float32(0.5) * np.float32((1000 + 1e-9) / (1000 - 1e-9)
                                            - 2 * 1000 * 1e-9 / ((1000 - 1e-9) * nearest)) + 0.5
    assert window_z == np.float32(1.0)  # what GL would have drawn: nothing
    with pytest.raises(ShadelabError, match="near = 1e-09 is too small"):
        frame_uniforms(prepared)
    # Likewise a far plane in front of the whole scene (fuzzing found far = 5e-324: fitted
    # near = far·1e-4 underflowed to 0, a NaN projection), which would clip it all away.
    for far in (5e-324, 1.0):
        cut = prepare_scene(replace(scene, camera=replace(scene.camera, near=None, far=far)),
                            MeshCache())
        with pytest.raises(ShadelabError, match="is in front of the whole scene"):
            frame_uniforms(cut)
    enough = replace(scene.camera, near=1.01 * nearest / NEAR_DEPTH_REACH)
    prepared = prepare_scene(replace(scene, camera=enough), MeshCache())
    for pair in render_modes(engines, prepared, MODE_NAMES).values():
        assert all((frame.face >= 0).sum() > 100 for frame in pair.frames)
