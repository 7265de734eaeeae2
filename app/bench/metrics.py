"""Error of a rendered Frame against the ground truth, in float intensity and 8-bit LSB.

Compared over the pixels both cover (the truth's ray hits the surface and the GPU drew a
triangle there); pixels covered by only one of them count as silhouette disagreement.
A pixel's error is its largest channel error. The highlight region is where the true
specular term reaches HIGHLIGHT_FRACTION of its peak over the image.
"""

from __future__ import annotations

import numpy as np

from app.bench.truth import TruthImage
from app.frame import Frame, to_unorm8

HIGHLIGHT_FRACTION = 0.1  # highlight region: true specular >= this fraction of its peak
PERCENTILE = 99.0


def pixel_errors(frame: Frame, truth: TruthImage) -> dict[str, np.ndarray]:
    """Per-pixel float and 8-bit errors (max over channels), and the masks they live on."""
    gpu_covered = frame.face >= 0
    both = gpu_covered & truth.covered
    diff_float = np.abs(frame.color.astype(np.float64) - truth.color)
    diff8 = np.abs(frame.color8.astype(np.int16) - to_unorm8(truth.color).astype(np.int16))
    peak = float(truth.specular[truth.covered].max()) if truth.covered.any() else 0.0
    highlight = both & (truth.specular >= HIGHLIGHT_FRACTION * peak) if peak > 0 else \
        np.zeros_like(both)
    return {"both": both, "silhouette": gpu_covered ^ truth.covered, "highlight": highlight,
            "float": diff_float.max(axis=2), "lsb": diff8.max(axis=2).astype(np.float64),
            "float_channels": diff_float, "lsb_channels": diff8.astype(np.float64)}


def _summary(per_pixel: np.ndarray, channels: np.ndarray, mask: np.ndarray) -> dict:
    if not mask.any():
        return {"rms": 0.0, "max": 0.0, "p99": 0.0}
    return {"rms": float(np.sqrt(np.mean(channels[mask] ** 2))),
            "max": float(per_pixel[mask].max()),
            "p99": float(np.percentile(per_pixel[mask], PERCENTILE))}


def error_stats(frame: Frame, truth: TruthImage) -> dict:
    """RMS (over channels), max and 99th percentile (of per-pixel max-channel error) over the
    pixels both cover, and over the highlight region; float and 8-bit; silhouette counts."""
    e = pixel_errors(frame, truth)
    both, highlight = e["both"], e["highlight"]
    stats = {
        "compared_pixels": int(both.sum()),
        "highlight_pixels": int(highlight.sum()),
        "silhouette_pixels": int(e["silhouette"].sum()),
        "silhouette_fraction": float(e["silhouette"].sum() / max(int(truth.covered.sum()), 1)),
    }
    for unit in ("float", "lsb"):
        stats[unit] = _summary(e[unit], e[f"{unit}_channels"], both)
        stats[f"highlight_{unit}"] = _summary(e[unit], e[f"{unit}_channels"], highlight)
    return stats


def error_image(frame: Frame, truth: TruthImage) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) 8-bit error, nan outside the compared pixels; and the silhouette mask."""
    e = pixel_errors(frame, truth)
    return np.where(e["both"], e["lsb"], np.nan), e["silhouette"]


def highlight_row(truth: TruthImage) -> int:
    """The image row through the peak of the true specular term."""
    return int(np.unravel_index(np.argmax(truth.specular), truth.specular.shape)[0])


def scanline(color: np.ndarray, covered: np.ndarray, row: int) -> np.ndarray:
    """Channel-mean intensity along a row, nan off the surface."""
    return np.where(covered[row], color[row].astype(np.float64).mean(axis=1), np.nan)


MACH_MARGIN = 2  # columns kept clear of the silhouette: the limb's fall-off is not a band


def edge_crossings(face_row: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """k where the row passes from one triangle (column k) to another (column k + 1)."""
    k = np.flatnonzero((face_row[1:] != face_row[:-1]) & (face_row[1:] >= 0)
                       & (face_row[:-1] >= 0))
    return k[keep[k]]


def mach_band_stats(truth: TruthImage, frames: dict[str, Frame], faces: int) -> dict:
    """Where the highlight row crosses a triangle edge (at least MACH_MARGIN pixels inside
    every profile's silhouette): the jump of intensity across the edge, |p[k+1] - p[k]|, and
    the jump of its slope, |(p[k+2] - p[k+1]) - (p[k] - p[k-1])|, for each method and for
    the truth at the same columns (what a smooth surface does there)."""
    row = highlight_row(truth)
    profiles = {"truth": scanline(truth.color, truth.covered, row)}
    profiles.update({mode: scanline(f.color, f.face >= 0, row) for mode, f in frames.items()})
    finite = np.logical_and.reduce([np.isfinite(p) for p in profiles.values()])
    width = 2 * MACH_MARGIN + 1
    interior = np.convolve(finite.astype(int), np.ones(width, int), mode="same") == width
    any_frame = next(iter(frames.values()))
    k = edge_crossings(any_frame.face[row], interior[:-1] & interior[1:])

    def largest(values):
        return float(np.abs(values).max()) if values.size else 0.0

    return {"faces": faces, "row": row, "edge_crossings": int(k.size),
            "max_step": {name: largest(p[k + 1] - p[k]) for name, p in profiles.items()},
            "max_slope_jump": {name: largest((p[k + 2] - p[k + 1]) - (p[k] - p[k - 1]))
                               for name, p in profiles.items()}}
