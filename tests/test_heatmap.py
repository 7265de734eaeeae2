"""The heat map's fixed, signed colour scale and its colour bar."""

from __future__ import annotations

import numpy as np

from app.heatmap import (
    BAR_MIN_IMAGE,
    FULL_SCALE_LSB,
    OUTSIDE,
    TICK_SPACING,
    TICKS_LSB,
    bar_ticks,
    colored,
    heat_map,
    scale_position,
    tick_row,
)
from app.outputs import drawable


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


def changed_box(image, plain) -> tuple[slice, slice]:
    changed = np.any(image != plain, axis=2)
    rows, columns = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    return slice(rows.min(), rows.max() + 1), slice(columns.min(), columns.max() + 1)


def test_the_colour_bar_is_drawn_only_where_it_fits_at_the_bottom_left():
    small = np.zeros((BAR_MIN_IMAGE[1] - 1, BAR_MIN_IMAGE[0]))
    assert np.array_equal(heat_map(small, ("Flat − truth",)), colored(small))
    assert not np.array_equal(heat_map(np.zeros(BAR_MIN_IMAGE[::-1])),
                              colored(np.zeros(BAR_MIN_IMAGE[::-1])))
    large = np.zeros((256, 384))  # a window's aspect
    image = heat_map(large)
    assert image.shape == (*large.shape, 3)
    rows, columns = changed_box(image, colored(large))
    # clear of the viewer's HUD (top left) and panel (right): the rest untouched
    assert columns.stop < large.shape[1] * 0.4 and rows.start > large.shape[0] * 0.25
    bar = image[rows, columns]
    assert (bar[..., 0].astype(int) - bar[..., 2] > 100).any()  # its red end
    assert (bar[..., 2].astype(int) - bar[..., 0] > 100).any()  # and its blue end


def test_the_caption_sits_above_the_bar_or_where_there_is_room_wrapped_to_the_width():
    errors = np.zeros((256, 160))
    plain = heat_map(errors)
    bar_rows, bar_columns = changed_box(plain, colored(errors))
    one = heat_map(errors, ("Phong − truth",))
    line, columns = changed_box(one, plain)
    assert line.stop < bar_rows.start and columns.start < 10  # just above the bar, left
    label = "truth: Phong on a 4× finer mesh (12 faces Loop-subdivided to 48; not exact)"
    wrapped = heat_map(errors, ("Phong − truth", label))
    rows, columns = changed_box(wrapped, plain)
    # the long label takes more lines than its own two, none past the edge nor on the bar
    assert rows.stop - rows.start > 2.5 * (line.stop - line.start) and columns.stop <= 160
    assert rows.stop < bar_rows.start
    low = np.zeros((BAR_MIN_IMAGE[1], 2 * BAR_MIN_IMAGE[0]))  # no room above its bar
    plain = heat_map(low)
    bar_rows, bar_columns = changed_box(plain, colored(low))
    rows, columns = changed_box(heat_map(low, ("Phong − truth",)), plain)
    assert rows.start < bar_rows.start and columns.start > bar_columns.stop  # top right


def test_tick_labels_never_overlap_and_the_ends_are_always_there():
    for bar_h, font_size in [(48, 8), (64, 8), (128, 10), (300, 14), (600, 14)]:
        ticks = bar_ticks(bar_h, font_size)
        assert ticks[0] == FULL_SCALE_LSB and ticks[-1] == -FULL_SCALE_LSB
        rows = [tick_row(t, bar_h) for t in ticks]
        assert (np.diff(rows) >= TICK_SPACING * font_size).all()
    assert sorted(bar_ticks(600, 8)) == sorted(TICKS_LSB)  # a tall bar has them all


def test_labels_are_drawn_in_glyphs_the_font_has():
    assert drawable("4× finer, 12 → 48, GPU − truth · x") == "4x finer, 12 -> 48, GPU - truth | x"
