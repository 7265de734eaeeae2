"""The default scene fitted around a bare mesh: what `shadelab render bunny.ply` shows."""

from __future__ import annotations

import math

from app.camera_checks import unit
from app.scene import Camera, Light, Material, RenderSettings, Scene, SceneObject


def fitted_scene(mesh_spec: str, center, radius: float, source: str | None = None) -> Scene:
    """The default scene for a bare mesh: camera framing its bounding sphere, two lights
    (a point key light and a directional fill), a neutral grey material."""
    cx, cy, cz = (float(c) for c in center)
    radius = float(radius) if radius > 0 else 1.0
    fov_y = 40.0
    distance = radius / math.sin(math.radians(fov_y) / 2) * 1.1
    d = unit((0.45, 0.35, 1.0))
    eye = (cx + d[0] * distance, cy + d[1] * distance, cz + d[2] * distance)
    key = (cx + radius * 2.5, cy + radius * 3.0, cz + radius * 4.0)
    return Scene(
        camera=Camera(eye=eye, target=(cx, cy, cz), up=(0.0, 1.0, 0.0), fov_y=fov_y),
        objects=(SceneObject(mesh=mesh_spec, material=Material(
            ka=(0.15, 0.15, 0.15), kd=(0.6, 0.6, 0.6), ks=(0.4, 0.4, 0.4), shininess=40.0)),),
        lights=(
            Light(kind="point", position=key, diffuse=(0.8, 0.8, 0.8),
                  specular=(1.0, 1.0, 1.0)),
            Light(kind="directional", direction=unit((-1.0, 0.3, 0.5)),
                  diffuse=(0.3, 0.3, 0.35), specular=(0.0, 0.0, 0.0)),
        ),
        ambient=(1.0, 1.0, 1.0),
        render=RenderSettings(),
        source=source,
    )
