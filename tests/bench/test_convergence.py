"""Measured convergence orders against theory, and the Gouraud crossover prediction."""

from __future__ import annotations

import numpy as np
import pytest

from app.bench.cases import ELLIPSOID, SPHERE
from app.bench.convergence import (
    convergence,
    crossover_angle,
    gouraud_regime,
    local_orders,
    mean_edge_length,
)
from app.prepared import prepare_scene
from app.shading import CLASSIC
from app.truth.analytic import cast, with_exact_normals
from app.truth.metrics import error_stats
from app.uniforms import frame_uniforms

SIZE = (256, 256)
LEVELS = (3, 4, 5, 6)
FLAT, PHONG = CLASSIC[0], CLASSIC[-1]  # the constant and the per-pixel method
# Bands: flat's error is the facet's constant against a varying truth, O(h); Phong's is the
# interpolated normal's, O(h²). The measured orders (256², levels 3-6, exact normals) were
# 0.9-1.0 and 1.9-2.0; the bands leave room for the pixel sampling of the finest levels.
FLAT_BAND = (0.8, 1.2)
PHONG_BAND = (1.75, 2.25)


@pytest.fixture(scope="module")
def sphere_sweep(bench_engine):
    records, truth = [], None
    for level in LEVELS:
        prepared = with_exact_normals(prepare_scene(SPHERE.scene(level, SIZE)))
        uniforms = frame_uniforms(prepared)
        truth = truth or cast(prepared, uniforms)
        for mode in (FLAT, PHONG):
            records.append({"surface": "sphere", "normals": "exact", "mode": mode,
                            "placement": "key", "shininess": 64.0, "size": list(SIZE),
                            "parameter": {"subdivisions": level},
                            "edge_length": mean_edge_length(prepared.objects[0]),
                            "error": error_stats(bench_engine.render(prepared, uniforms, mode),
                                                 truth)})
    return convergence(records, size=SIZE, placement="key", shininess=64.0)


def _order(items, mode, metric):
    return next(c for c in items if c["mode"] == mode and c["metric"] == metric)["order"]


def test_flat_converges_at_first_order(sphere_sweep):
    order = _order(sphere_sweep, FLAT, "surface_rms")
    assert FLAT_BAND[0] < order < FLAT_BAND[1], order


@pytest.mark.parametrize("metric", ["surface_rms", "highlight_rms"])
def test_phong_with_exact_normals_converges_at_second_order(sphere_sweep, metric):
    order = _order(sphere_sweep, PHONG, metric)
    assert PHONG_BAND[0] < order < PHONG_BAND[1], order


def test_edge_length_follows_the_model_matrix():
    sphere = prepare_scene(SPHERE.scene(2, (8, 8)))
    ellipsoid = prepare_scene(ELLIPSOID.scene(2, (8, 8)))
    h_sphere = mean_edge_length(sphere.objects[0])
    assert 0.2 < h_sphere < 0.3  # the icosahedron's 1.05 halved twice, pushed out to the sphere
    assert mean_edge_length(ellipsoid.objects[0]) > 1.02 * h_sphere  # stretched by (1.3, 0.8, 1)


def test_local_orders_and_the_crossover():
    h = [1.0, 0.5, 0.25]
    assert local_orders(h, [1.0, 0.25, 0.0625]) == pytest.approx([2.0, 2.0])
    assert local_orders(h, [1.0, 0.0, 1.0]) == [None, None]
    assert crossover_angle(64.0) == pytest.approx(np.sqrt(2 / 64))
    # Synthetic Gouraud errors: flat (missing the lobe) until h < √(2/α), then O(h²).
    alpha, limit = 64.0, crossover_angle(64.0)
    h = [1.05 / 2 ** k for k in range(7)]
    errors = [0.1 if x > limit else 0.1 * (x / limit) ** 2 for x in h]
    records = [{"surface": "sphere", "mode": "g", "normals": "exact", "placement": "key",
                "shininess": alpha, "size": [8, 8], "parameter": {"subdivisions": k},
                "edge_length": x, "error": {"highlight_float": {"rms": e}}}
               for k, (x, e) in enumerate(zip(h, errors, strict=True))]
    (item,) = gouraud_regime(records, [], surface="sphere", size=(8, 8), placement="key",
                             gouraud="g")
    assert item["predicted"] == 3  # 1.05/8 = 0.131 < 0.177
    assert item["measured"] == 4  # the first level after which every local order is 2
