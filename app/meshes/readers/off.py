"""OFF (Geomview's Object File Format) read as tokens (docs/mesh-readers.md#off).

Header: an optional [ST][C][N] prefix and OFF (any letter case), the counts following it
directly ("OFF8 6 12", as some writers glue them) or after any whitespace; 4OFF, nOFF and
binary OFF are refused. Vertex records: x y z, then nx ny nz (N), then a colour (C: r g b [a],
integers 0..255 or reals 0..1), then s t (ST). Face records: n i1 .. in, then an optional
face colour (ignored, with a warning). A record normally starts a line and its line's
remaining numbers are its colour; one that runs over several lines is read on across them,
and records written back to back without colours are read as a plain stream of numbers.
Polygons are triangulated by app.meshes.polygons (concave ones ear-clipped).
"""

from __future__ import annotations

import re

import numpy as np

from app.errors import ShadelabError
from app.meshes.parts import RawMesh, RawPart
from app.meshes.polygons import PolygonError, triangulate_faces
from app.meshes.readers.colors import filled, normalised
from app.meshes.readers.errors import FormatError
from app.meshes.readers.mtl import DEFAULTS
from app.meshes.readers.numbers import parse_floats
from app.meshes.readers.text import ascii_text, chunks

_HEADER = re.compile(rb"^(ST)?(C)?(N)?(4)?(n)?OFF", re.IGNORECASE)
# the fewest bytes a vertex record ("0 0 0\n") and a face record ("3 0 1 2\n") can take
MIN_VERTEX_BYTES, MIN_FACE_BYTES = 6, 8


def read_off(data: bytes, label: str) -> RawMesh:
    """An OFF file as one part; a FormatError names what is wrong."""
    text = ascii_text(data)
    values, lines, header = _values(text)
    texture, color, normal = (bool(group) for group in header.groups()[:3])
    if len(values) < 2:
        raise FormatError("has no vertex/face count line")
    vertex_count, face_count = _counts(values[:2], len(data))
    warnings: list[str] = []
    width = 3 + 3 * normal
    vertex_values, vertex_colors, next_token = _vertex_records(
        values, lines, 2, vertex_count, width, color, texture)
    positions = vertex_values[:, :3]
    normals = vertex_values[:, 3:6] if normal else None
    if face_count == 0:
        raise ShadelabError(f"has no faces (a point cloud of {vertex_count} points)", label)
    polygons, face_colors = _face_records(values, lines, next_token, face_count)
    if face_colors:
        warnings.append("per-face colours are not used (shadelab reads per-vertex colours)")
    try:
        faces = triangulate_faces(positions, polygons)
    except PolygonError as exc:
        raise FormatError(f"face {exc.index}: {exc}") from None
    colors = None
    if vertex_colors is not None:
        colors, notes = vertex_colors
        warnings += notes
        colors = filled(colors, DEFAULTS.kd)
    return RawMesh([RawPart("", positions, faces, normals, colors)], warnings)


def _values(text: bytes):
    """Every number after the header keyword, the line of each, and the header match."""
    values, lines = [], []
    header = None
    for chunk in chunks(text):
        starts, ends = chunk.starts, chunk.ends
        if header is None:
            if len(starts) == 0:
                continue
            first = chunk.token(0)
            header = _HEADER.match(first)
            if header is None:
                raise FormatError("does not start with an OFF header")
            if header.group(4) or header.group(5):
                raise FormatError("homogeneous (4OFF) and n-dimensional (nOFF) files are not "
                                  "supported")
            starts, ends = starts.copy(), ends.copy()
            starts[0] += header.end()  # "OFF8": the count glued to the keyword
            if starts[0] == ends[0]:
                starts, ends = starts[1:], ends[1:]
                chunk_lines = chunk.line[1:]
            else:
                chunk_lines = chunk.line
            if len(starts) and chunk.buf[starts[0]:ends[0]].tobytes().upper() == b"BINARY":
                raise FormatError("binary OFF is not supported")
        else:
            chunk_lines = chunk.line
        parsed, ok = parse_floats(chunk.buf, starts, ends)
        if not ok.all():
            bad = int(np.argmin(ok))
            raise FormatError(f"{chunk.buf[starts[bad]:ends[bad]].tobytes().decode('latin-1')!r}"
                              " is not a number", chunk.first_line + int(chunk_lines[bad]))
        values.append(parsed)
        lines.append((chunk.first_line + chunk_lines).astype(np.int32))
    if header is None:
        raise FormatError("does not start with an OFF header")
    return np.concatenate(values), np.concatenate(lines), header


def _counts(values: np.ndarray, file_size: int) -> tuple[int, int]:
    if not (np.isfinite(values).all() and (values == np.round(values)).all()):
        raise FormatError("the counts after the header are not 'vertices faces edges'")
    vertex_count, face_count = int(values[0]), int(values[1])
    if vertex_count < 0 or face_count < 0:
        raise FormatError(f"declares negative counts ({vertex_count} vertices, "
                          f"{face_count} faces)")
    needed = vertex_count * MIN_VERTEX_BYTES + face_count * MIN_FACE_BYTES
    if needed > file_size:  # refused before anything is allocated
        raise FormatError(f"declares {vertex_count} vertices and {face_count} faces, which "
                          f"need at least {needed} bytes, but the file has {file_size}")
    return vertex_count, face_count


def _line_starts(lines: np.ndarray, first: int):
    """Token indices (from `first` on) that begin a line, and the token count of each line."""
    tail = lines[first:]
    begins = np.flatnonzero(np.concatenate(([True], tail[1:] != tail[:-1]))) + first
    return begins, np.diff(np.append(begins, len(lines)))


def _vertex_records(values, lines, first, count, width, color, texture):
    """(count, width) vertex values, (colours, warnings) or None, and the next token index."""
    begins, per_line = _line_starts(lines, first)
    # the count line may carry the edge count: records start on the lines after it
    if len(begins) and lines[begins[0]] == lines[first - 1]:
        begins, per_line = begins[1:], per_line[1:]
    if count == 0:
        return np.zeros((0, width)), None, begins[0] if len(begins) else len(values)
    if len(begins) >= count and (per_line[:count] >= width).all():
        rows = begins[:count]
        table = values[rows[:, None] + np.arange(width)]
        colors = None
        if color:
            extra = per_line[:count] - width - (2 if texture else 0)
            has = extra >= 3
            raw = np.full((count, 3), np.nan)
            raw[has] = values[rows[has, None] + width + np.arange(3)]
            colors = _colors(raw)
        next_token = begins[count] if len(begins) > count else len(values)
        return table, colors, next_token
    if color or texture or len(values) - first < count * width:
        line = int(lines[begins[np.argmax(per_line < width)]]) if len(begins) else None
        raise FormatError(f"declares {count} vertices but the vertex records end early or do "
                          f"not hold {width} numbers", line)
    # records that run over lines: a plain stream of numbers, after the edge count if the
    # count line has one
    if first < len(values) and lines[first] == lines[first - 1]:
        first += 1
    if len(values) - first < count * width:
        raise FormatError(f"declares {count} vertices but the vertex records end early")
    table = values[first:first + count * width].reshape(count, width)
    return table, None, first + count * width


def _colors(raw: np.ndarray):
    """Vertex colours: integers 0..255 when every given one is a whole number above 1."""
    given = ~np.isnan(raw).any(axis=1)
    if not given.any():
        return None
    whole = (raw[given] == np.round(raw[given])).all() and raw[given].max() > 1
    colors, notes = normalised(raw[given], "vertex colours", "u1" if whole else None)
    full = np.full(raw.shape, np.nan)
    full[given] = colors
    return full, notes


def _face_records(values, lines, first, count):
    """The index lists of `count` face records from token `first`, and whether any record
    carried a face colour."""
    if len(values) - first < count:
        raise FormatError(f"declares {count} faces but ends after fewer (truncated?)")
    begins, per_line = _line_starts(lines, first)
    if len(begins) >= count:
        rows = begins[:count]
        sizes = values[rows]
        if _whole(sizes) and (sizes >= 0).all() and (per_line[:count] >= sizes + 1).all():
            sizes = sizes.astype(np.int64)
            extra = bool((per_line[:count] > sizes + 1).any())
            if (sizes == sizes[0]).all():  # one polygon size: one gather
                k = int(sizes[0])
                table = values[rows[:, None] + 1 + np.arange(k)]
                return _indices(table, lines[rows]), extra
            return [_indices(values[row + 1:row + 1 + k], lines[row:row + 1])
                    for row, k in zip(rows.tolist(), sizes.tolist(), strict=True)], extra
    return _walked(values, lines, first, count)


def _walked(values, lines, first, count):
    """Face records read one by one: across line breaks, or back to back on one line."""
    polygons, extra = [], False
    position, end = first, len(values)
    stream, line_of = values, lines  # read element by element (no Python list copies)
    plain = _plain_stream(stream, first, count)
    for _ in range(count):
        if position >= end:
            raise FormatError(f"declares {count} faces but ends after {len(polygons)} "
                              "(truncated?)")
        size = float(stream[position])
        if not np.isfinite(size) or size != int(size) or size < 0 or position + 1 + size > end:
            raise FormatError(f"a face record starts with {size:g}, not a corner count",
                              int(line_of[position]))
        size = int(size)
        polygons.append(_indices(np.asarray(stream[position + 1:position + 1 + size]),
                                 lines[position:position + 1]))
        position += 1 + size
        if not plain:  # the rest of the record's last line is its colour
            last_line = int(line_of[position - 1])
            while position < end and line_of[position] == last_line:
                position += 1
                extra = True
    return polygons, extra


def _plain_stream(stream: np.ndarray, first: int, count: int) -> bool:
    """True if the records, read as a plain stream of numbers, end exactly at the file's end."""
    position = first
    for _ in range(count):
        if position >= len(stream):
            return False
        size = float(stream[position])
        if not np.isfinite(size) or size != int(size) or size < 0:
            return False
        position += 1 + int(size)
    return position == len(stream)


def _whole(values: np.ndarray) -> bool:
    return bool(np.isfinite(values).all() and (values == np.round(values)).all())


def _indices(table: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Whole-number indices (one record, or one row per record with its line)."""
    whole = np.isfinite(table) & (table == np.round(table))
    if not whole.all():
        bad = int(np.argmax(~whole.all(axis=-1))) if table.ndim == 2 else 0
        raise FormatError("a face record holds something other than whole vertex indices",
                          int(line[min(bad, len(line) - 1)]) if len(line) else None)
    return table.astype(np.int64)
