"""The default scene fitted around a bare mesh: what `shadelab render bunny.ply` shows.

Every part of the file is an object of its own, with the file's material where the part has
one and a neutral grey where it has none; open parts are lit on both sides and closed ones
wound inwards are drawn reversed (app/scene_parts.py, docs/model.md#the-fitted-scene).
"""

from __future__ import annotations

import math

from app.camera_checks import unit
from app.scene import TWO_SIDED_AUTO, Camera, Light, Material, RenderSettings, Scene, SceneObject

# The light budget: ambient plus the most the two lights give one point together (both at their
# peak where one normal faces them best) stays at or below 1 in every channel, so a file's
# white or saturated colour (ka = kd = 1, an MTL `Ka` equal to `Kd`, or 1 as Blender writes it)
# is shaded rather than clipped; only specular highlights can reach past 1.
# (i_a = 0.2, key 0.68, fill up to 0.26: 0.2 + |0.68 L + 0.26 F| <= 0.99 over the framed ball.)
# The neutral grey has ka = kd, as a surface that returns ambient light as it returns diffuse
# light; its ambient-only level ka·i_a is 0.15.
AMBIENT = (0.2, 0.2, 0.2)
KEY_DIFFUSE = (0.68, 0.68, 0.68)
FILL_DIFFUSE = (0.22, 0.22, 0.26)
NEUTRAL = Material(ka=(0.75, 0.75, 0.75), kd=(0.75, 0.75, 0.75), ks=(0.4, 0.4, 0.4),
                   shininess=40.0)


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
            Light(kind="point", position=key, diffuse=KEY_DIFFUSE,
                  specular=(1.0, 1.0, 1.0)),
            Light(kind="directional", direction=unit((-1.0, 0.3, 0.5)),
                  diffuse=FILL_DIFFUSE, specular=(0.0, 0.0, 0.0)),
        ),
        ambient=AMBIENT,
        render=RenderSettings(),
        source=source,
    )
