"""Perceptual units: the sRGB encoding of linear intensities, and luminance.

Convention (docs/bench.md#perceptual-units): the image values of the illumination equation
are treated as *linear* light, clamped to [0, 1], encoded with the sRGB transfer function
(IEC 61966-2-1's OETF) and rounded to 8 bits, half to even, as GL_FRAMEBUFFER_SRGB would
store them. An error in these units is what a display expecting sRGB shows; the plain 8-bit
LSB columns treat the values as display intensities already (the classic model's view).
"""

from __future__ import annotations

import numpy as np

# IEC 61966-2-1: linear segment below 0.0031308, then 1.055·x^(1/2.4) − 0.055
SRGB_LINEAR_LIMIT = 0.0031308
SRGB_LINEAR_SLOPE = 12.92
SRGB_EXPONENT = 1 / 2.4

# Rec. 709 / sRGB primaries: relative luminance of linear RGB
LUMINANCE_WEIGHTS = np.array([0.2126, 0.7152, 0.0722])


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    """Linear [0, 1] -> sRGB-encoded [0, 1] (values outside [0, 1] are clamped first)."""
    x = np.clip(np.nan_to_num(np.asarray(linear, np.float64), nan=0.0), 0.0, 1.0)
    curved = 1.055 * np.power(np.maximum(x, SRGB_LINEAR_LIMIT), SRGB_EXPONENT) - 0.055
    return np.where(x <= SRGB_LINEAR_LIMIT, SRGB_LINEAR_SLOPE * x, curved)


def srgb_decode(encoded: np.ndarray) -> np.ndarray:
    """The inverse of srgb_encode on [0, 1]."""
    e = np.asarray(encoded, np.float64)
    return np.where(e <= SRGB_LINEAR_SLOPE * SRGB_LINEAR_LIMIT, e / SRGB_LINEAR_SLOPE,
                    ((e + 0.055) / 1.055) ** (1 / SRGB_EXPONENT))


# The linear value at which the 8-bit sRGB code steps from k to k + 1 (k = 0..254): the code of
# x is the number of thresholds at or below it, i.e. rint(encode(x)·255), a tie going up.
_SRGB8_THRESHOLDS = srgb_decode((np.arange(255) + 0.5) / 255.0)


def to_srgb8(linear: np.ndarray) -> np.ndarray:
    """The 8-bit sRGB code of linear values, exactly: a float32 estimate (within one code)
    corrected against the float64 thresholds (10x faster than the float64 formula)."""
    x = np.clip(np.nan_to_num(np.asarray(linear, np.float64), nan=0.0), 0.0, 1.0)
    x32 = x.astype(np.float32)
    curved = np.float32(1.055) * np.power(np.maximum(x32, np.float32(SRGB_LINEAR_LIMIT)),
                                          np.float32(SRGB_EXPONENT)) - np.float32(0.055)
    encoded = np.where(x32 <= np.float32(SRGB_LINEAR_LIMIT), np.float32(SRGB_LINEAR_SLOPE) * x32,
                       curved)
    code = np.clip(np.rint(encoded * np.float32(255)), 0, 255).astype(np.int16)
    above = _SRGB8_THRESHOLDS[np.minimum(code, 254)]  # where code k ends (k < 255)
    below = _SRGB8_THRESHOLDS[np.maximum(code - 1, 0)]  # where code k begins (k > 0)
    code += (code < 255) & (x >= above)
    code -= (code > 0) & (x < below)
    return code.astype(np.uint8)


def luminance(rgb: np.ndarray) -> np.ndarray:
    """Relative luminance Y of linear RGB (last axis)."""
    return np.asarray(rgb, np.float64) @ LUMINANCE_WEIGHTS
