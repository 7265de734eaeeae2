"""Declared sizes checked against the file size before a parser allocates anything.

A binary STL states its facet count and a PLY header its element counts; a corrupted count
(a billion faces in a few bytes) must be refused here, not discovered by running out of
memory. Each check computes the fewest bytes the declared content can occupy.
"""

from __future__ import annotations

import re
import struct

STL_HEADER_BYTES, STL_FACET_BYTES = 84, 50
MAX_PLY_HEADER_BYTES = 1 << 20

_PLY_SCALAR_BYTES = {
    "char": 1, "uchar": 1, "int8": 1, "uint8": 1,
    "short": 2, "ushort": 2, "int16": 2, "uint16": 2,
    "int": 4, "uint": 4, "int32": 4, "uint32": 4, "float": 4, "float32": 4,
    "double": 8, "float64": 8,
}
# an ASCII value is at least one character and one separator
_ASCII_VALUE_BYTES = 2


class SizeError(ValueError):
    """Declared counts that the file cannot hold, or a header that cannot be read."""


def stl_is_binary(data: bytes) -> bool:
    """Binary if the facet count matches the length exactly, ASCII if it reads as text.

    A binary STL whose count does not match is refused: a truncated or corrupted file.
    (A binary header may start with "solid", so that word alone does not make it ASCII.)
    """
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
        raise SizeError(f"is {len(data)} bytes: too short for a binary STL "
                        f"and not an ASCII one")
    raise SizeError(f"binary STL header declares {facets} facets ({expected} bytes) "
                    f"but the file has {len(data)} bytes (truncated or corrupt)")


def check_ply(data: bytes) -> None:
    """Refuse a PLY header whose element counts need more bytes than the file has."""
    end = data.find(b"end_header", 0, MAX_PLY_HEADER_BYTES)
    if not data.startswith(b"ply") or end < 0:
        raise SizeError("is not a PLY file (no 'ply' ... 'end_header' header)")
    header = data[:end].decode("ascii", errors="replace")
    formats = re.findall(r"^format\s+(\S+)", header, re.MULTILINE)
    if len(formats) != 1 or formats[0] not in ("ascii", "binary_little_endian",
                                               "binary_big_endian"):
        raise SizeError(f"PLY header has no valid 'format' line (found {formats})")
    binary = formats[0] != "ascii"
    needed = 0
    for count, properties in _ply_elements(header):
        row = 0
        for prop in properties:
            if prop[0] == "list":  # the length prefix; the list itself may be empty
                size = _PLY_SCALAR_BYTES.get(prop[1])
            else:
                size = _PLY_SCALAR_BYTES.get(prop[0])
            if size is None:
                raise SizeError(f"PLY header has a property of unknown type: {' '.join(prop)}")
            row += size if binary else _ASCII_VALUE_BYTES
        needed += count * row
    body = len(data) - end
    if needed > body:
        raise SizeError(f"PLY header declares elements needing at least {needed} bytes, "
                        f"but only {body} follow the header (truncated or corrupt)")


def _ply_elements(header: str) -> list[tuple[int, list[list[str]]]]:
    elements = []
    for line in header.splitlines():
        words = line.split()
        if words[:1] == ["element"]:
            if len(words) != 3 or not words[2].isdigit():
                raise SizeError(f"PLY header has a malformed element line: {line.strip()!r}")
            elements.append((int(words[2]), []))
        elif words[:1] == ["property"]:
            if not elements or len(words) < 3:
                raise SizeError(f"PLY header has a misplaced property line: {line.strip()!r}")
            elements[-1][1].append(words[1:-1])
    return elements
