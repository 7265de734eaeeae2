"""OBJ text fixed up before trimesh parses it: relative indices and concave polygons.

trimesh resolves a negative (relative) index against the end of the whole file, which is
right only when every vertex comes before every face, and it fans every polygon from its
first corner, which is wrong for a concave one. Both are repaired in the text: relative
indices become absolute where vertices follow faces, and each concave polygon's line is
replaced by triangle lines (same v/vt/vn tokens) from app.meshes.polygons.
"""

from __future__ import annotations

import re

import numpy as np
import trimesh

from app.meshes.polygons import PolygonError, triangulate_polygons

_FACE_LINE = re.compile(r"^f[ \t]+([^\n#]*)", re.MULTILINE)
_POLYGON_LINE = re.compile(r"^f((?:[ \t]+[^\s#]+){4,})[ \t]*(?:#[^\n]*)?$", re.MULTILINE)
_ELEMENT_STARTS = {kind: re.compile(rf"^{kind}[ \t]", re.MULTILINE) for kind in ("v", "vt", "vn")}
_VERTEX_LINE = re.compile(r"^v[ \t]+(\S+)[ \t]+(\S+)[ \t]+(\S+)", re.MULTILINE)


class ObjTextError(ValueError):
    """A problem in the OBJ text, with the 1-based line it is on."""

    def __init__(self, line: int, reason: str):
        super().__init__(f"line {line}: {reason}")


def fixed_obj_text(data: bytes) -> str:
    """Decode the file (UTF-8, else detected) and return text trimesh will read correctly."""
    text = trimesh.util.decode_text(data).lstrip("\ufeff")
    # the same normalisation trimesh applies, plus lone CR line ends, so line numbers agree
    text = text.replace("\r\n", "\n").replace("\r", "\n").replace("\\\n", "")
    if re.search(r"^f[ \t][^\n]*-\d", text, re.MULTILINE):
        text = _absolute_indices(text)
    return _triangulated_concave(text)


def _line_number(text: str, offset: int) -> int:
    return text.count("\n", 0, offset) + 1


def _counts_before(text: str, offsets: np.ndarray) -> dict[str, np.ndarray]:
    """How many v, vt and vn lines precede each offset (what a relative index counts back)."""
    counts = {}
    for kind, pattern in _ELEMENT_STARTS.items():
        starts = np.fromiter((m.start() for m in pattern.finditer(text)), dtype=np.int64)
        counts[kind] = np.searchsorted(starts, offsets)
    return counts


def _absolute_indices(text: str) -> str:
    """Rewrite every face line's negative indices as the absolute ones they refer to."""
    matches = list(_FACE_LINE.finditer(text))
    offsets = np.fromiter((m.start() for m in matches), dtype=np.int64, count=len(matches))
    counts = _counts_before(text, offsets)
    pieces, last = [], 0
    for n, match in enumerate(matches):  # only files that use relative indices come here
        before = (counts["v"][n], counts["vt"][n], counts["vn"][n])
        tokens = [_absolute_token(token, before) for token in match.group(1).split()]
        pieces += [text[last:match.start(1)], " ".join(tokens)]
        last = match.end(1)
    pieces.append(text[last:])
    return "".join(pieces)


def _absolute_token(token: str, before: tuple[int, int, int]) -> str:
    parts = token.split("/")
    for slot, value in enumerate(parts[:3]):
        if value.startswith("-") and value[1:].isdigit():
            parts[slot] = str(before[slot] + 1 + int(value))  # -1 is the latest one: count
    return "/".join(parts)


def _triangulated_concave(text: str) -> str:
    """Replace the line of every concave polygon (4+ corners) by its triangles."""
    matches = list(_POLYGON_LINE.finditer(text))
    if not matches:
        return text
    positions = _vertex_positions(text)
    polygons = {}  # corner count -> [(match, tokens, vertex indices)]
    for match in matches:  # polygon lines only; triangle lines never get here
        tokens = match.group(1).split()
        try:
            indices = np.array([int(t.split("/")[0]) - 1 for t in tokens], dtype=np.int64)
        except ValueError:
            continue  # malformed: trimesh decides what it means
        if (indices < 0).any() or (indices >= len(positions)).any():
            continue  # out of range: refused after loading
        polygons.setdefault(len(tokens), []).append((match, tokens, indices))
    replaced = []
    for rows in polygons.values():
        corners = positions[np.stack([indices for _, _, indices in rows])]
        try:
            triangles, fanned = triangulate_polygons(corners)
        except PolygonError as exc:
            match = rows[exc.index][0]
            raise ObjTextError(_line_number(text, match.start()), str(exc)) from None
        for (match, tokens, _), local, keep in zip(rows, triangles, fanned, strict=True):
            if not keep:
                lines = ["f " + " ".join(tokens[c] for c in triangle) for triangle in local]
                replaced.append((match.start(), match.end(), "\n".join(lines)))
    pieces, last = [], 0
    for start, end, lines in sorted(replaced):
        pieces += [text[last:start], lines]
        last = end
    pieces.append(text[last:])
    return "".join(pieces)


def _vertex_positions(text: str) -> np.ndarray:
    """Every `v` line's x, y, z, in order (needed to tell a concave polygon from a convex one)."""
    rows = _VERTEX_LINE.findall(text)
    try:
        positions = np.array(rows, dtype=np.float64).reshape(-1, 3)
    except ValueError:
        positions = None
    if positions is None or len(positions) != len(_ELEMENT_STARTS["v"].findall(text)):
        raise ObjTextError(_first_bad_vertex_line(text), "a vertex line does not hold 3 numbers")
    return positions


def _first_bad_vertex_line(text: str) -> int:
    for match in _ELEMENT_STARTS["v"].finditer(text):  # the error path only
        values = text[match.start():text.find("\n", match.start())].split()[1:4]
        try:
            if len(values) == 3 and [float(value) for value in values]:
                continue
        except ValueError:
            pass
        return _line_number(text, match.start())
    return 1
