"""OFF reader: counts checked against the file size, polygons triangulated correctly.

shadelab reads OFF itself: trimesh's reader fans polygons (wrong when concave) and fails on
files that mix triangles with polygons of five or more corners.
"""

from __future__ import annotations

import re

import numpy as np

from app.meshes.polygons import PolygonError, triangulate_faces

_HEADER = re.compile(r"^\s*(ST)?(C)?(N)?(4)?(n)?OFF(?=\s)", re.IGNORECASE)
# the fewest bytes a vertex line ("0 0 0\n") and a face line ("3 0 1 2\n") can take
MIN_VERTEX_BYTES, MIN_FACE_BYTES = 6, 8


class OffError(ValueError):
    """A malformed OFF file."""


def read_off(data: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """OFF bytes -> (positions (V, 3), triangles (F, 3), normals (V, 3) or None)."""
    text = data.decode("utf-8", errors="replace")
    text = re.sub(r"#[^\n\r]*", "", text)
    header = _HEADER.match(text)
    if header is None:
        raise OffError("does not start with an OFF header")
    if header.group(4) or header.group(5):
        raise OffError("homogeneous (4OFF) and n-dimensional (nOFF) files are not supported")
    has_normals = bool(header.group(3))
    lines = [line for line in text[header.end():].splitlines() if line.strip()]
    if not lines:
        raise OffError("has no vertex/face count line")
    vertex_count, face_count = _counts(lines[0], len(data))
    vertex_lines = lines[1:1 + vertex_count]
    face_lines = lines[1 + vertex_count:1 + vertex_count + face_count]
    if len(vertex_lines) < vertex_count or len(face_lines) < face_count:
        raise OffError(f"declares {vertex_count} vertices and {face_count} faces but ends after "
                       f"{len(vertex_lines)} vertices and {len(face_lines)} faces (truncated?)")
    vertex_values = _rows(vertex_lines, 6 if has_normals else 3, "vertex")
    positions = vertex_values[:, :3]
    normals = vertex_values[:, 3:6] if has_normals else None
    return positions, _faces(face_lines, positions), normals


def _counts(line: str, file_size: int) -> tuple[int, int]:
    values = line.split()
    try:
        vertex_count, face_count = int(values[0]), int(values[1])
    except (IndexError, ValueError):
        raise OffError(f"the count line {line.strip()!r} is not 'vertices faces edges'") from None
    if vertex_count < 0 or face_count < 0:
        raise OffError(f"declares negative counts ({vertex_count} vertices, {face_count} faces)")
    needed = vertex_count * MIN_VERTEX_BYTES + face_count * MIN_FACE_BYTES
    if needed > file_size:  # refused before anything is allocated
        raise OffError(f"declares {vertex_count} vertices and {face_count} faces, which need at "
                       f"least {needed} bytes, but the file has {file_size}")
    return vertex_count, face_count


def _rows(lines: list[str], columns: int, what: str) -> np.ndarray:
    """The first `columns` numbers of each line (colours and other extras are ignored)."""
    try:
        rows = [line.split()[:columns] for line in lines]
        values = np.array(rows, dtype=np.float64)
    except ValueError:
        values = None
    if values is None or values.shape != (len(lines), columns):
        raise OffError(f"a {what} line does not hold {columns} numbers")
    return values


def _faces(lines: list[str], positions: np.ndarray) -> np.ndarray:
    """Face lines ("n i1 .. in [colour]") -> triangles, each polygon triangulated correctly."""
    try:
        return triangulate_faces(positions, _polygon_rows(lines))
    except PolygonError as exc:
        raise OffError(f"face {exc.index}: {exc}") from None


def _polygon_rows(lines: list[str]):
    """The indices of each face: an (F, k) array when all faces are alike, else a list."""
    tokens = " ".join(lines).split()
    first = lines[0].split() if lines else ["3"]
    width = len(first)
    if len(tokens) == width * len(lines) and first[0].isdigit() and width == int(first[0]) + 1:
        try:  # every face line alike and without extras: read them all at once
            table = np.array(tokens, dtype=np.int64).reshape(len(lines), width)
        except ValueError:
            raise OffError("a face line holds something other than integer indices") from None
        if (table[:, 0] == width - 1).all():
            return table[:, 1:]
    try:
        rows = [line.split() for line in lines]
        polygons = [[int(value) for value in row[1:int(row[0]) + 1]] for row in rows]
        corner_counts = np.array([int(row[0]) for row in rows], dtype=np.int64)
    except ValueError:
        raise OffError("a face line holds something other than integer indices") from None
    lengths = np.array([len(polygon) for polygon in polygons], dtype=np.int64)
    if (lengths != corner_counts).any():
        raise OffError("a face line has fewer indices than its count says")
    return polygons
