"""What the viewer draws where: one full-size view, or the comparison view's side-by-side
panels with their shared (widened) camera."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from app.scene import Camera
from app.uniforms import FrameUniforms

MAX_PANEL_FOV = 150.0  # degrees: the comparison panels' widened field of view stops here


@dataclass(frozen=True)
class View:
    mode: str
    viewport: tuple[int, int, int, int]  # x, y (GL: from the bottom), width, height
    uniforms: FrameUniforms


def comparison_viewports(size: tuple[int, int], count: int) -> list[tuple[int, int, int, int]]:
    """`count` side-by-side viewports tiling the width exactly (no gaps, no overlap)."""
    width, height = size
    edges = [round(i * width / count) for i in range(count + 1)]
    return [(edges[i], 0, edges[i + 1] - edges[i], height) for i in range(count)]


def panel_camera(camera: Camera, window_size: tuple[int, int],
                 panel_size: tuple[int, int]) -> Camera:
    """The comparison view's camera: the same eye, target and up, with the vertical field of
    view widened so that each (narrower) panel spans the single view's full width: every
    panel shows what the single view shows, at the panel's scale, and more above and below."""
    if min(*window_size, *panel_size) <= 0:  # nothing of that size is drawn
        return camera
    widen = (window_size[0] / window_size[1]) / (panel_size[0] / panel_size[1])
    if widen <= 1.0:
        return camera
    half = math.atan(math.tan(math.radians(camera.fov_y) / 2) * widen)
    return replace(camera, fov_y=min(MAX_PANEL_FOV, math.degrees(2 * half)))
