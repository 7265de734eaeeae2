"""The signed error heat map: GPU − truth in 8-bit LSB on a diverging colour scale, with its
colour bar drawn into the image (docs/error-view.md#heat-map).

The scale is fixed, not fitted to the image: symmetric-logarithmic over the whole 8-bit
range (±1 LSB is already visible, ±255 saturates), so two panels, two frames or two files
compare colour for colour. The error view, `shadelab render --error-map` and app.show all
draw through `heat_map`, so they are equal pixel for pixel for equal errors.
"""

from __future__ import annotations

from functools import cache

import numpy as np

FULL_SCALE_LSB = 255  # the colour scale's ends: the largest 8-bit error there is
COLORMAP = "RdBu_r"  # diverging: blue too dark, white right, red too bright
OUTSIDE = (40, 40, 44)  # pixels neither the GPU nor the truth covers
TICKS_LSB = (255, 64, 16, 4, 1, 0, -1, -4, -16, -64, -255)
FEW_TICKS_LSB = (255, 16, 1, 0, -1, -16, -255)  # where the bar is too short for all
BAR_MIN_IMAGE = (128, 96)  # no colour bar on images smaller than this (width, height)
BAR_BACKING = (24, 24, 28)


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


def heat_map(lsb: np.ndarray) -> np.ndarray:
    """The heat map of (H, W) signed LSB errors, with its colour bar at the right edge where
    the image is at least BAR_MIN_IMAGE."""
    rgb = colored(lsb)
    height, width = lsb.shape
    if width < BAR_MIN_IMAGE[0] or height < BAR_MIN_IMAGE[1]:
        return rgb
    return _with_bar(rgb)


def _with_bar(rgb: np.ndarray) -> np.ndarray:
    from PIL import Image, ImageDraw

    from app.outputs import label_font

    height, width = rgb.shape[:2]
    font_size = int(np.clip(min(height // 32, width // 18), 8, 14))
    font = label_font(font_size)
    bar_w = max(5, font_size // 2 + 2)
    bar_h = int(height * 0.5)
    ticks = TICKS_LSB if bar_h >= 1.4 * font_size * len(TICKS_LSB) else FEW_TICKS_LSB
    draw_probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    label_w = max(int(np.ceil(draw_probe.textlength(_tick_text(t), font=font)))
                  for t in ticks)
    pad = 3
    box_w = pad + bar_w + pad + label_w + pad
    box_h = bar_h + 3 * font_size + 2 * pad
    x0, y0 = width - box_w - pad, (height - box_h) // 2
    image = Image.fromarray(rgb, "RGB")
    draw = ImageDraw.Draw(image)
    draw.rectangle((x0, y0, x0 + box_w - 1, y0 + box_h - 1), fill=BAR_BACKING)
    draw.text((x0 + pad, y0 + pad), "LSB", fill=(235, 235, 235), font=font)
    top = y0 + pad + 2 * font_size
    bar_x = x0 + pad
    # top row of the bar: +255 (too bright), bottom row: -255
    fraction = np.linspace(1.0, -1.0, bar_h)  # even steps of the (logarithmic) scale
    errors = np.sign(fraction) * (np.power(1.0 + FULL_SCALE_LSB, np.abs(fraction)) - 1.0)
    strip = colored(np.repeat(errors[:, None], bar_w, axis=1))
    image.paste(Image.fromarray(strip, "RGB"), (bar_x, top))
    for tick in ticks:
        y = top + round((1.0 - scale_position(tick)) / 2.0 * (bar_h - 1))
        draw.line((bar_x + bar_w, y, bar_x + bar_w + 2, y), fill=(235, 235, 235))
        draw.text((bar_x + bar_w + pad, y), _tick_text(tick), fill=(235, 235, 235),
                  font=font, anchor="lm")
    return np.asarray(image)


def _tick_text(lsb: int) -> str:
    return f"{lsb:+d}" if lsb else "0"
