"""The heat map's fixed, signed colour scale and its colour bar."""

from __future__ import annotations

import numpy as np

from app.heatmap import BAR_MIN_IMAGE, FULL_SCALE_LSB, OUTSIDE, colored, heat_map, scale_position


def test_the_scale_is_symmetric_logarithmic_over_the_8_bit_range():
    assert scale_position(0) == 0
    assert scale_position(FULL_SCALE_LSB) == 1 and scale_position(-FULL_SCALE_LSB) == -1
    assert scale_position(1000) == 1  # beyond 255 saturates
    steps = scale_position(np.array([1, 3, 15, 255]))  # log2(1 + e) = 1, 2, 4, 8
    assert np.allclose(steps, [1 / 8, 2 / 8, 4 / 8, 1])


def test_signs_are_red_too_bright_and_blue_too_dark_and_zero_is_neutral():
    rgb = colored(np.array([[-255.0, -1.0, 0.0, 1.0, 255.0, np.nan]])).astype(int)[0]
    dark, minus_one, zero, plus_one, bright, outside = rgb
    assert bright[0] > bright[2] and dark[2] > dark[0]  # red / blue
    assert plus_one[0] > plus_one[2] and minus_one[2] > minus_one[0]  # one LSB shows its sign
    assert np.ptp(zero) <= 2 and zero.min() > 230  # near white
    assert tuple(outside) == OUTSIDE


def test_the_colour_bar_is_drawn_only_where_it_fits():
    small = np.zeros((BAR_MIN_IMAGE[1] - 1, BAR_MIN_IMAGE[0]))
    assert np.array_equal(heat_map(small), colored(small))
    large = np.zeros((BAR_MIN_IMAGE[1], 2 * BAR_MIN_IMAGE[0]))
    image = heat_map(large)
    assert image.shape == (*large.shape, 3)
    changed = np.any(image != colored(large), axis=2)
    columns = np.flatnonzero(changed.any(axis=0))
    assert columns.min() > large.shape[1] * 0.6  # at the right edge, the rest untouched
    bar = image[:, columns.min():columns.max() + 1]
    assert (bar[..., 0].astype(int) - bar[..., 2] > 100).any()  # its red end
    assert (bar[..., 2].astype(int) - bar[..., 0] > 100).any()  # and its blue end
