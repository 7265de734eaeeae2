"""Window depth as GL stores and tests it: moderngl's depth attachments are always
GL_DEPTH_COMPONENT24, so window z in [0, 1] becomes a 24-bit unorm before the depth test
(docs/llvmpipe.md#depth)."""

from __future__ import annotations

import numpy as np

DEPTH_BITS = 24
DEPTH_MAX = (1 << DEPTH_BITS) - 1  # the largest stored depth: window z = 1


def quantize_depth(z_window) -> np.ndarray:
    """Window z in [0, 1] -> int64 24-bit unorm steps, as the depth test sees it (the value
    a depth buffer reads back is steps / DEPTH_MAX)."""
    return np.rint(np.clip(np.asarray(z_window, np.float64), 0.0, 1.0) * DEPTH_MAX
                   ).astype(np.int64)
