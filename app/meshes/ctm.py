"""OpenCTM headers checked before the C library behind trimesh's CTM reader sees the file.

libopenctm allocates what the header declares and, given a count a file cannot back, grows
past gigabytes or never returns: a 100-byte file declaring 10^9 triangles does both. The
header (OpenCTM 1.0 format, version 5: magic `OCTM`, version, compression method, vertex and
triangle counts, UV and attribute map counts, flags) is read here and its counts held against
the file's size: RAW data must be there in full; MG1/MG2 (LZMA) data may expand at most
MAX_COMPRESSION_RATIO times (the corpus's MG2 file: 6 times).
"""

from __future__ import annotations

import struct

from app.limits import MAX_COMPRESSION_RATIO, MAX_MESH_FACES, MAX_MESH_VERTICES

HEADER = struct.Struct("<4si4siiiii")
METHODS = (b"RAW\0", b"MG1\0", b"MG2\0")


class CtmError(ValueError):
    """A CTM header that is not OpenCTM's, or that declares more than the file holds."""


def check_ctm(data: bytes) -> None:
    if len(data) < HEADER.size:
        raise CtmError(f"{len(data)} bytes are too short for an OpenCTM header "
                       f"({HEADER.size} bytes)")
    magic, version, method, vertices, triangles, uv_maps, attribute_maps, _ = \
        HEADER.unpack_from(data)
    if magic != b"OCTM":
        raise CtmError(f"it does not start with the OpenCTM magic b'OCTM' (it starts with "
                       f"{magic!r})")
    if version != 5:
        raise CtmError(f"OpenCTM format version {version}; trimesh's reader reads version 5")
    if method not in METHODS:
        raise CtmError(f"unknown compression method {method!r} (OpenCTM has RAW, MG1, MG2)")
    if not (0 < triangles <= MAX_MESH_FACES and 0 < vertices <= MAX_MESH_VERTICES):
        raise CtmError(f"its header declares {vertices} vertices and {triangles} triangles "
                       f"(at least 1 and at most {MAX_MESH_VERTICES} and {MAX_MESH_FACES})")
    if not (0 <= uv_maps <= 8 and 0 <= attribute_maps <= 8):
        raise CtmError(f"its header declares {uv_maps} UV maps and {attribute_maps} "
                       "attribute maps (OpenCTM allows 8 of each)")
    raw = 12 * triangles + 12 * vertices  # indices and positions, before any other map
    allowed = len(data) * (1 if method == b"RAW\0" else MAX_COMPRESSION_RATIO)
    if raw > allowed:
        raise CtmError(f"its header declares {vertices} vertices and {triangles} triangles "
                       f"({raw} bytes of data), more than its {len(data)} bytes can hold "
                       "(truncated or corrupt)")
