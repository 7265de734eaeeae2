"""The viewer's state machine: what is shown and the edited scene; no GL, no window.

Every action returns an Effect saying what the front end must redo: SCENE (the Scene changed:
restage it, cheap), MESH (a mesh's normals and layout must be redone: crease angle, normal
weighting), or a one-off request (reset the camera, reload, screenshot, quit). Drawing happens
every frame anyway, so pure display toggles return Effect.NONE.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, replace

import numpy as np

from app.limits import MAX_SHININESS
from app.prepared import MeshCache, PreparedScene, object_parts, prepare_scene
from app.scene import LIGHTING_KINDS, NORMAL_SOURCES, Light, Material, Scene, SceneObject
from app.shading import MODE_NAMES, SPECULAR_FORMS, SPECULAR_MODELS, TERM_VIEWS

SHININESS_STEP = 1.25  # + and - multiply or divide by this
CREASE_STEP = 5.0  # degrees per [ or ]
LIGHT_ORBIT_DEGREES_PER_SECOND = 45.0


class Effect(enum.Flag):
    NONE = 0
    SCENE = enum.auto()  # lights, materials or options changed: restage the prepared scene
    MESH = enum.auto()  # normals and layout redone (the layout vertex count may change)
    RESET_CAMERA = enum.auto()
    RELOAD = enum.auto()
    SCREENSHOT = enum.auto()
    QUIT = enum.auto()


_TOGGLES = {"compare": "compare", "wireframe": "wireframe", "normals": "show_normals",
            "help": "show_help", "panel": "show_panel", "pause": "paused",
            "light_orbit": "light_orbit", "error_view": "error_view"}
_REQUESTS = {"reset_camera": Effect.RESET_CAMERA, "reload": Effect.RELOAD,
             "screenshot": Effect.SCREENSHOT, "quit": Effect.QUIT}


@dataclass
class ViewerState:
    scene: Scene  # the scene as edited (lights before the light orbit)
    mode: str
    compare: bool = False
    wireframe: bool = False
    show_normals: bool = False
    term_view: str = "full"
    light_orbit: bool = False
    paused: bool = False
    light_angle: float = 0.0  # degrees about the scene camera's up axis
    show_help: bool = False
    show_panel: bool = True
    error_view: bool = False  # the signed error against the best truth, not the image

    @classmethod
    def for_scene(cls, scene: Scene, mode: str | None = None) -> ViewerState:
        return cls(scene=scene, mode=mode or scene.render.mode)

    # ------------------------------------------------------------------ key actions
    def apply(self, action: str) -> Effect:
        """Apply one key-map action; unknown actions are a programming error."""
        if action.startswith("mode:"):
            return self._set_mode(action[len("mode:"):])
        if action in _TOGGLES:
            return self.set_toggle(action, not getattr(self, _TOGGLES[action]))
        if action in _REQUESTS:
            return _REQUESTS[action]
        if action == "term_view":
            views = list(TERM_VIEWS)
            return self.set_term_view(views[(views.index(self.term_view) + 1) % len(views)])
        if action == "two_sided":
            return self.set_two_sided(not self.scene.render.two_sided)
        if action == "specular_model":
            model = self.scene.render.specular_model
            return self.set_specular_model(
                SPECULAR_MODELS[(SPECULAR_MODELS.index(model) + 1) % len(SPECULAR_MODELS)])
        if action in ("shininess_up", "shininess_down"):
            return self.scale_shininess(SHININESS_STEP if action == "shininess_up"
                                        else 1 / SHININESS_STEP)
        if action in ("crease_up", "crease_down"):
            return self.step_crease_angle(CREASE_STEP if action == "crease_up"
                                          else -CREASE_STEP)
        raise ValueError(f"unknown viewer action {action!r}")

    def _set_mode(self, name: str) -> Effect:
        if name == "next":
            name = MODE_NAMES[(MODE_NAMES.index(self.mode) + 1) % len(MODE_NAMES)]
        if name not in MODE_NAMES:
            raise ValueError(f"unknown mode {name!r}")
        self.mode = name
        self.compare = False  # choosing a method leaves the comparison view
        return Effect.NONE

    # ------------------------------------------------------------------ display
    def set_toggle(self, action: str, value: bool) -> Effect:
        """Switch the display toggle of key-map action `action` ("compare", "wireframe",
        "normals", "help", "panel", "pause", "light_orbit", "error_view") on or off."""
        if action not in _TOGGLES:
            raise ValueError(f"unknown toggle {action!r}")
        setattr(self, _TOGGLES[action], bool(value))
        return Effect.NONE

    def set_term_view(self, view: str) -> Effect:
        if view not in TERM_VIEWS:
            raise ValueError(f"unknown term view {view!r}")
        self.term_view = view
        return Effect.NONE

    # ------------------------------------------------------------------ scene edits
    @property
    def crease_angles(self) -> tuple[float, ...]:
        return tuple(obj.crease_angle for obj in self.scene.objects)

    @property
    def normals(self) -> tuple[str, ...]:
        return tuple(obj.normals for obj in self.scene.objects)

    def _edit_objects(self, index: int | None, edit) -> None:
        """Replace object `index` (None: every object) by edit(object)."""
        self.scene = replace(self.scene, objects=tuple(
            edit(obj) if index is None or i == index else obj
            for i, obj in enumerate(self.scene.objects)))

    def _edit_render(self, **changes) -> Effect:
        self.scene = replace(self.scene, render=replace(self.scene.render, **changes))
        return Effect.SCENE

    def set_two_sided(self, value: bool) -> Effect:
        return self._edit_render(two_sided=bool(value))

    def set_specular_form(self, form: str) -> Effect:
        if form not in SPECULAR_FORMS:
            raise ValueError(f"unknown specular form {form!r}")
        return self._edit_render(specular=form)

    def set_specular_model(self, model: str) -> Effect:
        if model not in SPECULAR_MODELS:
            raise ValueError(f"unknown specular model {model!r}")
        return self._edit_render(specular_model=model)

    def set_crease_angle(self, degrees: float, index: int | None = None) -> Effect:
        """Object `index`'s crease angle (None: every object's), clamped to [0, 180]; the
        normals and layouts are redone."""
        angle = float(min(180.0, max(0.0, degrees)))
        self._edit_objects(index, lambda obj: replace(obj, crease_angle=angle))
        return Effect.SCENE | Effect.MESH

    def step_crease_angle(self, degrees: float) -> Effect:
        """Every object's own crease angle moved by `degrees` (clamped to [0, 180])."""
        self._edit_objects(None, lambda obj: replace(
            obj, crease_angle=float(min(180.0, max(0.0, obj.crease_angle + degrees)))))
        return Effect.SCENE | Effect.MESH

    def set_normals(self, source: str, index: int | None = None) -> Effect:
        if source not in NORMAL_SOURCES:
            raise ValueError(f"unknown normal source {source!r}")
        self._edit_objects(index, lambda obj: replace(obj, normals=source))
        return Effect.SCENE | Effect.MESH

    def scale_shininess(self, factor: float) -> Effect:
        """Every object's α times factor; α = 0 steps up to 1 (0 times anything stays 0)."""
        def scaled(material: Material) -> Material:
            alpha = material.shininess * factor
            if factor > 1 and material.shininess < 1:
                alpha = max(alpha, 1.0)
            return replace(material, shininess=float(min(MAX_SHININESS, alpha)))
        self._edit_objects(None, lambda obj: replace(obj, material=scaled(obj.material)))
        return Effect.SCENE

    def set_material(self, index: int, **fields) -> Effect:
        """Edit one object's material (ka, kd, ks as RGB triples, shininess, lighting), clamped
        to the ranges a scene file accepts. A kd replaces the part's vertex colours."""
        clean = {}
        for key, value in fields.items():
            if key == "shininess":
                clean[key] = float(min(MAX_SHININESS, max(0.0, value)))
            elif key == "lighting":
                if value not in LIGHTING_KINDS:
                    raise ValueError(f"unknown lighting {value!r}")
                clean[key] = value
            else:
                clean[key] = tuple(max(0.0, float(c)) for c in value)
        colors = {"vertex_colors": False} if "kd" in clean else {}
        self._edit_objects(index, lambda obj: replace(
            obj, material=replace(obj.material, **clean), **colors))
        return Effect.SCENE

    def set_vertex_colors(self, index: int, value: bool) -> Effect:
        """Whether object `index` draws its part's vertex colours as kd (where it has them)."""
        self._edit_objects(index, lambda obj: replace(obj, vertex_colors=bool(value)))
        return Effect.SCENE

    def set_light(self, index: int, **fields) -> Effect:
        """Edit one light: diffuse / specular (RGB), position (point) or direction
        (directional; normalised, a zero vector is ignored)."""
        light = self.scene.lights[index]
        clean = {}
        for key, value in fields.items():
            value = tuple(float(c) for c in value)
            if key in ("diffuse", "specular"):
                value = tuple(max(0.0, c) for c in value)
            elif key == "direction":
                length = math.sqrt(sum(c * c for c in value))
                if not length > 0:
                    continue
                value = tuple(c / length for c in value)
            clean[key] = value
        lights = list(self.scene.lights)
        lights[index] = replace(light, **clean)
        self.scene = replace(self.scene, lights=tuple(lights))
        return Effect.SCENE

    # ------------------------------------------------------------------ animation
    def advance(self, seconds: float) -> bool:
        """Move the light orbit on by `seconds`; True when the lights moved."""
        if not self.light_orbit or self.paused or not seconds > 0:
            return False
        self.light_angle = (self.light_angle + LIGHT_ORBIT_DEGREES_PER_SECOND * seconds) % 360.0
        return True

    def displayed_scene(self, center) -> Scene:
        """The scene as drawn: the edited scene with its lights turned by the light orbit
        about the axis through `center` along the scene camera's up."""
        if self.light_angle == 0.0:
            return self.scene
        rotation = axis_rotation(self.scene.camera.up, self.light_angle)
        return replace(self.scene, lights=tuple(_turned(light, rotation, np.asarray(center))
                                                for light in self.scene.lights))


def axis_rotation(axis, degrees: float) -> np.ndarray:
    """(3, 3) rotation by `degrees` about `axis` (right-handed), Rodrigues' formula."""
    k = np.asarray(axis, np.float64)
    k = k / np.linalg.norm(k)
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    angle = math.radians(degrees)
    return np.eye(3) + math.sin(angle) * cross + (1 - math.cos(angle)) * cross @ cross


def _turned(light: Light, rotation: np.ndarray, center: np.ndarray) -> Light:
    if light.kind == "point":
        position = rotation @ (np.asarray(light.position) - center) + center
        return replace(light, position=tuple(float(c) for c in position))
    return replace(light, direction=tuple(float(c) for c in rotation @ light.direction))


# ---------------------------------------------------------------------- restaging


def _geometry(obj: SceneObject) -> tuple:
    return (obj.mesh, obj.parts, obj.normals, obj.crease_angle, obj.winding, obj.translate,
            obj.rotate, obj.scale)


def restage(prepared: PreparedScene | None, scene: Scene, cache: MeshCache) -> PreparedScene:
    """The prepared scene for an edited Scene. When no object's geometry changed (only
    lights, materials or render options did) the prepared meshes and layouts are kept as
    they are, so the Renderer re-uploads nothing; otherwise the scene is re-prepared
    through the cache."""
    if prepared is not None and len(prepared.objects) == len(scene.objects) and all(
            _geometry(old.spec) == _geometry(new)
            for old, new in zip(prepared.objects, scene.objects, strict=True)):
        objects = tuple(replace(old, spec=new)
                        for old, new in zip(prepared.objects, scene.objects, strict=True))
        return replace(prepared, scene=scene, objects=objects)
    return prepare_scene(scene, cache)


def prune(cache: MeshCache, scene: Scene) -> None:
    """Drop cached meshes the scene no longer uses, so sweeping the crease angle or
    dropping file after file does not grow host memory."""
    def used(key: tuple, settings) -> bool:  # an object not yet resolved may use any parts
        spec, parts, *rest = key
        return any(obj.mesh == spec and object_parts(obj) in (parts, None)
                   and settings(obj) == tuple(rest) for obj in scene.objects)

    for key in [k for k in cache.laid_out if not used(k, lambda obj: (
            obj.normals, float(obj.crease_angle), obj.winding))]:
        del cache.laid_out[key]
    for key in [k for k in cache.meshes if not used(k, lambda obj: ())]:
        del cache.meshes[key]
    specs = {obj.mesh for obj in scene.objects}
    for spec in [s for s in cache.loaded if s not in specs]:
        del cache.loaded[spec]
