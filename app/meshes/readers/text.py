"""Text mesh files as tokens, a chunk of lines at a time, without a Python step per line.

Bytes up to and including the space (tabs, CR, NUL...) separate tokens, so `v<TAB>1 2 3`,
runs of spaces and CRLF line ends need nothing special; LF ends a line (a file with only CR
line ends is read as if they were LF); `#` starts a comment that runs to the end of its line;
a backslash just before the line end joins the next line to it (OBJ's line continuation).
The file is split into chunks of about CHUNK_BYTES at line ends and each chunk is tokenised
with a few NumPy passes, so the memory a reader needs beyond the file itself and what it
returns is bounded by the chunk size (docs/mesh-readers.md#memory).
"""

from __future__ import annotations

import codecs
from dataclasses import dataclass

import numpy as np

from app.meshes.readers.errors import FormatError

CHUNK_BYTES = 1 << 20
MAX_LINE_BYTES = 4 << 20  # a longer line is refused (all-blank stretches excepted)
_ZERO8 = np.zeros(1, dtype=np.int8)  # keeps a concatenation with an int8 mask int8
_NEWLINE, _HASH, _BACKSLASH = ord("\n"), ord("#"), ord("\\")
_BOMS = [(codecs.BOM_UTF32_LE, "utf-32-le"), (codecs.BOM_UTF32_BE, "utf-32-be"),
         (codecs.BOM_UTF8, "utf-8"), (codecs.BOM_UTF16_LE, "utf-16-le"),
         (codecs.BOM_UTF16_BE, "utf-16-be")]


@dataclass
class Chunk:
    """Some whole lines of a file, tokenised."""

    buf: np.ndarray  # uint8, the chunk's bytes
    starts: np.ndarray  # int64 token starts (offsets into buf)
    ends: np.ndarray  # int64 token ends
    line: np.ndarray  # int64 line of each token, 0-based within the chunk
    first_line: int  # 1-based line number of the chunk's first line in the file
    offset: int = 0  # of the chunk's first byte in the file
    physical: np.ndarray | None = None  # line of each token counting continued lines (if any)

    def token(self, index: int) -> bytes:
        return self.buf[self.starts[index]:self.ends[index]].tobytes()

    def line_number(self, token_index: int) -> int:
        """The 1-based line number of a token in the file, for messages."""
        lines = self.line if self.physical is None else self.physical
        return self.first_line + int(lines[token_index])


def ascii_text(data: bytes) -> bytes:
    """The file's bytes in an ASCII-compatible encoding: a UTF-8 byte-order mark dropped,
    UTF-16 and UTF-32 (by their mark, or UTF-16 by its zero bytes) re-encoded as UTF-8,
    CR-only line ends turned into LF. Any other encoding passes through: only names are not
    ASCII, and they are decoded by `decode_name`."""
    for bom, encoding in _BOMS:
        if data.startswith(bom):
            if encoding == "utf-8":
                data = data[len(bom):]
            else:
                data = data[len(bom):].decode(encoding, errors="replace").encode("utf-8")
            break
    else:
        head = data[:4096]
        if len(head) >= 8 and head.count(0) * 3 >= len(head):  # UTF-16 without a mark
            even, odd = head[0::2].count(0), head[1::2].count(0)
            if max(even, odd) * 4 >= len(head) and min(even, odd) * 8 < len(head):
                data = data.decode("utf-16-be" if even > odd else "utf-16-le",
                                   errors="replace").encode("utf-8")
    if b"\n" not in data and b"\r" in data:
        data = data.replace(b"\r", b"\n")
    return data


def decode_name(raw: bytes) -> str:
    """A name from the file: UTF-8, else Latin-1 (never fails)."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def chunks(data: bytes, start: int = 0, first_line: int = 1, chunk_bytes: int = CHUNK_BYTES,
           comments: bool = True, continuations: bool = False):
    """Yield Chunk after Chunk of data[start:], each ending at a line end."""
    size = len(data)
    position = start
    line = first_line
    while position < size:
        end = _chunk_end(data, position, chunk_bytes, continuations)
        raw = data[position:end]
        newlines = raw.count(b"\n")
        if end - position > MAX_LINE_BYTES and newlines == 0:
            if raw.strip(bytes(range(33))):
                raise FormatError(f"line {line} is longer than {MAX_LINE_BYTES >> 20} MiB "
                                  "(not a text mesh file?)")
        else:
            chunk = tokenised(raw, line, comments, continuations)
            chunk.offset = position
            yield chunk
        line += newlines
        position = end


def _chunk_end(data: bytes, position: int, chunk_bytes: int, continuations: bool) -> int:
    """The offset just past the first line end at or after position + chunk_bytes (the end
    of the file if none); a continued line end does not end a chunk."""
    target = position + chunk_bytes
    while True:
        if target >= len(data):
            return len(data)
        newline = data.find(b"\n", target, position + MAX_LINE_BYTES + chunk_bytes)
        if newline < 0:  # an overlong line: end the chunk at the limit, the caller refuses it
            return min(len(data), max(target, position + MAX_LINE_BYTES + 1))
        if continuations and _continued(data, newline):
            target = newline + 1
            continue
        return newline + 1


def _continued(data: bytes, newline: int) -> bool:
    before = data[max(0, newline - 2):newline]
    return before.endswith(b"\\") or before == b"\\\r"


def tokenised(raw: bytes, first_line: int = 1, comments: bool = True,
              continuations: bool = False) -> Chunk:
    """Tokens of some whole lines."""
    physical_newlines = None
    if continuations and b"\\" in raw:
        joined = _joined(raw)
        if joined is not raw:
            physical_newlines = np.flatnonzero(np.frombuffer(raw, dtype=np.uint8) == _NEWLINE)
            raw = joined
    buf = np.frombuffer(raw, dtype=np.uint8)
    solid = buf > 32
    edges = np.diff(np.concatenate((_ZERO8, solid.view(np.int8), _ZERO8)))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    is_newline = buf == _NEWLINE
    newlines = np.flatnonzero(is_newline)
    line = np.cumsum(is_newline, dtype=np.int32)[starts]  # newlines before each token
    physical = None
    if comments and _HASH in buf:
        starts, ends, line = _without_comments(buf, starts, ends, line, newlines)
    if physical_newlines is not None:
        physical = np.searchsorted(physical_newlines, starts)
    return Chunk(buf, starts, ends, line, first_line, physical=physical)


def _joined(raw: bytes) -> bytes:
    """Backslash-newline (and backslash-CRLF) become blanks of the same length: the line is
    joined to the next, and byte offsets stay put."""
    joined = raw.replace(b"\\\r\n", b"   ").replace(b"\\\n", b"  ")
    if joined == raw:
        return raw
    return joined


def _without_comments(buf, starts, ends, line, newlines):
    """Drop what follows a '#' on its line: tokens after it, and the rest of a token it is in."""
    hashes = np.flatnonzero(buf == _HASH)
    hash_line = np.searchsorted(newlines, hashes)
    first = np.ones(len(hashes), dtype=bool)
    first[1:] = hash_line[1:] != hash_line[:-1]
    comment_start = np.full(len(newlines) + 1, np.iinfo(np.int64).max, dtype=np.int64)
    comment_start[hash_line[first]] = hashes[first]
    cut = comment_start[line]
    keep = starts < cut
    return starts[keep], np.minimum(ends[keep], cut[keep]), line[keep]


_BYTE_MASKS = np.array([(1 << (8 * k)) - 1 for k in range(8)] + [(1 << 64) - 1], dtype=np.uint64)


def packed_words(chunk: Chunk, tokens: np.ndarray | None = None,
                 fold_case: bool = False) -> np.ndarray:
    """The first 8 bytes of each chosen token as one little-endian integer (0 for tokens
    longer than 8), to compare keywords without a Python step per token; `fold_case` maps
    ASCII letters to lower case."""
    starts = chunk.starts if tokens is None else chunk.starts[tokens]
    lengths = (chunk.ends if tokens is None else chunk.ends[tokens]) - starts
    padded = np.concatenate([chunk.buf, np.zeros(8, dtype=np.uint8)])
    words = np.lib.stride_tricks.sliding_window_view(padded, 8)[starts].view("<u8")[:, 0]
    if fold_case:
        words = words | np.uint64(0x2020202020202020)
    return np.where(lengths <= 8, words & _BYTE_MASKS[np.minimum(lengths, 8)], np.uint64(0))


def packed(keyword: bytes) -> int:
    """A keyword as packed_words packs it."""
    return int.from_bytes(keyword.ljust(8, b"\0"), "little")
