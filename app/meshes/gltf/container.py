"""A glTF 2.0 file's JSON and binary data: GLB chunks, .gltf text, buffers and their URIs.

GLB (glTF 2.0 specification, "GLB File Format"): a 12-byte header (magic `glTF`, version 2,
total length), then chunks of (length, type, data); the first is JSON, an optional second is
the BIN chunk that buffer 0 may use by having no `uri`. Every length is checked against the
bytes that are really there, so a truncated or corrupt GLB is named for what is wrong with it.

Buffer URIs are URI references (RFC 3986): `data:` URIs carry base64 bytes; any other is a
path relative to the glTF file, percent-encoded (`Unicode%20Binary.bin` names the file
`Unicode Binary.bin`). Buffers are opened only when an accessor reads them.
"""

from __future__ import annotations

import base64
import binascii
import json
import os
import struct
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path

from app.errors import ShadelabError
from app.inputs import read_input
from app.meshes.gltf.fields import GltfError, GltfUnsupported, as_object, integer, objects, text

GLB_MAGIC = b"glTF"
GLB_HEADER = struct.Struct("<4sII")  # magic, version, total length
CHUNK_HEADER = struct.Struct("<I4s")  # chunk length, chunk type
JSON_CHUNK, BIN_CHUNK = b"JSON", b"BIN\0"
MESHOPT = "EXT_meshopt_compression"
GLTF1_HINT = ("shadelab reads glTF 2.0 (gltf-pipeline converts a 1.0 file: "
              "gltf-pipeline -i IN.gltf -o OUT.gltf)")


@dataclass
class Document:
    """The parsed JSON of a glTF file, with what its buffers need to be read."""

    json: dict
    folder: Path  # where relative URIs point
    binary: bytes | None = None  # the GLB's BIN chunk
    _buffers: dict[int, bytes] = field(default_factory=dict)
    _items: dict[str, list[dict]] = field(default_factory=dict)

    def items(self, key: str) -> list[dict]:
        """A top-level array of objects (`meshes`, `accessors` ...), checked once."""
        if key not in self._items:
            self._items[key] = objects(self.json, key)
        return self._items[key]

    def buffer(self, number: int) -> bytes:
        """The bytes of buffer `number`, read on first use (at least its byteLength)."""
        if number not in self._buffers:
            self._buffers[number] = self._read_buffer(number)
        return self._buffers[number]

    def _read_buffer(self, number: int) -> bytes:
        buffers = self.items("buffers")
        what = f"buffer {number}"
        entry = buffers[number]
        length = integer(entry, "byteLength", what, lo=1)
        if "uri" in entry:
            uri = entry["uri"]
            if not isinstance(uri, str):
                raise GltfError(f"{what}: uri is not a string")
            data, source = _uri_bytes(uri, self.folder, what), repr(uri)
        elif MESHOPT in as_object(entry.get("extensions", {}), f"{what} extensions"):
            raise GltfUnsupported(meshopt_message(what))
        elif number == 0 and self.binary is not None:
            data, source = self.binary, "the GLB's BIN chunk"
        else:
            raise GltfError(f"{what} has no uri and no GLB BIN chunk holds it: "
                            "its data is not in the file")
        if len(data) < length:
            raise GltfError(f"{what} ({source}) has {len(data)} bytes but its byteLength is "
                            f"{length} (truncated)")
        return data


def meshopt_message(what: str) -> str:
    return (f"uses {MESHOPT} (meshoptimizer-compressed {what}), which shadelab does not "
            "decode and no Python package it uses does: decompress the file first (for "
            "example with gltfpack or glTF-Transform)")


def load_document(data: bytes, kind: str, folder: Path) -> Document:
    """The document of a .gltf (JSON text) or .glb (binary container) file."""
    if kind == "glb" or data[:4] == GLB_MAGIC:
        json_bytes, binary = _glb_chunks(data)
        return Document(_parsed_json(json_bytes, "the JSON chunk"), folder, binary)
    return Document(_parsed_json(data, "the file"), folder)


def _glb_chunks(data: bytes) -> tuple[bytes, bytes | None]:
    if len(data) < GLB_HEADER.size:
        raise GltfError(f"{len(data)} bytes are too short for a GLB header (12 bytes)")
    magic, version, length = GLB_HEADER.unpack_from(data)
    if magic != GLB_MAGIC:
        raise GltfError(f"it does not start with the GLB magic b'glTF' (it starts with "
                        f"{magic!r})")
    if version == 1:
        raise GltfUnsupported(f"is a glTF 1.0 binary file (GLB version 1); {GLTF1_HINT}")
    if version != 2:
        raise GltfError(f"its GLB header gives version {version} (glTF 2.0 files are "
                        "version 2)")
    if length > len(data):
        raise GltfError(f"truncated: its GLB header says {length} bytes, the file has "
                        f"{len(data)}")
    if length < GLB_HEADER.size + CHUNK_HEADER.size:
        raise GltfError(f"its GLB header gives a length of {length} bytes, too short to "
                        "hold a JSON chunk")
    chunks = []
    offset = GLB_HEADER.size
    while offset < length:
        if offset + CHUNK_HEADER.size > length:
            raise GltfError(f"chunk {len(chunks)} at byte {offset} is cut off before its "
                            "8-byte header ends (truncated)")
        chunk_length, chunk_type = CHUNK_HEADER.unpack_from(data, offset)
        start = offset + CHUNK_HEADER.size
        if start + chunk_length > length:
            raise GltfError(f"chunk {len(chunks)} ({_chunk_name(chunk_type)}) claims "
                            f"{chunk_length} bytes but only {length - start} remain "
                            "(truncated or corrupt)")
        chunks.append((chunk_type, data[start:start + chunk_length]))
        offset = start + chunk_length
    if chunks[0][0] != JSON_CHUNK:
        raise GltfError(f"its first chunk is {_chunk_name(chunks[0][0])}, not the JSON chunk "
                        "a GLB must start with")
    binary = chunks[1][1] if len(chunks) > 1 and chunks[1][0] == BIN_CHUNK else None
    return chunks[0][1], binary


def _chunk_name(chunk_type: bytes) -> str:
    name = chunk_type.rstrip(b"\0").decode("ascii", "replace")
    return name if name.isprintable() and name else repr(chunk_type)


def _parsed_json(data: bytes, what: str) -> dict:
    try:
        document = json.loads(data)
    except UnicodeDecodeError as exc:
        raise GltfError(f"{what} is not UTF-8 text ({exc.reason} at byte {exc.start})") \
            from None
    except json.JSONDecodeError as exc:
        raise GltfError(f"invalid JSON in {what} ({exc.msg} at line {exc.lineno} column "
                        f"{exc.colno})") from None
    except RecursionError:
        raise GltfError(f"{what} nests JSON arrays or objects too deeply to read") from None
    except ValueError as exc:  # e.g. an integer literal with too many digits
        raise GltfError(f"invalid JSON in {what} ({exc})") from None
    if not isinstance(document, dict):
        raise GltfError(f"{what} is JSON but not a glTF document (not an object)")
    _refuse_gltf1(document)
    return document


def _refuse_gltf1(document: dict) -> None:
    """glTF 1.0 keeps its objects in dictionaries keyed by id; 2.0 in arrays."""
    asset = document.get("asset")
    version = text(asset, "version") if isinstance(asset, dict) else ""
    if version.split(".")[0] == "1" or isinstance(document.get("meshes"), dict):
        raise GltfUnsupported(f"is a glTF 1.0 file; {GLTF1_HINT}")
    major = version.split(".")[0]
    if major.isdigit() and int(major) > 2:
        raise GltfUnsupported(f"is glTF {version}; shadelab reads glTF 2.0")


def _uri_bytes(uri: str, folder: Path, what: str) -> bytes:
    if uri.startswith("data:"):
        return _data_uri_bytes(uri, what)
    scheme = urllib.parse.urlsplit(uri).scheme
    if len(scheme) > 1:  # (one letter is a Windows drive, a path)
        raise GltfUnsupported(f"{what} refers to its data by URL ({uri[:80]}); shadelab reads "
                        "only files beside the glTF")
    for candidate in _uri_paths(uri):
        path = folder / candidate
        if os.path.lexists(path):  # a pipe or a device is refused by name, not "missing"
            return _companion_bytes(path, what)
    raise FileNotFoundError(2, "no such file", urllib.parse.unquote(uri))


def _uri_paths(uri: str) -> list[str]:
    """The file a relative URI names: percent-decoded as RFC 3986 says; some exporters write
    names unencoded (a literal `%` in the name) or with Windows separators, tried after."""
    decoded = urllib.parse.unquote(uri.split("#")[0].split("?")[0])
    return list(dict.fromkeys([decoded, uri, decoded.replace("\\", "/")]))


def _companion_bytes(path: Path, what: str) -> bytes:
    """A buffer file, read as every input is (a regular file, within the input limit)."""
    try:
        return read_input(path, "buffer file")
    except ShadelabError as exc:
        raise GltfError(f"{what}: {path.name} {exc.detail}") from None


def _data_uri_bytes(uri: str, what: str) -> bytes:
    header, comma, payload = uri.partition(",")
    if not comma:
        raise GltfError(f"{what}: its data: URI has no ',' before the data")
    if header.endswith(";base64"):
        try:
            return base64.b64decode(payload, validate=False)
        except (binascii.Error, ValueError) as exc:
            raise GltfError(f"{what}: its data: URI is not valid base64 ({exc})") from None
    return urllib.parse.unquote_to_bytes(payload)
