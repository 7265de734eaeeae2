"""Error statistics and the perceptual units, on hand-made images with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from app.frame import Frame, to_unorm8
from app.truth.analytic import TruthImage
from app.truth.metrics import HIGHLIGHT_FRACTION, error_image, error_stats
from app.truth.perceptual import luminance, srgb_decode, srgb_encode, to_srgb8


def _truth(color, covered, specular):
    nan = np.full((*covered.shape, 3), np.nan)
    return TruthImage(color, covered, specular, nan, nan)


def _frame(color, face):
    color32 = color.astype(np.float32)
    return Frame(color=color32, depth=np.ones(face.shape, np.float32), face=face,
                 color8=to_unorm8(color32), mode="phong", engine="test")


@pytest.fixture
def known_case():
    """A 6x6 true disc of 0.5 on black, a one-pixel highlight, a GPU image with one pixel
    10 LSB too bright on the highlight, one true pixel it misses and one it adds."""
    h, w = 10, 10
    covered = np.zeros((h, w), bool)
    covered[2:8, 2:8] = True  # 36 truth pixels
    truth_color = np.where(covered[..., None], 0.5, 0.0) * np.ones(3)
    specular = np.where(covered, 0.01, 0.0)
    specular[4, 4] = 1.0  # the highlight: one pixel at the peak
    face = np.where(covered, 0, -1).astype(np.int32)
    face[2, 2] = -1  # one truth pixel the GPU misses (it shows the black background)
    face[0, 0] = 0  # one GPU pixel off the true surface
    gpu = truth_color.copy()
    gpu[0, 0] = 0.25  # what the GPU drew there
    gpu[2, 2] = 0.0
    gpu[4, 4, 1] += 10 / 255  # 10 LSB on the highlight pixel, one channel
    return _frame(gpu, face), _truth(truth_color, covered, specular)


def test_regions_and_counts(known_case):
    stats = error_stats(*known_case)
    assert stats["compared_pixels"] == 35  # both cover
    assert stats["union_pixels"] == 37  # either covers
    assert stats["silhouette_pixels"] == 2
    assert stats["highlight_pixels"] == 1  # 0.01 < HIGHLIGHT_FRACTION of the peak
    assert HIGHLIGHT_FRACTION > 0.01


def test_whole_surface_statistics_leave_the_silhouette_out(known_case):
    stats = error_stats(*known_case)
    assert stats["lsb"]["max"] == 10 and stats["highlight_lsb"]["max"] == 10
    np.testing.assert_allclose(stats["float"]["max"], 10 / 255, rtol=1e-6)
    # RMS over channels: one channel of 35 x 3 differs by 10/255
    np.testing.assert_allclose(stats["float"]["rms"], np.sqrt((10 / 255) ** 2 / 105),
                               rtol=1e-6)


def test_union_statistics_count_the_silhouette(known_case):
    stats = error_stats(*known_case)
    # the missed pixel is 0.5 too dark (128 LSB: 0.5 rounds to 128), the added one 0.25 too
    # bright (64 LSB)
    assert stats["union_lsb"]["max"] == 128
    assert stats["signed_lsb"] == {"min": -128.0, "max": 64.0}
    expected_p99 = np.percentile(np.abs(np.r_[np.zeros(34), 10, 128, 64]), 99)
    assert stats["union_lsb"]["p99"] == pytest.approx(expected_p99)
    assert stats["union_lsb"]["p99"] > stats["lsb"]["p99"]


def test_peak_over_budget_and_srgb(known_case):
    stats = error_stats(*known_case)
    np.testing.assert_allclose(stats["peak"]["true"], 0.5)
    np.testing.assert_allclose(stats["peak"]["gpu"], 0.5 + 10 / 255, rtol=1e-6)
    np.testing.assert_allclose(stats["peak"]["signed_lsb"], 10.0, rtol=1e-5)  # too bright
    assert stats["highlight_over_budget"] == {"1": 1.0, "4": 1.0, "16": 0.0}
    # sRGB: 0.5 -> 188 (0.7354·255), 0.5 + 10/255 -> 194 (0.7606·255); the missed pixel 188 -> 0
    assert to_srgb8(np.array([0.5, 0.5 + 10 / 255])).tolist() == [188, 194]
    assert stats["highlight_srgb"]["max"] == 6 and stats["union_srgb"]["max"] == 188


def test_error_image_is_signed_over_the_union(known_case):
    image = error_image(*known_case)
    assert image[4, 4] == 10 and image[2, 2] == -128 and image[0, 0] == 64
    assert np.isnan(image[9, 9]) and np.count_nonzero(np.isfinite(image)) == 37


def test_a_highlight_the_gpu_does_not_cover_counts():
    covered = np.ones((4, 4), bool)
    color = np.full((4, 4, 3), 0.4)
    specular = np.zeros((4, 4))
    specular[1, 1] = 1.0
    face = np.zeros((4, 4), np.int32)
    face[1, 1] = -1  # the GPU misses exactly the highlight pixel
    gpu = color.copy()
    gpu[1, 1] = 0.0
    stats = error_stats(_frame(gpu, face), _truth(color, covered, specular))
    assert stats["highlight_pixels"] == 1 and stats["highlight_lsb"]["max"] == 102
    assert stats["lsb"]["max"] == 0  # the whole-surface statistic never sees it


def test_srgb_codes_are_exact():
    """The fast sRGB 8-bit code equals rint(encode(x)·255) of the float64 formula; exactly at
    a step (where the formula's own last-bit rounding decides) the code steps at the
    threshold: the value above it gets the upper code, the one below the lower."""
    x = np.linspace(-0.2, 1.2, 400_001)
    exact = np.rint(srgb_encode(x) * 255).astype(np.uint8)
    assert np.array_equal(to_srgb8(x), exact)
    steps = srgb_decode((np.arange(255) + 0.5) / 255)
    codes = np.arange(255)
    assert np.array_equal(to_srgb8(np.nextafter(steps, 2)), codes + 1)
    assert np.array_equal(to_srgb8(np.nextafter(steps, -1)), codes)
    np.testing.assert_allclose(srgb_decode(srgb_encode(np.linspace(0, 1, 101))),
                               np.linspace(0, 1, 101), atol=1e-12)
    assert to_srgb8(np.array([0.0, 1.0, 0.0031308, np.nan])).tolist() == [0, 255, 10, 0]


def test_luminance_weights_sum_to_one():
    np.testing.assert_allclose(luminance(np.ones(3)), 1.0)
    np.testing.assert_allclose(luminance(np.array([0.0, 1.0, 0.0])), 0.7152)
