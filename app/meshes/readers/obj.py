"""Wavefront OBJ (with its MTL libraries) read with NumPy, one chunk of lines at a time.

What is read (docs/mesh-readers.md#obj): `v` (x y z, an optional w ignored, optional r g b
vertex colours), `vn`, `f` with v, v/vt, v/vt/vn or v//vn corners, absolute or relative
(negative: counted back from the latest vertex at that line), polygons triangulated by
app.meshes.polygons (concave ones ear-clipped), `o`, `g`, `usemtl` and `mtllib`. Index 0 is
invalid OBJ and refused with its line, like any index that refers to no vertex. Skipped and
counted in a warning: `l` and `p` elements, free-form geometry, statements shadelab does not
use; ignored silently: `vt` (no textures) and `s` (smoothing comes from the file's normals or
the crease angle).

Parts: every face belongs to the object (`o`), group (`g`) and material (`usemtl`) in effect
at its line; faces sharing all three form one part, named "object/group" (or whichever of the
two is given; `o` starts a new object without a group). Parts of the same name that differ
only by material are told apart as "name [material]".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from app.errors import ShadelabError
from app.inputs import read_input
from app.meshes.parts import RawMesh, RawPart
from app.meshes.polygons import PolygonError, triangulate_polygons
from app.meshes.readers.colors import filled, normalised
from app.meshes.readers.errors import FormatError
from app.meshes.readers.mtl import DEFAULTS, read_mtl
from app.meshes.readers.numbers import parse_floats, parse_ints, split_fields
from app.meshes.readers.text import ascii_text, chunks, decode_name, packed, packed_words, tokenised

MAX_PARTS = 1000  # beyond this many object/group/material combinations, parts per material
# statement kinds
UNKNOWN, V, VN, VT, F, O, G, USEMTL, MTLLIB, S, L, P, FREEFORM, ATTRIBUTE = range(14)
_KEYWORDS = {b"v": V, b"vn": VN, b"vt": VT, b"f": F, b"o": O, b"g": G, b"usemtl": USEMTL,
             b"mtllib": MTLLIB, b"s": S, b"l": L, b"p": P,
             **{k: FREEFORM for k in (b"vp", b"cstype", b"deg", b"bmat", b"step", b"curv",
                                      b"curv2", b"surf", b"parm", b"trim", b"hole", b"scrv",
                                      b"sp", b"end", b"con")},
             **{k: ATTRIBUTE for k in (b"mg", b"lod", b"bevel", b"c_interp", b"d_interp",
                                       b"usemap", b"maplib", b"ctech", b"stech", b"call",
                                       b"csh")}}
_ZERO_INDEX = -(1 << 62)  # marks a corner that wrote index 0
_NO_INDEX = -(1 << 61)  # marks a corner without that index


_KIND_OF_KEY = {packed(k): kind for k, kind in _KEYWORDS.items()}


@dataclass
class _File:
    """What the chunks have read so far."""

    positions: list = field(default_factory=list)
    vertex_rows: list = field(default_factory=list)  # vertices per chunk
    colors: list = field(default_factory=list)  # per chunk: (n, 3) with NaN rows, or None
    normals: list = field(default_factory=list)
    corner_v: list = field(default_factory=list)
    corner_n: list = field(default_factory=list)
    sizes: list = field(default_factory=list)
    face_part: list = field(default_factory=list)
    v_count: int = 0
    vn_count: int = 0
    face_count: int = 0
    parts: dict = field(default_factory=dict)  # (object, group, material) -> part id
    current: tuple = (None, None, None)  # object, group, material at the end of the last chunk
    libraries: list = field(default_factory=list)  # (line, name as written)
    counts: dict = field(default_factory=dict)  # skipped statements by kind or name
    chunk_index: list = field(default_factory=list)  # (offset, length, first line, first face)


def read_obj(data: bytes, path: Path, label: str) -> RawMesh:
    """An OBJ file's parts; every problem is a FormatError (with its line) or a warning."""
    text = ascii_text(data)
    found = _File()
    for chunk in chunks(text, continuations=True):
        _read_chunk(chunk, found)
    return _assembled(found, text, path, label)


# --- one chunk -------------------------------------------------------------------------------

def _read_chunk(chunk, found: _File) -> None:
    found.chunk_index.append((chunk.offset, len(chunk.buf), chunk.first_line, found.face_count))
    count = len(chunk.starts)
    if count == 0:
        return
    is_first = np.ones(count, dtype=bool)
    is_first[1:] = chunk.line[1:] != chunk.line[:-1]
    statement_token = np.flatnonzero(is_first)
    kinds = _kinds(chunk, statement_token)
    statement_of_token = np.cumsum(is_first) - 1
    value_counts = np.diff(np.append(statement_token, count)) - 1
    token_kind = np.where(is_first, -1, kinds[statement_of_token])
    for kind, reader in ((V, _vertices), (VN, _normals)):
        if (kinds == kind).any():
            reader(chunk, np.flatnonzero(token_kind == kind), statement_token[kinds == kind],
                   value_counts[kinds == kind], found)
    if (kinds == F).any():
        _faces(chunk, kinds, statement_token, statement_of_token, value_counts, token_kind, found)
    _state_statements(chunk, kinds, statement_token, value_counts, found)
    found.v_count += int((kinds == V).sum())
    found.vn_count += int((kinds == VN).sum())


def _kinds(chunk, statement_token: np.ndarray) -> np.ndarray:
    """The statement kind of each line, from its first token (up to 8 bytes, packed)."""
    words = packed_words(chunk, statement_token)
    kinds = np.full(len(words), UNKNOWN, dtype=np.int8)
    for key, kind in _KIND_OF_KEY.items():
        kinds[words == np.uint64(key)] = kind
    return kinds


def _numbers_or_error(chunk, tokens, statements, counts, what: str) -> np.ndarray:
    """The numbers of some statements, each of which must hold at least 3."""
    values, ok = parse_floats(chunk.buf, chunk.starts[tokens], chunk.ends[tokens])
    if not ok.all():
        bad = tokens[np.argmin(ok)]
        raise FormatError(f"{chunk.token(bad).decode('latin-1')!r} in a {what} line is not a "
                          "number", chunk.line_number(bad))
    if (counts < 3).any():
        bad = statements[np.argmax(counts < 3)]
        raise FormatError(f"a {what} line does not hold 3 numbers", chunk.line_number(bad))
    return values


def _rows(values: np.ndarray, counts: np.ndarray, columns: int):
    """The first `columns` values of each statement's values (counts per statement)."""
    if (counts == counts[0]).all():
        return values.reshape(len(counts), counts[0])[:, :columns]
    offsets = np.cumsum(counts) - counts
    return values[offsets[:, None] + np.arange(columns)]


def _vertices(chunk, tokens, statements, counts, found: _File) -> None:
    values = _numbers_or_error(chunk, tokens, statements, counts, "vertex")
    found.positions.append(_rows(values, counts, 3))
    colored = counts >= 6  # x y z r g b, as MeshLab and others write (a w would come 4th)
    if colored.any():
        colors = np.full((len(counts), 3), np.nan)
        offsets = np.cumsum(counts) - counts
        colors[colored] = values[offsets[colored, None] + np.arange(3, 6)]
        found.colors.append((colors, colored))
    else:
        found.colors.append(None)


def _normals(chunk, tokens, statements, counts, found: _File) -> None:
    values = _numbers_or_error(chunk, tokens, statements, counts, "normal (vn)")
    found.normals.append(_rows(values, counts, 3))


def _faces(chunk, kinds, statement_token, statement_of_token, value_counts, token_kind,
           found: _File) -> None:
    faces = np.flatnonzero(kinds == F)
    corners = np.flatnonzero(token_kind == F)
    v, vn = _corner_indices(chunk, corners)
    # relative indices count back from the latest element at their own line
    v_before = found.v_count + np.cumsum(kinds == V) - (kinds == V)
    vn_before = found.vn_count + np.cumsum(kinds == VN) - (kinds == VN)
    statement = statement_of_token[corners]
    found.corner_v.append(_absolute(v, v_before[statement]))
    found.corner_n.append(None if vn is None else _absolute(vn, vn_before[statement]))
    found.sizes.append(value_counts[faces].astype(np.int32))
    found.face_part.append(_face_parts(chunk, kinds, statement_token, faces, found))
    found.face_count += len(faces)


def _corner_indices(chunk, corners: np.ndarray):
    """(vertex index, normal index) as written, _NO_INDEX where a corner has none."""
    starts, ends = chunk.starts[corners], chunk.ends[corners]
    if np.count_nonzero(chunk.buf == ord("/")) == 0:  # plain "f 1 2 3" corners
        values, ok = parse_ints(chunk.buf, starts, ends)
        if not ok.all():
            _bad_corner(chunk, corners[np.argmin(ok)])
        return values, None
    sub_starts, sub_ends, owner, slot = split_fields(chunk.buf, starts, ends, ord("/"))
    values, ok = parse_ints(chunk.buf, sub_starts, sub_ends)
    ok &= slot <= 2
    if not ok.all():
        _bad_corner(chunk, corners[owner[np.argmin(ok)]])
    v = np.full(len(corners), _NO_INDEX, dtype=np.int64)
    vn = np.full(len(corners), _NO_INDEX, dtype=np.int64)
    v[owner[slot == 0]] = values[slot == 0]
    if not (slot == 2).any():
        vn = None
    else:
        vn[owner[slot == 2]] = values[slot == 2]
    if (v == _NO_INDEX).any():
        bad = corners[np.argmax(v == _NO_INDEX)]
        raise FormatError(f"face corner {chunk.token(bad).decode('latin-1')!r} has no vertex "
                          "index", chunk.line_number(bad))
    return v, vn


def _bad_corner(chunk, token: int):
    raise FormatError(f"face corner {chunk.token(token).decode('latin-1')!r} is not "
                      "v, v/vt, v/vt/vn or v//vn (whole numbers)", chunk.line_number(token))


def _absolute(written: np.ndarray, before: np.ndarray) -> np.ndarray:
    """0-based indices: 1.. count from the first element, -1.. back from the latest one."""
    absolute = np.where(written > 0, written - 1, before + written)
    absolute = np.where(written == 0, _ZERO_INDEX, absolute)
    return np.where(written == _NO_INDEX, _NO_INDEX, absolute)


def _statement_names(chunk, statement_token, value_counts, which: np.ndarray) -> list[str]:
    """The text after the keyword of each chosen statement, blanks collapsed."""
    names = []
    for statement in which:
        first = statement_token[statement] + 1
        count = value_counts[statement]
        if count == 0:
            names.append("")
            continue
        raw = chunk.buf[chunk.starts[first]:chunk.ends[first + count - 1]].tobytes()
        names.append(decode_name(b" ".join(raw.split())))
    return names


def _face_parts(chunk, kinds, statement_token, faces, found: _File) -> np.ndarray:
    """The part id of each face: its object, group and material at its line."""
    index = np.arange(len(kinds))
    latest = {kind: np.maximum.accumulate(np.where(kinds == kind, index, -1))[faces]
              for kind in (O, G, USEMTL)}
    if not any((latest[kind] >= 0).any() for kind in latest):  # no o, g, usemtl here
        return np.full(len(faces), _part_id(found, found.current), dtype=np.int32)
    o, g, m = latest[O], latest[G], latest[USEMTL]
    # a group given before the object does not carry into it: -2 = no group
    g = np.where((o >= 0) & (g < o), -2, g)
    key = ((o + 2) * (len(kinds) + 3) + (g + 3)) * (len(kinds) + 3) + (m + 2)
    _, first_face, inverse = np.unique(key, return_index=True, return_inverse=True)
    value_counts = np.diff(np.append(statement_token, len(chunk.starts))) - 1
    ids = []
    for combo_face in first_face:
        names = []
        for kind, carried in zip((O, G, USEMTL), found.current, strict=True):
            at = {O: o, G: g, USEMTL: m}[kind][combo_face]
            if at >= 0:
                name = _statement_names(chunk, statement_token, value_counts, [at])[0]
                names.append(name or None)
            else:
                names.append(None if at == -2 else carried)
        ids.append(_part_id(found, tuple(names)))
    return np.asarray(ids, dtype=np.int32)[inverse]


def _part_id(found: _File, key: tuple) -> int:
    return found.parts.setdefault(key, len(found.parts))


def _state_statements(chunk, kinds, statement_token, value_counts, found: _File) -> None:
    """Carry the object, group and material in effect at the chunk's end; note libraries and
    what is skipped."""
    current = list(found.current)
    latest = {kind: (np.flatnonzero(kinds == kind)[-1] if (kinds == kind).any() else -1)
              for kind in (O, G, USEMTL)}
    for slot, kind in enumerate((O, G, USEMTL)):
        if latest[kind] >= 0:
            name = _statement_names(chunk, statement_token, value_counts, [latest[kind]])[0]
            current[slot] = name or None
    if latest[O] > latest[G]:
        current[1] = None
    found.current = tuple(current)
    libraries = np.flatnonzero(kinds == MTLLIB)
    for statement, name in zip(libraries, _statement_names(chunk, statement_token, value_counts,
                                                           libraries), strict=True):
        found.libraries.append((chunk.line_number(statement_token[statement]), name))
    for kind in (L, P, FREEFORM):
        if (kinds == kind).any():
            found.counts[kind] = found.counts.get(kind, 0) + int((kinds == kind).sum())
    others = np.flatnonzero((kinds == UNKNOWN) | (kinds == ATTRIBUTE))
    if len(others):
        keywords = [chunk.token(statement_token[s]) for s in others[:64]]
        for keyword in keywords:
            name = decode_name(keyword[:32])
            found.counts[name] = found.counts.get(name, 0) + 1
        if len(others) > 64:
            found.counts["..."] = found.counts.get("...", 0) + len(others) - 64


# --- the whole file --------------------------------------------------------------------------

def _assembled(found: _File, text: bytes, path: Path, label: str) -> RawMesh:
    warnings: list[str] = []
    positions = np.concatenate(found.positions) if found.positions else np.zeros((0, 3))
    found.vertex_rows = [len(block) for block in found.positions]
    found.positions = None  # the concatenated copy replaces the chunks' arrays
    if found.face_count == 0:
        lines, points = found.counts.get(L, 0), found.counts.get(P, 0)
        drawn = f", {lines} line and {points} point elements: shadelab draws faces" \
            if lines or points else ""
        raise ShadelabError(f"has no faces (a point cloud of {len(positions)} points{drawn})",
                            label)
    corner_v = np.concatenate(found.corner_v)
    corner_n = None
    if any(n is not None for n in found.corner_n):
        corner_n = np.concatenate([np.full(len(v), _NO_INDEX, dtype=np.int64) if n is None else n
                                   for v, n in zip(found.corner_v, found.corner_n, strict=True)])
    found.corner_v = found.corner_n = None  # the concatenated copies replace them
    sizes = np.concatenate(found.sizes).astype(np.int64)
    face_part = np.concatenate(found.face_part)
    _check_vertex_indices(corner_v, sizes, len(positions), found, text)
    normals = np.concatenate(found.normals) if found.normals else np.zeros((0, 3))
    found.normals = None
    corner_n = _checked_normal_indices(corner_n, sizes, len(normals), found, text, warnings)
    short = sizes < 3
    if short.any():
        first = _face_line(found, text, int(np.argmax(short)))
        warnings.append(f"skipped {int(short.sum())} faces with fewer than 3 corners "
                        f"(the first at line {first})")
        keep = np.repeat(~short, sizes)
        corner_v = corner_v[keep]
        corner_n = None if corner_n is None else corner_n[keep]
        face_ids = np.flatnonzero(~short)
        sizes, face_part = sizes[~short], face_part[~short]
    else:
        face_ids = None
    if len(sizes) == 0:
        raise ShadelabError(f"has no faces (a point cloud of {len(positions)} points)", label)
    try:
        tri_v, tri_n, tri_counts = _triangulated(positions, corner_v, corner_n, sizes)
    except PolygonError as exc:
        face = exc.index if face_ids is None else int(face_ids[exc.index])
        raise FormatError(str(exc), _face_line(found, text, face)) from None
    colors = _file_colors(found, warnings)
    materials = _materials(found, path, label, warnings)
    parts = _parts(found, positions, normals, colors, materials, tri_v, tri_n,
                   np.repeat(face_part, tri_counts), warnings)
    warnings += _skipped(found)
    return RawMesh(parts, warnings)


def _face_line(found: _File, text: bytes, face: int) -> int:
    """The line of the face'th face statement (the error path: its chunk is read again)."""
    starts = [entry[3] for entry in found.chunk_index]
    offset, length, first_line, first_face = found.chunk_index[
        int(np.searchsorted(starts, face, side="right")) - 1]
    chunk = tokenised(text[offset:offset + length], first_line, continuations=True)
    is_first = np.ones(len(chunk.starts), dtype=bool)
    is_first[1:] = chunk.line[1:] != chunk.line[:-1]
    statement_token = np.flatnonzero(is_first)
    faces = statement_token[_kinds(chunk, statement_token) == F]
    return chunk.line_number(faces[face - first_face])


def _check_vertex_indices(corner_v, sizes, vertex_count, found, text) -> None:
    bad = (corner_v < 0) | (corner_v >= vertex_count)
    if not bad.any():
        return
    corner = int(np.argmax(bad))
    face = int(np.searchsorted(np.cumsum(sizes), corner, side="right"))
    line = _face_line(found, text, face)
    if corner_v[corner] == _ZERO_INDEX:
        raise FormatError("face index 0 is not valid OBJ (indices count from 1, or back "
                          "from -1)", line)
    if corner_v[corner] < 0:
        raise FormatError("a relative face index counts back past the first vertex", line)
    raise FormatError(f"a face refers to vertex {int(corner_v[corner]) + 1}, but the file has "
                      f"{vertex_count} vertices", line)


def _checked_normal_indices(corner_n, sizes, normal_count, found, text, warnings):
    if corner_n is None:
        return None
    given = corner_n != _NO_INDEX
    bad = given & ((corner_n < 0) | (corner_n >= normal_count))
    if bad.any():
        face = int(np.searchsorted(np.cumsum(sizes), int(np.argmax(bad)), side="right"))
        warnings.append(f"line {_face_line(found, text, face)}: a face refers to a normal that "
                        f"is not there (the file has {normal_count}): file normals ignored")
        return None
    return np.where(given, corner_n, -1)


def _triangulated(positions, corner_v, corner_n, sizes):
    """Triangles (vertex and normal indices) in face order, and how many each face gave."""
    tri_counts = sizes - 2
    if (sizes == 3).all():
        return corner_v.reshape(-1, 3), \
            None if corner_n is None else corner_n.reshape(-1, 3), tri_counts
    total = int(tri_counts.sum())
    tri_v = np.empty((total, 3), dtype=np.int64)
    tri_n = None if corner_n is None else np.empty((total, 3), dtype=np.int64)
    corner_offsets = np.cumsum(sizes) - sizes
    tri_offsets = np.cumsum(tri_counts) - tri_counts
    for k in np.unique(sizes):
        faces = np.flatnonzero(sizes == k)
        corners = corner_offsets[faces, None] + np.arange(k)
        try:
            local, _ = triangulate_polygons(positions[corner_v[corners]])
        except PolygonError as exc:
            raise PolygonError(int(faces[exc.index]), str(exc)) from None
        rows = np.arange(len(faces))[:, None, None]
        slots = (tri_offsets[faces, None] + np.arange(k - 2)).ravel()
        tri_v[slots] = corner_v[corners][rows, local].reshape(-1, 3)
        if tri_n is not None:
            tri_n[slots] = corner_n[corners][rows, local].reshape(-1, 3)
    return tri_v, tri_n, tri_counts


def _file_colors(found: _File, warnings: list[str]):
    if all(colors is None for colors in found.colors):
        return None
    rows = [(np.full((n, 3), np.nan), np.zeros(n, dtype=bool)) if c is None else c
            for n, c in zip(found.vertex_rows, found.colors, strict=True)]
    colors = np.concatenate([values for values, _ in rows])
    given = np.concatenate([mask for _, mask in rows])
    missing = int((~given).sum())
    colors, notes = normalised(colors[given], "vertex colours")
    warnings += notes
    full = np.full((len(given), 3), np.nan)
    full[given] = colors
    if missing:
        warnings.append(f"{missing} of {len(given)} vertices have no colour: they take their "
                        "part's diffuse colour")
    return full


def _materials(found: _File, path: Path, label: str, warnings: list[str]) -> dict:
    """Every library the file names: the whole `mtllib` text as one file name if there is
    such a file (names with spaces), else each word a file name."""
    materials: dict = {}
    for line, written in found.libraries:
        whole = path.parent / written.replace("\\", "/")
        names = [written] if whole.is_file() or " " not in written else written.split()
        for name in names:
            candidate = path.parent / name.replace("\\", "/")
            if not candidate.is_file() and not candidate.exists():
                warnings.append(f"line {line}: material library {name!r} is not there: its "
                                "parts use the default material")
                continue
            try:
                data = read_input(candidate, "material library")
            except ShadelabError as exc:
                warnings.append(f"line {line}: material library {name!r} cannot be read "
                                f"({exc.detail}): its parts use the default material")
                continue
            found_here, notes = read_mtl(data, candidate.name)
            materials.update(found_here)
            warnings += notes
    return materials


def _parts(found, positions, normals, colors, materials, tri_v, tri_n, tri_part, warnings):
    keys = list(found.parts)
    if len(keys) > MAX_PARTS:  # thousands of groups: one part per material instead
        by_material = {}
        remap = np.array([by_material.setdefault((None, None, key[2]), len(by_material))
                          for key in keys], dtype=np.int32)
        tri_part, keys = remap[tri_part], list(by_material)
        warnings.append(f"{len(found.parts)} object/group/material combinations: parts are "
                        f"made per material ({len(keys)})")
    order = np.argsort(tri_part, kind="stable") if len(keys) > 1 else None
    bounds = np.searchsorted(tri_part[order], np.arange(len(keys) + 1)) if order is not None \
        else np.array([0, len(tri_v)])
    names = _part_names(keys)
    parts, unknown = [], {}
    for part, key in enumerate(keys):
        chosen = slice(None) if order is None else order[bounds[part]:bounds[part + 1]]
        faces_v = tri_v[chosen]
        faces_n = None if tri_n is None else tri_n[chosen]
        if len(faces_v) == 0:
            continue
        material = materials.get(key[2]) if key[2] is not None else None
        if key[2] is not None and key[2] not in materials:
            unknown[key[2]] = None
        ids, normal_ids, local = _compacted(faces_v, faces_n, len(positions), len(normals))
        part_normals = None
        if normal_ids is not None:
            part_normals = np.full((len(ids), 3), np.nan)
            has = normal_ids >= 0
            part_normals[has] = normals[normal_ids[has]]
        diffuse = material.kd if material is not None else DEFAULTS.kd
        part_colors = filled(colors[ids], diffuse) if colors is not None else None
        parts.append(RawPart(names[part], positions[ids], local, part_normals, part_colors,
                             material))
    if unknown:
        warnings.append(f"materials not in any library (default material used): "
                        f"{', '.join(repr(name) for name in unknown)}")
    return parts


def _compacted(faces_v, faces_n, vertex_count, normal_count):
    """A part's own vertices: (file vertex ids, file normal ids or None, faces into them). A
    vertex used with two different normals becomes two vertices."""
    if faces_n is None or (faces_n < 0).all():
        ids, local = _used(faces_v, vertex_count)
        return ids, None, local
    normal_of = np.full(vertex_count, -2, dtype=np.int64)
    normal_of[faces_v] = faces_n
    if (normal_of[faces_v] == faces_n).all():  # one normal per vertex: no split needed
        ids, local = _used(faces_v, vertex_count)
        return ids, normal_of[ids], local
    key = faces_v * (normal_count + 1) + (faces_n + 1)
    pairs, inverse = np.unique(key, return_inverse=True)
    return pairs // (normal_count + 1), pairs % (normal_count + 1) - 1, \
        inverse.reshape(faces_v.shape)


def _used(faces: np.ndarray, vertex_count: int):
    if faces.size * 4 < vertex_count:  # a small part of a large file
        ids, inverse = np.unique(faces, return_inverse=True)
        return ids, inverse.reshape(faces.shape)
    used = np.zeros(vertex_count, dtype=bool)
    used[faces] = True
    new_index = np.cumsum(used) - 1
    return np.flatnonzero(used), new_index[faces]


def _part_names(keys: list[tuple]) -> list[str]:
    names = []
    for obj, group, _ in keys:
        given = [name for name in (obj, group) if name]
        names.append("/".join(dict.fromkeys(given)))
    repeated = {name for name in names if names.count(name) > 1}
    return [f"{name} [{key[2]}]".strip() if name in repeated and key[2] else name
            for name, key in zip(names, keys, strict=True)]


def _skipped(found: _File) -> list[str]:
    counts = dict(found.counts)
    warnings = []
    lines, points = counts.pop(L, 0), counts.pop(P, 0)
    if lines or points:
        warnings.append(f"skipped {lines} line (l) and {points} point (p) elements: shadelab "
                        "draws faces")
    freeform = counts.pop(FREEFORM, 0)
    if freeform:
        warnings.append(f"skipped {freeform} free-form geometry statements (curves, surfaces): "
                        "shadelab draws polygons")
    if counts:
        listed = ", ".join(f"{name} ({n})" for name, n in list(counts.items())[:12])
        warnings.append(f"ignored statements shadelab does not use: {listed}")
    return warnings
