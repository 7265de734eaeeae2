"""with_normals: a loaded mesh welded, with vertex normals adopted or computed, creases
split and recentred: what the layout consumes (app/layout/build.py)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.errors import ShadelabError
from app.meshes.mesh_data import MeshData
from app.meshes.normals import corner_weights, face_geometry, group_normals, unit_rows
from app.meshes.topology import crease_groups, edge_pairs, weld_rows
from app.scene import NORMAL_SOURCES, SceneObject


@dataclass(frozen=True)
class MeshWithNormals:
    """Welded, normals computed, creases split, recentred: what the layout consumes."""

    positions: np.ndarray  # (V, 3) float64, relative to `center`
    normals: np.ndarray  # (V, 3) float64, unit length
    faces: np.ndarray  # (F, 3) int64
    center: np.ndarray  # (3,) float64 bounding-box centre in the file's coordinates
    normal_source: str  # what was used: "file" | "angle" | "area" | "uniform"
    welded_vertices: int  # vertex count after welding by position
    crease_splits: int  # vertices added by crease splitting
    watertight: bool  # every edge (of the position-welded mesh) shared by exactly two faces
    source: MeshData
    warnings: tuple[str, ...] = ()  # the source's warnings and any found while preparing


def with_normals(mesh: MeshData, normals: str = SceneObject.normals,
                 crease_angle: float = SceneObject.crease_angle) -> MeshWithNormals:
    """Weld by position, compute or adopt normals, split creases, recentre.

    normals="file" adopts the file's normals where they are valid; those vertices are not
    crease-split (the file's own hard edges survive through the weld by position and normal).
    Zero or non-finite file normals, and every other choice, are computed and crease-split.
    """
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
    return _with_normals(mesh, normals, crease)


def _with_normals(mesh: MeshData, normals: str, crease_angle: float) -> MeshWithNormals:
    warnings = list(mesh.warnings)
    welded_id, welded_first = weld_rows(mesh.positions)
    if len(welded_first) == len(mesh.positions):  # nothing to weld (numbered in order)
        welded_positions, welded_faces = mesh.positions, mesh.faces
    else:
        welded_positions = np.take(mesh.positions, welded_first, axis=0)
        welded_faces = np.take(welded_id, mesh.faces)
    face_normals, double_area, angles = face_geometry(welded_positions, welded_faces)

    file_unit = file_valid = None
    if normals == "file" and mesh.normals is not None:
        file_unit, file_valid = unit_rows(mesh.normals)
        invalid = int((~file_valid).sum())
        if invalid:
            warnings.append(f"{invalid} of {len(file_valid)} file normals are zero-length or "
                            "not finite: recomputed (angle-weighted)")
    weighting = "angle" if normals == "file" else normals

    if file_valid is not None and file_valid.all():  # adopt the file's normals everywhere
        watertight = edge_pairs(welded_faces, len(welded_first))[2]
        vertex_id, vertex_first = weld_rows(np.hstack([mesh.positions, file_unit]))
        positions = mesh.positions[vertex_first]
        vertex_normals = file_unit[vertex_first]
        faces = vertex_id[mesh.faces]
        source, splits = "file", 0
    else:
        group, group_count, watertight, group_vertex = crease_groups(
            welded_faces, face_normals, crease_angle, len(welded_first))
        weights = corner_weights(weighting, double_area, angles)
        group_normal, cancelled = group_normals(group, group_count, face_normals, weights)
        if cancelled:
            warnings.append(f"{cancelled} vertex normals cancelled out (opposing faces): "
                            "they use the normal of their first face")
        if file_valid is None or not file_valid.any():
            positions = np.take(welded_positions, group_vertex, axis=0)
            vertex_normals, faces = group_normal, group.reshape(-1, 3)
            source, splits = weighting, group_count - len(welded_first)
        else:  # some file normals valid: those corners keep them, the rest are computed
            positions, vertex_normals, faces, splits = _mixed(
                mesh, file_unit, file_valid, welded_positions, group, group_vertex, group_normal)
            source = "file"

    low, high = positions.min(axis=0), positions.max(axis=0)
    center = (low + high) / 2
    return MeshWithNormals(positions - center, vertex_normals, faces, center, source,
                        len(welded_first), int(splits), bool(watertight), mesh, tuple(warnings))


def _mixed(mesh, file_unit, file_valid, welded_positions, group, group_vertex, group_normal):
    """Corners with a valid file normal weld by (position, normal); the others use `group`."""
    file_id, file_first = weld_rows(np.hstack([mesh.positions, file_unit]))
    corner_vertex = mesh.faces.ravel()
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
