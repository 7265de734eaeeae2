"""Popping: turning a coarse sphere under a fixed light moves Gouraud's highlight, not
Phong's; the true image does not change."""

from __future__ import annotations

import numpy as np
import pytest

from app.bench.cases import SPHERE, TORUS
from app.bench.convergence import mean_edge_length
from app.bench.temporal import highlight_peak, spin_angles, track_stats
from app.prepared import prepare_scene
from app.shading import CLASSIC
from app.truth.analytic import cast
from app.uniforms import frame_uniforms

SIZE = (128, 128)
GOURAUD, PHONG = CLASSIC[1], CLASSIC[2]


@pytest.fixture(scope="module")
def tracks(bench_engine):
    level = 2  # 320 faces: edges span ~15°, several times the highlight's width
    angles = spin_angles(24, mean_edge_length(prepare_scene(SPHERE.scene(level, SIZE))
                                              .objects[0]))
    out = {mode: ([], []) for mode in (GOURAUD, PHONG)}
    still = prepare_scene(SPHERE.scene(level, SIZE))
    truth = cast(still, frame_uniforms(still))
    true_peak = np.unravel_index(np.argmax(truth.specular), truth.specular.shape)
    for angle in angles:
        prepared = prepare_scene(SPHERE.scene(level, SIZE, spin_deg=float(angle)))
        uniforms = frame_uniforms(prepared, term_view="specular")
        for mode in out:
            frame = bench_engine.render(prepared, uniforms, mode)
            peak, where = highlight_peak(frame.color, frame.face >= 0, near=true_peak)
            out[mode][0].append(peak)
            out[mode][1].append(where)
    return {mode: track_stats(*track, true_position=true_peak) for mode, track in out.items()}


def test_gouraud_pops_more_than_phong_at_a_coarse_tessellation(tracks):
    gouraud, phong = tracks[GOURAUD], tracks[PHONG]
    assert gouraud["frames"] == phong["frames"] == 24
    assert gouraud["peak_std_lsb"] > 5 * max(phong["peak_std_lsb"], 0.2), (gouraud, phong)
    assert gouraud["position_step_rms_px"] > 5 * max(phong["position_step_rms_px"], 0.05)
    assert phong["distance_from_true_rms_px"] < 1.0 < gouraud["distance_from_true_rms_px"]


@pytest.mark.parametrize("surface", [SPHERE, TORUS], ids=lambda s: s.name)
def test_the_true_image_does_not_change_as_the_object_turns(surface):
    images = []
    for angle in (0.0, 7.5):
        prepared = prepare_scene(surface.scene(surface.values[2], (40, 40), spin_deg=angle))
        images.append(cast(prepared, frame_uniforms(prepared)))
    assert np.array_equal(images[0].covered, images[1].covered)
    np.testing.assert_allclose(images[0].color, images[1].color, atol=1e-9)


def test_track_statistics_on_a_known_sequence():
    stats = track_stats([0.5, 0.5, 0.6, 0.5], [(10, 10), (10, 10), (13, 14), (10, 10)],
                        true_position=(10, 10))
    assert stats["distance_from_true_rms_px"] == pytest.approx(np.sqrt(25 / 4))
    assert stats["peak_step_max_lsb"] == pytest.approx(0.1 * 255)
    assert stats["position_step_max_px"] == pytest.approx(5.0)
    assert stats["position_step_rms_px"] == pytest.approx(np.sqrt((0 + 25 + 25) / 3))
    image = np.zeros((5, 5, 3))
    image[1, 3] = 1.0
    image[1, 2] = 0.6
    image[4, 0] = 0.9  # a second highlight, not connected to the first
    peak, (row, col) = highlight_peak(image, np.ones((5, 5), bool))
    assert peak == 1.0 and row == 1.0 and col == pytest.approx((3 * 1.0 + 2 * 0.6) / 1.6)
    peak, where = highlight_peak(image, np.ones((5, 5), bool), near=(4, 1))
    assert peak == 0.9 and where == (4.0, 0.0)  # the highlight nearest the given pixel
