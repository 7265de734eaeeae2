"""Provoking-vertex layout: the vertex and index buffers of the modes that read a face slot.

Each triangle's index triple is rotated so that its provoking vertex is a vertex that no
other triangle uses as provoking; that vertex's face slot carries the triangle's face normal
and centroid. Flat mode reads the face slot through a `flat` output. Modes that need no face
slot draw the mesh's own vertices instead (app/layout/shared.py); which mode draws which is
the Mode table's `face_slot` (app/layout/per_mode.py, docs/buffers.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from app.errors import ShadelabError
from app.layout.matching import UNMATCHED, match_corners
from app.meshes import MeshWithNormals

# The provoking-vertex convention, recorded once: GL's default, LAST_VERTEX_CONVENTION, so
# corner 2 of every index triple is the provoking vertex. The GPU renderer sets it on the
# context explicitly and the reference reads PROVOKING_CORNER.
PROVOKING = "last"
PROVOKING_CORNER = 2

# The vertex format, the one place it is defined: GLSL name, float32 components, and whether
# it belongs to each vertex ("vertex": every layout has it) or to the face slot ("face": only
# the provoking layout has it). A layout's field is the name without "in_".
ATTRIBUTES = (
    ("in_position", 3, "vertex"),
    ("in_normal", 3, "vertex"),
    ("in_face_normal", 3, "face"),
    ("in_face_centroid", 3, "face"),
    ("in_color", 3, "vertex"),  # per-vertex kd
    ("in_face_color", 3, "face"),  # the colour at the triangle's centroid (flat)
)
VERTEX_ATTRIBUTES = tuple(a for a in ATTRIBUTES if a[2] == "vertex")
# Held only by the layouts of meshes with per-vertex colours (their field is None otherwise),
# read only by programs compiled with VERTEX_COLORS: a mesh without colours pays nothing.
COLOR_ATTRIBUTES = ("in_color", "in_face_color")


def vertex_format(attributes) -> str:
    """moderngl's buffer format for interleaved float32 attributes ("3f 3f ...")."""
    return " ".join(f"{n}f" for _, n, _ in attributes)


def interleave(layout, attributes) -> np.ndarray:
    """(N, components) float32: the layout's attribute arrays side by side, in order."""
    return np.ascontiguousarray(
        np.hstack([getattr(layout, name.removeprefix("in_")) for name, _, _ in attributes]),
        dtype=np.float32)


class BufferArrays:
    """What the renderer needs of a layout: its attribute arrays (`attributes`, in order; a
    field per attribute, named without "in_"), `indices` (F, 3) and whether it has the face
    slot."""

    kinds: tuple = ()  # the ATTRIBUTES a layout of this kind can hold
    has_face_slot: bool = False

    @property
    def attributes(self) -> tuple:
        """The attributes this layout holds, in order (the colours only where it has them)."""
        return tuple(a for a in self.kinds if a[0] not in COLOR_ATTRIBUTES
                     or getattr(self, a[0].removeprefix("in_")) is not None)

    @property
    def vertex_count(self) -> int:
        return len(self.position)

    @property
    def face_count(self) -> int:
        return len(self.indices)

    def interleaved(self) -> np.ndarray:
        """(N, components) float32 in `attributes` order, ready for one VBO."""
        return interleave(self, self.attributes)

    def take_interleaved(self) -> np.ndarray:
        """interleaved() for the GPU upload, whose driver keeps its own copy: a layout that
        holds the buffer lets it go here (SharedLayout); this one stacks its fields anew."""
        return self.interleaved()


@dataclass(frozen=True)
class Layout(BufferArrays):
    position: np.ndarray  # (N, 3) float32, model space (recentred)
    normal: np.ndarray  # (N, 3) float32, smooth unit normal
    face_normal: np.ndarray  # (N, 3) float32, face slot: meaningful at provoking vertices
    face_centroid: np.ndarray  # (N, 3) float32, face slot
    indices: np.ndarray  # (F, 3) uint32, rows rotated so row[PROVOKING_CORNER] is provoking
    source_vertex: np.ndarray  # (N,) int64, the prepared-mesh vertex each one copies
    color: np.ndarray | None = None  # (N, 3) float32 per-vertex kd, or None (no colours)
    face_color: np.ndarray | None = None  # (N, 3) float32 face slot: the centroid's colour

    kinds = ATTRIBUTES
    has_face_slot = True


FRAME_BLOCK = 32768  # faces per block of face-slot work: its temporaries stay in cache


def _face_frames(positions_by_axis: np.ndarray, corners: np.ndarray):
    """Float64 unit face normals (right-handed from the winding) and centroids, per axis.

    positions_by_axis is (3, V), corners (3, F): one contiguous row per axis and per corner,
    which gathers and combines twice as fast as (F, 3) rows. Returns (n_x, n_y, n_z),
    (c_x, c_y, c_z), each (F,); the arithmetic is exactly np.cross, np.linalg.norm and
    (p0 + p1 + p2) / 3, so the results are bit for bit those of the row formulas.
    """
    p = [[axis[corner] for corner in corners] for axis in positions_by_axis]  # p[axis][corner]
    edge_1 = [axis[1] - axis[0] for axis in p]
    edge_2 = [axis[2] - axis[0] for axis in p]
    normal = [edge_1[(k + 1) % 3] * edge_2[(k + 2) % 3] - edge_1[(k + 2) % 3] * edge_2[(k + 1) % 3]
              for k in range(3)]
    length = np.sqrt(normal[0] * normal[0] + normal[1] * normal[1] + normal[2] * normal[2])
    has_area = length > 0  # a zero-area triangle keeps a zero normal, never NaN
    for component in normal:
        np.divide(component, length, out=component, where=has_area)
    centroid = [(axis[0] + axis[1] + axis[2]) / 3.0 for axis in p]
    return normal, centroid


def _face_slots(positions, faces, provoking_vertex, vertex_total):
    """(N, 3) float32 face normal and centroid slots, filled at each face's provoking vertex."""
    positions_by_axis = np.ascontiguousarray(positions.T)
    corners = np.ascontiguousarray(faces.T)
    # Filled axis by axis as (3, N): 1-D scatters are ~2x faster than into (N, 3) columns.
    normal_by_axis = np.zeros((3, vertex_total), dtype=np.float32)
    centroid_by_axis = np.zeros((3, vertex_total), dtype=np.float32)
    # Blocks, not one pass: the float64 temporaries of a 1M-face pass cost more in page
    # faults and cache misses than the arithmetic (measured ~4x slower on a first call).
    for start in range(0, len(faces), FRAME_BLOCK):
        block = slice(start, start + FRAME_BLOCK)
        normal, centroid = _face_frames(positions_by_axis, corners[:, block])
        rows = provoking_vertex[block]
        for axis in range(3):  # assignment rounds float64 to nearest float32, like astype
            normal_by_axis[axis][rows] = normal[axis]
            centroid_by_axis[axis][rows] = centroid[axis]
    return np.ascontiguousarray(normal_by_axis.T), np.ascontiguousarray(centroid_by_axis.T)


def _face_colour_slot(colors, faces, provoking_vertex, vertex_total):
    """(N, 3) float32: each face's colour at its centroid, (c0 + c1 + c2) / 3 in float64, at
    its provoking vertex (zero elsewhere, like the other face slots)."""
    slot = np.zeros((vertex_total, 3), dtype=np.float32)
    corner = [colors[faces[:, k]] for k in range(3)]
    slot[provoking_vertex] = (corner[0] + corner[1] + corner[2]) / 3.0
    return slot


def _rotate(faces: np.ndarray, provoking: np.ndarray) -> np.ndarray:
    """Cyclic rotation of each triple (winding kept) putting corner `provoking` last."""
    flat = faces.ravel()
    row_start = np.arange(0, flat.size, 3, dtype=np.intp)
    rotated = np.empty_like(faces)
    for slot in range(3):  # slot j takes corner provoking + j - PROVOKING_CORNER
        rotated[:, slot] = flat[row_start + (provoking + (slot - PROVOKING_CORNER)) % 3]
    return rotated


def _check(mesh: MeshWithNormals) -> None:
    name = mesh.source.name
    faces, vertex_count = mesh.faces, len(mesh.positions)
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0:
        raise ShadelabError(f"layout needs (F, 3) triangles, got shape {faces.shape}", name)
    if faces.min() < 0 or faces.max() >= vertex_count:
        raise ShadelabError(f"face index out of range 0..{vertex_count - 1}", name)
    if vertex_count + len(faces) > np.iinfo(np.int32).max:
        raise ShadelabError(f"too large for 32-bit indices: {vertex_count} vertices, "
                            f"{len(faces)} faces", name)


def build_layout(mesh: MeshWithNormals) -> Layout:
    """Rotate every triangle onto a provoking vertex of its own, duplicating only where needed."""
    _check(mesh)
    faces = mesh.faces.astype(np.intp, copy=False)  # intp: the fast index type
    vertex_count = len(mesh.positions)
    valence = np.bincount(faces.ravel(), minlength=vertex_count)
    tri_corner = match_corners(faces, valence)
    unmatched = np.flatnonzero(tri_corner == UNMATCHED)
    # A triangle with no free corner provokes from a copy of the corner already in the
    # provoking position, so its triple is not rotated.
    provoking = np.where(tri_corner == UNMATCHED, np.int8(PROVOKING_CORNER), tri_corner)

    # Keep only referenced vertices, in their original order; duplicates follow, in face order.
    used = valence > 0
    kept_vertices = np.flatnonzero(used)
    if len(kept_vertices) < vertex_count:
        faces_kept = (np.cumsum(used) - 1)[faces]
    else:
        faces_kept = faces
    indices = _rotate(faces_kept, provoking)
    indices[unmatched, PROVOKING_CORNER] = len(kept_vertices) + np.arange(len(unmatched))
    source_vertex = np.concatenate([kept_vertices, faces[unmatched, PROVOKING_CORNER]])

    face_normal, face_centroid = _face_slots(
        mesh.positions, faces, indices[:, PROVOKING_CORNER], len(source_vertex))
    # Rounding commutes with copying rows, so round the (smaller) source arrays first;
    # np.take copies rows several times faster than fancy indexing does.
    colors = getattr(mesh, "colors", None)
    return Layout(
        position=np.take(mesh.positions.astype(np.float32), source_vertex, axis=0),
        normal=np.take(mesh.normals.astype(np.float32), source_vertex, axis=0),
        face_normal=face_normal,
        face_centroid=face_centroid,
        indices=indices.astype(np.uint32),
        source_vertex=source_vertex.astype(np.int64, copy=False),
        color=None if colors is None else np.take(colors.astype(np.float32), source_vertex,
                                                  axis=0),
        face_color=None if colors is None else _face_colour_slot(
            colors, faces, indices[:, PROVOKING_CORNER], len(source_vertex)),
    )
