"""Mach bands in units that do not depend on the image resolution (docs/bench.md#mach-bands).

The eye sees a Mach band where luminance bends sharply: a lateral-inhibition (centre-surround)
response, modelled as the second derivative of a Gaussian. Here the luminance along image rows
across the surface is parameterised by the *true surface angle* θ (the angle the true normal
turns from the row's first pixel), resampled uniformly in θ and filtered with G'' of a fixed
angular width MACH_SIGMA_DEG. At a triangle edge the response measures, in
luminance per radian², both what flat shading does there (a step s gives s·max|G'|) and what
Gouraud and Phong do (a slope jump m gives m·G(0)), and it converges as the resolution grows
instead of scaling with the pixel size. The truth's own response at the same places is what
the smooth surface does; a method's *artefact* is the response of its error profile (method −
truth) at the edges. Edges whose filter support reaches the highlight are left out: there the
response measures the highlight a method misses, not a band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.frame import Frame
from app.truth.analytic import TruthImage
from app.truth.metrics import highlight_row
from app.truth.perceptual import luminance

MACH_SIGMA_DEG = 4.0  # the filter's width, in true surface angle
GRID_PER_SIGMA = 8  # resampling steps per sigma
KERNEL_SIGMAS = 4  # the kernel is truncated at ±4σ (G'(4σ) is 0.2 % of its peak)
WINDOW_SIGMAS = 1.5  # an edge's response is the largest |response| within ±1.5σ of it
MAX_PIXEL_STEP_SIGMAS = 0.5  # edges where one pixel spans more angle (near the limb) are skipped
MAX_VIEW_ANGLE_DEG = 55.0  # and edges whose support reaches surface seen more obliquely: the
# selection must depend on the geometry, not on the resolution
MARGIN_PX = 2  # pixels dropped at each end of the covered run
ROW_FRACTIONS = tuple(np.linspace(0.15, 0.85, 15))  # rows measured: fractions of the height
HIGHLIGHT_CLEARANCE = 0.01  # an edge is used only where the true specular stays below this
# fraction of its peak over the filter's support around the edge


@dataclass(frozen=True)
class AngleProfile:
    row: int
    columns: np.ndarray  # (K,) image columns of the run
    theta: np.ndarray  # (K,) true surface angle, radians, increasing
    luminance: dict  # name ("truth" or a mode) -> (K,) linear luminance
    specular: np.ndarray  # (K,) the true specular term
    view_angle: np.ndarray  # (K,) radians between the true normal and the direction to the eye
    edges: np.ndarray  # (E,) θ of the triangle edges the row crosses inside the run


def _longest_run(mask: np.ndarray) -> np.ndarray:
    padded = np.concatenate([[False], mask, [False]])
    changes = np.flatnonzero(padded[1:] != padded[:-1])
    starts, ends = changes[::2], changes[1::2]
    if not len(starts):
        return np.arange(0)
    longest = int(np.argmax(ends - starts))
    return np.arange(starts[longest], ends[longest])


def angle_profile(truth: TruthImage, frames: dict[str, Frame], row: int | None = None
                  ) -> AngleProfile:
    row = highlight_row(truth) if row is None else row
    covered = truth.covered[row] & np.logical_and.reduce([f.face[row] >= 0
                                                          for f in frames.values()])
    columns = _longest_run(covered)[MARGIN_PX:-MARGIN_PX or None]
    normals = truth.normal_view[row, columns]
    cosines = np.clip(np.einsum("ij,ij->i", normals[1:], normals[:-1]), -1.0, 1.0)
    theta = np.concatenate([[0.0], np.cumsum(np.arccos(cosines))])
    profiles = {"truth": luminance(truth.color[row, columns])}
    profiles.update({m: luminance(f.color[row, columns]) for m, f in frames.items()})
    face = next(iter(frames.values())).face[row, columns]
    k = np.flatnonzero(face[1:] != face[:-1])
    points = truth.position_view[row, columns]
    to_eye = -points / np.linalg.norm(points, axis=1, keepdims=True)
    view_angle = np.arccos(np.clip(np.einsum("ij,ij->i", normals, to_eye), -1.0, 1.0))
    return AngleProfile(row, columns, theta, profiles, truth.specular[row, columns],
                        view_angle, (theta[k] + theta[k + 1]) / 2)


def second_derivative_kernel(sigma: float, step: float) -> np.ndarray:
    """G'' of a unit-area Gaussian of width sigma, sampled every `step`, times the step (so a
    convolution approximates the integral), made to sum to zero exactly: truncated, it would
    respond to a constant level (by 2·G'(4σ)), and a constant or a linear ramp must give 0."""
    x = np.arange(-KERNEL_SIGMAS * sigma, KERNEL_SIGMAS * sigma + step / 2, step)
    gauss = np.exp(-0.5 * (x / sigma) ** 2) / (sigma * np.sqrt(2 * np.pi))
    kernel = (x ** 2 / sigma ** 4 - 1 / sigma ** 2) * gauss * step
    return kernel - kernel.mean()


def curvature_response(theta: np.ndarray, values: np.ndarray, sigma: float
                       ) -> tuple[np.ndarray, np.ndarray]:
    """(grid, response): `values` resampled uniformly in θ and filtered with G''_σ."""
    step = sigma / GRID_PER_SIGMA
    grid = np.arange(theta[0], theta[-1], step)
    resampled = np.interp(grid, theta, values)
    return grid, np.convolve(resampled, second_derivative_kernel(sigma, step), mode="same")


def usable_edges(profile: AngleProfile, sigma: float, specular_peak: float) -> np.ndarray:
    """Edges whose filter support lies inside the run, faces the eye within
    MAX_VIEW_ANGLE_DEG, is sampled finely (no pixel spans more than σ/2 of angle there) and
    stays clear of the highlight. A row that runs along an edge crosses it several times:
    crossings closer than the window count once."""
    theta = profile.theta
    if len(theta) < 2:
        return np.zeros(0)
    support = (WINDOW_SIGMAS + KERNEL_SIGMAS) * sigma
    pixel_step = np.concatenate([np.diff(theta), [0.0]])
    keep = []
    for e in profile.edges:
        if keep and e - keep[-1] < 2 * WINDOW_SIGMAS * sigma:
            continue
        near = np.abs(theta - e) <= support
        if (e - theta[0] >= support and theta[-1] - e >= support
                and pixel_step[near].max() <= MAX_PIXEL_STEP_SIGMAS * sigma
                and profile.view_angle[near].max() <= np.radians(MAX_VIEW_ANGLE_DEG)
                and profile.specular[near].max() <= HIGHLIGHT_CLEARANCE * specular_peak):
            keep.append(e)
    return np.array(keep)


def measured_rows(truth: TruthImage) -> list[int]:
    rows = np.flatnonzero(truth.covered.any(axis=1))
    top, bottom = int(rows.min()), int(rows.max())
    return sorted({round(top + f * (bottom - top)) for f in ROW_FRACTIONS})


def _edge_maxima(grid, response, edges, sigma) -> np.ndarray:
    window = WINDOW_SIGMAS * sigma
    return np.array([np.abs(response[np.abs(grid - e) <= window]).max() for e in edges])


def mach_band_stats(truth: TruthImage, frames: dict[str, Frame], sigma_deg=MACH_SIGMA_DEG
                    ) -> dict:
    """Over the usable edges of several rows, per method and for the truth: the largest and
    median edge response (luminance/rad²); per method, the same of the artefact (the response
    of method − truth)."""
    sigma = np.radians(sigma_deg)
    names = ["truth", *frames]
    response = {name: [] for name in names}
    artefact = {name: [] for name in frames}
    crossings = 0
    steps = []
    for row in measured_rows(truth):
        profile = angle_profile(truth, frames, row)
        if len(profile.theta) < 2:
            continue
        crossings += len(profile.edges)
        steps.append(np.diff(profile.theta))
        edges = usable_edges(profile, sigma, truth.specular_peak)
        truth_lum = profile.luminance["truth"]
        for name, lum in profile.luminance.items():
            grid, filtered = curvature_response(profile.theta, lum, sigma)
            response[name].extend(_edge_maxima(grid, filtered, edges, sigma))
            if name != "truth":
                _, filtered = curvature_response(profile.theta, lum - truth_lum, sigma)
                artefact[name].extend(_edge_maxima(grid, filtered, edges, sigma))

    def summary(values):
        values = np.asarray(values)
        return ({"max": float(values.max()), "median": float(np.median(values))}
                if len(values) else {"max": 0.0, "median": 0.0})

    step = float(np.median(np.concatenate(steps))) if steps else 0.0
    return {"rows": measured_rows(truth), "sigma_deg": float(sigma_deg),
            "edge_crossings": int(crossings), "edges_used": len(response["truth"]),
            "pixels_per_sigma": float(sigma / step) if step > 0 else 0.0,
            "response": {name: summary(v) for name, v in response.items()},
            "artefact": {name: summary(v) for name, v in artefact.items()}}
