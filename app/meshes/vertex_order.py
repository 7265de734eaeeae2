"""Each part of a file with its vertices numbered in the order its faces first use them.

A file's numbering can scatter the vertices of neighbouring faces through memory: an
ico-sphere's subdivision numbers each level's midpoints after every coarser vertex, so the
three corners of one face lie megabytes apart. Every pass that reads a face's vertices (the
normals, the edge pairs, the crease fans) then waits on memory. Numbered by first use, a
face's vertices lie near those of the faces just before it.

Only the numbering changes: the faces, their order and corner order, and every position,
normal and colour are the file's. Vertices no face uses keep their order, after the used
ones (validation drops them). A part validation will refuse (faces that are not whole
numbers within range, a coordinate that is not finite) keeps the file's numbering, so that
its message names the file's own vertex (docs/scale.md#vertices-in-first-use-order).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from app.meshes.mesh_data import INDEX_TYPE
from app.meshes.parts import RawMesh, RawPart
from app.native import passes


def in_first_use_order(raw: RawMesh, in_place: bool = False) -> RawMesh:
    """The file's parts, each renumbered (the RawMesh itself where none changes). in_place:
    the parts' faces and positions may be renumbered where they lie, for a reader's own arrays
    that nothing else holds (a 5M-face mesh's are 120 MB: no second copy is kept). Only a
    file of one part is renumbered in place: parts can share one index array (a glTF mesh
    under two nodes)."""
    in_place = in_place and len(raw.parts) == 1
    parts = [_renumbered(part, in_place) for part in raw.parts]
    if all(new is old for new, old in zip(parts, raw.parts, strict=True)):
        return raw
    return RawMesh(parts, raw.warnings)


def first_use_order(faces: np.ndarray, vertex_count: int, in_place: bool = False):
    """(order (V,): the old number of each new vertex, the faces in the new numbers as
    int32), or None where the numbering is already that or the faces are not whole numbers
    in 0..vertex_count - 1 (the faces are then as given). in_place: the new faces may be
    `faces` itself, where it is a writeable int32 array."""
    faces = np.asarray(faces)
    if faces.ndim != 2 or faces.size == 0 or faces.dtype.kind not in "iu":
        return None
    native = passes(len(faces))
    if native is None or faces.dtype != INDEX_TYPE:  # (the compiled pass checks int32 ones)
        if faces.min() < 0 or faces.max() >= vertex_count:
            return None
    if native is not None:  # other index types narrowed, as validation narrows them anyway
        found = native.first_use(faces.astype(INDEX_TYPE, copy=False), vertex_count, in_place)
        return None if found is False else found
    corners = faces.reshape(-1)
    first = np.full(vertex_count, corners.size, dtype=np.int64)  # unused: after every corner
    np.minimum.at(first, corners, np.arange(corners.size))
    order = np.argsort(first, kind="stable")  # ties (the unused) in their own order
    if (order == np.arange(vertex_count)).all():
        return None
    new_index = np.empty(vertex_count, dtype=INDEX_TYPE)
    new_index[order] = np.arange(vertex_count, dtype=INDEX_TYPE)
    renumbered = np.take(new_index, faces)
    if in_place and faces.dtype == INDEX_TYPE and faces.flags.writeable:
        faces[...] = renumbered
        renumbered = faces
    return order.astype(INDEX_TYPE), renumbered


def _renumbered(part: RawPart, in_place: bool) -> RawPart:
    positions = np.asarray(part.positions)
    if positions.ndim != 2 or positions.dtype.kind not in "iuf":
        return part  # for validation to refuse
    found = first_use_order(part.faces, len(positions), in_place)
    if found is None:
        return part
    order, faces = found
    native = passes(len(faces))
    if native is not None and positions.dtype == np.float64 and positions.shape[1] == 3:
        gathered, unfinished = native.gathered_rows(positions, order)
    else:
        gathered = np.take(positions, order, axis=0)
        unfinished = not np.isfinite(gathered).all()
    if unfinished:  # validation names the first such vertex: the file's number, not ours
        if faces is part.faces:  # renumbered where it lay: put back
            faces[...] = np.take(order, faces)
        return part
    if in_place and positions.flags.c_contiguous and positions.flags.writeable:
        # copied back into the reader's array and the gathered one freed at once (a kept
        # second array raised the peak: 674-711 MB -> 711-748 MB at 5M faces)
        positions[...] = gathered
        del gathered
    else:
        positions = gathered
    return replace(part, positions=positions, faces=faces,
                   normals=_taken(part.normals, order), colors=_taken(part.colors, order))


def _taken(values, order):
    """Per-vertex values in the new order (values of another length are left for validation
    to refuse)."""
    if values is None or len(values) != len(order):
        return values
    return np.take(np.asarray(values), order, axis=0)
