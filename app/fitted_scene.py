"""The default scene fitted around a bare mesh: what `shadelab render bunny.ply` shows.

Every part of the file is an object of its own, with the file's material where the part has
one and a neutral grey where it has none; open parts are lit on both sides and closed ones
wound inwards are drawn reversed (app/scene_parts.py, docs/model.md#the-fitted-scene).
"""

from __future__ import annotations

import math
from dataclasses import replace

from app.camera_checks import unit
from app.scene import TWO_SIDED_AUTO, Camera, Light, Material, RenderSettings, Scene, SceneObject

# The lights: a key light above, right and in front of the camera (it models the shape), and
# a dim fill light at the camera itself: every side of a surface the camera sees faces the
# fill, so nothing in view gets ambient light alone, whichever way it winds or leans.
# The light budget: ambient plus the most the two lights give one point together (where one
# normal faces them best) stays at or below 1 in every channel, so a white or saturated colour
# (ka = kd = 1) is shaded rather than clipped; only specular highlights reach past 1.
# (i_a = 0.2, key 0.58, fill up to 0.22: 0.2 + |0.58 L_key + 0.22 L_fill| <= 0.999 over the
# framed ball.)
AMBIENT = (0.2, 0.2, 0.2)
KEY_DIFFUSE = (0.58, 0.58, 0.58)
FILL_DIFFUSE = (0.2, 0.2, 0.22)
# The neutral grey has ka = kd, as a surface that returns ambient light as it returns diffuse
# light; its ambient-only level ka·i_a is 0.15.
NEUTRAL = Material(ka=(0.75, 0.75, 0.75), kd=(0.75, 0.75, 0.75), ks=(0.4, 0.4, 0.4),
                   shininess=40.0)


def fitted_object(mesh_spec: str) -> SceneObject:
    """The fitted scene's object for a mesh: every part, file materials over the neutral one,
    two-sided unless closed."""
    return SceneObject(mesh=mesh_spec, material=NEUTRAL, two_sided=TWO_SIDED_AUTO)


def ambient_as_diffuse(obj: SceneObject) -> SceneObject:
    """The fitted scene's ka for a resolved object: its kd (1 where vertex colours are its kd,
    as ka tints them), whatever a Ka the file wrote says; a ka its reader mapped from a format
    without one (glTF: kd + ks, at most 1) is kept, so a metal (kd = 0) is not black
    (docs/model.md#the-fitted-scene)."""
    if obj.vertex_colors is None:  # not resolved to its parts yet: nothing taken from a file
        return obj
    if obj.ka_mapped and not obj.vertex_colors:
        return obj
    ka = (1.0, 1.0, 1.0) if obj.vertex_colors else obj.material.kd
    return replace(obj, material=replace(obj.material, ka=ka))


def fitted_scene(objects, center, radius: float, source: str | None = None) -> Scene:
    """The default scene around `objects` (SceneObjects, or one mesh spec) whose bounding
    sphere is (center, radius): camera framing it, two point lights (a key light and a
    fill at the camera), the ambient light above; every resolved object's ka is its kd, or
    the ka its reader mapped (ambient_as_diffuse)."""
    if isinstance(objects, str):
        objects = (fitted_object(objects),)
    objects = tuple(ambient_as_diffuse(obj) for obj in objects)
    cx, cy, cz = (float(c) for c in center)
    radius = float(radius) if radius > 0 else 1.0
    fov_y = 40.0
    distance = radius / math.sin(math.radians(fov_y) / 2) * 1.1
    d = unit((0.45, 0.35, 1.0))
    eye = (cx + d[0] * distance, cy + d[1] * distance, cz + d[2] * distance)
    key = (cx + radius * 2.5, cy + radius * 3.0, cz + radius * 4.0)
    return Scene(
        camera=Camera(eye=eye, target=(cx, cy, cz), up=(0.0, 1.0, 0.0), fov_y=fov_y),
        objects=objects,
        lights=(
            Light(kind="point", position=key, diffuse=KEY_DIFFUSE,
                  specular=(1.0, 1.0, 1.0)),
            Light(kind="point", position=eye, diffuse=FILL_DIFFUSE, specular=(0.0, 0.0, 0.0)),
        ),
        ambient=AMBIENT,
        render=RenderSettings(),
        source=source,
    )
