"""The Mach-band measure: its filter on profiles with a known step and slope jump, and its
independence of the image resolution on the coarse sphere."""

from __future__ import annotations

import numpy as np
import pytest

from app.bench.cases import SPHERE
from app.bench.mach import curvature_response, mach_band_stats
from app.prepared import prepare_scene
from app.shading import CLASSIC
from app.truth.analytic import cast
from app.uniforms import frame_uniforms

SIGMA = np.radians(4.0)


def _profile(values_of, span=1.0, samples=2001):
    theta = np.linspace(-span, span, samples)
    return theta, values_of(theta)


def test_a_step_responds_with_the_gaussian_slope_peak():
    step = 0.1
    theta, values = _profile(lambda t: np.where(t >= 0, step, 0.0))
    grid, response = curvature_response(theta, values, SIGMA)
    near = np.abs(grid) < 3 * SIGMA
    expected = step / (SIGMA ** 2 * np.sqrt(2 * np.pi * np.e))  # step · max|G'|
    assert np.abs(response[near]).max() == pytest.approx(expected, rel=0.03)


def test_a_slope_jump_responds_with_the_gaussian_peak():
    jump = 0.5  # luminance per radian
    theta, values = _profile(lambda t: jump * np.maximum(t, 0.0))
    grid, response = curvature_response(theta, values, SIGMA)
    near = np.abs(grid) < 3 * SIGMA
    expected = jump / (SIGMA * np.sqrt(2 * np.pi))  # jump · G(0)
    assert np.abs(response[near]).max() == pytest.approx(expected, rel=0.03)


def test_a_straight_profile_does_not_respond():
    theta, values = _profile(lambda t: 0.3 + 0.2 * t)
    grid, response = curvature_response(theta, values, SIGMA)
    inside = np.abs(grid) < 1.0 - 4 * SIGMA
    assert np.abs(response[inside]).max() < 1e-9


@pytest.fixture(scope="module")
def two_sizes(bench_engine):
    out = {}
    for size in ((256, 256), (512, 512)):
        prepared = prepare_scene(SPHERE.scene(1, size))
        uniforms = frame_uniforms(prepared)
        frames = {mode: bench_engine.render(prepared, uniforms, mode) for mode in CLASSIC}
        out[size] = mach_band_stats(cast(prepared, uniforms), frames)
    return out


def test_every_method_has_a_measure_and_flat_bands_most(two_sizes):
    stats = two_sizes[256, 256]
    assert stats["edges_used"] >= 8
    artefact = {mode: stats["artefact"][mode]["median"] for mode in CLASSIC}
    assert all(value > 0 for value in artefact.values()), artefact
    flat, gouraud, phong = (artefact[m] for m in CLASSIC)
    assert flat > gouraud > phong, artefact


def test_the_measure_does_not_depend_on_the_resolution(two_sizes):
    """Measured: medians agree within 5 % (Gouraud, Phong) and 15 % (flat, whose steps fall
    at a pixel boundary); the old per-pixel slope jump changed 4x between 256² and 1024²."""
    low, high = two_sizes[256, 256], two_sizes[512, 512]
    for mode, tolerance in zip(CLASSIC, (0.25, 0.1, 0.15), strict=True):
        a, b = low["artefact"][mode]["median"], high["artefact"][mode]["median"]
        assert abs(a - b) <= tolerance * max(a, b), (mode, a, b)
