"""Error of a rendered Frame against the ground truth: float intensity, 8-bit LSB, sRGB LSB.

Reusable on its own (a Frame and a TruthImage in, plain numbers and images out). The regions
(docs/bench.md#criteria):

- **both**: pixels the GPU and the truth both cover (the whole-surface statistics);
- **union**: pixels either covers; where only one does, the error is against the background,
  so a silhouette the mesh gets wrong counts;
- **highlight**: pixels where the true specular term reaches HIGHLIGHT_FRACTION of its peak
  (taken on the truth's coverage, so a highlight the mesh does not cover counts too).

A pixel's error is its largest channel error; its signed error keeps that channel's sign
(positive: the GPU is too bright).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.frame import Frame
from app.truth.analytic import TruthImage
from app.truth.perceptual import to_srgb8

HIGHLIGHT_FRACTION = 0.1  # highlight region: true specular >= this fraction of its peak
PERCENTILE = 99.0
BUDGETS_LSB = (1, 4, 16)  # the error budgets the answer is given for, 8-bit LSB


@dataclass(frozen=True)
class Regions:
    both: np.ndarray  # (H, W) bool
    union: np.ndarray
    silhouette: np.ndarray  # covered by exactly one of GPU and truth
    highlight: np.ndarray


def regions(frame: Frame, truth: TruthImage) -> Regions:
    gpu = frame.face >= 0
    peak = truth.specular_peak
    highlight = (truth.covered & (truth.specular >= HIGHLIGHT_FRACTION * peak) if peak > 0
                 else np.zeros_like(truth.covered))
    return Regions(gpu & truth.covered, gpu | truth.covered, gpu ^ truth.covered, highlight)


def _largest_channel(diff: np.ndarray) -> np.ndarray:
    """Per pixel (rows: pixels, columns: channels), the channel difference of largest
    magnitude, with its sign (a tie between +e and -e reads +e)."""
    columns = [diff[:, c] for c in range(diff.shape[1])]  # elementwise beats a short-axis max
    high, low = columns[0], columns[0]
    for column in columns[1:]:
        high, low = np.maximum(high, column), np.minimum(low, column)
    return np.where(-low > high, low, high)


def signed_errors(frame: Frame, truth: TruthImage, where: np.ndarray) -> dict[str, np.ndarray]:
    """Signed per-pixel errors GPU − truth at the pixels `where` selects (1-D arrays): `float`
    (unclamped intensity, and `float_channels`), `lsb` (GL's 8-bit output against the truth
    rounded as GL rounds) and `srgb` (both sRGB-encoded, 8-bit). Outside the GPU's coverage
    the GPU side is the background its target was cleared to."""
    index = np.flatnonzero(where)  # one gather per image instead of one mask each

    def rows(image):
        return image.reshape(-1, image.shape[-1])[index]

    gpu = rows(frame.color).astype(np.float64)
    float_diff = gpu - rows(truth.color)
    lsb_diff = rows(frame.color8).astype(np.int16) - rows(truth.color8).astype(np.int16)
    srgb_diff = to_srgb8(gpu).astype(np.int16) - rows(truth.srgb8).astype(np.int16)
    return {"float": _largest_channel(float_diff), "lsb": _largest_channel(lsb_diff),
            "srgb": _largest_channel(srgb_diff), "float_channels": float_diff, "gpu": gpu}


def _summary(per_pixel: np.ndarray, mask: np.ndarray, channels: np.ndarray | None = None
             ) -> dict:
    """rms (over the channels when given, else over pixels), max and p99 of |error|."""
    if not mask.any():
        return {"rms": 0.0, "max": 0.0, "p99": 0.0}
    values = np.abs(per_pixel[mask]).astype(np.float64)
    rms_of = values if channels is None else channels[mask]
    return {"rms": float(np.sqrt(np.mean(np.square(rms_of, dtype=np.float64)))),
            "max": float(values.max()), "p99": float(np.percentile(values, PERCENTILE))}


def error_stats(frame: Frame, truth: TruthImage, budgets=BUDGETS_LSB) -> dict:
    """Every statistic the bench reports for one frame (docs/bench-schema.md, *error*)."""
    r = regions(frame, truth)
    return _stats(r, signed_errors(frame, truth, r.union), truth, budgets)


def _stats(r: Regions, e: dict[str, np.ndarray], truth: TruthImage, budgets) -> dict:
    """error_stats from the regions and the signed errors over their union."""
    both, highlight = r.both[r.union], r.highlight[r.union]
    true_peak = float(truth.color[r.highlight].max()) if highlight.any() else 0.0
    gpu_peak = float(e["gpu"][highlight].max()) if highlight.any() else 0.0
    highlight_lsb = np.abs(e["lsb"][highlight])
    highlight_count = int(highlight.sum())
    everywhere = np.ones(len(e["lsb"]), bool)
    return {
        "compared_pixels": int(both.sum()),
        "union_pixels": int(len(e["lsb"])),
        "highlight_pixels": highlight_count,
        "silhouette_pixels": int(r.silhouette.sum()),
        "silhouette_fraction": float(r.silhouette.sum() / max(int(truth.covered.sum()), 1)),
        "float": _summary(e["float"], both, e["float_channels"]),
        "lsb": _summary(e["lsb"], both),
        "union_lsb": _summary(e["lsb"], everywhere),
        "highlight_float": _summary(e["float"], highlight, e["float_channels"]),
        "highlight_lsb": _summary(e["lsb"], highlight),
        "union_srgb": _summary(e["srgb"], everywhere),
        "highlight_srgb": _summary(e["srgb"], highlight),
        "signed_lsb": {"min": float(e["lsb"].min()) if everywhere.any() else 0.0,
                       "max": float(e["lsb"].max()) if everywhere.any() else 0.0},
        "peak": {"true": true_peak, "gpu": gpu_peak,
                 "signed_lsb": (gpu_peak - true_peak) * 255.0},
        "highlight_over_budget": {
            str(b): float(np.count_nonzero(highlight_lsb > b) / highlight_count)
            if highlight_count else 0.0 for b in budgets},
    }


def _over_union(r: Regions, values: np.ndarray) -> np.ndarray:
    image = np.full(r.union.shape, np.nan)
    image[r.union] = values
    return image


def error_image(frame: Frame, truth: TruthImage) -> np.ndarray:
    """(H, W) signed 8-bit error over the union of coverages, nan elsewhere."""
    r = regions(frame, truth)
    return _over_union(r, signed_errors(frame, truth, r.union)["lsb"])


@dataclass(frozen=True)
class ErrorReport:
    """One frame against its truth: the statistics and the signed images, from one pass."""

    stats: dict  # error_stats
    lsb: np.ndarray  # (H, W) float64 signed 8-bit error over the union, nan elsewhere
    signed: np.ndarray  # (H, W) float64 signed float error (largest channel), nan elsewhere
    signed_channels: np.ndarray  # (H, W, 3) float64 per-channel float error, nan elsewhere
    regions: Regions


def error_report(frame: Frame, truth: TruthImage, budgets=BUDGETS_LSB) -> ErrorReport:
    """error_stats and the error images (error_image's, and the float error) at once."""
    r = regions(frame, truth)
    e = signed_errors(frame, truth, r.union)
    channels = np.full((*r.union.shape, e["float_channels"].shape[1]), np.nan)
    channels[r.union] = e["float_channels"]
    return ErrorReport(_stats(r, e, truth, budgets), _over_union(r, e["lsb"]),
                       _over_union(r, e["float"]), channels, r)


def highlight_row(truth: TruthImage) -> int:
    """The image row through the peak of the true specular term."""
    return int(np.unravel_index(np.argmax(truth.specular), truth.specular.shape)[0])
