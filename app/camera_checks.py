"""What makes a camera usable: look_at and the projection must be finite and well defined.

Scene files are checked when they are read, and cameras from the API or the viewer when a
frame's uniforms are made (app/uniforms.py), so no path renders through a degenerate camera.
"""

from __future__ import annotations

import math

from app.errors import ShadelabError
from app.limits import MIN_FOV_Y
from app.scene import Camera, Vec3


def unit(v: Vec3) -> Vec3 | None:
    """v scaled to unit length, or None where it has none (zero or not finite)."""
    n = math.sqrt(sum(c * c for c in v))
    if not n > 0 or not math.isfinite(n):
        return None
    return tuple(c / n for c in v)


def check_camera(camera: Camera, path: str | None = None, where: str = "[camera]") -> None:
    """Eye and target distinct, up not parallel to the view direction (look_at would be NaN),
    fov_y in (0, 180): what the scene loader checks, for cameras made in code too."""
    for key in ("eye", "target", "up"):
        value = getattr(camera, key)
        try:
            numbers = [float(c) for c in value]
        except (TypeError, ValueError, OverflowError):
            numbers = []
        if len(numbers) != 3 or not all(math.isfinite(c) for c in numbers):
            text = repr(value)
            text = text if len(text) <= 40 else text[:37] + "..."
            raise ShadelabError(f"{where} {key}: expected 3 finite numbers, got "
                                f"{type(value).__name__} {text}", path)
    try:
        fov_y = float(camera.fov_y)
    except (TypeError, ValueError, OverflowError):
        fov_y = math.nan
    if not 0 < fov_y < 180:
        raise ShadelabError(f"{where} fov_y: must be in (0, 180), got {camera.fov_y!r}", path)
    view = tuple(t - e for t, e in zip(camera.target, camera.eye, strict=True))
    forward = unit(view)
    if forward is None:
        raise ShadelabError(f"{where}: eye and target are the same point", path)
    up = unit(camera.up)
    if up is None:
        raise ShadelabError(f"{where}: up must not be the zero vector", path)
    cross = (forward[1] * up[2] - forward[2] * up[1], forward[2] * up[0] - forward[0] * up[2],
             forward[0] * up[1] - forward[1] * up[0])
    if math.sqrt(sum(c * c for c in cross)) < 1e-6:
        raise ShadelabError(f"{where}: up is parallel to the view direction (eye to target)",
                            path)
    if not camera.fov_y >= MIN_FOV_Y:  # (also catches NaN from API cameras)
        raise ShadelabError(f"{where}: fov_y = {camera.fov_y:g} is too narrow (at least "
                            f"{MIN_FOV_Y:g} degrees: below that the projection overflows)", path)
    if camera.near is not None and camera.far is not None and not camera.near < camera.far:
        raise ShadelabError(f"{where}: near ({camera.near:g}) must be less than far "
                            f"({camera.far:g})", path)
