"""The signed error heat map: GPU − truth in 8-bit LSB on a diverging colour scale, with its
colour bar and a caption (which method, against which truth) drawn into the image
(docs/error-view.md#heat-map).

The scale is fixed, not fitted to the image: symmetric-logarithmic over the whole 8-bit
range (±1 LSB is already visible, ±255 saturates), so two panels, two frames or two files
compare colour for colour. The error view, `shadelab render --error-map` and app.show all
draw through `heat_map`, so they are equal pixel for pixel for equal errors.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import numpy as np

FULL_SCALE_LSB = 255  # the colour scale's ends: the largest 8-bit error there is
COLORMAP = "RdBu_r"  # diverging: blue too dark, white right, red too bright
OUTSIDE = (40, 40, 44)  # pixels neither the GPU nor the truth covers
# the colour bar's ticks, most wanted first: each is drawn where it clears those before it
TICKS_LSB = (255, -255, 0, 16, -16, 1, -1, 64, -64, 4, -4)
TICK_SPACING = 1.15  # font sizes between two ticks' labels
BAR_MIN_IMAGE = (128, 96)  # no colour bar on images smaller than this (width, height)
BAR_BACKING = (24, 24, 28)
BAR_TITLE = "LSB (8-bit)"  # the unit of the scale: one step of an 8-bit channel
TEXT = (235, 235, 235)
PAD = 3


def scale_position(lsb) -> np.ndarray:
    """Where a signed LSB error sits on the colour scale, in [-1, 1]: sign·log2(1+|e|)/8."""
    lsb = np.asarray(lsb, np.float64)
    return np.sign(lsb) * np.log2(1.0 + np.minimum(np.abs(lsb), FULL_SCALE_LSB)) / np.log2(
        1.0 + FULL_SCALE_LSB)


@cache
def _lookup() -> np.ndarray:
    """(2·FULL_SCALE_LSB + 1, 3) uint8: the colour of every integer error -255..255."""
    from matplotlib import colormaps

    errors = np.arange(-FULL_SCALE_LSB, FULL_SCALE_LSB + 1)
    rgb = colormaps[COLORMAP](0.5 + 0.5 * scale_position(errors))[:, :3]
    return np.rint(rgb * 255).astype(np.uint8)


def colored(lsb: np.ndarray) -> np.ndarray:
    """(H, W) signed LSB errors (nan: not covered) -> (H, W, 3) uint8, no colour bar."""
    lsb = np.asarray(lsb, np.float64)
    covered = np.isfinite(lsb)
    index = np.clip(np.rint(np.where(covered, lsb, 0.0)), -FULL_SCALE_LSB, FULL_SCALE_LSB)
    rgb = _lookup()[index.astype(np.int64) + FULL_SCALE_LSB]
    rgb[~covered] = OUTSIDE
    return rgb


def heat_map(lsb: np.ndarray, caption: Sequence[str] = ()) -> np.ndarray:
    """The heat map of (H, W) signed LSB errors where the image is at least BAR_MIN_IMAGE:
    its colour bar at the bottom left (the viewer's HUD sits top left, its panel at the
    right) and `caption` (what is measured, against which truth) above the bar, or at the
    top right where there is no room above it."""
    rgb = colored(lsb)
    height, width = lsb.shape
    if width < BAR_MIN_IMAGE[0] or height < BAR_MIN_IMAGE[1]:
        return rgb
    from PIL import Image, ImageDraw

    from app.outputs import label_font

    font_size = int(np.clip(min(height // 24, width // 14), 8, 14))
    image = Image.fromarray(rgb, "RGB")
    draw = ImageDraw.Draw(image)
    font = label_font(font_size)
    bar_top = _draw_bar(image, draw, font, font_size)
    _draw_caption(draw, font, font_size, width, bar_top, caption)
    return np.asarray(image)


def _draw_bar(image, draw, font, font_size: int) -> int:
    """The colour bar in its box at the bottom left; the box's top row."""
    from PIL import Image

    width, height = image.size
    bar_w = max(5, font_size // 2 + 2)
    bar_h = int(height * 0.5)
    ticks = bar_ticks(bar_h, font_size)
    label_w = max(int(np.ceil(draw.textlength(_tick_text(t), font=font))) for t in ticks)
    box_w = max(PAD + bar_w + PAD + label_w, int(np.ceil(draw.textlength(BAR_TITLE, font=font))))
    box_w += PAD
    box_h = bar_h + 3 * font_size + 2 * PAD
    x0, y0 = PAD, height - box_h - PAD
    draw.rectangle((x0, y0, x0 + box_w - 1, y0 + box_h - 1), fill=BAR_BACKING)
    draw.text((x0 + PAD, y0 + PAD), BAR_TITLE, fill=TEXT, font=font)
    top = y0 + PAD + 2 * font_size
    bar_x = x0 + PAD
    # top row of the bar: +255 (too bright), bottom row: -255
    fraction = np.linspace(1.0, -1.0, bar_h)  # even steps of the (logarithmic) scale
    errors = np.sign(fraction) * (np.power(1.0 + FULL_SCALE_LSB, np.abs(fraction)) - 1.0)
    strip = colored(np.repeat(errors[:, None], bar_w, axis=1))
    image.paste(Image.fromarray(strip, "RGB"), (bar_x, top))
    for tick in ticks:
        y = top + tick_row(tick, bar_h)
        draw.line((bar_x + bar_w, y, bar_x + bar_w + 2, y), fill=TEXT)
        draw.text((bar_x + bar_w + PAD, y), _tick_text(tick), fill=TEXT, font=font,
                  anchor="lm")
    return y0


def tick_row(lsb: int, bar_h: int) -> int:
    return round((1.0 - scale_position(lsb)) / 2.0 * (bar_h - 1))


def bar_ticks(bar_h: int, font_size: int) -> list[int]:
    """The ticks whose labels do not overlap on a bar `bar_h` rows tall, top to bottom."""
    rows: dict[int, int] = {}
    for tick in TICKS_LSB:
        row = tick_row(tick, bar_h)
        if all(abs(row - other) >= TICK_SPACING * font_size for other in rows.values()):
            rows[tick] = row
    return sorted(rows, reverse=True)


def _draw_caption(draw, font, font_size: int, width: int, bar_top: int,
                  caption: Sequence[str]) -> None:
    """The caption's lines, each wrapped to the image's width: left-aligned just above the
    colour bar's box, or right-aligned at the top where they do not fit above it."""
    from app.outputs import drawable

    lines = [row for line in map(drawable, caption)
             for row in _wrapped(draw, font, line, width - 4 * PAD)]
    if not lines:
        return
    step = font_size + 3
    text_w = max(int(np.ceil(draw.textlength(line, font=font))) for line in lines)
    box_w, box_h = text_w + 2 * PAD, step * len(lines) + 2 * PAD - 3
    x0, y0 = PAD, bar_top - PAD - box_h
    if y0 < PAD:
        x0, y0 = max(0, width - PAD - box_w), PAD
    draw.rectangle((x0, y0, x0 + box_w - 1, y0 + box_h - 1), fill=BAR_BACKING)
    for row, line in enumerate(lines):
        draw.text((x0 + PAD, y0 + PAD + row * step), line, fill=TEXT, font=font)


def _wrapped(draw, font, text: str, room: float) -> list[str]:
    """Words of `text` in lines no wider than `room` (a longer word keeps its own line)."""
    lines: list[str] = []
    for word in text.split():
        joined = f"{lines[-1]} {word}" if lines else word
        if lines and draw.textlength(joined, font=font) <= room:
            lines[-1] = joined
        else:
            lines.append(word)
    return lines


def _tick_text(lsb: int) -> str:
    return f"{lsb:+d}" if lsb else "0"
