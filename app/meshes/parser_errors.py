"""What a third-party parser's exception says about the file, in shadelab's words.

trimesh's readers (and lxml, pycollada, zipfile, libopenctm under them) raise whatever their
code hits on bad bytes: `BadZipFile: Bad CRC-32`, `XMLSyntaxError: ...`, `IndexError: list
index out of range`. The file's problem is named from the exception's class (and, where the
text is a description of the file, its position or its name); an internal error of the
parser itself (IndexError, KeyError ...) says the file is damaged or uses what the reader
does not handle, without the parser's own text.
"""

from __future__ import annotations

import re
import zipfile
import zlib

_CTM_ERRORS = {
    "CTM_INVALID_MESH": "its mesh data is invalid (indices or counts out of range)",
    "CTM_LZMA_ERROR": "its compressed (LZMA) data is damaged",
    "CTM_BAD_FORMAT": "it is not an OpenCTM file, or its data is damaged",
    "CTM_UNSUPPORTED_FORMAT_VERSION": "its OpenCTM version is not one the reader knows",
    "CTM_OUT_OF_MEMORY": "its declared sizes need more memory than there is",
    "CTM_FILE_ERROR": "it cannot be read",
}


def described(exc: BaseException, kind: str) -> str:
    """One line for "not a readable KIND file: <this>"."""
    name = type(exc).__name__
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    text = text.removeprefix(f"{name}: ")  # pycollada repeats its class name
    if isinstance(exc, zipfile.BadZipFile | zlib.error):
        return _zip_problem(text, kind, isinstance(exc, zlib.error))
    if name == "XMLSyntaxError" or text.startswith("XML Parsing Error"):
        return _xml_problem(exc, text)
    if name.startswith("Dae"):  # pycollada: its messages describe the document
        return f"its COLLADA document is {_DAE.get(name, 'not readable')}: {text[:200]}"
    if isinstance(exc, UnicodeDecodeError):
        return f"it holds text that is not UTF-8 (byte {exc.start} cannot be decoded)"
    match = re.search(r"CTM_[A-Z_]+", text)
    if match:
        return _CTM_ERRORS.get(match.group(0), f"the OpenCTM reader reports {match.group(0)}")
    match = re.match(r"index (-?\d+) is out of bounds for axis \d+ with size (\d+)", text)
    if isinstance(exc, IndexError) and match:  # NumPy indexing vertices by a face's index
        return (f"index {match.group(1)} is out of bounds: something in it refers to element "
                f"{match.group(1)} of {match.group(2)} (an index out of range)")
    if isinstance(exc, KeyError):
        return f"something it needs is missing ({text[:80]} is not there)"
    if isinstance(exc, ValueError) and "could not convert" in text:
        return f"a number in it is not a number ({text.rsplit(':', 1)[-1].strip()[:60]})"
    return f"it is damaged, or uses a part of the {kind.upper()} format trimesh does not read"


_DAE = {"DaeMalformedError": "malformed", "DaeIncompleteError": "incomplete",
        "DaeBrokenRefError": "inconsistent (a reference leads nowhere)",
        "DaeUnsupportedError": "using a feature pycollada does not read"}


def _zip_problem(text: str, kind: str, compressed: bool) -> str:
    container = f"a .{kind} file is a ZIP archive"
    if compressed:
        return f"its ZIP archive is damaged: compressed data inside cannot be unpacked " \
               f"({container})"
    if text == "File is not a zip file":
        return f"it is not a ZIP archive ({container})"
    match = re.match(r"Bad CRC-32 for file '(.*)'", text)
    if match:
        return f"its ZIP archive is damaged: '{match.group(1)}' inside fails its checksum"
    return f"its ZIP archive is damaged ({text[:100].lower()})"


def _xml_problem(exc: BaseException, text: str) -> str:
    message = str(getattr(exc, "msg", None) or text).removeprefix("XML Parsing Error: ")
    message = re.sub(r"\s*\(<string>, line \d+\)$", "", message)
    message = re.sub(r", line \d+, column \d+$", "", message)
    position = getattr(exc, "position", None)
    where = f" at line {position[0]}, column {position[1]}" if position else ""
    return f"its XML is malformed{where}: {message[:160]}"
