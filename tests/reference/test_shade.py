"""app/reference/shade.py, the NumPy mirror of lighting.glsl, against the model stated
independently (tests/analytic.py) and at its guarded edges."""

from __future__ import annotations

import numpy as np
import pytest

from app.reference.shade import UNDEFINED_LENGTH2, Lighting, normalize_or, specular_power
from app.shading import SPECULAR_FORMS, SPECULAR_MODELS, Specialisation
from app.uniforms import coefficient_products
from tests.analytic import equation, unit

# Coefficients and intensities exact in float32 (binary fractions), so the float32
# material-by-light products the reference reads (app/uniforms.py) are exact and the model
# below can be held to float64 rounding.
MATERIAL = {"u_ka": np.array([0.125, 0.25, 0.375]), "u_kd": np.array([0.625, 0.5, 0.375]),
            "u_ks": np.array([0.5, 0.5, 0.5]), "u_shininess": 24.0}


def lighting(points, dirs, form="stable", model="phong", **spec):
    frame = {"u_ambient": np.array([0.5, 0.5, 0.5])}
    if points:
        frame.update(u_point_position_view=np.array([p for p, _, _ in points]),
                     u_point_diffuse=np.array([d for _, d, _ in points]),
                     u_point_specular=np.array([s for _, _, s in points]))
    if dirs:
        frame.update(u_dir_direction_view=np.array([unit(v) for v, _, _ in dirs]),
                     u_dir_diffuse=np.array([d for _, d, _ in dirs]),
                     u_dir_specular=np.array([s for _, _, s in dirs]))
    return Lighting(frame, {**MATERIAL, **coefficient_products(MATERIAL, frame)},
                    Specialisation(point_lights=len(points), dir_lights=len(dirs),
                                   specular_form=form, specular_model=model, **spec))


POINTS = [((1.0, 2.0, 1.0), (0.875, 0.75, 0.625), (1.0, 1.0, 1.0))]
DIRS = [((-0.3, 0.5, 1.0), (0.25, 0.3125, 0.375), (0.5, 0.5, 0.0))]


@pytest.mark.parametrize("model", SPECULAR_MODELS)
@pytest.mark.parametrize("form", SPECULAR_FORMS)
def test_shade_is_the_model_on_random_points_and_normals(form, model):
    rng = np.random.default_rng(3)
    P = rng.uniform(-1, 1, (500, 3)) + [0.0, 0.0, -4.0]
    N = unit(rng.normal(size=(500, 3)))
    lights = [("point", p, d, s) for p, d, s in POINTS] + [("directional", v, d, s)
                                                           for v, d, s in DIRS]
    expected = equation(P, N, ka=MATERIAL["u_ka"], kd=MATERIAL["u_kd"], ks=MATERIAL["u_ks"],
                        alpha=MATERIAL["u_shininess"], ambient=(0.5, 0.5, 0.5), lights=lights,
                        model=model)
    np.testing.assert_allclose(lighting(POINTS, DIRS, form, model).shade(P, N), expected,
                               rtol=1e-12, atol=1e-13)


def test_the_models_differ_and_blinn_is_the_wider_lobe():
    """Same exponent: N·H is nearer 1 than R·V off the peak, so Blinn-Phong is brighter."""
    N, L = np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.6, 0.8]])
    V = np.array([[0.0, -0.5, np.sqrt(0.75)]])  # 6.9° off the mirror direction
    phong = lighting([], []).specular_term(N, L, V)
    blinn = lighting([], [], model="blinn").specular_term(N, L, V)
    assert 0 < phong[0] < blinn[0] < 1


@pytest.mark.parametrize("form", SPECULAR_FORMS)
def test_blinn_gives_no_specular_where_the_halfway_vector_is_undefined(form):
    """L = -V (light straight behind the point as the eye sees it): H = normalize(0)."""
    N = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    L = np.array([[0.0, 0.6, 0.8], [0.0, 0.6, 0.8]])
    V = np.array([[0.0, -0.6, -0.8], [0.0, 0.6, 0.8]])  # exactly -L, and L itself (H = L)
    term = lighting([], [], form, "blinn").specular_term(N, L, V)
    assert term[0] == 0 and term[1] == pytest.approx(0.8 ** MATERIAL["u_shininess"])


def test_compiled_out_terms_are_left_out():
    P, N = np.array([[0.0, 0.0, -3.0]]), np.array([[0.0, 0.0, 1.0]])
    only_ambient = lighting(POINTS, DIRS, diffuse=False, specular=False).shade(P, N)
    np.testing.assert_allclose(only_ambient, [MATERIAL["u_ka"] * 0.5])
    np.testing.assert_allclose(lighting(POINTS, DIRS, show_normals=True).shaded_output(P, N),
                               [[0.5, 0.5, 1.0]])


def test_normalize_or_falls_back_where_a_vector_is_undefined():
    v = np.array([[3.0, 0.0, 4.0], [0.0, 0.0, 0.0], [1e-16, 0.0, 0.0]])
    assert 1e-16 ** 2 < UNDEFINED_LENGTH2
    np.testing.assert_allclose(normalize_or(v, [0.0, 1.0, 0.0]),
                               [[0.6, 0.0, 0.8], [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])


@pytest.mark.parametrize("form", SPECULAR_FORMS)
def test_specular_power_is_exact_where_r_dot_v_is_positive_and_zero_elsewhere(form):
    angles = np.array([0.0, 0.3, 1.2, 2.0])
    R = np.stack([np.sin(angles), np.zeros(4), np.cos(angles)], axis=1)
    R = np.vstack([R, [1.0, 0.0, 0.0]])  # R·V = 0 exactly: excluded, even for alpha = 0
    V = np.tile([0.0, 0.0, 1.0], (5, 1))
    rv = R[:, 2]
    expected = np.where(rv > 0, np.abs(rv) ** 24.0, 0.0)
    np.testing.assert_allclose(specular_power(R, V, 24.0, form), expected, rtol=1e-12,
                               atol=1e-300)
    zero_alpha = specular_power(R, V, 0.0, form)
    np.testing.assert_array_equal(zero_alpha, np.where(rv > 0, 1.0, 0.0))


def test_a_point_light_at_the_point_and_an_eye_on_the_surface_are_guarded():
    light = lighting([((0.0, 0.0, -2.0), (1.0, 1.0, 1.0), (1.0, 1.0, 1.0))], [])
    N = np.array([[0.0, 0.0, 1.0]])
    at_light = light.shade(np.array([[0.0, 0.0, -2.0]]), N)
    np.testing.assert_allclose(at_light, [MATERIAL["u_ka"] * 0.5])  # ambient only
    eye = lighting([], [((0.0, 0.0, 1.0), (1.0, 1.0, 1.0), (1.0, 1.0, 1.0))])
    on_surface = eye.shade(np.zeros((1, 3)), N)  # V undefined: diffuse, no specular
    np.testing.assert_allclose(on_surface, [MATERIAL["u_ka"] * 0.5 + MATERIAL["u_kd"]])
    assert np.isfinite(on_surface).all()
