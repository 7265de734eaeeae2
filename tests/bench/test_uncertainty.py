"""Bootstrap intervals of a median over visits, and least-squares fits with standard errors,
on synthetic data with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from app.bench.uncertainty import least_squares, loglog_slope, median_interval


def test_interval_contains_the_median_and_narrows_with_more_visits():
    rng = np.random.default_rng(3)
    few = [list(10 + rng.normal(0, 1, 3)) for _ in range(4)]
    many = [list(10 + rng.normal(0, 1, 3)) for _ in range(64)]
    a, b = median_interval(few), median_interval(many)
    for interval in (a, b):
        assert interval.low <= interval.median <= interval.high
    assert (b.high - b.low) < (a.high - a.low)
    assert 9.5 < b.median < 10.5 and b.low < 10 < b.high


def test_drift_between_visits_widens_the_interval():
    """Runs inside a visit agree to 0.1 %, visits differ by 20 %: resampling visits (not runs)
    must report the 20 %."""
    rng = np.random.default_rng(4)
    levels = 10 * (1 + 0.2 * rng.standard_normal(8))
    visits = [list(level * (1 + 0.001 * rng.standard_normal(5))) for level in levels]
    interval = median_interval(visits)
    assert interval.high - interval.low > 0.1 * interval.median


def test_identical_samples_give_a_zero_width_interval():
    interval = median_interval([[2.0, 2.0], [2.0, 2.0], [2.0]])
    assert (interval.median, interval.low, interval.high) == (2.0, 2.0, 2.0)
    with pytest.raises(ValueError):
        median_interval([])


def test_least_squares_recovers_known_coefficients_and_errors():
    rng = np.random.default_rng(5)
    x1, x2 = rng.uniform(0, 100, 200), rng.uniform(0, 1e4, 200)
    truth = np.array([2.0, 0.05, 3e-3])
    design = np.stack([np.ones_like(x1), x1, x2], axis=1)
    noise = rng.normal(0, 0.5, 200)
    fit = least_squares(design, design @ truth + noise)
    assert np.all(np.abs(fit.coefficients - truth) < 4 * fit.standard_errors)
    # the classical standard error of the intercept-free slopes, from the known noise
    expected = 0.5 * np.sqrt(np.diag(np.linalg.inv(design.T @ design)))
    np.testing.assert_allclose(fit.standard_errors, expected, rtol=0.2)
    exact = least_squares(design[:3], design[:3] @ truth)
    np.testing.assert_allclose(exact.coefficients, truth, rtol=1e-9)


def test_loglog_slope():
    h = np.array([1, 0.5, 0.25, 0.125])
    slope, se = loglog_slope(h, 3 * h ** 2)
    assert slope == pytest.approx(2.0) and se < 1e-9
    slope, se = loglog_slope(h, h * (1 + 0.1 * np.array([1, -1, 1, -1])))
    assert abs(slope - 1) < 0.2 and se > 0
