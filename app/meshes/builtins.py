"""Built-in shapes: `builtin:NAME?key=value&key=value`, every parameter typed and range-checked.

All shapes are built here in NumPy, outward-wound (counter-clockwise seen from outside).
trimesh.creation has most of them, but importing trimesh (and the scipy it pulls in) takes
~0.5 s, half of the 1 s budget for `shadelab render` of a builtin; the icosphere follows
trimesh's construction (icosahedron, midpoint subdivision, projection at every level), so the
counts match: 20·4^n faces, 10·4^n + 2 vertices.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from app.errors import ShadelabError
from app.limits import MAX_SCENE_COORD

PREFIX = "builtin:"
MAX_FACES = 1 << 22  # ~4.2M triangles: above the largest benchmark icosphere (1.3M)


@dataclass(frozen=True)
class Param:
    kind: type  # int or float
    default: float
    low: float  # int: inclusive bounds; float: exclusive lower bound, inclusive upper
    high: float


def _length(default: float) -> Param:
    return Param(float, default, 0.0, MAX_SCENE_COORD)  # radius, size, height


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
    "tube": {"radius": _length(0.5), "height": _length(1.0), "sections": _count(32, 3, 1 << 20),
             "sweep": Param(float, 360.0, 0.0, 360.0)},
}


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
        "tube": lambda v: 2 * v["sections"],
    }.get(name, lambda v: 0)(values)
    if faces > MAX_FACES:
        raise ShadelabError(f"those parameters make {faces} triangles; the limit is {MAX_FACES}",
                            spec)


_PHI = (1 + 5 ** 0.5) / 2
_ICOSAHEDRON_POSITIONS = np.array(
    [[-1, _PHI, 0], [1, _PHI, 0], [-1, -_PHI, 0], [1, -_PHI, 0], [0, -1, _PHI], [0, 1, _PHI],
     [0, -1, -_PHI], [0, 1, -_PHI], [_PHI, 0, -1], [_PHI, 0, 1], [-_PHI, 0, -1], [-_PHI, 0, 1]])
_ICOSAHEDRON_FACES = np.array(
    [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
     [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
     [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], np.int64)


def _to_radius(positions, radius):
    return positions * (radius / np.linalg.norm(positions, axis=1, keepdims=True))


def _subdivide(positions, faces):
    """Split every triangle in four at its edge midpoints (shared edges share the midpoint)."""
    a, b, c = faces.T
    edges = np.stack([np.stack([a, b], 1), np.stack([b, c], 1), np.stack([c, a], 1)])  # (3,F,2)
    key = np.sort(edges, axis=2)
    key = key[..., 0] * len(positions) + key[..., 1]
    unique, first, inverse = np.unique(key.ravel(), return_index=True, return_inverse=True)
    ends = edges.reshape(-1, 2)[first]
    midpoints = (positions[ends[:, 0]] + positions[ends[:, 1]]) / 2
    ab, bc, ca = (len(positions) + inverse).reshape(3, -1)
    faces = np.vstack([np.stack([a, ab, ca], 1), np.stack([ab, b, bc], 1),
                       np.stack([ca, bc, c], 1), np.stack([ab, bc, ca], 1)])
    return np.vstack([positions, midpoints]), faces


def _icosphere(subdivisions, radius):
    positions, faces = _to_radius(_ICOSAHEDRON_POSITIONS, radius), _ICOSAHEDRON_FACES
    for _ in range(subdivisions):
        positions, faces = _subdivide(positions, faces)
        positions = _to_radius(positions, radius)
    return positions, faces


def _grid_faces(rows: int, columns: int, wrap: bool) -> np.ndarray:
    """Two triangles per cell of a rows x columns vertex grid (row-major), counter-clockwise
    seen from the side where columns x rows points (for a revolved profile: columns run
    around +Z, rows up the profile, so the outside); `wrap` joins the last column to the
    first."""
    cells = columns if wrap else columns - 1
    r, k = np.meshgrid(np.arange(rows - 1), np.arange(cells), indexing="ij")
    k_next = (k + 1) % columns
    v00, v01 = r * columns + k, r * columns + k_next
    v10, v11 = v00 + columns, v01 + columns
    return np.vstack([np.stack([v00, v11, v10], -1).reshape(-1, 3),
                      np.stack([v00, v01, v11], -1).reshape(-1, 3)])


def _revolve(profile: np.ndarray, sections: int, sweep_degrees: float = 360.0):
    """Revolve a (radius, z) profile about +Z; a profile running up an outer wall (or
    counter-clockwise around a tube) faces outwards."""
    full = sweep_degrees >= 360.0
    columns = sections if full else sections + 1
    theta = np.arange(columns) * (np.radians(sweep_degrees) / sections)
    radius, z = profile[:, :1], profile[:, 1:]
    positions = np.stack(np.broadcast_arrays(radius * np.cos(theta), radius * np.sin(theta),
                                             z), axis=-1).reshape(-1, 3)
    return positions, _grid_faces(len(profile), columns, wrap=full)


def _torus(major, minor, sections, tube_sections):
    """Around +Z, `sections` around the main ring, `tube_sections` around the tube."""
    phi = np.arange(tube_sections) * (2 * np.pi / tube_sections)
    profile = np.stack([major + minor * np.cos(phi), minor * np.sin(phi)], axis=1)
    positions, faces = _revolve(profile, sections)
    # the tube is closed too: join its last ring of the profile to the first
    columns = sections
    last = (tube_sections - 1) * columns + np.arange(columns)
    first = np.arange(columns)
    nxt = (np.arange(columns) + 1) % columns
    seam = np.vstack([np.stack([last, first[nxt], first], 1),
                      np.stack([last, last[nxt], first[nxt]], 1)])
    return positions, np.vstack([faces, seam])


def _capped(positions, faces, ring_bottom, ring_top, z_bottom, z_top):
    """Close a revolved wall with fans around a centre vertex at each end."""
    bottom, top = len(positions), len(positions) + 1
    nxt = np.roll(ring_bottom, -1)
    caps = [np.stack([np.full(len(ring_bottom), bottom), nxt, ring_bottom], 1)]
    if ring_top is not None:
        caps.append(np.stack([np.full(len(ring_top), top), ring_top, np.roll(ring_top, -1)], 1))
    centres = [[0.0, 0.0, z_bottom], [0.0, 0.0, z_top]][:len(caps)]
    return np.vstack([positions, centres]), np.vstack([faces, *caps])


def _cube(size):
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
                       np.float64) * (size / 2)  # index = 4x + 2y + z, each bit 0 = minus
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    faces = [[q[0], q[1], q[2]] for q in quads] + [[q[0], q[2], q[3]] for q in quads]
    return corners, np.array(faces, np.int64)


def _cylinder(radius, height, sections):
    """Along Z, centred, with caps."""
    positions, faces = _revolve(np.array([[radius, -height / 2], [radius, height / 2]]),
                                sections)
    ring = np.arange(sections)
    return _capped(positions, faces, ring, ring + sections, -height / 2, height / 2)


def _tube(radius, height, sections, sweep):
    """An open cylinder wall (no caps), `sweep` degrees around Z: an open surface."""
    return _revolve(np.array([[radius, -height / 2], [radius, height / 2]]), sections, sweep)


def _cone(radius, height, sections):
    """Base (capped) at z = 0, a single apex vertex at z = height."""
    theta = np.arange(sections) * (2 * np.pi / sections)
    ring = np.stack([radius * np.cos(theta), radius * np.sin(theta), np.zeros(sections)], 1)
    positions = np.vstack([ring, [[0.0, 0.0, height]]])
    k = np.arange(sections)
    side = np.stack([k, (k + 1) % sections, np.full(sections, sections)], 1)
    return _capped(positions, side, k, None, 0.0, height)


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
           "cylinder": _cylinder, "plane": _plane, "cone": _cone, "tube": _tube}
