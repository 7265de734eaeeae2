"""Geometry hard cases: degenerate triangles and normals, open and non-manifold meshes, extreme
scales and positions, non-uniform and mirrored transforms, a camera looking along `up`.

Meshes go through the app's own pipeline (app.meshes.mesh_from_arrays / load_mesh ->
with_normals -> layout) unless a case needs a state that pipeline never produces (a zero
vertex normal), which is then built by hand and says so. Every render is on both engines,
finite, and agreeing (tests/hard_cases/both.py).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from app.errors import ShadelabError
from app.meshes import load_mesh, mesh_from_arrays, with_normals
from app.prepared import MeshCache, prepare_scene
from app.reference.vertex import mat_vec_f32
from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject
from app.shading import MODE_NAMES
from app.uniforms import frame_uniforms
from tests.analytic import equation, unit
from tests.hard_cases.both import render_both, render_modes
from tests.hard_cases.scenes import EXACT_CAMERA, UP_Z, window_mesh
from tests.helpers import array_scene, directional, mesh_with_normals, point

pytestmark = pytest.mark.gl

MATERIAL = Material(ka=(0.2, 0.2, 0.2), kd=(0.6, 0.5, 0.4), ks=(0.4, 0.4, 0.4), shininess=12.0)
MATTE = Material(ka=(0.2, 0.2, 0.2), kd=(0.6, 0.5, 0.4), ks=(0.0, 0.0, 0.0), shininess=1.0)
LIGHTS = [point((1.5, 2.0, 3.0)), directional((-0.5, 0.3, 1.0), specular=(0.3, 0.3, 0.3))]
CAMERA = Camera(eye=(0.6, 0.8, 2.6), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=45.0)


def render_all(engines, prepared, **kwargs):
    return render_modes(engines, prepared, MODE_NAMES, **kwargs)


def test_zero_area_and_coincident_corners_are_dropped_and_slivers_render(engines):
    # A fan of good triangles plus: a collinear one, one with two coincident corners (two
    # vertices at the same position, distinct indices) and a sliver of height 1e-7. Loading
    # drops the two zero-area ones (and says so); the weld merges the coincident vertices;
    # the sliver stays, with a unit face normal, and renders finite on both engines.
    positions = np.array([[0, 0, 0], [1, 0, 0], [0.6, 0.8, 0], [-0.7, 0.5, 0], [-0.4, -0.9, 0],
                          [2, 0, 0], [0.6, 0.8, 0], [0.5, 1e-7, 0]], np.float64)
    faces = np.array([[0, 1, 2], [0, 6, 3], [0, 3, 4], [0, 4, 1],  # 6 coincides with 2
                      [0, 1, 5],  # collinear: zero area
                      [1, 2, 6],  # corners 2 and 6 coincide: zero area
                      [0, 1, 7]])  # sliver, area 5e-8
    mesh = mesh_from_arrays(positions, faces, name="degenerate")
    assert mesh.dropped_faces == 2 and "dropped 2 zero-area triangles" in mesh.warnings[0]
    prepared_mesh_ = with_normals(mesh, normals="angle")
    assert prepared_mesh_.welded_vertices == 6  # 8 given, 5 unused after the drop... welded
    assert np.isfinite(prepared_mesh_.normals).all()
    assert np.allclose(np.linalg.norm(prepared_mesh_.normals, axis=1), 1)
    camera = Camera(eye=(0.2, 0.1, 2.0), target=(0.1, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=60)
    prepared = array_scene([(prepared_mesh_, MATERIAL)], lights=LIGHTS, camera=camera,
                           size=(48, 48), ambient=(0.3, 0.3, 0.3))
    pairs = render_all(engines, prepared)
    assert (pairs["phong"].gl.face >= 0).sum() > 300


def test_box_with_zero_file_normals_is_recomputed_and_every_side_stays_flat(engines, measure,
                                                                        shared_meshes):
    # BoxBadNormals.glb's NORMAL attribute has zero vectors (one side's four corners; another
    # side's are 0.1 long): normalising a zero vector gives NaN. The loader recomputes those
    # (with a warning) on the crease-split box, so under a directional light with ks = 0
    # every side of the box is one colour in all three modes.
    path = str(shared_meshes / "BoxBadNormals.glb")
    mesh = load_mesh(path)
    lengths = np.linalg.norm(mesh.normals, axis=1)
    assert (lengths == 0).sum() == 4
    prepared_box = with_normals(mesh, normals="file")
    assert any("zero-length" in w for w in prepared_box.warnings), prepared_box.warnings
    assert np.allclose(np.linalg.norm(prepared_box.normals, axis=1), 1)
    camera = Camera(eye=(1.2, 0.9, 1.6), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=50)
    prepared = array_scene([(prepared_box, MATTE)], lights=[directional((0.4, 0.7, 0.6))],
                           camera=camera, size=(64, 64), ambient=(0.3, 0.3, 0.3))
    layout = prepared.objects[0].layout
    side = np.round(layout.face_normal[layout.indices[:, 2]], 3)  # provoking corner's slot
    _, side_of_face = np.unique(side, axis=0, return_inverse=True)
    for mode, pair in render_all(engines, prepared).items():
        for frame in pair.frames:
            covered = frame.face >= 0
            sides = side_of_face[frame.face[covered]]
            assert len(np.unique(sides)) == 3, mode  # three sides face the camera
            for s in np.unique(sides):
                colours = frame.color[covered][sides == s]
                measure(f"{mode} {frame.engine} side {s} spread", np.ptp(colours, axis=0).max())
                assert np.ptp(colours, axis=0).max() <= 1e-6, (mode, frame.engine, s)


def test_vertex_normals_that_cancel_fall_back_to_the_face_normal(engines):
    # docs/model.md#undefined-vectors: vertex normals (0,0,1), (0,0,-1), (0,0,1) (a file can hold
    # these; with_normals adopts valid file normals). The interpolated normal's z is
    # 1 - x/8 in pixel units, exactly 0 on column 8 (dyadic corners, w = 1: exact on both
    # engines), where Phong must use the face normal (0,0,1): those pixels equal the same
    # scene with every normal (0,0,1), bit for bit. Left of it the normal is +z (lit), right
    # of it -z (ambient only).
    size = 32
    corners = [(0.5, 0.5), (16.5, 0.5), (0.5, 16.5)]
    cancelling = window_mesh(corners, [(0, 1, 2)], size,
                             normals=np.array([[0, 0, 1], [0, 0, -1], [0, 0, 1]], np.float64))
    plain = window_mesh(corners, [(0, 1, 2)], size)
    material = Material(ka=(0.2, 0.2, 0.2), kd=(0.6, 0.6, 0.6), ks=(0.3, 0.3, 0.3),
                        shininess=4.0)
    scenes = [array_scene([(mesh, material)], lights=[directional(UP_Z)], camera=EXACT_CAMERA,
                          size=(size, size), ambient=(1, 1, 1)) for mesh in (cancelling, plain)]
    render_all(engines, scenes[0])
    phong = [render_both(engines, prepared, "phong") for prepared in scenes]
    x = np.arange(size)[None, :].repeat(size, axis=0)
    for cancel_frame, plain_frame in zip(phong[0].frames, phong[1].frames, strict=True):
        covered = cancel_frame.face >= 0
        on_zero = covered & (x == 8)
        assert on_zero.sum() == 8  # rows 0..7 of column 8 lie inside
        np.testing.assert_array_equal(cancel_frame.color[on_zero], plain_frame.color[on_zero])
        left = covered & (x < 8)
        np.testing.assert_allclose(cancel_frame.color[left], plain_frame.color[left], atol=1e-6)
        right = covered & (x > 8)
        assert right.sum() > 20
        np.testing.assert_array_equal(cancel_frame.color[right], np.float32(0.2))


def test_cone_apex_and_a_hand_made_zero_vertex_normal_stay_finite(engines):
    # builtin:cone: every side triangle meets at the apex; its angle-weighted normal is the
    # axis. Then the apex normal is zeroed by hand (the mesh pipeline never produces a zero
    # normal: it recomputes them): Gouraud falls back to the view axis, Phong's interpolated
    # normal is the other corners' (or the face normal where all vanish), and both engines
    # stay finite and agree.
    cone = with_normals(load_mesh("builtin:cone?sections=24&height=1.2"))
    apex = int(np.argmax(cone.positions[:, 2]))
    assert (cone.positions[:, 2] == cone.positions[apex, 2]).sum() == 1
    np.testing.assert_allclose(cone.normals[apex], UP_Z, atol=1e-12)
    camera = Camera(eye=(1.4, 0.6, 1.9), target=(0.0, 0.0, 0.1), up=(0.0, 0.0, 1.0), fov_y=50)
    prepared = array_scene([(cone, MATERIAL)], lights=LIGHTS, camera=camera, size=(56, 56),
                           ambient=(0.3, 0.3, 0.3))
    render_all(engines, prepared)
    normals = cone.normals.copy()
    normals[apex] = 0.0
    zeroed = replace(cone, normals=normals)
    render_all(engines, array_scene([(zeroed, MATERIAL)], lights=LIGHTS, camera=camera,
                                    size=(56, 56), ambient=(0.3, 0.3, 0.3)))


def open_bowl():
    """The lower half of an icosphere, opening towards +z: an open mesh, outward normals."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3)
    lower = sphere.triangles_center[:, 2] < -0.05
    mesh = mesh_from_arrays(sphere.vertices, sphere.faces[lower], name="bowl")
    return with_normals(mesh, normals="angle", crease_angle=180.0)


@pytest.mark.parametrize("two_sided", [False, True])
def test_open_bowl_seen_from_inside_is_lit_only_when_two_sided(engines, two_sided):
    # Looking into the bowl from above, every visible triangle is a back face. One-sided,
    # back faces are lit with their own (outward) normal, which faces away from the light
    # overhead: L·N = 2z - 1 < 0 on the unit sphere's lower half, so only ka·ia remains.
    # Two-sided lighting uses -N there: L·(-N) = 1 - 2z > 0, every pixel is lit.
    bowl = open_bowl()
    assert not bowl.watertight
    camera = Camera(eye=(0.0, 0.0, 3.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=50)
    prepared = array_scene([(bowl, MATERIAL)], lights=[point((0.0, 0.0, 2.0))], camera=camera,
                           size=(48, 48), ambient=(1, 1, 1), two_sided=two_sided)
    for mode, pair in render_all(engines, prepared).items():
        for frame in pair.frames:
            covered = frame.color[frame.face >= 0]
            assert len(covered) > 600
            if two_sided:
                assert (covered.min(axis=1) > 0.2 + 0.05).all(), (mode, frame.engine)
            else:
                np.testing.assert_allclose(covered, np.float32(0.2), rtol=1e-6,
                                           err_msg=f"{mode} {frame.engine}")


def test_non_manifold_mesh_renders_on_both_engines(engines):
    # Three triangles on one edge (a "book") and two triangles meeting at one vertex only (a
    # bow tie), through the app's loader and normal computation.
    positions = np.array([[0, -1, 0], [0, 1, 0], [1, 0, 0.3], [-1, 0, 0.3], [0.3, 0, 1],
                          [0, 1, 0], [0.8, 1.6, 0.2], [-0.8, 1.6, 0.2],  # bow tie at (0, 1, 0)
                          [0.8, 2.2, 0.1], [-0.8, 2.2, 0.1]], np.float64)
    faces = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [5, 6, 8], [5, 9, 7]])
    mesh = with_normals(mesh_from_arrays(positions, faces, name="non-manifold"))
    assert np.isfinite(mesh.normals).all() and not mesh.watertight
    camera = Camera(eye=(0.8, 0.9, 3.4), target=(0.0, 0.6, 0.3), up=(0.0, 1.0, 0.0), fov_y=55)
    for two_sided in (False, True):
        render_all(engines, array_scene([(mesh, MATERIAL)], lights=LIGHTS, camera=camera,
                                        size=(48, 48), two_sided=two_sided,
                                        ambient=(0.3, 0.3, 0.3)))


def test_scanned_bunny_with_holes_and_non_manifold_edges(engines, shared_meshes):
    scene = Scene(camera=Camera(eye=(-0.05, 0.2, 0.35), target=(-0.02, 0.1, 0.0), fov_y=40.0),
                  objects=(SceneObject(mesh=str(shared_meshes / "bunny.ply"),
                                       material=MATERIAL),),
                  lights=tuple(LIGHTS), ambient=(0.3, 0.3, 0.3),
                  render=RenderSettings(size=(48, 48)))
    prepared = prepare_scene(scene, MeshCache())
    assert not prepared.objects[0].mesh.watertight
    render_all(engines, prepared)


def builtin_scene(mesh: str, *, offset=(0.0, 0.0, 0.0), scale_by=1.0, size=(48, 48),
                  **object_args) -> Scene:
    """An object, a camera and two lights, all moved by `offset` and scaled by `scale_by`."""
    offset = np.asarray(offset, np.float64)
    at = lambda p: tuple(offset + scale_by * np.asarray(p, np.float64))  # noqa: E731
    return Scene(
        camera=Camera(eye=at((0.9, 1.1, 2.7)), target=at((0.0, 0.05, 0.0)), fov_y=40.0),
        objects=(SceneObject(mesh=mesh, translate=at((0.0, 0.0, 0.0)), material=MATERIAL,
                             **object_args),),
        lights=(Light(kind="point", position=at((1.4, 2.2, 2.0))),
                Light(kind="directional", direction=tuple(unit(np.array([-0.4, 0.3, 0.5]))),
                      specular=(0.3, 0.3, 0.3))),
        ambient=(0.3, 0.3, 0.3), render=RenderSettings(size=size))


def assert_same_image(a, b, colour_tol: float) -> float:
    np.testing.assert_array_equal(a.face, b.face)
    difference = float(np.abs(a.color - b.color).max())
    assert difference <= colour_tol
    return difference


def test_a_one_micron_object_renders_like_a_one_metre_one(engines, measure):
    # Floating point is scale-free and no threshold in shadelab is absolute at this scale
    # (UNDEFINED_LENGTH2 = 1e-30 is far below |P|² ~ 1e-11). An icosphere of radius 2^-20
    # (9.5e-7) with its camera and lights scaled alike is the radius-1 image bit for bit:
    # every product and quotient scales exactly by the power of two. At radius 1e-6 the
    # float32 roundings fall differently, so the two images differ as two float32
    # evaluations of the same values do: within app/compare.py's colour tolerance (the
    # GPU-vs-reference one, the same error model), face ids equal but for a few ties.
    from app.tolerance import colour_tolerance, material_images

    cache = MeshCache()
    for mode in MODE_NAMES:
        frames, prepared = {}, {}
        for radius in (1.0, 2.0 ** -20, 1e-6):
            scene = builtin_scene(f"builtin:icosphere?subdivisions=2&radius={radius!r}",
                                  scale_by=radius)
            prepared[radius] = prepare_scene(scene, cache)
            frames[radius] = render_both(engines, prepared[radius], mode).frames
        for engine_index in (0, 1):
            one, dyadic, decimal = (frames[r][engine_index] for r in (1.0, 2.0 ** -20, 1e-6))
            assert_same_image(one, dyadic, 0.0)
            same = one.face == decimal.face
            assert (~same).sum() <= 4, (mode, (~same).sum())
            tolerance = colour_tolerance(one.color, mode, *material_images(prepared[1.0],
                                                                           one.face), "stable")
            error = np.abs(one.color - decimal.color).max(axis=-1)
            measure(f"{mode} {('gl', 'numpy')[engine_index]} radius 1e-6 vs 1: max colour "
                    "difference", error[same].max())
            assert (error <= tolerance)[same].all(), (mode, error.max())


@pytest.mark.parametrize("offset", [(1e6, 0.0, 0.0), (-7e5, 4e5, 6e5)])
def test_an_object_a_million_units_out_renders_like_one_at_the_origin(engines, measure,
                                                                     offset):
    # docs/llvmpipe.md#large-coordinates: positions stay local to the object; view·model is
    # composed in float64 (camera-relative) and only then rounded to float32. The image at 1e6
    # equals the image at the origin: face ids everywhere, colours to 1e-6 (the float64 products
    # differ in their last bits, ~1e-10 relative, before the float32 rounding).
    cache = MeshCache()
    for mode in MODE_NAMES:
        here = render_both(engines, prepare_scene(builtin_scene("builtin:icosphere"), cache),
                           mode)
        there = render_both(engines, prepare_scene(
            builtin_scene("builtin:icosphere", offset=offset), cache), mode)
        for a, b in zip(here.frames, there.frames, strict=True):
            measure(f"{mode} {a.engine} max colour difference", assert_same_image(a, b, 1e-6))


def test_a_mesh_file_whose_coordinates_are_near_1e6_is_recentred_without_jitter(engines,
                                                                               measure):
    # The same shape with its vertices stored at 1e6: with_normals recentres it (the offset
    # goes into the float64 model matrix), so its image matches the shape stored at the
    # origin and placed at 1e6 by translate. A float32 world-space pipeline would not: world
    # positions at 1e6 are multiples of 0.0625, which moves corners by pixels here.
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    far = np.array([1e6, -1e6, 5e5])
    stored_far = with_normals(mesh_from_arrays(sphere.vertices + far, sphere.faces))
    stored_here = with_normals(mesh_from_arrays(sphere.vertices, sphere.faces))
    np.testing.assert_allclose(stored_far.center, far)
    camera = Camera(eye=tuple(far + [0.9, 1.1, 2.7]), target=tuple(far), fov_y=40.0,
                    near=1.0, far=6.0)
    lights = [point(tuple(far + [1.4, 2.2, 2.0]))]
    scenes = [array_scene([(stored_far, MATERIAL)], lights=lights, camera=camera, size=(48, 48)),
              array_scene([(stored_here, MATERIAL, {"translate": tuple(far)})], lights=lights,
                          camera=camera, size=(48, 48))]
    for mode in MODE_NAMES:
        a, b = (render_both(engines, prepared, mode) for prepared in scenes)
        for frame_a, frame_b in zip(a.frames, b.frames, strict=True):
            measure(f"{mode} {frame_a.engine} max colour difference",
                    assert_same_image(frame_a, frame_b, 1e-6))
    # What the float64 composition avoids: the float32 world-space product.
    uniforms = frame_uniforms(scenes[1])
    local = np.c_[sphere.vertices, np.ones(len(sphere.vertices))].astype(np.float32)
    model = scenes[1].objects[0].model
    world32 = mat_vec_f32(model.astype(np.float32), local)
    naive = mat_vec_f32((uniforms.projection @ uniforms.view).astype(np.float32), world32)
    good = mat_vec_f32(uniforms.values["u_projection"],
                       mat_vec_f32(uniforms.objects[0].values["u_model_view"], local))
    shift_px = np.abs(naive[:, :2] / naive[:, 3:] - good[:, :2] / good[:, 3:]).max() * 24
    assert shift_px > 1.0, shift_px
    measure("float32 world-space MVP: corner shift (px)", shift_px)


def test_non_uniform_scale_uses_the_inverse_transpose_normal(engines, measure):
    # A tilted triangle scaled by (3, 1, 1): its true world normal is the normal of the
    # scaled triangle, which the inverse-transpose gives; M·n (the classic bug) tilts it the
    # other way. Flat shading's one colour per triangle shows the difference: the GPU and the
    # reference match the equation with the true normal to 1e-5 (float32 evaluation, as
    # tests/gpu/test_programs.py), and the wrong normal would miss by more than 0.02.
    triangle = np.array([[-0.2, -0.25, 0.1], [0.25, -0.2, -0.15], [0.0, 0.3, 0.05]])
    mesh = mesh_with_normals(triangle, [[0, 1, 2]])
    scale = (3.0, 1.0, 1.0)
    camera = Camera(eye=(0.3, 0.2, 2.5), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=45)
    light = point((2.0, 1.0, 2.0))
    prepared = array_scene([(mesh, MATERIAL, {"scale": scale})], lights=[light], camera=camera,
                           size=(48, 48), ambient=(0.3, 0.3, 0.3))
    uniforms = frame_uniforms(prepared)
    world = triangle * scale
    to_view = lambda p: (np.c_[p, np.ones(len(p))] @ uniforms.view.T)[:, :3]  # noqa: E731
    tri_view = to_view(world)
    centroid = tri_view.mean(axis=0)[None]
    true_normal = unit(np.cross(tri_view[1] - tri_view[0], tri_view[2] - tri_view[0]))[None]
    model_normal = unit(np.cross(triangle[1] - triangle[0], triangle[2] - triangle[0]))
    wrong_normal = unit(uniforms.view[:3, :3] @ (np.asarray(scale) * model_normal))[None]
    shade = lambda n: equation(centroid, n, ka=MATERIAL.ka, kd=MATERIAL.kd,  # noqa: E731
                               ks=MATERIAL.ks, alpha=MATERIAL.shininess, ambient=(0.3, 0.3, 0.3),
                               lights=[("point", to_view(np.array([light.position]))[0],
                                        (1, 1, 1), (1, 1, 1))])[0]
    expected, wrong = shade(true_normal), shade(wrong_normal)
    assert np.abs(expected - wrong).max() > 0.02
    pairs = render_all(engines, prepared, uniforms=uniforms)
    for frame in pairs["flat"].frames:
        colours = frame.color[frame.face == 0]
        assert len(colours) > 50
        measure(f"{frame.engine} flat error", np.abs(colours - expected).max())
        assert np.abs(colours - expected).max() <= 1e-5, frame.engine


def bumpy_sphere():
    """An icosphere with a seeded bump: no mirror symmetry of its own."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    v = sphere.vertices
    bump = 1 + 0.15 * np.sin(3 * v[:, 0] + 1) * np.cos(2 * v[:, 1] - 0.5) + 0.1 * v[:, 0]
    return with_normals(mesh_from_arrays(v * bump[:, None], sphere.faces), normals="angle")


@pytest.mark.parametrize("two_sided", [False, True])
def test_mirrored_object_is_the_mirror_image_with_front_faces_kept(engines, measure,
                                                                   two_sided):
    # scale (-1, 1, 1) has a negative determinant: the winding flips, so front faces are
    # clockwise in window space (glFrontFace(GL_CW), and the reference's facing flips), and
    # the normal matrix (inverse-transpose) mirrors the normals. With the light mirrored
    # too and a camera on the mirror plane, the image is the original flipped left to right.
    # Two-sided lighting would light the outside with -N if the facing were wrong. Pixels
    # whose centre lies exactly on an edge can differ (the tie rule is not mirror-symmetric):
    # at most 1 % of the covered pixels.
    mesh = bumpy_sphere()
    camera = Camera(eye=(0.0, 0.4, 3.0), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=50)
    frames = []
    for sign in (1.0, -1.0):
        prepared = array_scene([(mesh, MATERIAL, {"scale": (sign, 1.0, 1.0)})],
                               lights=[point((1.6 * sign, 1.2, 2.2))], camera=camera,
                               size=(48, 48), ambient=(0.3, 0.3, 0.3), two_sided=two_sided)
        assert prepared.objects[0].mirrored == (sign < 0)
        frames.append(render_all(engines, prepared))
    for mode in MODE_NAMES:
        for engine_index in (0, 1):
            a = frames[0][mode].frames[engine_index]
            b = frames[1][mode].frames[engine_index]
            face_b, colour_b = np.fliplr(b.face), np.fliplr(b.color)
            same = (a.face >= 0) & (a.face == face_b)
            assert (a.face != face_b).sum() <= 0.01 * (a.face >= 0).sum(), mode
            measure(f"{mode} {a.engine} ids differing from the mirror image",
                    (a.face != face_b).sum())
            assert np.abs(a.color - colour_b)[same].max() <= 1e-5, (mode, engine_index)


def test_a_camera_looking_along_up_is_refused_and_the_orbit_camera_never_gets_there(engines,
                                                                                    tmp_path):
    # look_at is NaN when the view direction is parallel to up (docs/llvmpipe.md#large-coordinates).
    # A scene file with such a camera is refused by the loader (tests/test_scene_file.py checks up
    # parallel); here: anti-parallel and within 1e-9 rad, and the same camera handed to the API,
    # which used to render an empty image without a word. The viewer's orbit camera clamps its
    # pitch: at the clamp the render is finite and agreeing on both engines.
    from app import api
    from app.scene_file import load_scene
    from app.viewer.orbit import PITCH_LIMIT, OrbitCamera

    body = '[[object]]\nmesh = "builtin:icosphere?subdivisions=1"\n'
    for eye in ("[0, -5, 0]", "[1e-9, 5, 0]"):
        path = tmp_path / "scene.toml"
        path.write_text(f"[camera]\neye = {eye}\n{body}")
        with pytest.raises(ShadelabError, match="up is parallel to the view direction"):
            load_scene(path)
    scene = api.load("builtin:icosphere?subdivisions=1")
    with pytest.raises(ShadelabError, match="camera: up is parallel"):
        api.render(scene, "phong", (16, 16), camera=Camera(eye=(0.0, -3.0, 0.0)))
    # A field of view in (0, 180) that is subnormal: 1/tan(fov/2) overflows float32 and the
    # projection is inf (an empty image, silently, before MIN_FOV_Y); refused instead.
    path.write_text(f"[camera]\neye = [0, 1, 4]\nfov_y = 5e-324\n{body}")
    with pytest.raises(ShadelabError, match="fov_y = 4.94066e-324 is too narrow"):
        load_scene(path)
    for dy in (1e4, -1e4):
        orbit = OrbitCamera(CAMERA)
        orbit.orbit(0.0, dy)
        assert abs(orbit.pose.pitch) == PITCH_LIMIT
        prepared = array_scene([(with_normals(load_mesh("builtin:icosphere")), MATERIAL)],
                               lights=LIGHTS, camera=CAMERA, size=(32, 32))
        uniforms = frame_uniforms(prepared, camera=orbit.camera())
        pair = render_both(engines, prepared, "phong", uniforms)
        assert (pair.gl.face >= 0).sum() > 100

