"""The default scene fitted around a bare mesh: what `shadelab render bunny.ply` shows.

Every part of the file is an object of its own, with the file's material where the part has
one and a neutral grey where it has none; open parts are lit on both sides and closed ones
wound inwards are drawn reversed (app/scene_parts.py, docs/model.md#the-fitted-scene).
"""

from __future__ import annotations

import math

from app.camera_checks import unit
from app.scene import TWO_SIDED_AUTO, Camera, Light, Material, RenderSettings, Scene, SceneObject

# The ambient intensity and the neutral material: ka·ia = 0.15, a quarter of kd. ka = kd, as
# for a surface that reflects ambient light as it reflects diffuse light; ia is low enough
# that a file's own ka (often equal to its kd, or 1) does not wash the diffuse shading out.
AMBIENT = (0.25, 0.25, 0.25)
NEUTRAL = Material(ka=(0.6, 0.6, 0.6), kd=(0.6, 0.6, 0.6), ks=(0.4, 0.4, 0.4), shininess=40.0)


def fitted_object(mesh_spec: str) -> SceneObject:
    """The fitted scene's object for a mesh: every part, file materials over the neutral one,
    two-sided unless closed."""
    return SceneObject(mesh=mesh_spec, material=NEUTRAL, two_sided=TWO_SIDED_AUTO)


def fitted_scene(objects, center, radius: float, source: str | None = None) -> Scene:
    """The default scene around `objects` (SceneObjects, or one mesh spec) whose bounding
    sphere is (center, radius): camera framing it, two lights (a point key light and a
    directional fill), the ambient light above."""
    if isinstance(objects, str):
        objects = (fitted_object(objects),)
    cx, cy, cz = (float(c) for c in center)
    radius = float(radius) if radius > 0 else 1.0
    fov_y = 40.0
    distance = radius / math.sin(math.radians(fov_y) / 2) * 1.1
    d = unit((0.45, 0.35, 1.0))
    eye = (cx + d[0] * distance, cy + d[1] * distance, cz + d[2] * distance)
    key = (cx + radius * 2.5, cy + radius * 3.0, cz + radius * 4.0)
    return Scene(
        camera=Camera(eye=eye, target=(cx, cy, cz), up=(0.0, 1.0, 0.0), fov_y=fov_y),
        objects=tuple(objects),
        lights=(
            Light(kind="point", position=key, diffuse=(0.8, 0.8, 0.8),
                  specular=(1.0, 1.0, 1.0)),
            Light(kind="directional", direction=unit((-1.0, 0.3, 0.5)),
                  diffuse=(0.3, 0.3, 0.35), specular=(0.0, 0.0, 0.0)),
        ),
        ambient=AMBIENT,
        render=RenderSettings(),
        source=source,
    )
