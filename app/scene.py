"""Scene, camera, light and material: the dataclasses every part of shadelab passes around.

Their field defaults are the defaults of a scene file too (app/scene_file.py reads them from
here). Reading and validating a scene file is app/scene_file.py, the default scene fitted
around a bare mesh is app/fitted_scene.py, and what makes a camera usable is
app/camera_checks.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

Vec3 = tuple[float, float, float]
RGB = tuple[float, float, float]

NORMAL_SOURCES = ("file", "angle", "area", "uniform")  # SceneObject.normals
LIGHT_KINDS = ("point", "directional")  # Light.kind
# Material.lighting: which terms of the equation a surface takes (docs/model.md#lighting-kinds)
LIGHTING_KINDS = ("full", "ambient+diffuse", "unlit")
MATERIAL_KEYS = ("ka", "kd", "ks", "shininess", "lighting")  # what a file's material can give
WINDINGS = ("outward", "file")  # SceneObject.winding
TWO_SIDED_AUTO = "auto"  # SceneObject.two_sided: lit two-sided unless closed
ALL_PARTS, MERGED_PARTS = "all", "merged"  # SceneObject.parts, besides a tuple of part numbers


@dataclass(frozen=True)
class Camera:
    eye: Vec3
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: float = 45.0  # vertical field of view, degrees
    near: float | None = None  # None: fitted to the scene's bounding sphere
    far: float | None = None


@dataclass(frozen=True)
class RenderSettings:
    size: tuple[int, int] = (800, 600)
    background: RGB = (0.0, 0.0, 0.0)
    mode: str = "phong"
    two_sided: bool = False
    specular: str = "stable"  # the specular form: how the power is evaluated in float32
    specular_model: str = "phong"  # the specular term's model (app/shading.py SPECULAR_MODELS)


@dataclass(frozen=True)
class Light:
    kind: str  # "point" | "directional"
    position: Vec3 | None = None  # world space, point lights
    direction: Vec3 | None = None  # world space, unit, *towards* the light
    diffuse: RGB = (1.0, 1.0, 1.0)  # i_d
    specular: RGB = (1.0, 1.0, 1.0)  # i_s


@dataclass(frozen=True)
class Material:
    ka: RGB = (0.1, 0.1, 0.1)
    kd: RGB = (0.7, 0.7, 0.7)
    ks: RGB = (0.5, 0.5, 0.5)
    shininess: float = 32.0  # alpha
    lighting: str = "full"  # one of LIGHTING_KINDS


@dataclass(frozen=True)
class SceneObject:
    """One object of a scene: a mesh (a builtin, or parts of a file) placed, with its material.

    A file's parts (app/scene_parts.py): `parts` is ALL_PARTS (each part becomes an object of
    its own when the scene is prepared), MERGED_PARTS (the file as one mesh) or a tuple of
    part numbers (1-based) and names, merged into this one object. Its material: the keys in
    `material_from_file` are taken from the file's material of the part where it has one,
    the others from `material`; `vertex_colors` None means "the file's, if kd comes from the
    file". Preparing resolves all three (the resolved object has a tuple of part numbers, an
    empty `material_from_file` and a bool `vertex_colors`)."""

    mesh: str  # absolute path or "builtin:…"
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)  # degrees about X, then Y, then Z (world axes)
    scale: Vec3 = (1.0, 1.0, 1.0)
    normals: str = "file"
    crease_angle: float = 30.0  # degrees; 180 = never split
    material: Material = field(default_factory=Material)
    parts: str | tuple[int | str, ...] = ALL_PARTS
    material_from_file: frozenset[str] = frozenset(MATERIAL_KEYS)
    vertex_colors: bool | None = None  # the part's per-vertex colours as its kd (and ka tint)
    two_sided: bool | str = False  # back faces lit with -N; TWO_SIDED_AUTO: unless closed
    winding: str = "outward"  # outward: a closed mesh wound inwards is reversed; file: as read
    notes: tuple[str, ...] = ()  # what resolving its parts had to say (not a scene-file key)
    ka_mapped: bool = False  # its ka is the file reader's mapping, not a Ka the file wrote
    #                          (set by resolving its parts; not a scene-file key)


@dataclass(frozen=True)
class Scene:
    camera: Camera
    objects: tuple[SceneObject, ...]
    lights: tuple[Light, ...] = ()
    ambient: RGB = (0.2, 0.2, 0.2)  # i_a
    render: RenderSettings = field(default_factory=RenderSettings)
    source: str | None = None  # the file it came from, for messages and metadata

    def with_render(self, **changes) -> Scene:
        """This scene with some render settings changed; a value of None leaves its setting
        as it is (a command-line option that was not given)."""
        changes = {key: value for key, value in changes.items() if value is not None}
        return replace(self, render=replace(self.render, **changes)) if changes else self


