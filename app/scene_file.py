"""Scene files: TOML read and validated, every table and key checked for type, range and
spelling; a problem raises :class:`ShadelabError` naming the file and the key.

The format is the README's "Scene files"; a key left out takes the default of its dataclass
field in app/scene.py (`_default`), so each default is written once.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any

from app.camera_checks import check_camera, unit
from app.errors import ShadelabError
from app.inputs import read_input
from app.limits import (
    MAX_IMAGE_SIDE,
    MAX_INTENSITY,
    MAX_LIGHTS,
    MAX_MESH_PARTS,
    MAX_ROTATE_DEGREES,
    MAX_SCENE_BYTES,
    MAX_SCENE_COORD,
    MAX_SHININESS,
    MIN_SCALE,
)
from app.paths import resolved, user_path
from app.scene import (
    ALL_PARTS,
    LIGHT_KINDS,
    LIGHTING_KINDS,
    MATERIAL_KEYS,
    MERGED_PARTS,
    NORMAL_SOURCES,
    RGB,
    TWO_SIDED_AUTO,
    WINDINGS,
    Camera,
    Light,
    Material,
    RenderSettings,
    Scene,
    SceneObject,
    Vec3,
)
from app.shading import MODE_NAMES, SPECULAR_FORMS, SPECULAR_MODELS


def _default(cls, name: str) -> Any:
    """The default of dataclass `cls`'s field `name`: a key left out of a scene file."""
    spec = next(f for f in fields(cls) if f.name == name)
    return spec.default_factory() if spec.default is MISSING else spec.default


class _Reader:
    """Reads one TOML table, remembering which keys were used so unknown ones are errors."""

    def __init__(self, table: Any, where: str, path: str | None):
        self.path = path
        self.where = where
        if not isinstance(table, dict):
            self.fail(f"expected a table, got {_describe(table)}")
        self.table = table
        self.used: set[str] = set()

    def fail(self, message: str, key: str | None = None):
        where = self.where if key is None else f"{self.where} {key}"
        raise ShadelabError(f"{where}: {message}".lstrip(": ").strip(), self.path)

    def has(self, key: str) -> bool:
        return key in self.table

    def raw(self, key: str, default: Any = ..., *, required: bool = False) -> Any:
        self.used.add(key)
        if key not in self.table:
            if required or default is ...:
                self.fail("missing required key", key)
            return default
        return self.table[key]

    def number(self, key, default=..., *, lo=-math.inf, hi=math.inf, lo_open=False,
               hi_open=False, required=False) -> float:
        value = self.raw(key, default, required=required)
        if value is default and key not in self.table:
            return value
        return _number(self, key, value, lo, hi, lo_open, hi_open)

    def integer(self, value, key, lo, hi) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(f"expected an integer, got {_describe(value)}", key)
        if not lo <= value <= hi:
            self.fail(f"must be between {lo} and {hi}, got {value}", key)
        return value

    def vector(self, key, default=..., *, lo=-MAX_SCENE_COORD, hi=MAX_SCENE_COORD,
               allow_scalar=False, required=False) -> Vec3:
        value = self.raw(key, default, required=required)
        if value is default and key not in self.table:
            return value
        if allow_scalar and not isinstance(value, list):
            x = _number(self, key, value, lo, hi, False, False)
            return (x, x, x)
        if not isinstance(value, list) or len(value) != 3:
            self.fail(f"expected a list of 3 numbers, got {_describe(value)}", key)
        return tuple(_number(self, f"{key}[{i}]", v, lo, hi, False, False)
                     for i, v in enumerate(value))

    def choice(self, key, default, options) -> str:
        value = self.raw(key, default)
        if not isinstance(value, str):
            self.fail(f"expected a string, got {_describe(value)}", key)
        if value not in options:
            self.fail(f"must be one of {', '.join(options)}; got {value!r}", key)
        return value

    def boolean(self, key, default) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            self.fail(f"expected true or false, got {_describe(value)}", key)
        return value

    def finish(self):
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            self.fail(f"unknown key {unknown[0]!r}" + (f" (and {len(unknown) - 1} more)"
                                                       if len(unknown) > 1 else ""))


def _describe(value: Any) -> str:
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


def _number(reader: _Reader, key, value, lo, hi, lo_open, hi_open) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        reader.fail(f"expected a number, got {_describe(value)}", key)
    try:
        x = float(value)
    except OverflowError:  # a TOML integer beyond float range (10^309 and up)
        reader.fail(f"must be a finite number, got an integer of {len(str(abs(value)))} "
                    "digits", key)
    if not math.isfinite(x):
        reader.fail(f"must be a finite number, got {value}", key)
    below = x <= lo if lo_open else x < lo
    above = x >= hi if hi_open else x > hi
    if below or above:
        lo_b, hi_b = ("(" if lo_open else "["), (")" if hi_open else "]")
        reader.fail(f"must be in {lo_b}{lo:g}, {hi:g}{hi_b}, got {x:g}", key)
    return x


def _read_camera(doc: dict, path: str | None) -> Camera:
    r = _Reader(doc.get("camera"), "[camera]", path) if "camera" in doc else None
    if r is None:
        raise ShadelabError("missing [camera] table", path)
    camera = Camera(
        eye=r.vector("eye", required=True),
        target=r.vector("target", _default(Camera, "target")),
        up=r.vector("up", _default(Camera, "up")),
        fov_y=r.number("fov_y", _default(Camera, "fov_y"), lo=0.0, hi=180.0, lo_open=True,
                       hi_open=True),
        near=r.number("near", _default(Camera, "near"), lo=0.0, hi=MAX_SCENE_COORD,
                      lo_open=True),
        far=r.number("far", _default(Camera, "far"), lo=0.0, hi=MAX_SCENE_COORD,
                     lo_open=True),
    )
    r.finish()
    check_camera(camera, path)
    return camera


def _read_render(doc: dict, path: str | None) -> RenderSettings:
    r = _Reader(doc.get("render", {}), "[render]", path)
    size = r.raw("size", list(_default(RenderSettings, "size")))
    if not isinstance(size, list) or len(size) != 2:
        r.fail(f"expected [width, height], got {_describe(size)}", "size")
    w, h = (r.integer(v, f"size[{i}]", 1, MAX_IMAGE_SIDE) for i, v in enumerate(size))
    settings = RenderSettings(
        size=(w, h),
        background=r.vector("background", _default(RenderSettings, "background"), lo=0.0,
                            hi=MAX_INTENSITY),
        mode=r.choice("mode", _default(RenderSettings, "mode"), MODE_NAMES),
        two_sided=r.boolean("two_sided", _default(RenderSettings, "two_sided")),
        specular=r.choice("specular", _default(RenderSettings, "specular"), SPECULAR_FORMS),
        specular_model=r.choice("specular_model", _default(RenderSettings, "specular_model"),
                                SPECULAR_MODELS),
    )
    r.finish()
    return settings


def _read_ambient(doc: dict, path: str | None) -> RGB:
    r = _Reader(doc.get("ambient", {}), "[ambient]", path)
    value = r.vector("intensity", _default(Scene, "ambient"), lo=0.0, hi=MAX_INTENSITY,
                     allow_scalar=True)
    r.finish()
    return value


def _read_lights(doc: dict, path: str | None) -> tuple[Light, ...]:
    tables = doc.get("light", [])
    if not isinstance(tables, list):
        raise ShadelabError("light: expected an array of tables ([[light]])", path)
    lights = []
    for i, table in enumerate(tables):
        r = _Reader(table, f"[[light]] #{i + 1}", path)
        kind = r.raw("kind", required=True)
        if kind not in LIGHT_KINDS:
            r.fail(f"must be one of {', '.join(LIGHT_KINDS)}; got {_describe(kind)}", "kind")
        position = direction = None
        if kind == "point":
            position = r.vector("position", required=True)
        else:
            direction = unit(r.vector("direction", required=True))
            if direction is None:
                r.fail("must not be the zero vector", "direction")
        light = Light(
            kind=kind, position=position, direction=direction,
            diffuse=r.vector("diffuse", _default(Light, "diffuse"), lo=0.0,
                             hi=MAX_INTENSITY, allow_scalar=True),
            specular=r.vector("specular", _default(Light, "specular"), lo=0.0,
                              hi=MAX_INTENSITY, allow_scalar=True),
        )
        r.finish()
        lights.append(light)
    for kind in LIGHT_KINDS:
        count = sum(light.kind == kind for light in lights)
        if count > MAX_LIGHTS:
            raise ShadelabError(f"too many {kind} lights ({count}); at most {MAX_LIGHTS}", path)
    return tuple(lights)


FILE_MATERIAL = "file"  # [[object]] material = "file": every key from the file's material


def _read_material(value: Any, where: str, path: str | None) -> tuple[Material, frozenset]:
    """The object's material and the keys still taken from the file's material: a table's
    keys override the file's, the ones it leaves out come from the file (where the part has a
    material) or shadelab's defaults; the string "file" is an empty table."""
    if value == FILE_MATERIAL:
        value = {}
    if isinstance(value, str):
        raise ShadelabError(f"{where}: expected a table or \"{FILE_MATERIAL}\", got "
                            f"{_describe(value)}", path)
    r = _Reader(value, where, path)
    coef = dict(lo=0.0, hi=MAX_INTENSITY, allow_scalar=True)
    material = Material(
        ka=r.vector("ka", _default(Material, "ka"), **coef),
        kd=r.vector("kd", _default(Material, "kd"), **coef),
        ks=r.vector("ks", _default(Material, "ks"), **coef),
        shininess=r.number("shininess", _default(Material, "shininess"), lo=0.0,
                           hi=MAX_SHININESS),
        lighting=r.choice("lighting", _default(Material, "lighting"), LIGHTING_KINDS),
    )
    r.finish()
    return material, frozenset(key for key in MATERIAL_KEYS if key not in r.table)


def _read_parts(r: _Reader) -> str | tuple[int | str, ...]:
    """parts = "all" | "merged" | [names and 1-based numbers]."""
    value = r.raw("parts", ALL_PARTS)
    if value in (ALL_PARTS, MERGED_PARTS):
        return value
    if not isinstance(value, list) or not value:
        r.fail(f"expected \"{ALL_PARTS}\", \"{MERGED_PARTS}\" or a non-empty list of part "
               f"names and numbers, got {_describe(value)}", "parts")
    for i, item in enumerate(value):
        if isinstance(item, str):
            if not item:
                r.fail("a part name must not be empty", f"parts[{i}]")
        else:
            r.integer(item, f"parts[{i}]", 1, MAX_MESH_PARTS)
    return tuple(value)


def _read_two_sided(r: _Reader) -> bool | str:
    value = r.raw("two_sided", _default(SceneObject, "two_sided"))
    if not isinstance(value, bool) and value != TWO_SIDED_AUTO:
        r.fail(f"expected true, false or \"{TWO_SIDED_AUTO}\", got {_describe(value)}",
               "two_sided")
    return value


def resolve_mesh_spec(spec: str, base_dir: Path | None) -> str:
    """Builtins pass through; file paths resolve relative to the scene file's folder."""
    if spec.startswith("builtin:"):
        return spec
    p = user_path(spec)
    if not p.is_absolute() and base_dir is not None:
        p = base_dir / p
    return str(p)


def _read_objects(doc: dict, path: str | None, base_dir: Path | None) -> tuple[SceneObject, ...]:
    tables = doc.get("object")
    if tables is None:
        raise ShadelabError("no [[object]]: a scene needs at least one object", path)
    if not isinstance(tables, list) or not tables:
        raise ShadelabError("object: expected a non-empty array of tables ([[object]])", path)
    objects = []
    for i, table in enumerate(tables):
        where = f"[[object]] #{i + 1}"
        r = _Reader(table, where, path)
        mesh = r.raw("mesh", required=True)
        if not isinstance(mesh, str) or not mesh.strip():
            r.fail(f"expected a path or builtin name, got {_describe(mesh)}", "mesh")
        scale = r.vector("scale", _default(SceneObject, "scale"), allow_scalar=True)
        if any(abs(s) < MIN_SCALE for s in scale):
            r.fail("components must be non-zero (a zero scale has no normals)", "scale")
        material, from_file = _read_material(r.raw("material", FILE_MATERIAL),
                                             f"{where} material", path)
        try:
            mesh = resolve_mesh_spec(mesh, base_dir)
        except ShadelabError as exc:  # ~nosuchuser/...: name the scene file and the object
            r.fail(str(exc), "mesh")
        obj = SceneObject(
            mesh=mesh,
            translate=r.vector("translate", _default(SceneObject, "translate")),
            rotate=r.vector("rotate", _default(SceneObject, "rotate"), lo=-MAX_ROTATE_DEGREES,
                            hi=MAX_ROTATE_DEGREES),
            scale=scale,
            normals=r.choice("normals", _default(SceneObject, "normals"), NORMAL_SOURCES),
            crease_angle=r.number("crease_angle", _default(SceneObject, "crease_angle"),
                                  lo=0.0, hi=180.0),
            material=material,
            material_from_file=from_file,
            parts=_read_parts(r),
            two_sided=_read_two_sided(r),
            winding=r.choice("winding", _default(SceneObject, "winding"), WINDINGS),
        )
        r.finish()
        objects.append(obj)
    return tuple(objects)


_TOP_LEVEL = ("camera", "render", "ambient", "light", "object")


def parse_scene(doc: dict, path: str | None = None, base_dir: Path | None = None) -> Scene:
    """Validate a parsed TOML document and build the Scene."""
    if not isinstance(doc, dict):
        raise ShadelabError("a scene must be a TOML document", path)
    unknown = sorted(set(doc) - set(_TOP_LEVEL))
    if unknown:
        raise ShadelabError(f"unknown table or key {unknown[0]!r} (expected one of "
                            f"{', '.join(_TOP_LEVEL)})", path)
    return Scene(
        camera=_read_camera(doc, path),
        render=_read_render(doc, path),
        ambient=_read_ambient(doc, path),
        lights=_read_lights(doc, path),
        objects=_read_objects(doc, path, base_dir),
        source=path,
    )


def load_scene(path: str | Path) -> Scene:
    """Read and validate a TOML scene file."""
    p = Path(path)
    data = read_input(p, "scene file", limit=MAX_SCENE_BYTES)  # a regular file, bounded
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ShadelabError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", p) from None
    try:
        doc = tomllib.loads(text)
        # tomllib recurses once per nesting level; so does validating what it returns
        return parse_scene(doc, str(p), resolved(p).parent)
    except tomllib.TOMLDecodeError as exc:
        raise ShadelabError(f"TOML syntax error: {exc}", p) from None
    except RecursionError:
        raise ShadelabError("arrays or tables are nested too deeply (a scene needs three "
                            "levels)", p) from None
    except ValueError as exc:  # an integer of more than 4300 digits
        raise ShadelabError(f"TOML value error: {str(exc).split(';')[0]}", p) from None
