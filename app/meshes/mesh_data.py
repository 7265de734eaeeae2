"""MeshData: a loaded triangle mesh, validated. Every loader (files, builtins, arrays) ends
in `mesh_from_arrays`'s checks: finite coordinates, indices in range, at least one triangle
of non-zero area (zero-area ones are dropped, counted and reported)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.errors import ShadelabError
from app.limits import MAX_MESH_COORD, MAX_MESH_FACES, MAX_MESH_VERTICES
from app.meshes.normals import double_areas, triangle_vector_blocks
from app.native import passes

# A face is degenerate when |e1 x e2| <= this * |e1| |e2| (sin of its angle at rounding level).
ZERO_AREA_SINE = 8 * np.finfo(np.float64).eps
SCATTER_BLOCK = 1 << 16  # faces per block of the used-vertex scatter
# Vertex indices: MAX_MESH_VERTICES fits 32 bits, and half the bytes of int64 is what a
# 5M-face mesh's index arrays cost (docs/scale.md#memory-per-face).
INDEX_TYPE = np.int32


@dataclass(frozen=True)
class MeshData:
    """A loaded, validated triangle mesh, before welding and normal computation."""

    positions: np.ndarray  # (V, 3) float64, all finite
    faces: np.ndarray  # (F, 3) int32 (INDEX_TYPE), indices in range, no zero-area face
    normals: np.ndarray | None  # (V, 3) float64 per-vertex normals from the file, or None
    name: str  # the spec it came from, for messages
    file_vertices: int  # vertex count as loaded, before anything was dropped
    file_faces: int  # triangle count as loaded (after triangulating polygons)
    dropped_faces: int  # zero-area triangles removed
    warnings: tuple[str, ...] = ()
    parts: tuple = ()  # app.meshes.parts.PartSummary of each part of a file (none: builtins)
    colors: np.ndarray | None = None  # (V, 3) float64 in [0, 1]: per-vertex kd, or None
    material: object | None = None  # app.meshes.parts.FileMaterial of these faces, or None

    def origin(self) -> MeshOrigin:
        """Its names and counts without its arrays: what a prepared mesh keeps of it."""
        return MeshOrigin(self.name, self.file_vertices, self.file_faces, self.dropped_faces,
                          self.parts)


@dataclass(frozen=True)
class MeshOrigin:
    """What a prepared mesh keeps of the validated mesh it was made from: its names and
    counts, not its arrays, so that a command that has prepared what it draws can let the
    file's arrays go (120 MB at 5M faces: docs/scale.md#file-arrays-let-go-once-prepared).
    Its warnings travel in the prepared mesh's own."""

    name: str
    file_vertices: int
    file_faces: int
    dropped_faces: int
    parts: tuple = ()


def mesh_from_arrays(positions, faces, normals=None, name: str = "arrays",
                     colors=None) -> MeshData:
    """Validate raw arrays (the path every loader ends in); raises ShadelabError. The
    MeshData holds copies: changing the arrays afterwards does not change it."""
    return validated(positions, faces, normals, name, (), colors)


def validated(positions, faces, normals, name: str, warnings, colors=None,
              material=None, copy: bool = True) -> MeshData:
    """MeshData from raw arrays and the loader's warnings, or a ShadelabError naming `name`.
    copy=False lets MeshData keep arrays that already have its dtypes (a reader's own
    arrays, which nothing else holds)."""
    warnings = list(warnings)
    positions = _positions(positions, name, copy)
    faces = _faces(faces, len(positions), name, copy)
    normals = _file_normals(normals, positions.shape, warnings)
    colors = _colors(colors, positions.shape, warnings)
    file_vertices, file_faces = len(positions), len(faces)
    native = passes(len(faces))
    if native is not None:  # the zero-area test and the used vertices in one compiled pass
        solid, used = native.solid_faces(positions, faces, ZERO_AREA_SINE)
    else:
        solid, used = _nonzero_area(positions, faces), None
    dropped = int((~solid).sum())
    if not solid.any():
        raise ShadelabError(f"all {file_faces} triangles have zero area (total area 0): "
                            "nothing to draw", name)
    if dropped:
        faces = faces[solid]
        warnings.append(f"dropped {dropped} zero-area triangles of {file_faces}")
    if used is None:
        used = np.zeros(len(positions), dtype=bool)
        for lo in range(0, len(faces), SCATTER_BLOCK):  # blocks: the index casts stay small
            used[faces[lo:lo + SCATTER_BLOCK]] = True
    if not used.all():  # drop vertices no face refers to (keeping their order)
        new_index = (np.cumsum(used) - 1).astype(INDEX_TYPE)
        faces, positions = np.take(new_index, faces), positions[used]
        normals = None if normals is None else normals[used]
        colors = None if colors is None else colors[used]
    return MeshData(positions, faces, normals, name, file_vertices, file_faces, dropped,
                    tuple(warnings), colors=colors, material=material)


def _numeric(values, what: str, name: str) -> np.ndarray:
    try:
        array = np.asarray(values)
    except (ValueError, TypeError) as exc:
        raise ShadelabError(f"{what} are not an array: {exc}", name) from None
    if array.dtype.kind not in "iuf":
        raise ShadelabError(f"{what} must be numbers, got dtype {array.dtype}", name)
    if array.ndim != 2 or array.shape[1] != 3 or len(array) == 0:
        raise ShadelabError(f"{what} must be a non-empty (N, 3) array, got shape {array.shape}",
                            name)
    # checked before any conversion allocates: an array view can claim a billion rows
    limit = MAX_MESH_FACES if what == "faces" else MAX_MESH_VERTICES
    if len(array) > limit:
        raise ShadelabError(f"{len(array)} {what}: more than shadelab's limit of {limit}", name)
    return array


def _positions(values, name: str, copy: bool) -> np.ndarray:
    positions = _numeric(values, "vertex positions", name).astype(np.float64, copy=copy)
    if not np.isfinite(positions).all():  # (the whole array first: all(axis=1) is slow)
        bad = ~np.isfinite(positions).all(axis=1)
        raise ShadelabError(f"{int(bad.sum())} of {len(positions)} vertices have non-finite "
                            f"coordinates (NaN or infinity), the first is vertex "
                            f"{int(np.argmax(bad))}", name)
    largest = max(float(positions.max()), -float(positions.min()))  # no |positions| copy
    if largest > MAX_MESH_COORD:
        raise ShadelabError(f"a coordinate is {largest:.3g}; shadelab accepts at most "
                            f"{MAX_MESH_COORD:.0e} in magnitude", name)
    return positions


def _faces(values, vertex_count: int, name: str, copy: bool) -> np.ndarray:
    faces = _numeric(values, "faces", name)
    if faces.dtype.kind == "f":
        if not (np.isfinite(faces).all() and (faces == np.round(faces)).all()):
            raise ShadelabError("face indices must be whole numbers", name)
    low, high = faces.min(), faces.max()
    if low < 0 or high >= vertex_count:
        outside = int(((faces < 0) | (faces >= vertex_count)).any(axis=1).sum())
        raise ShadelabError(f"{outside} faces refer to vertices outside 0..{vertex_count - 1} "
                            f"(indices run from {low:g} to {high:g})", name)
    return faces.astype(INDEX_TYPE, copy=copy)


def _per_vertex(values, shape, what: str, warnings: list[str]) -> np.ndarray | None:
    """(V, 3) float64 values given per vertex, or None (with a warning if they are not)."""
    if values is None:
        return None
    array = np.asarray(values)
    if array.shape != shape or array.dtype.kind not in "iuf":
        warnings.append(f"ignored {what} of shape {array.shape} "
                        f"(expected one per vertex, {shape})")
        return None
    return array.astype(np.float64)


def _file_normals(values, shape, warnings: list[str]) -> np.ndarray | None:
    return _per_vertex(values, shape, "file normals", warnings)


def _colors(values, shape, warnings: list[str]) -> np.ndarray | None:
    """Per-vertex colours in [0, 1], one per vertex (the readers bring them to that range);
    anything else is not used, with a warning."""
    colors = _per_vertex(values, shape, "vertex colours", warnings)
    if colors is None:
        return None
    with np.errstate(invalid="ignore"):
        usable = bool(np.isfinite(colors).all() and (colors >= 0).all() and (colors <= 1).all())
    if not usable:
        warnings.append("ignored vertex colours that are not all finite and within 0..1")
        return None
    return colors


def _nonzero_area(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces whose area is non-zero beyond rounding: |e1 x e2| > ZERO_AREA_SINE |e1| |e2|."""
    solid = np.empty(len(faces), dtype=bool)
    for block, cross, (aa, bb, _) in triangle_vector_blocks(positions, faces):
        double_area = double_areas(cross)
        solid[block] = (double_area > ZERO_AREA_SINE * np.sqrt(aa * bb)) & (double_area > 0)
    return solid
