"""Scene, camera, light and material dataclasses; TOML loading with every key validated.

A scene file is TOML (DESIGN §5). Every table and key is checked for type, range and
spelling; a problem raises :class:`ShadelabError` naming the file and the key.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from app.errors import ShadelabError
from app.inputs import MAX_SCENE_BYTES, read_input
from app.paths import resolved, user_path

Vec3 = tuple[float, float, float]
RGB = tuple[float, float, float]

MODE_NAMES = ("flat", "gouraud", "phong")
SPECULAR_FORMS = ("stable", "naive")
NORMAL_SOURCES = ("file", "angle", "area", "uniform")
LIGHT_KINDS = ("point", "directional")
MAX_LIGHTS = 8  # per kind; also the general (benchmark baseline) program's array size
MAX_SIZE = 8192  # pixels per side
MAX_COORD = 1e8  # |coordinate| bound: keeps float32 products finite
MAX_INTENSITY = 1e6
MAX_SHININESS = 1e6
MIN_FOV_Y = 1e-3  # degrees: narrower, 1/tan(fov/2) heads for float32 overflow (1e-300: inf)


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
    specular: str = "stable"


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


@dataclass(frozen=True)
class SceneObject:
    mesh: str  # absolute path or "builtin:…"
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)  # degrees about X, then Y, then Z (world axes)
    scale: Vec3 = (1.0, 1.0, 1.0)
    normals: str = "file"
    crease_angle: float = 30.0  # degrees; 180 = never split
    material: Material = field(default_factory=Material)


@dataclass(frozen=True)
class Scene:
    camera: Camera
    objects: tuple[SceneObject, ...]
    lights: tuple[Light, ...] = ()
    ambient: RGB = (0.2, 0.2, 0.2)  # i_a
    render: RenderSettings = field(default_factory=RenderSettings)
    source: str | None = None  # the file it came from, for messages and metadata

    def with_mode(self, mode: str) -> Scene:
        return replace(self, render=replace(self.render, mode=mode))


# --------------------------------------------------------------------------- validation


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

    def vector(self, key, default=..., *, lo=-MAX_COORD, hi=MAX_COORD, allow_scalar=False,
               required=False) -> Vec3:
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


def _unit(v: Vec3) -> Vec3 | None:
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
            raise ShadelabError(f"{where} {key}: expected 3 finite numbers, got "
                                f"{_describe(value)}", path)
    try:
        fov_y = float(camera.fov_y)
    except (TypeError, ValueError, OverflowError):
        fov_y = math.nan
    if not 0 < fov_y < 180:
        raise ShadelabError(f"{where} fov_y: must be in (0, 180), got {camera.fov_y!r}", path)
    view = tuple(t - e for t, e in zip(camera.target, camera.eye, strict=True))
    forward = _unit(view)
    if forward is None:
        raise ShadelabError(f"{where}: eye and target are the same point", path)
    up = _unit(camera.up)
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


def _read_camera(doc: dict, path: str | None) -> Camera:
    r = _Reader(doc.get("camera"), "[camera]", path) if "camera" in doc else None
    if r is None:
        raise ShadelabError("missing [camera] table", path)
    camera = Camera(
        eye=r.vector("eye", required=True),
        target=r.vector("target", (0.0, 0.0, 0.0)),
        up=r.vector("up", (0.0, 1.0, 0.0)),
        fov_y=r.number("fov_y", 45.0, lo=0.0, hi=180.0, lo_open=True, hi_open=True),
        near=r.number("near", None, lo=0.0, hi=MAX_COORD, lo_open=True),
        far=r.number("far", None, lo=0.0, hi=MAX_COORD, lo_open=True),
    )
    r.finish()
    check_camera(camera, path)
    return camera


def _read_render(doc: dict, path: str | None) -> RenderSettings:
    r = _Reader(doc.get("render", {}), "[render]", path)
    size = r.raw("size", [800, 600])
    if not isinstance(size, list) or len(size) != 2:
        r.fail(f"expected [width, height], got {_describe(size)}", "size")
    w, h = (r.integer(v, f"size[{i}]", 1, MAX_SIZE) for i, v in enumerate(size))
    settings = RenderSettings(
        size=(w, h),
        background=r.vector("background", (0.0, 0.0, 0.0), lo=0.0, hi=MAX_INTENSITY),
        mode=r.choice("mode", "phong", MODE_NAMES),
        two_sided=r.boolean("two_sided", False),
        specular=r.choice("specular", "stable", SPECULAR_FORMS),
    )
    r.finish()
    return settings


def _read_ambient(doc: dict, path: str | None) -> RGB:
    r = _Reader(doc.get("ambient", {}), "[ambient]", path)
    value = r.vector("intensity", (0.2, 0.2, 0.2), lo=0.0, hi=MAX_INTENSITY, allow_scalar=True)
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
            direction = _unit(r.vector("direction", required=True))
            if direction is None:
                r.fail("must not be the zero vector", "direction")
        light = Light(
            kind=kind, position=position, direction=direction,
            diffuse=r.vector("diffuse", (1.0, 1.0, 1.0), lo=0.0, hi=MAX_INTENSITY,
                             allow_scalar=True),
            specular=r.vector("specular", (1.0, 1.0, 1.0), lo=0.0, hi=MAX_INTENSITY,
                              allow_scalar=True),
        )
        r.finish()
        lights.append(light)
    for kind in LIGHT_KINDS:
        count = sum(light.kind == kind for light in lights)
        if count > MAX_LIGHTS:
            raise ShadelabError(f"too many {kind} lights ({count}); at most {MAX_LIGHTS}", path)
    return tuple(lights)


def _read_material(table: Any, where: str, path: str | None) -> Material:
    r = _Reader(table, where, path)
    coef = dict(lo=0.0, hi=MAX_INTENSITY, allow_scalar=True)
    material = Material(
        ka=r.vector("ka", Material.ka, **coef),
        kd=r.vector("kd", Material.kd, **coef),
        ks=r.vector("ks", Material.ks, **coef),
        shininess=r.number("shininess", Material.shininess, lo=0.0, hi=MAX_SHININESS),
    )
    r.finish()
    return material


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
        scale = r.vector("scale", (1.0, 1.0, 1.0), allow_scalar=True)
        if any(abs(s) < 1e-12 for s in scale):
            r.fail("components must be non-zero (a zero scale has no normals)", "scale")
        try:
            mesh = resolve_mesh_spec(mesh, base_dir)
        except ShadelabError as exc:  # ~nosuchuser/...: name the scene file and the object
            r.fail(str(exc), "mesh")
        obj = SceneObject(
            mesh=mesh,
            translate=r.vector("translate", (0.0, 0.0, 0.0)),
            rotate=r.vector("rotate", (0.0, 0.0, 0.0), lo=-1e6, hi=1e6),
            scale=scale,
            normals=r.choice("normals", "file", NORMAL_SOURCES),
            crease_angle=r.number("crease_angle", 30.0, lo=0.0, hi=180.0),
            material=_read_material(r.raw("material", {}), f"{where} material", path),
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


def fitted_scene(mesh_spec: str, center, radius: float, source: str | None = None) -> Scene:
    """The default scene for a bare mesh: camera framing its bounding sphere, two lights
    (a point key light and a directional fill), a neutral grey material."""
    cx, cy, cz = (float(c) for c in center)
    radius = float(radius) if radius > 0 else 1.0
    fov_y = 40.0
    distance = radius / math.sin(math.radians(fov_y) / 2) * 1.1
    d = _unit((0.45, 0.35, 1.0))
    eye = (cx + d[0] * distance, cy + d[1] * distance, cz + d[2] * distance)
    key = (cx + radius * 2.5, cy + radius * 3.0, cz + radius * 4.0)
    return Scene(
        camera=Camera(eye=eye, target=(cx, cy, cz), up=(0.0, 1.0, 0.0), fov_y=fov_y),
        objects=(SceneObject(mesh=mesh_spec, material=Material(
            ka=(0.15, 0.15, 0.15), kd=(0.6, 0.6, 0.6), ks=(0.4, 0.4, 0.4), shininess=40.0)),),
        lights=(
            Light(kind="point", position=key, diffuse=(0.8, 0.8, 0.8),
                  specular=(1.0, 1.0, 1.0)),
            Light(kind="directional", direction=_unit((-1.0, 0.3, 0.5)),
                  diffuse=(0.3, 0.3, 0.35), specular=(0.0, 0.0, 0.0)),
        ),
        ambient=(1.0, 1.0, 1.0),
        render=RenderSettings(),
        source=source,
    )
