"""Broken GLB containers and glTF buffers: each says what is wrong with the file, in one line,
never a parser's own exception text."""

from __future__ import annotations

import json
import struct

import pytest

from app.errors import ShadelabError
from app.meshes import load_mesh
from tests.meshes.gltf_builder import GltfBuilder, glb


def good_glb() -> bytes:
    builder = GltfBuilder()
    builder.node(builder.mesh(builder.primitive([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])))
    return builder.glb_bytes()


def json_chunk_length(data: bytes) -> int:
    return struct.unpack_from("<I", data, 12)[0]


def with_length(data: bytes, length: int) -> bytes:
    return data[:8] + struct.pack("<I", length) + data[12:]


GOOD = good_glb()
END_OF_JSON = 20 + json_chunk_length(GOOD)
DOCUMENT = GOOD[20:END_OF_JSON]

BROKEN = {
    "bad magic": (b"PK\x03\x04" + GOOD[4:],
                  r"does not start with the GLB magic b'glTF' \(it starts with b'PK\\x03\\x04'\)"),
    "header cut short": (GOOD[:9], "9 bytes are too short for a GLB header"),
    "truncated": (GOOD[:-10], f"truncated: its GLB header says {len(GOOD)} bytes, the file "
                              f"has {len(GOOD) - 10}"),
    "length too small for a chunk": (with_length(GOOD, 14)[:14],
                                     "gives a length of 14 bytes, too short"),
    "chunk header cut": (with_length(GOOD[:END_OF_JSON + 4], END_OF_JSON + 4),
                         f"chunk 1 at byte {END_OF_JSON} is cut off before its 8-byte header"),
    "chunk beyond the file": (GOOD[:12] + struct.pack("<I", 10 ** 6) + GOOD[16:],
                              r"chunk 0 \(JSON\) claims 1000000 bytes but only"),
    "JSON chunk not JSON": (glb(b"{ this is not json }"),
                            "invalid JSON in the JSON chunk"),
    "JSON chunk not UTF-8": (glb(b'{"asset": "\xff\xfe"}'), "the JSON chunk is not UTF-8"),
    "JSON chunk an array": (glb(b"[1, 2, 3]"), "is JSON but not a glTF document"),
    "JSON nested too deep": (glb(b"[" * 100_000 + b"]" * 100_000),
                             "nests JSON arrays or objects too deeply"),
    "BIN chunk first": (with_length(GOOD[:12], 24) + struct.pack("<I4s", 4, b"BIN\0")
                        + b"\0" * 4, r"its first chunk is BIN, not the JSON chunk"),
    "version 1": (GOOD[:4] + struct.pack("<I", 1) + GOOD[8:],
                  r"is a glTF 1.0 binary file \(GLB version 1\)"),
    "version 7": (GOOD[:4] + struct.pack("<I", 7) + GOOD[8:],
                  "its GLB header gives version 7"),
    "no BIN chunk": (glb(DOCUMENT), "buffer 0 has no uri and no GLB BIN chunk holds it"),
    "BIN chunk shorter than the buffer": (
        glb(DOCUMENT, b"\0" * 8),
        r"buffer 0 \(the GLB's BIN chunk\) has 8 bytes but its byteLength is 36"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_a_broken_glb_names_what_is_wrong(tmp_path, case):
    data, message = BROKEN[case]
    path = tmp_path / "broken.glb"
    path.write_bytes(data)
    with pytest.raises(ShadelabError, match=message) as caught:
        load_mesh(str(path))
    text = str(caught.value)
    assert text.startswith(f"{path}: ") and "\n" not in text
    assert "Error" not in text  # no exception class name: shadelab's own words


def test_the_glb_the_cases_break_loads(tmp_path):
    assert json.loads(DOCUMENT)["buffers"][0]["byteLength"] == 36  # as the cases assume
    path = tmp_path / "good.glb"
    path.write_bytes(GOOD)
    assert load_mesh(str(path)).file_faces == 1


MESHOPT = "EXT_meshopt_compression"


def meshopt_document(fallback_uri: str | None) -> dict:
    """A bufferView compressed by EXT_meshopt_compression whose fallback buffer holds (or,
    without a uri, lacks) the uncompressed triangle."""
    builder = GltfBuilder()
    builder.node(builder.mesh(builder.primitive([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])))
    document = builder.document("plain.bin")
    fallback = {"byteLength": 36, "extensions": {MESHOPT: {"fallback": True}}}
    if fallback_uri:
        fallback["uri"] = fallback_uri
    document["buffers"] = [fallback, {"uri": "compressed.bin", "byteLength": 4}]
    document["bufferViews"][0]["extensions"] = {MESHOPT: {
        "buffer": 1, "byteLength": 4, "byteStride": 12, "count": 3, "mode": "ATTRIBUTES"}}
    document["extensionsUsed"] = [MESHOPT]
    return document, builder.blob


@pytest.mark.parametrize("with_fallback", [False, True])
def test_meshopt_compressed_views_are_named_or_read_from_their_fallback(tmp_path,
                                                                        with_fallback):
    document, blob = meshopt_document("plain.bin" if with_fallback else None)
    (tmp_path / "plain.bin").write_bytes(bytes(blob))
    (tmp_path / "compressed.bin").write_bytes(b"\0" * 4)
    path = tmp_path / "meshopt.gltf"
    path.write_text(json.dumps(document))
    if with_fallback:
        assert load_mesh(str(path)).file_faces == 1
        return
    with pytest.raises(ShadelabError, match=f"uses {MESHOPT} .meshoptimizer-compressed "
                                            "bufferView 0., which shadelab does not decode"):
        load_mesh(str(path))
