"""The provoking-vertex layout: one vertex buffer and one index buffer serving all three
modes (build.py), with the provoking corners assigned by matching.py."""

from app.layout.build import (
    ATTRIBUTES,
    PROVOKING,
    PROVOKING_CORNER,
    VERTEX_FORMAT,
    Layout,
    build_layout,
)

__all__ = ["ATTRIBUTES", "PROVOKING", "PROVOKING_CORNER", "VERTEX_FORMAT", "Layout",
           "build_layout"]
