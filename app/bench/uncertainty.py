"""Medians with bootstrap confidence intervals, overlap (ties), and least-squares fits with
their standard errors (docs/bench.md#uncertainty)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CONFIDENCE = 0.95
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 20240610  # fixed: the same samples give the same interval


@dataclass(frozen=True)
class Interval:
    median: float
    low: float
    high: float

    def overlaps(self, other: Interval) -> bool:
        return self.low <= other.high and other.low <= self.high

    def as_dict(self) -> dict:
        return {"median": self.median, "ci_low": self.low, "ci_high": self.high}


def median_interval(visits: list[list[float]], confidence: float = CONFIDENCE,
                    resamples: int = BOOTSTRAP_RESAMPLES, seed: int = BOOTSTRAP_SEED
                    ) -> Interval:
    """Median of every sample, and a percentile-bootstrap interval that resamples whole
    *visits* (the runs of one configuration timed back to back share the machine's state at
    that moment, so they are one cluster; resampling clusters keeps the drift between visits
    in the interval instead of pretending every run is independent)."""
    clusters = [np.asarray(v, np.float64) for v in visits if len(v)]
    if not clusters:
        raise ValueError("no samples")
    pooled = np.concatenate(clusters)
    median = float(np.median(pooled))
    if len(clusters) == 1:
        return Interval(median, float(pooled.min()), float(pooled.max()))
    width = max(len(c) for c in clusters)
    table = np.full((len(clusters), width), np.nan)  # ragged visits padded with nan
    for i, c in enumerate(clusters):
        table[i, :len(c)] = c
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(clusters), size=(resamples, len(clusters)))
    medians = np.nanmedian(table[picks].reshape(resamples, -1), axis=1)
    tail = (1 - confidence) / 2
    low, high = np.quantile(medians, [tail, 1 - tail])
    return Interval(median, float(low), float(high))


@dataclass(frozen=True)
class Fit:
    coefficients: np.ndarray
    standard_errors: np.ndarray
    residual_rms: float  # of the weighted residuals
    count: int

    def predict(self, design_row) -> float:
        return float(np.asarray(design_row, np.float64) @ self.coefficients)


def least_squares(design: np.ndarray, observed: np.ndarray, weights: np.ndarray | None = None
                  ) -> Fit:
    """Weighted linear least squares; standard errors from the residual variance times
    (XᵀWX)⁻¹ (zero when the system is exactly determined)."""
    X = np.asarray(design, np.float64)
    y = np.asarray(observed, np.float64)
    w = np.ones_like(y) if weights is None else np.asarray(weights, np.float64)
    root = np.sqrt(w)
    Xw, yw = X * root[:, None], y * root
    coefficients, *_ = np.linalg.lstsq(Xw, yw, rcond=None)
    residual = yw - Xw @ coefficients
    dof = len(y) - X.shape[1]
    variance = float(residual @ residual / dof) if dof > 0 else 0.0
    covariance = variance * np.linalg.pinv(Xw.T @ Xw)
    return Fit(coefficients, np.sqrt(np.maximum(np.diag(covariance), 0.0)),
               float(np.sqrt(np.mean(residual ** 2))), len(y))


def loglog_slope(x, y) -> tuple[float, float]:
    """Slope of log y against log x and its standard error (x, y > 0)."""
    lx, ly = np.log(np.asarray(x, np.float64)), np.log(np.asarray(y, np.float64))
    fit = least_squares(np.stack([np.ones_like(lx), lx], axis=1), ly)
    return float(fit.coefficients[1]), float(fit.standard_errors[1])
