"""Popping: the object turned through small steps about one of its symmetry axes (so the true
image stays the same), and how much each method's highlight peak moves and flickers from frame
to frame (docs/bench.md#temporal). Gouraud's peak sits on whichever vertex is nearest the true
peak, so it jumps as vertices pass under it; Phong's follows the true peak."""

from __future__ import annotations

import numpy as np

PEAK_REGION = 0.5  # a highlight: the connected pixels at >= this fraction of its peak value


def highlight_peak(specular_image: np.ndarray, covered: np.ndarray, near=None
                   ) -> tuple[float, tuple[float, float]]:
    """(peak value, (row, column) of the value-weighted centroid) of one highlight of a
    specular-only image (H, W, 3): the connected region within PEAK_REGION of its own peak
    that comes nearest the pixel `near` (the true peak), else the brightest. A surface can
    have several highlights of nearly equal height (the torus has one on each side of the
    tube); following the brightest would jump between them."""
    from scipy import ndimage

    value = np.where(covered, specular_image.max(axis=2), 0.0).astype(np.float64)
    peak = float(value.max())
    if peak <= 0:
        return 0.0, (np.nan, np.nan)
    labels, count = ndimage.label(value >= PEAK_REGION * peak)
    if near is None:
        chosen = labels[np.unravel_index(np.argmax(value), value.shape)]
    else:
        rows, cols = np.nonzero(labels)
        distance = np.hypot(rows - near[0], cols - near[1])
        chosen = labels[rows[np.argmin(distance)], cols[np.argmin(distance)]]
    region = labels == chosen
    weights = np.where(region, value, 0.0)
    rows, cols = np.indices(value.shape)
    total = weights.sum()
    return (float(value[region].max()),
            (float((rows * weights).sum() / total), float((cols * weights).sum() / total)))


def track_stats(peaks: list[float], positions: list[tuple[float, float]],
                true_position=None) -> dict:
    """Frame-to-frame statistics of a sequence: the spread of the peak value (LSB), the RMS
    and largest step of the value (LSB) and of the position (pixels); and, given the true
    peak's position, the RMS distance from it."""
    values = np.asarray(peaks) * 255.0
    where = np.asarray(positions)
    off = (np.linalg.norm(where - np.asarray(true_position), axis=1)
           if true_position is not None else np.zeros(len(where)))
    value_steps = np.diff(values)
    moves = np.linalg.norm(np.diff(where, axis=0), axis=1)
    return {"frames": len(values), "peak_mean_lsb": float(values.mean()),
            "peak_std_lsb": float(values.std()),
            "peak_step_rms_lsb": float(np.sqrt(np.mean(value_steps ** 2))),
            "peak_step_max_lsb": float(np.abs(value_steps).max()),
            "position_std_px": float(np.sqrt(where.var(axis=0).sum())),
            "position_step_rms_px": float(np.sqrt(np.mean(moves ** 2))),
            "position_step_max_px": float(moves.max()),
            "distance_from_true_rms_px": float(np.sqrt(np.mean(off ** 2)))}


def spin_angles(steps: int, edge_length: float, radius: float = 1.0) -> np.ndarray:
    """`steps` angles (degrees) spanning two mean edge lengths at `radius` from the axis:
    every vertex near the highlight passes under it about twice."""
    span = np.degrees(2.0 * edge_length / radius)
    return np.linspace(0.0, span, steps)
