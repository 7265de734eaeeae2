"""The provoking-vertex layout: one vertex buffer and one index buffer serving all three
modes (build.py), with the provoking corners assigned by matching.py."""

from app.layout.build import (
    ATTRIBUTES,
    PROVOKING,
    PROVOKING_CORNER,
    Layout,
    build_layout,
    vertex_format,
)

__all__ = ["ATTRIBUTES", "PROVOKING", "PROVOKING_CORNER", "Layout", "build_layout",
           "vertex_format"]
