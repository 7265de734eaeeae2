"""The whole-array preparation code that the blocked, packed-key fast paths replaced, kept
as the reference they are pinned to (tests/meshes/test_fast_paths.py): edge pairing by a
stable sort of the full keys, crease grouping with the successor built from it, face
geometry and the zero-area test over whole arrays, the group normals as three stacked
bincounts over every corner's stored weight, and the with_normals step made of them. The
weld, the fan walk, the fan split and the corner angle (normals.corner_angle) are the
application's own (their logic did not change, or is pinned elsewhere).
"""

from __future__ import annotations

import numpy as np

from app.meshes.mesh_data import ZERO_AREA_SINE
from app.meshes.normals import CANCELLED, corner_angle, corner_weights
from app.meshes.topology import (
    ANGLE_TOLERANCE,
    _one_fan_vertices,
    _split_fans,
    first_occurrence,
    weld_rows,
)


def triangle_vectors(positions, faces):
    x, y, z = (np.ascontiguousarray(positions[:, axis]) for axis in range(3))
    corner = [np.ascontiguousarray(faces[:, slot]) for slot in range(3)]
    ax, ay, az = (np.take(c, corner[1]) - np.take(c, corner[0]) for c in (x, y, z))
    bx, by, bz = (np.take(c, corner[2]) - np.take(c, corner[0]) for c in (x, y, z))
    cross = np.stack([ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx], axis=1)
    return cross, ax * ax + ay * ay + az * az, bx * bx + by * by + bz * bz, \
        ax * bx + ay * by + az * bz


def nonzero_area(positions, faces):
    cross, aa, bb, _ = triangle_vectors(positions, faces)
    double_area = np.sqrt(np.einsum("ij,ij->i", cross, cross))
    return (double_area > ZERO_AREA_SINE * np.sqrt(aa * bb)) & (double_area > 0)


def face_geometry(positions, faces):
    cross, aa, bb, ab = triangle_vectors(positions, faces)
    double_area = np.sqrt(np.einsum("ij,ij->i", cross, cross))
    normals = cross / np.where(double_area > 0, double_area, 1.0)[:, None]
    angles = np.empty((len(faces), 3))
    angles[:, 0] = corner_angle(double_area, ab)
    angles[:, 1] = corner_angle(double_area, aa - ab)
    angles[:, 2] = np.maximum(np.pi - angles[:, 0] - angles[:, 1], 0.0)
    return normals, double_area, angles


def group_normals(group, group_count, face_normals, weights):
    summed = np.stack([np.bincount(group, minlength=group_count,
                                   weights=(weights * face_normals[:, axis:axis + 1]).ravel())
                       for axis in range(3)], axis=1)
    total = np.bincount(group, weights=weights.ravel(), minlength=group_count)
    length = np.sqrt(np.einsum("ij,ij->i", summed, summed))
    cancelled = ~(length > CANCELLED * total)
    unit = summed / np.where(cancelled, 1.0, length)[:, None]
    if cancelled.any():
        unit[cancelled] = face_normals[first_occurrence(group, group_count)[cancelled] // 3]
    return unit, int(cancelled.sum())


def edge_pairs(faces, vertex_count):
    """(first, second, watertight) with pairs in full-key order, as the stable sort gives."""
    start = faces.ravel().astype(np.int64)
    end = np.roll(faces, -1, axis=1).ravel().astype(np.int64)
    key = np.minimum(start, end) * vertex_count + np.maximum(start, end)
    order = np.argsort(key, kind="stable")
    ordered = key[order]
    same = ordered[1:] == ordered[:-1]
    watertight = len(key) % 2 == 0 and bool(same[0::2].all()) and not same[1::2].any()
    if watertight:
        first, second = order[0::2], order[1::2]
    else:
        alone = np.ones(len(same) + 2, dtype=bool)
        alone[1:-1] = ~same
        pair_start = np.flatnonzero(same & alone[:-2] & alone[2:])
        first, second = order[pair_start], order[pair_start + 1]
    opposite = start[first] == end[second]
    return first[opposite], second[opposite], watertight


def crease_groups(faces, face_normals, crease_angle, vertex_count):
    first, second, watertight = edge_pairs(faces, vertex_count)
    corner_vertex = faces.ravel().astype(np.int64)
    unsplit = corner_vertex, vertex_count, watertight, np.arange(vertex_count)
    if crease_angle >= 180.0:
        return unsplit
    face_a, face_b = first // 3, second // 3
    chord_squared = np.zeros(len(first))
    for axis in range(3):
        difference = face_normals[face_a, axis] - face_normals[face_b, axis]
        chord_squared += difference * difference
    limit = 2 * np.sin(min(np.radians(crease_angle) + ANGLE_TOLERANCE, np.pi) / 2)
    joined = chord_squared <= limit**2
    first, second = first[joined], second[joined]
    successor = np.arange(faces.size)
    successor[first] = np.where(second % 3 == 2, second - 2, second + 1)
    successor[second] = np.where(first % 3 == 2, first - 2, first + 1)
    valence = np.bincount(corner_vertex, minlength=vertex_count)
    several = ~_one_fan_vertices(successor, corner_vertex, valence)
    if not several.any():
        return unsplit
    return _split_fans(successor, corner_vertex, valence, several, watertight)


def with_computed_normals(mesh, weighting, crease_angle):
    """(positions, normals, faces, center, welded vertices, splits, watertight, cancelled)
    of with_normals for computed normals, as the whole-array code made them."""
    welded_id, welded_first = weld_rows(mesh.positions)
    welded_positions = mesh.positions[welded_first]
    welded_faces = welded_id[mesh.faces]
    face_normals, double_area, angles = face_geometry(welded_positions, welded_faces)
    group, group_count, watertight, group_vertex = crease_groups(
        welded_faces, face_normals, crease_angle, len(welded_first))
    weights = corner_weights(weighting, double_area, angles)
    group_normal, cancelled = group_normals(group, group_count, face_normals, weights)
    positions = welded_positions[group_vertex]
    center = (positions.min(axis=0) + positions.max(axis=0)) / 2
    return (positions - center, group_normal, group.reshape(-1, 3), center, len(welded_first),
            group_count - len(welded_first), watertight, cancelled)
