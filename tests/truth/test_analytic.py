"""Ground truth (app/truth/analytic.py) against closed-form values at chosen pixels."""

from __future__ import annotations

import numpy as np
import pytest

from app.bench.cases import MATERIAL
from app.errors import ShadelabError
from app.scene import Camera
from app.shading import SPECULAR_MODELS
from app.truth.analytic import Torus, cast, pixel_rays_view, surface_for
from app.uniforms import frame_uniforms
from tests.analytic import equation, unit
from tests.bench.scenes import icosphere, sphere_scene, torus
from tests.helpers import array_scene, directional, point

# Light vectors reach Lighting as float32 uniforms (relative rounding 6e-8), promoted to
# float64; intensities are O(1), so the truth matches the float64 closed form to ~1e-7.
CLOSED_FORM_TOLERANCE = 1e-6
ODD = (65, 65)  # odd: the middle pixel's centre is exactly on the optical axis


def _equation_world(P, N, eye, lights, material=MATERIAL, ambient=(0.5, 0.5, 0.5),
                    model="phong"):
    """tests/analytic's equation with world-space vectors (it is invariant under the rigid
    view transform: only differences and dot products enter)."""
    vectors = [(light.kind, np.asarray(light.position if light.kind == "point"
                                        else light.direction, np.float64) - (
                    np.asarray(eye) if light.kind == "point" else 0.0),
                light.diffuse, light.specular) for light in lights]
    return equation(np.asarray(P, np.float64) - eye, N, ka=material.ka, kd=material.kd,
                    ks=material.ks, alpha=material.shininess, ambient=ambient, lights=vectors,
                    model=model)[0]


@pytest.mark.parametrize("model", SPECULAR_MODELS)
def test_sphere_centre_pixel_matches_closed_form(model):
    """The truth shades through the reference's Lighting, so it follows the scene's specular
    model with no code of its own."""
    eye = np.array([0.0, 0.0, 3.0])
    lights = [point((1.5, 2.0, 3.5), diffuse=(0.8, 0.7, 0.6), specular=(1, 1, 1)),
              directional((-0.4, 0.2, 1.0), diffuse=(0.2, 0.2, 0.3), specular=(0.5, 0.5, 0.5))]
    prepared = sphere_scene(1, ODD, camera=Camera(eye=tuple(eye), fov_y=40.0), lights=lights,
                            specular_model=model)
    truth = cast(prepared, frame_uniforms(prepared))
    row, col = ODD[1] // 2, ODD[0] // 2
    assert truth.covered[row, col]
    # The axis ray meets the unit sphere at (0, 0, 1): 2 units in front of the eye, N = +z.
    np.testing.assert_allclose(truth.position_view[row, col], [0.0, 0.0, -2.0], atol=1e-12)
    np.testing.assert_allclose(truth.normal_view[row, col], [0.0, 0.0, 1.0], atol=1e-12)
    expected = _equation_world([[0.0, 0.0, 1.0]], [[0.0, 0.0, 1.0]], eye, lights, model=model)
    np.testing.assert_allclose(truth.color[row, col], expected, atol=CLOSED_FORM_TOLERANCE)
    assert expected.max() > 0.5  # lit, with both lights contributing: a test that can fail


def _reflection_peak(L, eye):
    """The point of the unit sphere where R = V for directional light L: its normal bisects
    L and the direction to the eye. Fixed-point iteration (a contraction for |eye| >> 1)."""
    N = unit(L + unit(eye))
    for _ in range(200):
        N = unit(L + unit(eye - N))
    return N


def _project(point_world, prepared, size):
    """(row, col) of a world point, pixel centres at integers, row 0 at the top."""
    uniforms = frame_uniforms(prepared, size=size)
    clip = uniforms.projection @ uniforms.view @ np.r_[point_world, 1.0]
    ndc = clip[:2] / clip[3]
    col = (ndc[0] + 1) / 2 * size[0] - 0.5
    row = (1 - ndc[1]) / 2 * size[1] - 0.5
    return row, col


def test_highlight_peak_is_where_reflection_geometry_puts_it():
    eye = np.array([0.0, 0.0, 4.0])
    L = unit(np.array([0.5, 0.3, 1.0]))
    size = (129, 129)
    lights = [directional(L, diffuse=(0.6, 0.6, 0.6), specular=(1, 1, 1))]
    prepared = sphere_scene(1, size, camera=Camera(eye=tuple(eye), fov_y=45.0), lights=lights)
    truth = cast(prepared, frame_uniforms(prepared))
    peak = _reflection_peak(L, eye)
    row, col = _project(peak, prepared, size)
    found = np.unravel_index(np.argmax(truth.specular), truth.specular.shape)
    # The brightest pixel is the one whose centre is nearest the peak: within half a pixel
    # on each axis (plus nothing: the specular lobe is symmetric to first order).
    assert abs(found[0] - row) <= 0.5 + 1e-9 and abs(found[1] - col) <= 0.5 + 1e-9
    # The peak is far from the centre pixel, so this is not the trivial on-axis case.
    assert np.hypot(row - 64, col - 64) > 10
    # At ~0.0193 world units per pixel the normal turns 0.0193 rad/px; 0.71 px off the peak
    # R turns 2·0.0137 rad, so R·V >= 0.99963 and (R·V)^32 >= 0.988 of ks·i_s.
    assert truth.specular[found] >= 0.988 * MATERIAL.ks[0]


def torus_scene(size, eye, target):
    mesh = torus(1.0, 0.35, 32, 12)
    lights = [point((2.0, -1.0, 4.0), diffuse=(0.8, 0.8, 0.8), specular=(1, 1, 1))]
    return array_scene([(mesh, MATERIAL)], lights=lights,
                       camera=Camera(eye=eye, target=target, fov_y=40.0), size=size,
                       ambient=(0.5, 0.5, 0.5)), lights


def test_torus_axis_ray_hits_the_tube_top_with_closed_form_shading():
    # Looking straight down at (R, 0, 0) from above: the middle ray meets the top of the tube
    # at (R, 0, r) with normal +z; the ray down the axis of the hole misses.
    eye = np.array([1.0, 0.0, 4.0])
    prepared, lights = torus_scene(ODD, tuple(eye), (1.0, 0.0, 0.0))
    truth = cast(prepared, frame_uniforms(prepared))
    row, col = ODD[1] // 2, ODD[0] // 2
    np.testing.assert_allclose(truth.position_view[row, col], [0.0, 0.0, -(4.0 - 0.35)],
                               atol=1e-9)
    np.testing.assert_allclose(truth.normal_view[row, col], [0.0, 0.0, 1.0], atol=1e-9)
    expected = _equation_world([[1.0, 0.0, 0.35]], [[0.0, 0.0, 1.0]], eye, lights)
    np.testing.assert_allclose(truth.color[row, col], expected, atol=CLOSED_FORM_TOLERANCE)


def test_torus_hits_are_first_crossings_and_misses_never_cross():
    """March every ray densely with the exact distance function: a hit must have no earlier
    sign change, and a miss none at all (sample spacing 2e-3 < the tube's 0.7 width)."""
    prepared, _ = torus_scene((48, 48), (0.4, -2.0, 2.9), (0.0, 0.0, 0.0))
    uniforms = frame_uniforms(prepared)
    truth = cast(prepared, uniforms)
    covered = truth.covered.ravel()
    assert 0.2 < covered.mean() < 0.8  # hits, misses and the hole all present
    surface = surface_for(prepared.objects[0])
    assert isinstance(surface, Torus)
    eye_world = np.array([0.4, -2.0, 2.9])
    dirs = pixel_rays_view(uniforms).reshape(-1, 3) @ uniforms.view[:3, :3]  # to world
    t_hit = np.linalg.norm(truth.position_view.reshape(-1, 3), axis=1)
    samples = np.arange(0.0, 6.0, 2e-3)
    for rays in np.array_split(np.arange(len(dirs)), 8):
        points = eye_world + samples[None, :, None] * dirs[rays, None, :]
        inside = surface.distance(points.reshape(-1, 3)).reshape(len(rays), -1) < 0
        first = np.where(inside.any(axis=1), samples[np.argmax(inside, axis=1)], np.inf)
        hit = covered[rays]
        assert not inside[~hit].any(), "a missed ray passes through the torus"
        # the march's first inside sample lies at most one spacing past the true entry
        assert np.all((first[hit] >= t_hit[rays][hit] - 1e-9)
                      & (first[hit] <= t_hit[rays][hit] + 2e-3 + 1e-9))
    hit_points = truth.position_view.reshape(-1, 3)[covered]
    assert np.abs(surface.distance(hit_points @ uniforms.view[:3, :3]
                                   - uniforms.view[:3, 3] @ uniforms.view[:3, :3])).max() < 1e-9


def test_vertices_off_the_analytic_surface_are_refused():
    mesh = icosphere(1)
    squashed = type(mesh)(**{**mesh.__dict__, "positions": mesh.positions * [1, 1, 0.9]})
    prepared = array_scene([(squashed, MATERIAL)], lights=[directional((0, 0, 1))],
                           camera=Camera(eye=(0, 0, 3)), size=(8, 8))
    with pytest.raises(ShadelabError, match="off the analytic icosphere"):
        cast(prepared, frame_uniforms(prepared))


# ----------------------------------------------------------------------- the bench's builtins


def test_ellipsoid_truth_is_the_scaled_sphere_with_its_true_normals():
    """A non-uniformly scaled builtin icosphere: every hit lies on x²/a² + y²/b² + z²/c² = 1
    and its normal is the normalised gradient (x/a², y/b², z/c²), in world coordinates."""
    from app.bench.cases import ELLIPSOID, ELLIPSOID_SCALE
    from app.prepared import prepare_scene

    prepared = prepare_scene(ELLIPSOID.scene(2, (48, 48)))
    uniforms = frame_uniforms(prepared)
    truth = cast(prepared, uniforms)
    assert 0.2 < truth.covered.mean() < 0.8
    view = uniforms.view
    points = truth.position_view[truth.covered]
    world = (points - view[:3, 3]) @ view[:3, :3]  # view -> world (rigid)
    semi = np.asarray(ELLIPSOID_SCALE)
    np.testing.assert_allclose(((world / semi) ** 2).sum(axis=1), 1.0, atol=1e-9)
    gradient = world / semi ** 2
    expected = unit(gradient) @ view[:3, :3].T
    np.testing.assert_allclose(truth.normal_view[truth.covered], expected, atol=1e-9)


def test_the_kind_of_analytic_surface_is_recognised_from_the_builtin_and_its_scale():
    from app.bench.cases import ELLIPSOID, SPHERE, TORUS
    from app.prepared import prepare_scene
    from app.truth.analytic import analytic_kind

    kinds = [analytic_kind(prepare_scene(s.scene(1 if s is not TORUS else 8, (8, 8)))
                           .objects[0]) for s in (SPHERE, ELLIPSOID, TORUS)]
    assert kinds == ["sphere", "ellipsoid", "torus"]
    turned = prepare_scene(SPHERE.scene(1, (8, 8), spin_deg=30.0)).objects[0]
    assert analytic_kind(turned) == "sphere"  # a rotation is not a stretch


def test_shading_cached_hits_equals_casting_and_refuses_another_camera():
    from app.bench.cases import SPHERE
    from app.prepared import prepare_scene
    from app.truth.analytic import shade_hits, surface_hits

    prepared = prepare_scene(SPHERE.scene(1, (32, 32)))
    uniforms = frame_uniforms(prepared)
    hits = surface_hits(prepared, uniforms)
    brighter = prepare_scene(SPHERE.scene(1, (32, 32), shininess=8.0))
    direct = cast(brighter, frame_uniforms(brighter))
    reshaded = shade_hits(hits, brighter, frame_uniforms(brighter))
    assert np.array_equal(direct.color, reshaded.color)
    assert np.array_equal(direct.specular, reshaded.specular)
    moved = prepare_scene(SPHERE.scene(1, (32, 32), spin_deg=10.0))
    with pytest.raises(ValueError, match="another camera"):
        shade_hits(hits, moved, frame_uniforms(moved))
    with pytest.raises(ValueError, match="another camera"):
        shade_hits(hits, prepared, frame_uniforms(prepared, size=(16, 16)))


@pytest.mark.parametrize("surface_name", ["sphere", "ellipsoid", "torus"])
def test_exact_normals_are_the_analytic_ones_and_change_nothing_else(surface_name):
    from app.bench import cases
    from app.prepared import prepare_scene
    from app.truth.analytic import normal_error_degrees, with_exact_normals

    surface = {"sphere": cases.SPHERE, "ellipsoid": cases.ELLIPSOID,
               "torus": cases.TORUS}[surface_name]
    prepared = prepare_scene(surface.scene(surface.values[2], (16, 16)))
    exact = with_exact_normals(prepared)
    (obj,), (exact_obj,) = prepared.objects, exact.objects
    assert normal_error_degrees(obj)["max"] > 0.5  # the computed ones are estimates
    # arccos of a dot product 1 - 2e-16 is 2e-8 rad = 1.2e-6 degrees: the floor of the measure
    assert normal_error_degrees(exact_obj)["max"] < 1e-5
    assert np.array_equal(obj.mesh.positions, exact_obj.mesh.positions)
    assert np.array_equal(obj.layout.face_normal, exact_obj.layout.face_normal)
    assert exact_obj.layout.face_count == obj.layout.face_count
    assert exact_obj.mesh.normal_source == "exact"
