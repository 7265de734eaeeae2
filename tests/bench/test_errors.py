"""The GPU's methods against the ground truth on the bench's sphere scene:
the ordering of their highlight error and the measured convergence of Phong shading."""

from __future__ import annotations

import numpy as np
import pytest

from app.shading import CLASSIC
from app.truth.analytic import cast
from app.truth.metrics import error_stats
from app.uniforms import frame_uniforms
from tests.bench.scenes import sphere_scene

SIZE = (160, 160)
LEVELS = (1, 2, 3, 4, 5)


@pytest.fixture(scope="module")
def highlight_rms(bench_engine):
    """Highlight-region RMS float error per (subdivisions, mode), GL against the truth."""
    table, truth = {}, None
    for level in LEVELS:
        prepared = sphere_scene(level, SIZE)
        uniforms = frame_uniforms(prepared)
        truth = truth or cast(prepared, uniforms)  # independent of the tessellation
        for mode in CLASSIC:
            stats = error_stats(bench_engine.render(prepared, uniforms, mode), truth)
            assert stats["highlight_pixels"] > 50  # the region is there to be measured
            table[level, mode] = stats["highlight_float"]["rms"]
    return table


@pytest.mark.parametrize("level", [3, 4, 5])
def test_highlight_error_flat_above_gouraud_above_phong(highlight_rms, level):
    # From 1,280 faces up; at 20-320 faces a vertex near the peak can smear Gouraud's
    # highlight over a wider area than flat's one-colour facets err (the report shows it).
    flat, gouraud, phong = (highlight_rms[level, m] for m in CLASSIC)
    assert flat > gouraud > phong, (flat, gouraud, phong)


def test_phong_error_falls_with_tessellation(highlight_rms):
    """Each subdivision halves the edge length h. Interpolated normals err by O(h²), so the
    error should fall ~4x per level; require > 2x (what an O(h) method would give) at every
    step, measured, not assumed."""
    phong = [highlight_rms[level, "phong"] for level in LEVELS]
    ratios = np.array(phong[:-1]) / np.array(phong[1:])
    assert np.all(ratios > 2.0), ratios


def test_errors_are_compared_only_where_both_cover(bench_engine):
    prepared = sphere_scene(0, SIZE)  # 20 faces: the mesh is well inside the true sphere
    uniforms = frame_uniforms(prepared)
    truth = cast(prepared, uniforms)
    frame = bench_engine.render(prepared, uniforms, "phong")
    stats = error_stats(frame, truth)
    covered = frame.face >= 0
    assert stats["compared_pixels"] == int((covered & truth.covered).sum())
    assert stats["silhouette_pixels"] == int((covered ^ truth.covered).sum()) > 0
