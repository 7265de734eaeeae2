"""The cost model on synthetic timings made from known coefficients."""

from __future__ import annotations

import numpy as np
import pytest

from app.bench.costmodel import fit_cost_model, held_out
from app.shading import CLASSIC


def _timings(a, b, c, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for mode in CLASSIC:
        for size in (128, 256, 512):
            for faces in (20, 80, 320, 1280, 5120, 20480):
                covered = int(0.4 * size * size)
                t = (a + b * faces + c * covered) * (1 + noise * rng.standard_normal())
                out.append({"surface": "sphere", "size": [size, size], "mode": mode,
                            "parameter": {"subdivisions": faces}, "faces": faces,
                            "covered_pixels": covered,
                            "time_ms": {"draw": {"median": t, "ci_low": 0.95 * t,
                                                 "ci_high": 1.05 * t}}})
    return out


def test_exact_timings_give_back_the_coefficients_and_predict_the_held_out_one():
    model = fit_cost_model(_timings(0.5, 2e-3, 4e-5))
    assert set(model) == set(CLASSIC)
    for fit in model.values():
        assert fit["a_ms"] == pytest.approx(0.5, rel=1e-6)
        assert fit["b_ms_per_face"] == pytest.approx(2e-3, rel=1e-6)
        assert fit["c_ms_per_pixel"] == pytest.approx(4e-5, rel=1e-6)
        assert abs(fit["held_out"]["relative_error"]) < 1e-6
        assert fit["configurations"] == 17  # 18 configurations, one held out


def test_noisy_timings_have_errors_that_cover_the_truth():
    model = fit_cost_model(_timings(0.5, 2e-3, 4e-5, noise=0.05, seed=2))
    for fit in model.values():
        assert abs(fit["b_ms_per_face"] - 2e-3) < 4 * fit["b_ms_per_face_se"]
        assert abs(fit["c_ms_per_pixel"] - 4e-5) < 4 * fit["c_ms_per_pixel_se"]
        assert 0.01 < fit["relative_residual_rms"] < 0.2


def test_the_held_out_configuration_is_inside_the_range():
    records = _timings(0.5, 2e-3, 4e-5)[:18]
    check = held_out(records)
    times = sorted(r["time_ms"]["draw"]["median"] for r in records)
    assert times[0] < check["time_ms"]["draw"]["median"] < times[-1]
