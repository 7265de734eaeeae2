"""Built-in shapes: `builtin:NAME?key=value&key=value`, every parameter typed and range-checked.

trimesh.creation makes the shapes it has (icosphere, torus, cube, cylinder, cone); the UV
sphere (trimesh's rounds and doubles its counts) and the plane are built here so their
parameters mean exactly what they say.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import trimesh

from app.errors import ShadelabError

PREFIX = "builtin:"
MAX_SIZE = 1e8  # the largest radius, size or height, as scene coordinates are bounded
MAX_FACES = 1 << 22  # ~4.2M triangles: above the largest benchmark icosphere (1.3M)


@dataclass(frozen=True)
class Param:
    kind: type  # int or float
    default: float
    low: float  # int: inclusive bounds; float: exclusive lower bound, inclusive upper
    high: float


def _length(default: float) -> Param:
    return Param(float, default, 0.0, MAX_SIZE)


def _count(default: int, low: int, high: int) -> Param:
    return Param(int, default, low, high)


SHAPES: dict[str, dict[str, Param]] = {
    "icosphere": {"subdivisions": _count(3, 0, 8), "radius": _length(1.0)},
    "uvsphere": {"segments": _count(32, 3, 4096), "rings": _count(16, 2, 4096),
                 "radius": _length(1.0)},
    "torus": {"major": _length(1.0), "minor": _length(0.3), "sections": _count(64, 3, 4096),
              "tube_sections": _count(32, 3, 4096)},
    "cube": {"size": _length(1.0)},
    "cylinder": {"radius": _length(0.5), "height": _length(1.0),
                 "sections": _count(32, 3, 1 << 20)},
    "plane": {"size": _length(2.0), "divisions": _count(1, 1, 1024)},
    "cone": {"radius": _length(0.5), "height": _length(1.0), "sections": _count(32, 3, 1 << 20)},
}


def is_builtin(spec: str) -> bool:
    return spec.startswith(PREFIX)


def builtin_arrays(spec: str) -> tuple[np.ndarray, np.ndarray]:
    """(positions, faces) of a builtin spec; raises ShadelabError naming the spec."""
    name, params = parse_builtin(spec)
    positions, faces = _MAKERS[name](**params)
    return np.asarray(positions, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def parse_builtin(spec: str) -> tuple[str, dict[str, float]]:
    """'builtin:torus?minor=0.2' -> ('torus', every parameter with defaults filled in)."""
    name, _, query = spec[len(PREFIX):].strip().partition("?")
    if name not in SHAPES:
        raise ShadelabError(f"unknown builtin {name!r}; choose one of {', '.join(SHAPES)}", spec)
    schema = SHAPES[name]
    values = {key: p.default for key, p in schema.items()}
    seen = set()
    for pair in filter(None, query.split("&")):
        key, eq, text = (part.strip() for part in pair.partition("="))
        if not eq:
            raise ShadelabError(f"parameter {pair!r} is not key=value", spec)
        if key not in schema:
            raise ShadelabError(f"{name} has no parameter {key!r}; its parameters are "
                                f"{', '.join(schema)}", spec)
        if key in seen:
            raise ShadelabError(f"parameter {key!r} is given twice", spec)
        seen.add(key)
        values[key] = _value(schema[key], key, text, spec)
    _check_shape(name, values, spec)
    return name, values


def _value(param: Param, key: str, text: str, spec: str) -> float:
    if param.kind is int:
        if not re.fullmatch(r"[+-]?\d{1,9}", text):
            raise ShadelabError(f"{key} must be an integer, got {text!r}", spec)
        value = int(text)
        if not param.low <= value <= param.high:
            raise ShadelabError(f"{key} must be in {param.low}..{param.high}, got {value}", spec)
        return value
    try:
        value = float(text)
    except ValueError:
        raise ShadelabError(f"{key} must be a number, got {text!r}", spec) from None
    if not (math.isfinite(value) and param.low < value <= param.high):
        raise ShadelabError(f"{key} must be > {param.low:g} and <= {param.high:g}, got {text}",
                            spec)
    return value


def _check_shape(name: str, values: dict[str, float], spec: str) -> None:
    if name == "torus" and values["minor"] >= values["major"]:
        raise ShadelabError(f"torus minor radius ({values['minor']:g}) must be smaller than "
                            f"its major radius ({values['major']:g})", spec)
    faces = {
        "uvsphere": lambda v: 2 * v["segments"] * (v["rings"] - 1),
        "torus": lambda v: 2 * v["sections"] * v["tube_sections"],
        "plane": lambda v: 2 * v["divisions"] ** 2,
        "cylinder": lambda v: 4 * v["sections"],
        "cone": lambda v: 2 * v["sections"],
    }.get(name, lambda v: 0)(values)
    if faces > MAX_FACES:
        raise ShadelabError(f"those parameters make {faces} triangles; the limit is {MAX_FACES}",
                            spec)


def _icosphere(subdivisions, radius):
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return mesh.vertices, mesh.faces


def _uvsphere(segments, rings, radius):
    """Poles on +-Z, `rings` latitude bands, `segments` around; one vertex per pole."""
    theta = np.linspace(0.0, np.pi, rings + 1)[1:-1]  # polar angle of the inner rings
    phi = np.arange(segments) * (2 * np.pi / segments)
    sin_t, cos_t = np.sin(theta)[:, None], np.cos(theta)[:, None]
    ring_points = np.stack(np.broadcast_arrays(sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t),
                           axis=-1).reshape(-1, 3)
    positions = np.vstack([[0, 0, 1], ring_points, [0, 0, -1]]) * radius
    south = len(positions) - 1
    j = np.arange(segments)
    j_next = (j + 1) % segments
    ring = lambda r, k: 1 + r * segments + k  # noqa: E731  (vertex of inner ring r)
    north_cap = np.stack([np.zeros(segments, np.int64), ring(0, j), ring(0, j_next)], axis=1)
    r = np.arange(rings - 2)[:, None]
    quads_a = np.stack(np.broadcast_arrays(ring(r, j), ring(r + 1, j), ring(r + 1, j_next)), -1)
    quads_b = np.stack(np.broadcast_arrays(ring(r, j), ring(r + 1, j_next), ring(r, j_next)), -1)
    last = rings - 2
    south_cap = np.stack([np.full(segments, south), ring(last, j_next), ring(last, j)], axis=1)
    faces = np.vstack([north_cap, quads_a.reshape(-1, 3), quads_b.reshape(-1, 3), south_cap])
    return positions, faces


def _torus(major, minor, sections, tube_sections):
    mesh = trimesh.creation.torus(major_radius=major, minor_radius=minor,
                                  major_sections=sections, minor_sections=tube_sections)
    return mesh.vertices, mesh.faces


def _cube(size):
    mesh = trimesh.creation.box(extents=[size, size, size])
    return mesh.vertices, mesh.faces


def _cylinder(radius, height, sections):
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    return mesh.vertices, mesh.faces


def _cone(radius, height, sections):
    mesh = trimesh.creation.cone(radius=radius, height=height, sections=sections)
    return mesh.vertices, mesh.faces


def _plane(size, divisions):
    """A square in the XY plane facing +Z, `divisions` cells per side."""
    ticks = np.linspace(-size / 2, size / 2, divisions + 1)
    x, y = np.meshgrid(ticks, ticks)  # row = y, column = x
    positions = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    corner = (np.arange(divisions)[:, None] * (divisions + 1) + np.arange(divisions)).ravel()
    right, up = corner + 1, corner + divisions + 1
    faces = np.vstack([np.stack([corner, right, up + 1], 1), np.stack([corner, up + 1, up], 1)])
    return positions, faces


_MAKERS = {"icosphere": _icosphere, "uvsphere": _uvsphere, "torus": _torus, "cube": _cube,
           "cylinder": _cylinder, "plane": _plane, "cone": _cone}
