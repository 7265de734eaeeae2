"""A cost model of the lean draw: time = a + b·faces + c·covered pixels, per method, by
weighted least squares on the measured medians (weights 1/t²: relative residuals, so the
many cheap configurations count as much as the few dear ones), checked on a configuration
held out of the fit (docs/bench.md#cost-model)."""

from __future__ import annotations

import numpy as np

from app.bench.uncertainty import least_squares
from app.shading import CLASSIC

TERMS = ("a_ms", "b_ms_per_face", "c_ms_per_pixel")


def _design(records: list[dict]) -> np.ndarray:
    return np.array([[1.0, r["faces"], r["covered_pixels"]] for r in records], np.float64)


def held_out(records: list[dict]) -> dict:
    """The configuration with the median time: inside the range, so the check is a fair
    interpolation, not an extrapolation."""
    ordered = sorted(records, key=lambda r: r["time_ms"]["draw"]["median"])
    return ordered[len(ordered) // 2]


def fit_cost_model(timings: list[dict]) -> dict:
    """Per method: the coefficients and their standard errors, the fit's relative residual,
    and the prediction for the held-out configuration against its measured interval."""
    out = {}
    for mode in CLASSIC:
        records = [r for r in timings if r["mode"] == mode]
        if len(records) < 5:
            continue
        check = held_out(records)
        train = [r for r in records if r is not check]
        observed = np.array([r["time_ms"]["draw"]["median"] for r in train])
        fit = least_squares(_design(train), observed, weights=1.0 / observed ** 2)
        predicted = fit.predict(_design([check])[0])
        measured = check["time_ms"]["draw"]
        (value,) = check["parameter"].values()
        out[mode] = {
            **{name: float(c) for name, c in zip(TERMS, fit.coefficients, strict=True)},
            **{f"{name}_se": float(s) for name, s in zip(TERMS, fit.standard_errors,
                                                         strict=True)},
            "configurations": fit.count,
            "relative_residual_rms": fit.residual_rms,
            "held_out": {"surface": check["surface"], "size": check["size"],
                         "parameter": check["parameter"], "faces": check["faces"],
                         "covered_pixels": check["covered_pixels"],
                         "predicted_ms": predicted, "measured_ms": measured["median"],
                         "ci_low": measured["ci_low"], "ci_high": measured["ci_high"],
                         "relative_error": (predicted - measured["median"]) / measured["median"],
                         "label": f"{check['surface']} {value} {check['size'][0]}x"
                                  f"{check['size'][1]}"},
        }
    return out
