"""Small glTF 2.0 files written by the tests themselves, byte by byte.

trimesh's exporter writes only indexed TRIANGLES; the reader's tests need strips, fans,
interleaved (byteStride) views, normalized integers, sparse accessors, GLB containers,
data: URIs and percent-encoded file names, so they build the JSON and the buffer here.
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np

COMPONENT = {np.dtype("int8"): 5120, np.dtype("uint8"): 5121, np.dtype("int16"): 5122,
             np.dtype("uint16"): 5123, np.dtype("uint32"): 5125, np.dtype("float32"): 5126}
TYPE = {1: "SCALAR", 2: "VEC2", 3: "VEC3", 4: "VEC4"}


class GltfBuilder:
    """Accumulates accessors, meshes, nodes and materials; writes .gltf (+ .bin) or .glb."""

    def __init__(self):
        self.json: dict = {"asset": {"version": "2.0"}, "buffers": [], "bufferViews": [],
                           "accessors": [], "meshes": [], "nodes": [], "materials": [],
                           "scenes": [{"nodes": []}], "scene": 0}
        self.blob = bytearray()

    def view(self, data: bytes, stride: int | None = None) -> int:
        while len(self.blob) % 4:
            self.blob.append(0)
        view = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if stride:
            view["byteStride"] = stride
        self.blob += data
        self.json["bufferViews"].append(view)
        return len(self.json["bufferViews"]) - 1

    def accessor(self, values, dtype="float32", normalized: bool = False,
                 stride: int | None = None, **extra) -> int:
        """An accessor over `values` ((count, n) or (count,)), `stride` bytes apart."""
        array = np.asarray(values, dtype=dtype)
        columns = 1 if array.ndim == 1 else array.shape[1]
        rows = array.reshape(len(array), columns)
        element = rows.dtype.itemsize * columns
        if stride:
            padded = np.zeros((len(rows), stride), np.uint8)
            padded[:, :element] = rows.view(np.uint8).reshape(len(rows), element)
            data = padded.tobytes()
        else:
            data = rows.tobytes()
        accessor = {"bufferView": self.view(data, stride), "componentType": COMPONENT[rows.dtype],
                    "count": len(rows), "type": TYPE[columns], **extra}
        if normalized:
            accessor["normalized"] = True
        self.json["accessors"].append(accessor)
        return len(self.json["accessors"]) - 1

    def interleaved(self, *arrays) -> list[int]:
        """float32 (count, n) arrays in one view, element after element (byteStride)."""
        rows = [np.asarray(a, np.float32) for a in arrays]
        stride = sum(a.shape[1] * 4 for a in rows)
        packed = np.concatenate(rows, axis=1)
        view = self.view(packed.tobytes(), stride)
        numbers, offset = [], 0
        for array in rows:
            self.json["accessors"].append({"bufferView": view, "byteOffset": offset,
                                           "componentType": 5126, "count": len(array),
                                           "type": TYPE[array.shape[1]]})
            numbers.append(len(self.json["accessors"]) - 1)
            offset += array.shape[1] * 4
        return numbers

    def sparse(self, base: int | None, count: int, columns: int, where, values,
               dtype="float32") -> int:
        """An accessor of `count` elements: the base accessor's view (or zeros), with the
        elements at `where` replaced by `values`."""
        where = np.asarray(where, np.uint16)
        replacement = np.asarray(values, dtype)
        accessor = {"componentType": COMPONENT[replacement.dtype], "count": count,
                    "type": TYPE[columns],
                    "sparse": {"count": len(where),
                               "indices": {"bufferView": self.view(where.tobytes()),
                                           "componentType": 5123},
                               "values": {"bufferView": self.view(replacement.tobytes())}}}
        if base is not None:
            accessor["bufferView"] = self.json["accessors"][base]["bufferView"]
        self.json["accessors"].append(accessor)
        return len(self.json["accessors"]) - 1

    def primitive(self, positions, indices=None, mode: int | None = None, material=None,
                  index_dtype="uint16", **attributes) -> dict:
        primitive = {"attributes": {"POSITION": self.accessor(positions), **attributes}}
        if indices is not None:
            primitive["indices"] = self.accessor(np.asarray(indices).reshape(-1), index_dtype)
        if mode is not None:
            primitive["mode"] = mode
        if material is not None:
            primitive["material"] = material
        return primitive

    def mesh(self, *primitives: dict, name: str | None = None, **extra) -> int:
        mesh = {"primitives": list(primitives), **extra}
        if name:
            mesh["name"] = name
        self.json["meshes"].append(mesh)
        return len(self.json["meshes"]) - 1

    def node(self, mesh: int | None = None, children=(), root: bool = True, **extra) -> int:
        node = dict(extra)
        if mesh is not None:
            node["mesh"] = mesh
        if children:
            node["children"] = list(children)
        self.json["nodes"].append(node)
        number = len(self.json["nodes"]) - 1
        if root:
            self.json["scenes"][0]["nodes"].append(number)
        return number

    def material(self, **properties) -> int:
        self.json["materials"].append(properties)
        return len(self.json["materials"]) - 1

    def document(self, uri: str | None) -> dict:
        document = json.loads(json.dumps(self.json))
        document["buffers"] = [{"byteLength": len(self.blob)}]
        if uri is not None:
            document["buffers"][0]["uri"] = uri
        for key in ("materials", "nodes"):
            if not document[key]:
                del document[key]
        return document

    def write_gltf(self, path: Path, uri: str = "buffer.bin", file_name: str | None = None) -> Path:
        """A .gltf with its buffer in the file `file_name` (default: the uri as written)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.parent / (file_name or uri)).write_bytes(bytes(self.blob))
        path.write_text(json.dumps(self.document(uri)), encoding="utf-8")
        return path

    def write_embedded(self, path: Path) -> Path:
        """A .gltf whose buffer is a base64 data: URI."""
        uri = "data:application/octet-stream;base64," + base64.b64encode(self.blob).decode()
        path.write_text(json.dumps(self.document(uri)), encoding="utf-8")
        return path

    def glb_bytes(self) -> bytes:
        return glb(json.dumps(self.document(None)).encode(), bytes(self.blob))

    def write_glb(self, path: Path) -> Path:
        path.write_bytes(self.glb_bytes())
        return path


def glb(json_bytes: bytes, binary: bytes | None = None) -> bytes:
    """A GLB container: header, JSON chunk (space-padded), optional BIN chunk (zero-padded)."""
    json_bytes += b" " * (-len(json_bytes) % 4)
    chunks = struct.pack("<I4s", len(json_bytes), b"JSON") + json_bytes
    if binary is not None:
        binary += b"\0" * (-len(binary) % 4)
        chunks += struct.pack("<I4s", len(binary), b"BIN\0") + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks


def triangle_area(positions, faces) -> float:
    p = np.asarray(positions, np.float64)[np.asarray(faces)]
    return float(np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1).sum() / 2)


def node_chain(depth: int, step=(0.0, 0.0, 1.0)) -> GltfBuilder:
    """A scene whose one triangle hangs at the bottom of a chain of `depth` nodes, each
    translated by `step` from its parent (the attack file of a deep scene graph)."""
    builder = GltfBuilder()
    mesh = builder.mesh(builder.primitive([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]))
    for level in range(depth):
        builder.json["nodes"].append({"translation": list(step), "children": [level + 1]})
    builder.json["nodes"].append({"mesh": mesh})
    builder.json["scenes"][0]["nodes"] = [0]
    return builder
