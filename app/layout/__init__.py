"""The layouts a mode draws: the provoking-vertex layout (build.py, with the provoking corners
assigned by matching.py), the shared-vertex layout (shared.py) and which mode draws which
(per_mode.py)."""

from app.layout.build import (
    ATTRIBUTES,
    COLOR_ATTRIBUTES,
    PROVOKING,
    PROVOKING_CORNER,
    VERTEX_ATTRIBUTES,
    Layout,
    build_layout,
    interleave,
    vertex_format,
)

__all__ = ["ATTRIBUTES", "COLOR_ATTRIBUTES", "PROVOKING", "PROVOKING_CORNER",
           "VERTEX_ATTRIBUTES", "Layout", "build_layout", "interleave", "vertex_format"]
