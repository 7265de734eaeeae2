"""STL, binary and ASCII, read with NumPy (docs/mesh-readers.md#stl).

Binary: an 80-byte header, a facet count and 50-byte facets, read with one `frombuffer`; a
count that does not match the file's length is refused (a binary header may begin with
"solid", so that word alone does not make a file ASCII). ASCII: every `vertex x y z` of every
facet, each `solid ... endsolid` block its own part named by its solid line. Facet normals
are not used (shadelab computes normals); the result is a triangle soup, welded later.
"""

from __future__ import annotations

import struct

import numpy as np

from app.errors import ShadelabError
from app.meshes.parts import RawMesh, RawPart
from app.meshes.readers.errors import FormatError
from app.meshes.readers.numbers import parse_floats
from app.meshes.readers.text import chunks, decode_name, packed, packed_words

STL_HEADER_BYTES, STL_FACET_BYTES = 84, 50
_FACET = np.dtype([("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
_WORDS = {name: packed(name) for name in (b"solid", b"facet", b"vertex", b"endsolid")}


def read_stl(data: bytes, label: str) -> RawMesh:
    """An STL file's parts (one per ASCII solid); a FormatError names what is wrong. `data`:
    the file's bytes or a read-only mapping of them (app/inputs.py input_view); nothing
    returned views it."""
    if stl_is_binary(data):
        count = (len(data) - STL_HEADER_BYTES) // STL_FACET_BYTES
        facets = np.frombuffer(data, _FACET, count, STL_HEADER_BYTES)
        positions = facets["corners"].reshape(-1, 3).astype(np.float64)
        mesh = RawMesh([RawPart("", positions, np.arange(len(positions)).reshape(-1, 3))])
    else:  # text is parsed from bytes (a mapping is copied first)
        mesh = _read_ascii(bytes(data))
    if sum(len(part.faces) for part in mesh.parts) == 0:
        raise ShadelabError("has no faces (an STL with no facets)", label)
    return mesh


def stl_is_binary(data: bytes) -> bool:
    """Binary if the facet count matches the length exactly, ASCII if it reads as text; a
    binary STL whose count does not match is refused (truncated or corrupt)."""
    if len(data) >= STL_HEADER_BYTES:
        (facets,) = struct.unpack_from("<I", data, 80)
        expected = STL_HEADER_BYTES + STL_FACET_BYTES * facets
        if expected == len(data):
            return True
    else:
        facets = expected = None
    head = data[:4096].lstrip().lower()
    if head.startswith(b"solid") and (b"facet" in head or b"endsolid" in head):
        return False
    if facets is None:
        raise FormatError(f"is {len(data)} bytes: too short for a binary STL and not an "
                          "ASCII one")
    raise FormatError(f"binary STL header declares {facets} facets ({expected} bytes) but the "
                      f"file has {len(data)} bytes (truncated or corrupt)")


def _read_ascii(data: bytes) -> RawMesh:
    corners, solids, facet_count, vertex_count = [], [], 0, 0
    for chunk in chunks(data, comments=False):
        words = packed_words(chunk, fold_case=True)
        vertex = np.flatnonzero(words == _WORDS[b"vertex"])
        if len(vertex) and vertex[-1] + 3 >= len(words):
            raise FormatError("a vertex has fewer than 3 coordinates",
                              chunk.line_number(int(vertex[-1])))
        numbers = (vertex[:, None] + np.arange(1, 4)).ravel()
        values, ok = parse_floats(chunk.buf, chunk.starts[numbers], chunk.ends[numbers])
        if not ok.all():
            bad = int(numbers[np.argmin(ok)])
            raise FormatError(f"{chunk.token(bad).decode('latin-1')!r} is not a coordinate",
                              chunk.line_number(bad))
        for solid in np.flatnonzero(words == _WORDS[b"solid"]):
            same_line = chunk.line == chunk.line[solid]
            rest = np.flatnonzero(same_line)[1:] if solid + 1 < len(words) else []
            raw = b" ".join(chunk.token(int(t)) for t in rest)
            solids.append((vertex_count + int((vertex < solid).sum()), decode_name(raw)))
        corners.append(values.reshape(-1, 3))
        facet_count += int((words == _WORDS[b"facet"]).sum())
        vertex_count += len(vertex)
    if vertex_count != 3 * facet_count:
        raise FormatError(f"{facet_count} facets hold {vertex_count} vertices, not 3 each")
    positions = np.concatenate(corners) if corners else np.zeros((0, 3))
    if not solids or solids[0][0] > 0:
        solids.insert(0, (0, ""))
    parts = []
    for (start, name), (end, _) in zip(solids, solids[1:] + [(vertex_count, "")], strict=True):
        if end > start:
            block = positions[start:end]
            parts.append(RawPart(name, block, np.arange(len(block)).reshape(-1, 3)))
    return RawMesh(parts or [RawPart("", positions, np.zeros((0, 3), dtype=np.int64))])
