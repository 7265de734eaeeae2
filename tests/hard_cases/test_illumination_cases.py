"""Illumination hard cases (docs/numerics.md#illumination), on the GPU and the reference.

Two levels. The probe (tests/hard_cases/glsl_probe.py) runs lighting.glsl's light_term and
shade on float32 inputs chosen exactly (L·N = 0, R·V = 1 + 1 ulp, P = 0, a light at P) and
app/reference/shade.py on the same inputs. The end-to-end cases render scenes whose geometry
produces those values and check the image on both engines. Probe channels: red = diffuse,
green = specular, blue = ambient (the probe's material).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from app.reference.shade import Lighting
from app.scene import Camera, Material
from app.shading import MODE_NAMES, MODES, Specialisation
from app.uniforms import frame_uniforms
from tests.analytic import equation, pixel_rays, unit
from tests.hard_cases.both import eight_bit_holds, render_both, render_modes
from tests.hard_cases.glsl_probe import reference
from tests.hard_cases.scenes import EXACT_CAMERA, UP_Z, window_mesh
from tests.helpers import array_scene, directional, mesh_with_normals, point

pytestmark = pytest.mark.gl

ALPHAS = (0.0, 1.0, 512.0, 4096.0, 20000.0)
FORMS = ("stable", "naive")
F32_ULP_BELOW_1 = 2.0 ** -24


def probe_both(probe, kind, a, b, c=None, *, form="stable", alpha=1.0, spec=None, **uniforms):
    spec = spec or Specialisation(specular_form=form)
    values = {"u_shininess": np.float32(alpha), **uniforms}
    gl = probe.run(kind, a, b, c, spec=spec, uniforms=values)
    ref = reference(kind, a, b, c, spec=spec, uniforms=values)
    assert np.isfinite(gl).all() and np.isfinite(ref).all()
    return gl, ref


# ----------------------------------------------------------------------------- probe level

@pytest.mark.parametrize("form", FORMS)
def test_grazing_light_gives_neither_diffuse_nor_specular_although_r_dot_v_is_positive(probe,
                                                                                      form):
    # Case 12: L·N = 0 exactly and L·N = -1e-7 (float32). R = 2(L·N)N - L ~ -L, and V is
    # chosen with R·V = 0.6 > 0: an ungated specular term would show 0.6^alpha. The control,
    # L·N = +1e-7, is lit: diffuse 1e-7 and the specular term, so the zeros come from the gate.
    n = np.tile(UP_Z, (3, 1))
    lights = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, -1e-7], [1.0, 0.0, 1e-7]], np.float32)
    v = np.tile([-0.6, 0.0, 0.8], (3, 1))
    for alpha in ALPHAS:
        gl, ref = probe_both(probe, "light_term", n, lights, v, form=form, alpha=alpha)
        for result in (gl, ref):
            assert (result[:2] == 0).all(), (alpha, result[:2])
            assert result[2, 0] == pytest.approx(1e-7, rel=1e-6)
        assert gl[2, 1] == pytest.approx(0.6 ** alpha, rel=1e-5, abs=1e-30)


@pytest.mark.parametrize("form", FORMS)
def test_r_dot_v_of_one_and_one_ulp_above_give_exactly_ks_is_never_more(probe, form):
    # Case 13: N = L = (0, 0, 1), so R = (0, 0, 1) exactly. V = R gives R·V = 1; V = (0, 0,
    # 1 + 2^-23) gives R·V = 1 + 1 ulp. Unclamped, pow(1 + 2^-23, 20000) = 1.0024 would
    # exceed ks·i_s. The stable form's d = |R - V|²/2 >= 0 cannot overshoot; the naive one
    # clamps the base to 1. Result: 1, or 1 - 1 ulp (llvmpipe's exp of a value within 1e-10
    # of 0), never above.
    n = np.tile(UP_Z, (2, 1))
    v = np.array([[0, 0, 1], [0, 0, 1 + 2.0 ** -23]], np.float32)
    assert (v[1] @ np.float32(UP_Z)).astype(np.float32) > 1
    for alpha in ALPHAS:
        gl, ref = probe_both(probe, "light_term", n, n, v, form=form, alpha=alpha)
        assert gl[0, 1] == 1.0 and ref[0, 1] == 1.0
        for result in (gl, ref):
            assert 1 - 2 * F32_ULP_BELOW_1 <= result[1, 1] <= 1.0, (alpha, result[1, 1])


@pytest.mark.parametrize("form", FORMS)
def test_alpha_zero_gives_ks_is_exactly_where_both_dots_are_positive(probe, form):
    # docs/model.md#inclusion-rules: alpha = 0 means a specular term of ks·i_s wherever L·N > 0 and
    # R·V > 0, and 0 elsewhere, including R·V = 0 exactly and R·V < 0, where pow(0, 0) or
    # pow(negative, 0) would be undefined (llvmpipe: pow(0, 0) = 0).
    n = np.tile(UP_Z, (4, 1))
    light = np.tile(UP_Z, (4, 1))  # R = (0, 0, 1)
    v = np.array([[0.6, 0.0, 0.8], [1.0, 0.0, 0.0], [0.6, 0.0, -0.8], [0.0, 0.0, 1.0]])
    gl, ref = probe_both(probe, "light_term", n, light, v, form=form, alpha=0.0)
    for result in (gl, ref):
        np.testing.assert_array_equal(result[:, 1], [1.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("form", FORMS)
def test_blinn_phong_keeps_the_inclusion_rules_and_has_no_term_where_h_is_undefined(probe, form):
    # docs/model.md#specular-models. Row 0: V = -L exactly (float32 negation is exact), so
    # L + V = 0 and H is undefined: diffuse only. Row 1: L·N = 0.141 > 0 but N·H < 0 (the eye
    # below the surface): no specular. Row 2: V = L = N: N·H = 1, the full ks·i_s. Row 3:
    # the same geometry as Phong's R·V = 0.6 case of the grazing test (L·N = 0): nothing.
    spec = Specialisation(specular_form=form, specular_model="blinn")
    n = np.tile(UP_Z, (4, 1))
    lights = np.array([[0.0, 0.6, 0.8], [0.99, 0.0, 0.141], UP_Z, [1.0, 0.0, 0.0]], np.float32)
    v = np.array([[0.0, -0.6, -0.8], [-0.99, 0.0, -0.3], UP_Z, [-0.6, 0.0, 0.8]], np.float32)
    for alpha in ALPHAS:
        gl, ref = probe_both(probe, "light_term", n, lights, v, alpha=alpha, spec=spec)
        for result in (gl, ref):
            np.testing.assert_allclose(result[:, 0], [0.8, 0.141, 1.0, 0.0], rtol=1e-6)
            np.testing.assert_array_equal(result[[0, 1, 3], 1], [0.0, 0.0, 0.0])
            assert result[2, 1] == pytest.approx(1.0, rel=1e-6)


def test_the_gpus_float32_product_is_the_correctly_rounded_one(probe):
    # app/uniforms.py uploads ka·i_a, kd·i_d, ks·i_s multiplied in NumPy float32 instead of
    # letting every fragment multiply the uniforms: exact only if the GPU's own float32
    # product is the correctly rounded one, bit for bit, as NumPy's is.
    rng = np.random.default_rng(11)
    a = rng.uniform(0.0, 1.0, (4096, 3)).astype(np.float32)
    b = (rng.uniform(0.0, 1.0, (4096, 3)) * 10.0 ** rng.integers(-3, 4, (4096, 3))
         ).astype(np.float32)
    products = probe.run("product", a, b, spec=Specialisation())
    assert np.isfinite(products).all()
    assert (products != a.astype(np.float64) * b).any()  # rounding happened: a real check
    np.testing.assert_array_equal(products, a * b)


def test_eye_on_the_surface_gives_no_specular_but_keeps_diffuse_and_ambient(probe):
    # Case 16: P = 0 (the eye on the surface): V is undefined, so no specular; diffuse and
    # ambient do not need V. A point 1e-3 in front is lit fully (control).
    spec = Specialisation(dir_lights=1)
    lights = {"u_dir_direction_view": np.float32([UP_Z]),
              "u_dir_diffuse": np.ones((1, 3), np.float32),
              "u_dir_specular": np.ones((1, 3), np.float32)}
    p = np.array([[0, 0, 0], [0, 0, -1e-3]], np.float32)
    n = np.tile(UP_Z, (2, 1))
    for form in FORMS:
        gl, ref = probe_both(probe, "shade", p, n, spec=replace(spec, specular_form=form),
                             alpha=8.0, **lights)
        for result in (gl, ref):
            np.testing.assert_array_equal(result[0], [1.0, 0.0, 1.0])
            np.testing.assert_allclose(result[1], [1.0, 1.0, 1.0], rtol=1e-6)


def test_point_light_at_the_shaded_point_contributes_nothing(probe):
    # Case 16: a point light at P is undefined (L = 0/0): it contributes nothing. "At" is
    # relative (lighting.glsl COINCIDENT_REL2): a light placed exactly on a vertex is only
    # float32-close to the GPU's P (~1e-7 |P|), which must count as at P. Controls: 1e-3 |P|
    # away, above the surface, it lights the point.
    p = np.float32([[0.3, -0.2, -2.0]] * 4)
    scale = np.linalg.norm(p[0])
    offsets = np.float32([[0, 0, 0], [0, 0, 1e-7], [1e-7, -1e-7, 1e-7], [0, 0, 1e-3]]) * scale
    n = np.tile(UP_Z, (4, 1))
    for row, offset in enumerate(offsets):
        lights = {"u_point_position_view": (p[0] + offset)[None],
                  "u_point_diffuse": np.ones((1, 3), np.float32),
                  "u_point_specular": np.ones((1, 3), np.float32)}
        gl, ref = probe_both(probe, "shade", p[:1], n[:1], spec=Specialisation(point_lights=1),
                             alpha=4.0, **lights)
        for result in (gl, ref):
            if row < 3:
                np.testing.assert_array_equal(result[0], [0.0, 0.0, 1.0])
            else:
                assert result[0, 0] == pytest.approx(1.0, rel=1e-6), result


# ----------------------------------------------------------------------------- end to end

def plane_scene(material, light, *, size=64, fov_y=90.0, two_sided=False, specular="stable"):
    """The z = 0 plane seen head-on by the exact camera (w = 1 everywhere), normals +z."""
    half = 4.0  # far beyond the view at fov 90: the whole image is the plane
    corners = np.array([[-half, -half, 0], [half, -half, 0], [half, half, 0], [-half, half, 0]])
    mesh = mesh_with_normals(corners, [[0, 1, 2], [0, 2, 3]], np.tile(UP_Z, (4, 1)))
    camera = replace(EXACT_CAMERA, fov_y=fov_y)
    return array_scene([(mesh, material)], lights=[light], camera=camera, size=(size, size),
                       ambient=(0.25, 0.25, 0.25), two_sided=two_sided, specular=specular)


@pytest.mark.parametrize("light_direction, lit", [
    ((1.0, 0.0, 0.0), False),  # L·N = 0 exactly
    ((1.0, 0.0, -1e-7), False),  # L·N = -1e-7
    ((1.0, 0.0, 1e-7), True),  # control: L·N = +1e-7, the specular term shows
])
def test_grazing_light_on_a_plane_leaves_only_ambient(engines, light_direction, lit):
    # Case 12 end to end: N = (0, 0, 1) exactly at every fragment (constant vertex normals
    # interpolate exactly), L = the light direction (the view rotation is the identity), and
    # R·V > 0 on the right half of the image. Ambient ka·ia is all that may remain.
    material = Material(ka=(0.4, 0.4, 0.4), kd=(0.5, 0.5, 0.5), ks=(0.8, 0.8, 0.8), shininess=1.0)
    prepared = plane_scene(material, directional(light_direction, specular=(1, 1, 1)))
    ambient = np.float32(0.4) * np.float32(0.25)
    for mode, pair in render_modes(engines, prepared, MODE_NAMES).items():
        for frame in pair.frames:
            covered = frame.color[frame.face >= 0]
            assert len(covered) == 64 * 64
            if lit and mode == "phong":
                assert covered.max() > ambient + 0.3  # the specular term where R·V > 0
            elif not lit:
                assert (covered == ambient).all(), (mode, frame.engine, covered.max())


@pytest.mark.parametrize("form", FORMS)
def test_alpha_zero_on_a_plane_is_ks_is_where_r_dot_v_is_positive_and_zero_elsewhere(engines,
                                                                                      form):
    # Case 11 end to end: L tilted so that R·V changes sign across the image (at x = -0.05 in
    # the plane's model coordinates). kd = ka = 0: the image is the specular term alone,
    # exactly ks·i_s = 0.75 or 0. Pixels whose R·V is within 1e-5 of 0 are left out (float32
    # decides them either way).
    material = Material(ka=(0, 0, 0), kd=(0, 0, 0), ks=(0.75, 0.75, 0.75), shininess=0.0)
    light_direction = unit(np.array([1.0, 0.0, 0.05]))
    prepared = plane_scene(material, directional(light_direction), specular=form)
    r = 2 * light_direction[2] * np.array(UP_Z) - light_direction
    rays = pixel_rays((64, 64), 90.0)
    r_dot_v = -(rays @ r)  # V = -ray direction
    decided = np.abs(r_dot_v) > 1e-5
    expected = np.where(r_dot_v > 0, np.float32(0.75), 0.0)
    for mode in MODE_NAMES:
        pair = render_both(engines, prepared, mode)
        if MODES[mode].stage != "fragment":
            continue  # per vertex / per triangle: the sign is sampled elsewhere; agreement only
        for frame in pair.frames:
            np.testing.assert_array_equal(frame.color[..., 0][decided], expected[decided])
    assert (expected[decided] == 0).sum() > 500 and (expected[decided] > 0).sum() > 500


def lobe_fov(alpha: float) -> float:
    """A field of view spanning the lobe out to exp(-9) ~ 1e-4 of its peak: tan = 3·sqrt(2/α)."""
    return min(90.0, 2 * math.degrees(math.atan(3 * math.sqrt(2 / max(alpha, 1.0)))))


@pytest.mark.parametrize("form", FORMS)
@pytest.mark.parametrize("alpha", ALPHAS[1:])
def test_specular_lobe_peaks_at_ks_is_and_follows_the_equation(engines, measure, alpha,
                                                              form):
    # Case 14 end to end: L = N = (0, 0, 1), so R = (0, 0, 1) and the term is (V·z)^alpha
    # with V the unit vector to the eye. The 65 px image (odd: pixel 32 is on the axis)
    # spans the lobe down to ~1e-4. The peak pixel sees V = R to float32 rounding: value
    # ks·i_s = 1 to the form's own error. Elsewhere the GPU must follow the float64 equation
    # at the pixel ray to the form's tolerance (stable 1e-4, naive 1.2e-6·alpha, as
    # app/compare.py) plus the view-vector error: V is float32 (normalize: ~2 ulp = 1.2e-7
    # rad), and d(spec)/spec = alpha·sin(theta)·d(theta), theta the angle from R.
    material = Material(ka=(0, 0, 0), kd=(0, 0, 0), ks=(1, 1, 1), shininess=alpha)
    size = 65
    fov = lobe_fov(alpha)
    prepared = plane_scene(material, directional(UP_Z), size=size, fov_y=fov, specular=form)
    form_rel = 1e-4 if form == "stable" else 1.2e-6 * alpha
    pair = render_both(engines, prepared, "phong", eight_bit=eight_bit_holds(form, alpha))
    rays = pixel_rays((size, size), fov)
    cos_theta = -rays[..., 2]
    exact = cos_theta ** alpha
    theta = np.arccos(np.clip(cos_theta, -1, 1))
    tolerance = exact * (form_rel + alpha * np.sin(theta) * 1.2e-7) + 1e-7
    for frame in pair.frames:
        spec = frame.color[..., 1].astype(np.float64)
        assert spec[32, 32] == pytest.approx(1.0, abs=form_rel), frame.engine
        assert (spec <= 1.0).all()
        worst = (np.abs(spec - exact) / tolerance).max()
        lobe = exact >= 1e-3
        measure(f"{frame.engine} max relative error (lobe >= 1e-3)",
                (np.abs(spec - exact) / exact)[lobe].max())
        assert worst <= 1, f"{frame.engine}: {worst:.2f} x the tolerance"
    if alpha >= 512:
        assert exact[0, 32] < 1e-3  # the image really spans the lobe


def test_highlight_inside_a_large_triangle_is_caught_by_phong_and_missed_by_gouraud(engines,
                                                                                  measure):
    # Case 24: a plane triangle with constant normals, lit so that R = V at model (0.3, 0.2):
    # well inside, far from every vertex. Phong evaluates there and reaches the full peak
    # ka·ia + kd·(L·N) + ks; Gouraud interpolates the three vertex colours, which are dim, and
    # can be no brighter than the brightest of them. Both engines; the model says so.
    size = 64
    corners = [(4.0, 4.0), (62.0, 8.0), (40.0, 62.0)]
    mesh = window_mesh(corners, [(0, 1, 2)], size)
    material = Material(ka=(0.1, 0.1, 0.1), kd=(0.5, 0.5, 0.5), ks=(0.6, 0.6, 0.6),
                        shininess=60.0)
    light_direction = unit(np.array([0.3, 0.2, 1.0]))  # R = reflect(-L, z): V = R at (.3, .2)
    prepared = array_scene([(mesh, material)], lights=[directional(light_direction)],
                           camera=EXACT_CAMERA, size=(size, size), ambient=(1, 1, 1))
    uniforms = frame_uniforms(prepared)
    phong = render_both(engines, prepared, "phong", uniforms)
    gouraud = render_both(engines, prepared, "gouraud", uniforms)
    lights = [("directional", light_direction, (1, 1, 1), (1, 1, 1))]
    shade = lambda p: equation(p, np.tile(UP_Z, (len(p), 1)), ka=material.ka,  # noqa: E731
                               kd=material.kd, ks=material.ks, alpha=material.shininess,
                               ambient=(1, 1, 1), lights=lights)
    vertices_view = mesh.positions - [0.0, 0.0, 1.0]
    brightest_vertex = shade(vertices_view).sum(axis=1).max()
    peak = shade(np.array([[0.3, 0.2, -1.0]])).sum()
    peak_pixel = (round(size / 2 * 1.3 - 0.5), size - 1 - round(size / 2 * 1.2 - 0.5))  # x, row
    for p_frame, g_frame in zip(phong.frames, gouraud.frames, strict=True):
        covered = p_frame.face == 0
        brightness = np.where(covered, p_frame.color.sum(axis=2), 0)
        row, col = np.unravel_index(np.argmax(brightness), brightness.shape)
        assert abs(col - peak_pixel[0]) <= 1 and abs(row - peak_pixel[1]) <= 1
        # the pixel centre is within 0.71 px of the peak: alpha·theta²/2 costs < 2 %
        assert brightness.max() == pytest.approx(peak, rel=0.02)
        measure(f"{p_frame.engine} Phong peak / analytic peak", brightness.max() / peak)
        measure(f"{g_frame.engine} Gouraud max / Phong peak",
                g_frame.color.sum(axis=2)[covered].max() / brightness.max())
        assert g_frame.color.sum(axis=2)[covered].max() <= brightest_vertex + 1e-5
        assert brightness.max() > brightest_vertex + 0.4


def dish_mesh(n=9):
    """z = 0.4·(x² + y²) over [-1, 1]²: concave towards +z, so each vertex sees every other
    above its tangent plane (a light on one vertex lights all the others)."""
    u = np.linspace(-1, 1, n)
    x, y = np.meshgrid(u, u)
    positions = np.c_[x.ravel(), y.ravel(), 0.4 * (x ** 2 + y ** 2).ravel()]
    normals = unit(np.c_[-0.8 * x.ravel(), -0.8 * y.ravel(), np.ones(n * n)])
    k = np.arange(n - 1)
    i, j = np.meshgrid(k, k)
    a = (j * n + i).ravel()
    faces = np.r_[np.c_[a, a + 1, a + n + 1], np.c_[a, a + n + 1, a + n]]
    return mesh_with_normals(positions, faces, normals), positions


def test_point_light_exactly_on_a_vertex_of_a_transformed_dish(engines):
    # Case 16 end to end, with rounding: a generic transform (rotation, translation, scale),
    # so the GPU's float32 P of that vertex is ~1e-7 away from the light's float32 view
    # position. Before the relative test in lighting.glsl, Gouraud lit that vertex with a
    # random L and GPU and reference disagreed by 0.6 around it. Now: that vertex gets
    # ambient only, on both engines; every other vertex is lit by the light.
    from app.transforms import model_matrix

    mesh, positions = dish_mesh()
    transform = {"translate": (0.3, -0.2, 0.1), "rotate": (25.0, -10.0, 40.0),
                 "scale": (1.3, 1.3, 1.3)}
    model = model_matrix(transform["translate"], transform["rotate"], transform["scale"],
                         np.zeros(3))
    eye = model[:3, :3] @ np.array([0.0, 0.0, 4.0]) + model[:3, 3]
    camera = Camera(eye=tuple(eye), target=tuple(model[:3, 3]), up=(0.0, 1.0, 0.0), fov_y=50.0)
    # With the light rounded ~1e-7 off its vertex, L there points anywhere, towards the
    # surface or away: every interior vertex in turn (for about a third the GPU's float32 P
    # and the light's view position round to the same point, which is the exact case).
    material = Material(ka=(0.2, 0.2, 0.2), kd=(0.7, 0.7, 0.7), ks=(0.5, 0.5, 0.5),
                        shininess=10.0)
    interior = np.nonzero((np.abs(positions[:, :2]) < 0.8).all(axis=1))[0]
    for vertex in interior:
        light_world = (model @ np.r_[positions[vertex], 1.0])[:3]
        prepared = array_scene([(mesh, material, transform)], lights=[point(light_world)],
                               camera=camera, size=(64, 64), ambient=(1, 1, 1))
        uniforms = frame_uniforms(prepared)
        render_both(engines, prepared, "gouraud", uniforms)  # finite, agreeing
        # Flat and Phong shade points near the light, not on it: finite. (Their float32 L
        # errs by ~ulp·D/r with the eye D and the light r away: at r = D/20 that exceeds
        # compare's flat bound, which assumes r ~ D. docs/numerics.md.)
        render_modes(engines, prepared, ("flat", "phong"), uniforms, agree=False)
        # The reference's vertex colours, from the float32 inputs the GPU has:
        values = uniforms.objects[0].values
        lighting = Lighting(uniforms.values, values, uniforms.objects[0].specialisation)
        mv = values["u_model_view"].astype(np.float64)
        layout = prepared.objects[0].layout
        p_view = layout.position.astype(np.float64) @ mv[:3, :3].T + mv[:3, 3]
        n_view = unit(layout.normal.astype(np.float64)
                      @ values["u_normal_matrix"].astype(np.float64).T)
        colours = lighting.shade(p_view, n_view)
        at_light = layout.source_vertex == vertex
        np.testing.assert_allclose(colours[at_light], np.float32(0.2), rtol=1e-7)
        assert (colours[~at_light] > 0.2 + 1e-3).all()


def test_eye_exactly_on_a_vertex_sees_none_of_the_triangles_through_it(engines):
    # Case 16 end to end: the eye on the surface. Every triangle through the eye's vertex
    # lies in a plane through the eye: seen edge-on, it must draw nothing (its clipped or
    # w = 0 corners must not smear across the image), while the rest of the sphere (seen from
    # inside, two-sided) is drawn, finite and agreeing on both engines.
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=2)
    mesh = mesh_with_normals(sphere.vertices, sphere.faces)
    vertex = int(np.argmax(sphere.vertices @ unit(np.array([0.3, 0.5, 0.8]))))
    eye = tuple(sphere.vertices[vertex])
    camera = Camera(eye=eye, target=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0), fov_y=100.0,
                    near=1e-3, far=3.0)
    material = Material(ka=(0.2, 0.2, 0.2), kd=(0.6, 0.6, 0.6), ks=(0.5, 0.5, 0.5),
                        shininess=16.0)
    prepared = array_scene([(mesh, material)], lights=[point((0.0, 0.0, 0.0))], camera=camera,
                           size=(64, 64), two_sided=True, ambient=(1, 1, 1))
    through_eye = np.nonzero((sphere.faces == vertex).any(axis=1))[0]
    for mode, pair in render_modes(engines, prepared, MODE_NAMES).items():
        for frame in pair.frames:
            assert (frame.face >= 0).sum() > 0.5 * 64 * 64, mode
            assert not np.isin(frame.face, through_eye).any(), mode
