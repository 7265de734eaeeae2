"""PLY (ASCII, binary little and big endian) read with NumPy (docs/mesh-readers.md#ply).

The header's elements are read in order. A binary element of scalar properties is one
`frombuffer` of a structured dtype; an element with list properties is read the same way
when every row's lists have the first row's lengths (a triangle list: one `frombuffer`),
and otherwise in runs of rows of equal list lengths. Every list length is checked against
the bytes that remain: a corrupt length (2**31 - 1 indices) is refused, never read as
something else. ASCII bodies are read as one stream of numbers with the same row logic.

Used: vertex x y z, nx ny nz, red green blue (also r g b, diffuse_red ...; integer colours
divided by their type's maximum, alpha dropped) and face vertex_indices (or vertex_index),
polygons triangulated by app.meshes.polygons. Other properties and elements are read past.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from app.errors import ShadelabError
from app.meshes.parts import RawMesh, RawPart
from app.meshes.polygons import PolygonError, triangulate_faces
from app.meshes.readers.colors import filled, normalised
from app.meshes.readers.errors import FormatError
from app.meshes.readers.mtl import DEFAULTS
from app.meshes.readers.numbers import parse_floats
from app.meshes.readers.text import chunks
from app.native import passes

MAX_HEADER_BYTES = 1 << 20
MAX_FACES = 20_000_000
_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
          "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
          "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
          "float64": "f8"}
_COLOR_NAMES = [("red", "green", "blue"), ("r", "g", "b"),
                ("diffuse_red", "diffuse_green", "diffuse_blue")]
_ASCII_VALUE_BYTES = 2  # an ASCII value is at least one character and one separator
_SHORT_RUN = 8  # runs of equal list lengths shorter than this: rows are read one by one
_ROW_BY_ROW = 4096


@dataclass
class Property:
    name: str
    type: str  # numpy type code without byte order ("f4")
    count_type: str | None = None  # for a list: the type of its length


@dataclass
class Element:
    name: str
    count: int
    properties: list[Property]


@dataclass
class Header:
    format: str  # "ascii" | "binary_little_endian" | "binary_big_endian"
    elements: list[Element]
    body: int  # offset of the first byte after the header
    unknown_lines: list[int]  # header lines that are none of the known kinds (skipped)


def read_ply(data: bytes, label: str) -> RawMesh:
    """A PLY file as one part; a FormatError names what is wrong. `data`: the file's bytes or
    a read-only mapping of them (app/inputs.py input_view); nothing returned views it."""
    header = read_header(data)
    _check_declared_sizes(header, len(data))
    wanted = {"vertex", "face"}
    if header.format == "ascii":  # text is parsed from bytes (a mapping is copied first)
        elements = _ascii_elements(bytes(data), header, wanted)
    else:
        elements = _binary_elements(data, header, wanted)
    warnings = elements.pop("_warnings", [])
    if header.unknown_lines:
        warnings.append(f"skipped {len(header.unknown_lines)} unknown header lines (the first "
                        f"is header line {header.unknown_lines[0]})")
    vertex = elements.get("vertex")
    if vertex is None:
        raise FormatError("has no vertex element")
    positions = _columns(vertex, ("x", "y", "z"), "vertex")
    if positions is None:
        raise FormatError("its vertex element has no x, y, z properties")
    face = elements.get("face")
    if face is None or face["_count"] == 0:
        if any(e.name == "tristrips" for e in header.elements):
            raise FormatError("triangle strips (a tristrips element) are not supported")
        raise ShadelabError(f"has no faces (a point cloud of {len(positions)} points)", label)
    counts, flat = _face_lists(face)
    try:
        faces = _triangles(positions, counts, flat)
    except PolygonError as exc:
        raise FormatError(f"face {exc.index}: {exc}") from None
    normals = _columns(vertex, ("nx", "ny", "nz"), "vertex")
    colors = _vertex_colors(vertex, warnings)
    if any(name in face for names in _COLOR_NAMES for name in names):
        warnings.append("per-face colours are not used (shadelab reads per-vertex colours)")
    return RawMesh([RawPart("", positions, faces, normals, colors)], warnings)


# --- header ----------------------------------------------------------------------------------

def read_header(data: bytes) -> Header:
    """The header's format and elements; a FormatError for a malformed one."""
    end = data.find(b"end_header", 0, MAX_HEADER_BYTES)
    if data[:4] not in (b"ply\n", b"ply\r") or end < 0:
        raise FormatError("is not a PLY file (no 'ply' ... 'end_header' header)")
    body = end + len(b"end_header")
    while body < len(data) and data[body:body + 1] in (b" ", b"\t"):
        body += 1
    if data[body:body + 2] == b"\r\n":
        body += 2
    elif data[body:body + 1] in (b"\n", b"\r"):
        body += 1
    fmt, elements, unknown = None, [], []
    for number, raw in enumerate(data[:end].decode("ascii", errors="replace").splitlines(), 1):
        words = raw.split()
        if not words or words[0] in ("comment", "obj_info", "ply"):
            continue
        if words[0] == "format":
            if fmt is not None or len(words) < 2 or words[1] not in (
                    "ascii", "binary_little_endian", "binary_big_endian"):
                raise FormatError(f"header line {number}: {raw.strip()!r} is not a valid "
                                  "format line")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise FormatError(f"header line {number}: malformed element line "
                                  f"{raw.strip()!r}")
            elements.append(Element(words[1], int(words[2]), []))
        elif words[0] == "property":
            elements_or_fail = elements[-1] if elements else None
            prop = _property(words)
            if elements_or_fail is None or prop is None:
                raise FormatError(f"header line {number}: malformed or misplaced property "
                                  f"line {raw.strip()!r}")
            elements_or_fail.properties.append(prop)
        else:
            unknown.append(number)  # Blender 2.4 wrote a comment without the keyword
    if fmt is None:
        raise FormatError("PLY header has no valid 'format' line")
    return Header(fmt, elements, body, unknown)


def _property(words: list[str]) -> Property | None:
    if len(words) == 3 and words[1] in _TYPES:
        return Property(words[2], _TYPES[words[1]])
    if len(words) == 5 and words[1] == "list" and words[2] in _TYPES and words[3] in _TYPES \
            and _TYPES[words[2]][0] in "iu" and _TYPES[words[3]][0] in "iuf":
        return Property(words[4], _TYPES[words[3]], _TYPES[words[2]])
    return None


def _check_declared_sizes(header: Header, file_size: int) -> None:
    """Refuse counts whose rows need more bytes than follow the header (before reading)."""
    binary = header.format != "ascii"
    needed = 0
    for element in header.elements:
        row = sum((np.dtype(p.count_type or p.type).itemsize if binary else _ASCII_VALUE_BYTES)
                  for p in element.properties)
        needed += element.count * row
    body = file_size - header.body
    if needed > body:
        raise FormatError(f"PLY header declares elements needing at least {needed} bytes, but "
                          f"only {body} follow the header (truncated or corrupt)")
    for element in header.elements:
        if element.name == "face" and element.count > MAX_FACES:
            raise FormatError(f"declares {element.count} faces; shadelab's limit is {MAX_FACES}")


# --- binary ----------------------------------------------------------------------------------

def _binary_elements(data: bytes, header: Header, wanted: set[str]) -> dict:
    order = "<" if header.format == "binary_little_endian" else ">"
    position, found = header.body, {}
    for element in header.elements:
        if all(p.count_type is None for p in element.properties):
            dtype = _row_dtype(element, order, None)
            size = dtype.itemsize * element.count
            if position + size > len(data):
                raise FormatError(f"the {element.name} element ends beyond the file "
                                  "(truncated or corrupt)")
            if element.name in wanted:
                rows = np.frombuffer(data, dtype, element.count, position)
                found[element.name] = _as_columns(element, rows, None)
            position += size
        else:
            values, position = _binary_lists(data, element, order, position)
            if element.name in wanted:
                found[element.name] = values
    if position < len(data):
        found["_warnings"] = [f"{len(data) - position} bytes after the last element are "
                              "ignored"]
    return found


def _row_dtype(element: Element, order: str, lengths) -> np.dtype:
    """A structured dtype for one row, lists of the given lengths as sub-arrays."""
    fields, list_index = [], 0
    for i, prop in enumerate(element.properties):
        if prop.count_type is None:
            fields.append((f"p{i}", order + prop.type))
        else:
            fields.append((f"n{i}", order + prop.count_type))
            fields.append((f"p{i}", order + prop.type, (int(lengths[list_index]),)))
            list_index += 1
    return np.dtype(fields)


def _list_lengths(data: bytes, element: Element, order: str, position: int, row: int):
    """The list lengths of the row at `position`, each checked against the bytes left."""
    lengths = []
    for prop in element.properties:
        if prop.count_type is None:
            position += np.dtype(prop.type).itemsize
            continue
        size = np.dtype(prop.count_type).itemsize
        if position + size > len(data):
            raise FormatError(f"{element.name} {row} ends beyond the file (truncated or corrupt)")
        (length,) = struct.unpack_from(order + _STRUCT[prop.count_type], data, position)
        item = np.dtype(prop.type).itemsize
        if length < 0 or position + size + length * item > len(data):
            raise FormatError(f"{element.name} {row}: its {prop.name} list claims {length} "
                              f"entries, more than the {len(data) - position - size} bytes "
                              "left in the file hold (corrupt)")
        lengths.append(length)
        position += size + length * item
    return lengths


_STRUCT = {"i1": "b", "u1": "B", "i2": "h", "u2": "H", "i4": "i", "u4": "I"}


def _binary_lists(data: bytes, element: Element, order: str, position: int):
    """An element with list properties: runs of rows whose lists have equal lengths, each run
    one frombuffer."""
    runs, row, guess = [], 0, element.count
    if element.count == 0:
        return _as_columns(element, np.zeros(0, _row_dtype(element, order, [0] * len(
            [p for p in element.properties if p.count_type]))), [0] * 8), position
    while row < element.count:
        lengths = _list_lengths(data, element, order, position, row)
        dtype = _row_dtype(element, order, lengths)
        fits = (len(data) - position) // dtype.itemsize
        probe = min(element.count - row, fits, max(guess, 1))
        if probe == 0:
            raise FormatError(f"{element.name} {row} ends beyond the file (truncated or corrupt)")
        rows = np.frombuffer(data, dtype, probe, position)
        same = np.ones(probe, dtype=bool)
        list_index = 0
        for i, prop in enumerate(element.properties):
            if prop.count_type is not None:
                same &= rows[f"n{i}"] == lengths[list_index]
                list_index += 1
        taken = probe if same.all() else int(np.argmin(same))
        runs.append(_as_columns(element, rows[:taken], lengths))
        position += taken * dtype.itemsize
        row += taken
        guess = max(2 * taken, _SHORT_RUN) if taken == probe else taken
        if taken < _SHORT_RUN and row < element.count:  # mixed lengths: a stretch row by row
            stretch, position = _rows_one_by_one(data, element, order, position, row,
                                                 min(_ROW_BY_ROW, element.count - row))
            runs.append(stretch)
            row += stretch["_count"]
    return _joined_runs(element, runs), position


def _rows_one_by_one(data, element, order, position, row, count):
    lists = {i: [] for i, p in enumerate(element.properties) if p.count_type is not None}
    scalars = {i: [] for i, p in enumerate(element.properties) if p.count_type is None}
    for r in range(row, row + count):
        lengths = _list_lengths(data, element, order, position, r)
        list_index = 0
        for i, prop in enumerate(element.properties):
            if prop.count_type is None:
                (value,) = struct.unpack_from(order + _struct_code(prop.type), data, position)
                scalars[i].append(value)
                position += np.dtype(prop.type).itemsize
            else:
                length = lengths[list_index]
                list_index += 1
                position += np.dtype(prop.count_type).itemsize
                lists[i].append(np.frombuffer(data, order + prop.type, length, position))
                position += length * np.dtype(prop.type).itemsize
    columns = {"_count": count}
    for i, prop in enumerate(element.properties):
        if prop.count_type is None:
            columns[prop.name] = np.asarray(scalars[i], dtype=prop.type)
        else:
            items = lists[i]
            columns[prop.name] = (np.array([len(x) for x in items], dtype=np.int64),
                                  np.concatenate(items) if items else np.zeros(0, prop.type))
    return columns, position


def _struct_code(code: str) -> str:
    return {"f4": "f", "f8": "d"}.get(code) or _STRUCT[code]


def _as_columns(element: Element, rows: np.ndarray, lengths) -> dict:
    """{property name: values} for scalars, {name: (lengths, flat values)} for lists."""
    columns = {"_count": len(rows)}
    list_index = 0
    for i, prop in enumerate(element.properties):
        values = rows[f"p{i}"]
        if prop.count_type is None:
            columns[prop.name] = values
        else:
            length = int(lengths[list_index])
            list_index += 1
            # one length for every row: a read-only view of it, not an array of 5M copies
            columns[prop.name] = (np.broadcast_to(np.int64(length), (len(rows),)),
                                  _flat(values) if length else np.zeros(0, values.dtype))
    return columns


def _flat(values: np.ndarray) -> np.ndarray:
    """The lists' values, row after row (a copy out of the records; big ones on the cores)."""
    native = passes(len(values))
    if native is not None and values.ndim == 2:
        return native.copied_rows(values).reshape(-1)
    return values.reshape(-1)


def _joined_runs(element: Element, runs: list[dict]) -> dict:
    if len(runs) == 1:
        return runs[0]
    joined = {"_count": sum(run["_count"] for run in runs)}
    for prop in element.properties:
        if prop.count_type is None:
            joined[prop.name] = np.concatenate([run[prop.name] for run in runs])
        else:
            joined[prop.name] = (np.concatenate([run[prop.name][0] for run in runs]),
                                 np.concatenate([run[prop.name][1] for run in runs]))
    return joined


# --- ASCII -----------------------------------------------------------------------------------

def _ascii_elements(data: bytes, header: Header, wanted: set[str]) -> dict:
    """Each row on a line of its own (as every writer does): a row's values beyond what the
    header declares are ignored (with a warning), a row that needs more is refused."""
    values, line_first, line_count = _ascii_values(data, header.body)
    line, found, extra = 0, {}, 0
    for element in header.elements:
        rows, available = line_first[line:line + element.count], line_count[line:line
                                                                             + element.count]
        if len(rows) < element.count:
            raise FormatError(f"declares {element.count} {element.name} rows but holds "
                              f"{len(rows)} (truncated?)")
        columns, used = _ascii_rows(values, element, rows, available)
        extra += int((used < available).sum())
        if element.name in wanted:
            found[element.name] = columns
        line += element.count
    warnings = []
    if extra:
        warnings.append(f"{extra} rows hold more values than the header declares: the extra "
                        "ones are ignored")
    if line < len(line_first):
        warnings.append(f"{len(line_first) - line} lines after the last element are ignored")
    found["_warnings"] = warnings
    return found


def _ascii_values(data: bytes, body: int):
    """Every number of the body, and each non-blank line's first value and value count."""
    parts, firsts, counts, total = [], [], [], 0
    for chunk in chunks(data, start=body, comments=False):
        values, ok = parse_floats(chunk.buf, chunk.starts, chunk.ends)
        if not ok.all():
            bad = int(np.argmin(ok))
            raise FormatError(f"{chunk.token(bad).decode('latin-1')!r} is not a number",
                              chunk.line_number(bad))
        begins = np.flatnonzero(np.concatenate(([True], chunk.line[1:] != chunk.line[:-1])))
        if len(values) == 0:
            continue
        parts.append(values)
        firsts.append(begins + total)
        counts.append(np.diff(np.append(begins, len(values))).astype(np.int32))
        total += len(values)
    if not parts:
        empty = np.zeros(0, dtype=np.int64)
        return np.zeros(0), empty, empty
    return np.concatenate(parts), np.concatenate(firsts), np.concatenate(counts)


def _ascii_rows(values, element: Element, rows: np.ndarray, available: np.ndarray):
    """{property: values} of an element's rows (first values at `rows`), and how many
    values each row used."""
    columns = {"_count": element.count}
    offset = rows.astype(np.int64)
    ends = offset + available
    for prop in element.properties:
        short = offset >= ends
        if short.any():
            raise FormatError(f"{element.name} {int(np.argmax(short))} holds fewer values "
                              "than the header declares")
        if prop.count_type is None:
            columns[prop.name] = _ascii_typed(values[offset], prop.type, element.name)
            offset = offset + 1
            continue
        lengths = _ascii_typed(values[offset], prop.count_type, element.name).astype(np.int64)
        over = (lengths < 0) | (offset + 1 + lengths > ends)
        if over.any():
            row = int(np.argmax(over))
            raise FormatError(f"{element.name} {row}: its {prop.name} list claims "
                              f"{int(lengths[row])} entries, more than its line holds")
        if len(lengths) and (lengths == lengths[0]).all():
            flat = values[(offset[:, None] + 1 + np.arange(lengths[0])).reshape(-1)]
        else:
            flat = values[np.repeat(offset + 1, lengths) + _ranks(lengths)]
        columns[prop.name] = (lengths, _ascii_typed(flat, prop.type, element.name))
        offset = offset + 1 + lengths
    return columns, offset - rows


def _ranks(lengths: np.ndarray) -> np.ndarray:
    """0, 1, .., n-1 for each length n, concatenated."""
    total = int(lengths.sum())
    starts = np.repeat(np.cumsum(lengths) - lengths, lengths)
    return np.arange(total, dtype=np.int64) - starts


def _ascii_typed(values: np.ndarray, code: str, where: str) -> np.ndarray:
    if code[0] in "iu":
        if not (np.isfinite(values).all() and (values == np.round(values)).all()):
            raise FormatError(f"the {where} element holds a non-integer where the header "
                              "declares an integer")
        info = np.iinfo(code)
        if len(values) and (values.min() < info.min or values.max() > info.max):
            raise FormatError(f"the {where} element holds a value outside its integer type")
        return values.astype(code)
    return values.astype(code)


# --- what shadelab uses ----------------------------------------------------------------------

def _columns(element: dict, names: tuple[str, str, str], where: str):
    if not all(name in element and not isinstance(element[name], tuple) for name in names):
        return None
    columns = np.empty((element["_count"], 3))
    rows = _adjacent_fields([element[name] for name in names])
    if rows is not None:  # x, y, z side by side in each record: one copy of (N, 3)
        np.copyto(columns, rows)
        return columns
    for axis, name in enumerate(names):  # converted as they are copied: one pass, no stack
        columns[:, axis] = element[name]
    return columns


def _adjacent_fields(fields: list[np.ndarray]) -> np.ndarray | None:
    """The fields as one (N, k) view where they are consecutive fields of one type in the
    same records (x, y, z of a vertex), else None: its copy converts twice as fast as k
    strided columns (9 against 19 ms for 2.6M float32 vertices)."""
    first = fields[0]
    size = first.dtype.itemsize
    same = all(f.dtype == first.dtype and f.strides == first.strides and len(f) == len(first)
               for f in fields)
    if not same or first.ndim != 1 or len(first) == 0:
        return None
    start = first.__array_interface__["data"][0]
    if any(f.__array_interface__["data"][0] != start + i * size for i, f in enumerate(fields)):
        return None
    if first.strides[0] < len(fields) * size:  # the records must hold all k side by side
        return None
    return np.lib.stride_tricks.as_strided(first, shape=(len(first), len(fields)),
                                           strides=(first.strides[0], size), writeable=False)


def _face_lists(face: dict):
    for name in ("vertex_indices", "vertex_index"):
        if isinstance(face.get(name), tuple):
            return face[name]
    lists = [value for key, value in face.items() if isinstance(value, tuple)]
    if not lists:
        raise FormatError("its face element has no vertex_indices list")
    return lists[0]


def _triangles(positions: np.ndarray, counts: np.ndarray, flat: np.ndarray) -> np.ndarray:
    flat = np.asarray(flat)
    if flat.dtype.kind == "f":
        if not (np.isfinite(flat).all() and (flat == np.round(flat)).all()):
            raise FormatError("face indices are not whole numbers")
        flat = flat.astype(np.int64)
    else:  # native byte order; the triangulation narrows them to int32 once range-checked
        flat = flat.astype(flat.dtype.newbyteorder("="), copy=False)
    if len(counts) and (counts.strides == (0,) or (counts == counts[0]).all()):
        return triangulate_faces(positions, flat.reshape(len(counts), int(counts[0])))
    bounds = np.cumsum(counts)
    return triangulate_faces(positions, np.split(flat, bounds[:-1]))


def _vertex_colors(vertex: dict, warnings: list[str]):
    for names in _COLOR_NAMES:
        if all(isinstance(vertex.get(name), np.ndarray) for name in names):
            raw = np.stack([vertex[name] for name in names], axis=1)
            code = raw.dtype.str[1:] if raw.dtype.kind in "iu" else None
            colors, notes = normalised(raw, "vertex colours", code)
            warnings += notes
            return filled(colors, DEFAULTS.kd)
    return None
