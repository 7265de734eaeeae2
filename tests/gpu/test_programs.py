"""The GLSL programs against the model evaluated independently in float64 (tests/analytic.py)."""

from __future__ import annotations

import numpy as np
import pytest

from app.scene import Camera
from app.shading import MODE_NAMES, MODES, SPECULAR_MODELS
from app.uniforms import frame_uniforms
from tests.analytic import equation, pixel_rays, ray_barycentrics, unit
from tests.helpers import SHINY, array_scene, directional, mesh_with_normals, point

SIZE = (128, 128)
CAMERA = Camera(eye=(0.0, 0.0, 2.2), target=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov_y=60.0)
TRIANGLE = np.array([[-1.2, -1.0, 0.0], [1.3, -0.9, 0.0], [0.1, 1.2, 0.0]])
NORMALS = unit(np.array([[-0.3, -0.2, 1.0], [0.4, -0.1, 1.0], [0.0, 0.5, 1.0]]))
LIGHTS = {
    "directional": directional((0.3, 0.4, 1.0), diffuse=(0.9, 0.8, 0.7), specular=(1, 1, 1)),
    "point": point((0.5, 0.6, 1.5), diffuse=(0.8, 0.9, 1.0), specular=(0.9, 0.9, 0.9)),
}
AMBIENT = (0.3, 0.3, 0.3)


def triangle_scene(light, specular_model="phong"):
    mesh = mesh_with_normals(TRIANGLE, [[0, 1, 2]], NORMALS)
    return array_scene([(mesh, SHINY)], lights=[light], camera=CAMERA, size=SIZE,
                       ambient=AMBIENT, specular_model=specular_model)


def expected_image(prepared, light, mode):
    """The equation in float64 where the method evaluates it (its stage), for every pixel
    centre; a method this function does not know is an error, not a Phong image."""
    if mode not in MODES:
        raise ValueError(f"no expected image for shading method {mode!r}")
    stage = MODES[mode].stage
    uniforms = frame_uniforms(prepared)
    view = uniforms.view
    tri_view = (np.c_[TRIANGLE, np.ones(3)] @ view.T)[:, :3]
    normals_view = unit(NORMALS @ view[:3, :3].T)
    if light.kind == "point":
        vector = (view @ np.r_[light.position, 1.0])[:3]
    else:
        vector = view[:3, :3] @ np.asarray(light.direction)
    m = SHINY
    lit = lambda P, N: equation(P, N, ka=m.ka, kd=m.kd, ks=m.ks, alpha=m.shininess,  # noqa: E731
                                ambient=AMBIENT, lights=[(light.kind, vector, light.diffuse,
                                                          light.specular)],
                                model=prepared.scene.render.specular_model)
    P, bary = ray_barycentrics(pixel_rays(SIZE, CAMERA.fov_y), tri_view)
    flat_p = P.reshape(-1, 3)
    bary = bary.reshape(-1, 3)
    if stage == "centroid":
        face_n = unit(np.cross(tri_view[1] - tri_view[0], tri_view[2] - tri_view[0]))
        value = lit(tri_view.mean(axis=0)[None], face_n[None])
        return np.broadcast_to(value, flat_p.shape).reshape(*P.shape)
    if stage == "vertex":
        vertex_colors = lit(tri_view, normals_view)
        return (bary @ vertex_colors).reshape(P.shape)
    if stage == "fragment":
        return lit(flat_p, unit(bary @ normals_view)).reshape(P.shape)
    raise ValueError(f"no expected image for stage {stage!r}")


@pytest.mark.parametrize("model", SPECULAR_MODELS)
@pytest.mark.parametrize("light_kind", sorted(LIGHTS))
@pytest.mark.parametrize("mode", MODE_NAMES)
def test_large_triangle_matches_equation(gl_engine, mode, light_kind, model):
    light = LIGHTS[light_kind]
    prepared = triangle_scene(light, model)
    frame = gl_engine.render(prepared, frame_uniforms(prepared), mode)
    assert np.isfinite(frame.color).all() and np.isfinite(frame.depth).all()
    covered = frame.face == 0
    assert covered.sum() > 0.3 * SIZE[0] * SIZE[1], "the triangle should fill much of the image"
    expected = expected_image(prepared, light, mode)
    error = np.abs(frame.color - expected)[covered]
    # 1e-5 absolute: values are O(1); float32 evaluation of the equation contributes a few ulp
    # (~1e-7 each), interpolation of unit-scale attributes across a 128-px triangle with constant w
    # (it faces the camera) ~1e-6 (docs/llvmpipe.md#attribute-interpolation: 1.8e-5 worst with w≡1
    # on random triangles, here the gradients are small), and alpha=8 amplifies an R·V error 8-fold:
    # the budget is ~1e-5.
    assert error.max() <= 1e-5, f"max error {error.max():.3g}"


def sphere_scene(mode="phong", two_sided=False, lights=None, size=(96, 96), specular="stable"):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    mesh = mesh_with_normals(sphere.vertices, sphere.faces)
    camera = Camera(eye=(0.4, 0.5, 3.2), target=(0, 0, 0), up=(0, 1, 0), fov_y=45)
    if lights is None:
        lights = [LIGHTS["point"], LIGHTS["directional"]]
    return array_scene([(mesh, SHINY)], lights=lights,
                       camera=camera, size=size, ambient=AMBIENT, two_sided=two_sided,
                       specular=specular, mode=mode)


def test_flat_is_one_colour_per_triangle_equal_to_the_centroid_equation(gl_engine):
    prepared = sphere_scene()
    uniforms = frame_uniforms(prepared)
    frame = gl_engine.render(prepared, uniforms, "flat")
    mesh = prepared.objects[0].mesh
    view = uniforms.view
    p_view = (np.c_[mesh.positions, np.ones(len(mesh.positions))] @ view.T)[:, :3]
    tri = p_view[mesh.faces]
    centroid = tri.mean(axis=1)
    face_n = unit(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    lights = [(light.kind, (view @ np.r_[light.position, 1])[:3] if light.kind == "point"
               else view[:3, :3] @ light.direction, light.diffuse, light.specular)
              for light in prepared.scene.lights]
    m = SHINY
    expected = equation(centroid, face_n, ka=m.ka, kd=m.kd, ks=m.ks, alpha=m.shininess,
                        ambient=AMBIENT, lights=lights)
    faces_seen = np.unique(frame.face[frame.face >= 0])
    assert len(faces_seen) > 100
    for face_id in faces_seen:
        colours = frame.color[frame.face == face_id]
        assert (colours == colours[0]).all(), f"triangle {face_id} is not one colour"
    first = {f: frame.color[frame.face == f][0] for f in faces_seen}
    got = np.array([first[f] for f in faces_seen])
    assert np.abs(got - expected[faces_seen]).max() <= 1e-5


def test_gouraud_at_a_vertex_on_a_pixel_centre_equals_the_vertex_equation(gl_engine):
    # 65x65: the view axis meets the image at (32.5, 32.5), the centre of pixel (32, 32).
    size = (65, 65)
    ring = [(np.cos(a), np.sin(a), -0.3) for a in np.linspace(0, 2 * np.pi, 7)[:-1]]
    positions = np.array([(0.0, 0.0, 0.0), *ring])
    faces = [[0, 1 + i, 1 + (i + 1) % 6] for i in range(6)]
    normals = unit(np.array([(0.2, 0.1, 1.0), *[(x, y, 0.6) for x, y, _ in ring]]))
    mesh = mesh_with_normals(positions, faces, normals)
    camera = Camera(eye=(0.0, 0.0, 2.0), target=(0, 0, 0), up=(0, 1, 0), fov_y=50)
    light = LIGHTS["point"]
    prepared = array_scene([(mesh, SHINY)], lights=[light], camera=camera, size=size,
                           ambient=AMBIENT)
    uniforms = frame_uniforms(prepared)
    frame = gl_engine.render(prepared, uniforms, "gouraud")
    view = uniforms.view
    centre_view = (view @ np.r_[positions[0], 1])[:3]
    m = SHINY
    expected = equation(centre_view[None], unit(view[:3, :3] @ normals[0])[None], ka=m.ka,
                        kd=m.kd, ks=m.ks, alpha=m.shininess, ambient=AMBIENT,
                        lights=[("point", (view @ np.r_[light.position, 1])[:3], light.diffuse,
                                 light.specular)])[0]
    row, col = 65 - 1 - 32, 32  # row 0 is the top
    assert frame.face[row, col] >= 0
    assert np.abs(frame.color[row, col] - expected).max() <= 1e-5


def test_phong_catches_a_highlight_inside_a_large_triangle_that_gouraud_misses(gl_engine):
    light = LIGHTS["directional"]
    prepared = triangle_scene(light)
    uniforms = frame_uniforms(prepared)
    phong = gl_engine.render(prepared, uniforms, "phong")
    gouraud = gl_engine.render(prepared, uniforms, "gouraud")
    covered = phong.face == 0
    # The highlight's peak (R = V) lies inside the triangle: Phong reaches the full
    # ka·ia + kd·i_d(L·N) + ks·i_s there; Gouraud only interpolates the dim vertex colours.
    peak_phong = phong.color[covered].sum(axis=1).max()
    peak_gouraud = gouraud.color[covered].sum(axis=1).max()
    vertex_sum = expected_image(prepared, light, "gouraud")[covered].sum(axis=1).max()
    assert peak_phong > peak_gouraud + 1.0, (peak_phong, peak_gouraud)
    assert peak_gouraud <= vertex_sum + 1e-5  # never brighter than its brightest vertex
    row, col = np.unravel_index(np.argmax(np.where(covered, phong.color.sum(axis=2), 0)),
                                covered.shape)
    assert 10 < row < SIZE[1] - 10 and 10 < col < SIZE[0] - 10, "the peak is inside"


def test_changing_only_the_mode_changes_no_coverage_and_depth_only_by_rounding(gl_engine):
    """Modes may draw different buffers (docs/buffers.md): the same triangles in the same
    order, but the provoking layout rotates their corners. Coverage does not depend on the
    corner order (the same directed edges), so face ids agree everywhere; llvmpipe builds the
    depth plane from the first corner, so window depth agrees within its interpolation error
    (DEPTH_ABS, the policy for GPU against reference), and exactly between modes that draw
    the same buffers."""
    from app.tolerance import DEPTH_ABS

    prepared = sphere_scene()
    uniforms = frame_uniforms(prepared)
    frames = {mode: gl_engine.render(prepared, uniforms, mode) for mode in MODE_NAMES}
    first = frames[MODE_NAMES[0]]
    for mode, frame in frames.items():
        np.testing.assert_array_equal(frame.face, first.face)
        assert np.abs(frame.depth - first.depth).max() <= DEPTH_ABS, mode
        same_buffers = [other for other in MODE_NAMES if prepared.objects[0].layout_for(other)
                        is prepared.objects[0].layout_for(mode)]
        for other in same_buffers:
            np.testing.assert_array_equal(frames[other].depth, frame.depth)
    assert len({f.color.tobytes() for f in frames.values()}) == 3  # ... but shading differs


@pytest.mark.parametrize("mode", MODE_NAMES)
def test_every_program_compiles_and_renders_finite_for_any_light_counts(gl_engine, mode):
    from app.shading import specialise

    counts = [0, 1, 3]
    compiled = 0
    for n_point in counts:
        for n_dir in counts:
            lights = ([point((1.0 + i, 2.0, 2.0 - i)) for i in range(n_point)]
                      + [directional((0.2 * i - 0.3, 1.0, 0.5)) for i in range(n_dir)])
            for two_sided in (False, True):
                for form in ("stable", "naive"):
                    prepared = sphere_scene(mode, two_sided, lights, size=(32, 32), specular=form)
                    uniforms = frame_uniforms(prepared)
                    spec = specialise(prepared.scene)
                    assert (spec.point_lights, spec.dir_lights) == (n_point, n_dir)
                    frame = gl_engine.render(prepared, uniforms, mode)
                    assert np.isfinite(frame.color).all() and np.isfinite(frame.depth).all()
                    assert (frame.face >= 0).any()
                    compiled += 1
    assert len(gl_engine.renderer.programs) == compiled  # one program per specialisation


def test_a_method_row_that_fixes_a_define_renders_as_that_variant(gl_engine, monkeypatch):
    """A new method "Phong plus one define" is one row of the table: the GPU compiles the
    define in and the reference follows the same Specialisation, so they agree and equal
    the Phong method on a scene that asks for the same variant."""
    from app.reference.render import ReferenceEngine
    from app.shading import Mode

    row = Mode("blinn_phong", "Blinn-Phong shading", ("9",), "phong", "fragment", "#9467bd",
               "Phong shading with the Blinn-Phong model", (("specular_model", "blinn"),))
    monkeypatch.setitem(MODES, row.name, row)
    light = LIGHTS["point"]
    as_row = triangle_scene(light)  # the scene says Phong's model; the row fixes Blinn's
    as_scene = triangle_scene(light, "blinn")
    for engine in (gl_engine, ReferenceEngine()):
        by_row = engine.render(as_row, frame_uniforms(as_row), row.name).color
        by_scene = engine.render(as_scene, frame_uniforms(as_scene), "phong").color
        np.testing.assert_array_equal(by_row, by_scene)
        phong = engine.render(as_row, frame_uniforms(as_row), "phong").color
        assert np.abs(phong - by_row).max() > 0.05  # the define made a difference


def test_the_expected_image_refuses_a_method_it_does_not_know():
    with pytest.raises(ValueError, match="no expected image"):
        expected_image(triangle_scene(LIGHTS["point"]), LIGHTS["point"], "sepia")
