"""with_normals: a loaded mesh welded, oriented, with vertex normals adopted or computed,
creases split and recentred: what the layout consumes (app/layout/build.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from app.errors import ShadelabError
from app.meshes.mesh_data import INDEX_TYPE, MeshData, MeshOrigin
from app.meshes.normals import group_normals, unit_rows, vertex_sums
from app.meshes.orientation import (
    VolumeSum,
    box_center,
    normals_follow_winding,
    orientation,
    reversed_winding,
    signed_volume,
)
from app.meshes.topology import crease_groups, weld_rows
from app.native import passes
from app.scene import NORMAL_SOURCES, WINDINGS, SceneObject


@dataclass(frozen=True)
class MeshWithNormals:
    """Welded, normals computed, creases split, recentred: what the layout consumes."""

    positions: np.ndarray  # (V, 3) float64, relative to `center`
    normals: np.ndarray  # (V, 3) float64, unit length
    faces: np.ndarray  # (F, 3) int32 (INDEX_TYPE)
    center: np.ndarray  # (3,) float64 bounding-box centre in the file's coordinates
    normal_source: str  # what was used: "file" | "angle" | "area" | "uniform"
    welded_vertices: int  # vertex count after welding by position
    crease_splits: int  # vertices added by crease splitting
    watertight: bool  # every edge (of the position-welded mesh) shared by exactly two faces
    source: MeshOrigin  # the validated mesh's names and counts (not its arrays)
    warnings: tuple[str, ...] = ()  # the source's warnings and any found while preparing
    colors: np.ndarray | None = None  # (V, 3) float64 per-vertex kd, or None
    closed: bool = False  # watertight and consistently wound (app/meshes/orientation.py)
    signed_volume: float = 0.0  # as read (negative: wound inwards); 0 unless closed
    winding_reversed: bool = False  # closed and wound inwards, drawn reversed
    colour_splits: int = 0  # vertices added where one vertex had corners of several colours

    def without_arrays(self) -> MeshWithNormals:
        """This mesh's counts and flags without the memory of its arrays: positions, normals
        and colours become read-only NaN placeholders of the same shapes, the faces an index
        no vertex has, none of them holding memory. Any use of them shows (NaN fails every
        finite check, the index every gather). For a capture whose driver already holds the
        buffers it draws (docs/scale.md#host-arrays-let-go-once-uploaded)."""
        return replace(self, positions=placeholder(self.positions, np.nan),
                       normals=placeholder(self.normals, np.nan),
                       faces=placeholder(self.faces, np.iinfo(self.faces.dtype).max),
                       colors=None if self.colors is None else placeholder(self.colors, np.nan))


def placeholder(array: np.ndarray, value) -> np.ndarray:
    """A read-only array of `array`'s shape and type, every element `value`, in no memory."""
    return np.broadcast_to(np.array(value, dtype=array.dtype), array.shape)


def with_normals(mesh: MeshData, normals: str = SceneObject.normals,
                 crease_angle: float = SceneObject.crease_angle,
                 winding: str = SceneObject.winding) -> MeshWithNormals:
    """Weld by position, orient, compute or adopt normals, split creases, recentre.

    normals="file" adopts the file's normals where they are valid; those vertices are not
    crease-split (the file's own hard edges survive through the weld by position and normal).
    Zero or non-finite file normals, and every other choice, are computed and crease-split.
    winding="outward" reverses a closed mesh wound inwards (its file normals too, where they
    followed the inward winding); "file" keeps the winding as read. A vertex whose corners
    have different colours is split, one vertex per colour (colour seams are not shading
    seams: the normals are computed before the split).
    """
    if winding not in WINDINGS:
        raise ShadelabError(f"winding must be one of {', '.join(WINDINGS)}, got {winding!r}",
                            mesh.name)
    if normals not in NORMAL_SOURCES:
        raise ShadelabError(f"normals must be one of {', '.join(NORMAL_SOURCES)}, "
                            f"got {normals!r}", mesh.name)
    try:
        crease = float(crease_angle)
    except (TypeError, ValueError):
        crease = math.nan
    if not 0.0 <= crease <= 180.0:
        raise ShadelabError(f"crease_angle must be 0..180 degrees, got {crease_angle!r}",
                            mesh.name)
    return _with_normals(mesh, normals, crease, winding)


def _with_normals(mesh: MeshData, normals: str, crease_angle: float,
                  winding: str) -> MeshWithNormals:
    warnings = list(mesh.warnings)
    welded_id, welded_first = weld_rows(mesh.positions)
    if len(welded_first) == len(mesh.positions):  # nothing to weld (numbered in order)
        welded_positions, welded_faces = mesh.positions, mesh.faces
    else:
        welded_positions = np.take(mesh.positions, welded_first, axis=0)
        welded_faces = np.take(welded_id, mesh.faces).astype(INDEX_TYPE)
    pairing = orientation(welded_positions, welded_faces)  # handed on to crease grouping
    closed, watertight = pairing.closed, pairing.watertight
    mesh_faces = mesh.faces

    file_unit = file_valid = None
    if normals == "file" and mesh.normals is not None:
        file_unit, file_valid = unit_rows(mesh.normals)
        invalid = int((~file_valid).sum())
        if invalid:
            warnings.append(f"{invalid} of {len(file_valid)} file normals are zero-length or "
                            "not finite: recomputed (angle-weighted)")
    weighting = "angle" if normals == "file" else normals
    adopt_file = file_valid is not None and file_valid.all()  # the file's normals everywhere
    sums, volume = None, 0.0
    # every vertex made below is a copy of a welded position, and every welded position is
    # used: this box is the finished mesh's too (one pass over the positions, not two)
    center = box_center(welded_positions)
    if closed and adopt_file:
        volume = signed_volume(welded_positions, welded_faces, center)
    elif closed:  # the normals' face pass sums the volume too: no pass of its own
        summed_volume = VolumeSum(welded_positions, center)
        sums = vertex_sums(welded_positions, welded_faces, weighting, summed_volume)
        volume = summed_volume.value
    reverse = winding == "outward" and closed and volume < 0
    if reverse:
        warnings.append(f"closed and wound inwards (signed volume {volume:.3g}):"
                        " drawn with its winding reversed")
        if file_unit is not None and normals_follow_winding(mesh.positions, mesh_faces,
                                                            file_unit, file_valid):
            file_unit = -file_unit  # they pointed inwards with the faces: outwards now
        mesh_faces = reversed_winding(mesh_faces)
        welded_faces = reversed_winding(welded_faces)
        pairing = None  # the directed edges changed: crease grouping pairs them again
        sums = None  # and the normals are summed again over the reversed faces

    if adopt_file:
        vertex_id, vertex_first = weld_rows(np.hstack([mesh.positions, file_unit]))
        positions = mesh.positions[vertex_first]
        vertex_normals = file_unit[vertex_first]
        faces = vertex_id[mesh_faces]
        source, splits = "file", 0
    else:
        if sums is None:
            sums = vertex_sums(welded_positions, welded_faces, weighting)
        face_normals, vertex_summed, vertex_total = sums
        del sums
        group, group_count, watertight, group_vertex = crease_groups(
            welded_positions, welded_faces, face_normals, crease_angle, pairing)
        del face_normals
        group_normal, cancelled = group_normals(
            group, group_count, welded_positions, welded_faces, weighting, vertex_summed,
            vertex_total)
        del vertex_summed, vertex_total
        if cancelled:
            warnings.append(f"{cancelled} vertex normals cancelled out (opposing faces): "
                            "they use the normal of their first face")
        if file_valid is None or not file_valid.any():
            if group_count == len(welded_positions):  # no split: the welded vertices as they are
                positions = welded_positions
            else:
                positions = np.take(welded_positions, group_vertex, axis=0)
            vertex_normals, faces = group_normal, group.reshape(-1, 3)
            source, splits = weighting, group_count - len(welded_first)
        else:  # some file normals valid: those corners keep them, the rest are computed
            positions, vertex_normals, faces, splits = _mixed(
                mesh, mesh_faces, file_unit, file_valid, group, group_vertex, group_normal)
            source = "file"

    colors, colour_splits = None, 0
    if mesh.colors is not None:
        positions, vertex_normals, faces, colors, colour_splits = _split_by_colour(
            positions, vertex_normals, faces, mesh.colors, mesh_faces)
    faces = faces.astype(INDEX_TYPE, copy=False)
    native = passes(len(positions))
    recentred = positions - center if native is None else native.recentred(positions, center)
    return MeshWithNormals(recentred, vertex_normals, faces, center, source,
                           len(welded_first), int(splits), bool(watertight), mesh.origin(),
                           tuple(warnings), colors=colors, closed=closed,
                           signed_volume=volume,
                           winding_reversed=reverse, colour_splits=colour_splits)


def _split_by_colour(positions, normals, faces, mesh_colors, mesh_faces):
    """Each output vertex split by the colours of its corners (the mesh vertex colour each
    corner came from): a vertex keeps its number for the colour of its first corner; other
    colours are added after the existing vertices, in order of first corner."""
    colour_id, colour_first = weld_rows(mesh_colors)
    corner_colour = np.take(colour_id, mesh_faces.ravel())
    corner_vertex = faces.ravel().astype(np.int64)
    key = corner_vertex * len(colour_first) + corner_colour
    unique_keys, first_corner, inverse = np.unique(key, return_index=True, return_inverse=True)
    vertex_of_key = unique_keys // len(colour_first)
    colour_of_key = np.take(colour_first, unique_keys % len(colour_first))
    if len(unique_keys) == len(positions):  # no colour seam: numbering unchanged
        colors = np.empty((len(positions), 3))
        colors[vertex_of_key] = mesh_colors[colour_of_key]
        return positions, normals, faces, colors, 0
    # the primary key of each vertex: its smallest first corner (keys sorted by vertex)
    by_vertex = np.lexsort((first_corner, vertex_of_key))
    primary = np.zeros(len(unique_keys), dtype=bool)
    starts = np.ones(len(by_vertex), dtype=bool)
    starts[1:] = vertex_of_key[by_vertex[1:]] != vertex_of_key[by_vertex[:-1]]
    primary[by_vertex[starts]] = True
    extra = np.flatnonzero(~primary)
    extra = extra[np.argsort(first_corner[extra], kind="stable")]
    number = np.empty(len(unique_keys), dtype=np.int64)
    number[primary] = vertex_of_key[primary]
    number[extra] = len(positions) + np.arange(len(extra))
    source = np.concatenate([np.arange(len(positions)), vertex_of_key[extra]])
    key_of_number = np.empty(len(source), dtype=np.int64)
    key_of_number[number] = np.arange(len(unique_keys))
    colors = mesh_colors[colour_of_key[key_of_number]]
    new_faces = np.take(number, inverse.ravel()).reshape(-1, 3)
    return positions[source], normals[source], new_faces, colors, len(extra)


def _mixed(mesh, mesh_faces, file_unit, file_valid, group, group_vertex, group_normal):
    """Corners with a valid file normal weld by (position, normal); the others use `group`."""
    file_id, file_first = weld_rows(np.hstack([mesh.positions, file_unit]))
    corner_vertex = mesh_faces.ravel()
    valid = file_valid[corner_vertex]
    key = np.where(valid, file_id[corner_vertex], len(file_first) + group)
    _, first_corner, vertex_of_corner = np.unique(key, return_index=True, return_inverse=True)
    order = np.argsort(first_corner)  # number vertices by first corner: deterministic
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    vertex_of_corner = rank[vertex_of_corner.ravel()]
    first_corner = first_corner[order]
    from_file = valid[first_corner]
    representative = corner_vertex[first_corner]
    positions = mesh.positions[representative]
    normals = np.where(from_file[:, None], file_unit[representative],
                       group_normal[group[first_corner]])
    computed_groups = group[first_corner[~from_file]]
    splits = len(computed_groups) - len(np.unique(group_vertex[computed_groups]))
    return positions, normals, vertex_of_corner.reshape(-1, 3), splits
