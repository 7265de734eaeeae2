"""glTF accessors to NumPy arrays: component types, byteStride, normalized integers, sparse.

glTF 2.0 specification, "Accessors": an accessor reads `count` elements of a `type` (SCALAR,
VEC2 ...) made of a `componentType`, from a bufferView at a byteOffset, each element
`byteStride` bytes after the previous one (tightly packed when the view has no byteStride).
Integer components marked `normalized` map to [0, 1] (unsigned, c / max) or [-1, 1] (signed,
max(c / max, -1)). A `sparse` accessor replaces some elements of its base (the bufferView, or
zeros when it has none). KHR_mesh_quantization needs nothing more: it only allows integer
components for positions and normals, which these rules read.

Every offset and length is checked against the bytes that are there before NumPy sees them.
"""

from __future__ import annotations

import numpy as np

from app.limits import MAX_UNBACKED_ELEMENTS  # (no bytes behind such an accessor)
from app.meshes.gltf.container import MESHOPT, Document, meshopt_message
from app.meshes.gltf.fields import (
    GltfError,
    GltfUnsupported,
    as_object,
    index,
    integer,
    shown,
    text,
)

COMPONENT_TYPES = {
    5120: np.dtype("<i1"), 5121: np.dtype("<u1"), 5122: np.dtype("<i2"),
    5123: np.dtype("<u2"), 5125: np.dtype("<u4"), 5126: np.dtype("<f4"),
}
INDEX_TYPES = (5121, 5123, 5125)  # unsigned integers only, for indices
ELEMENT_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}  # (matrices are never read)


class Accessors:
    """Reads a document's accessors, each at most once."""

    def __init__(self, document: Document):
        self.document = document
        self.accessors = document.items("accessors")
        self.views = document.items("bufferViews")
        self._cache: dict[int, np.ndarray] = {}

    def count(self, number: int) -> int:
        return integer(self.accessors[number], "count", f"accessor {number}", lo=1)

    def floats(self, number: int, types: tuple[str, ...]) -> np.ndarray:
        """(count, n) float64, normalized integers mapped to [0, 1] or [-1, 1]."""
        raw = self.raw(number, types)
        accessor = self.accessors[number]
        if raw.dtype.kind == "f":
            return raw.astype(np.float64)
        if accessor.get("normalized") is True:
            return normalized(raw)
        return raw.astype(np.float64)

    def indices(self, number: int) -> np.ndarray:
        """A flat int64 array of vertex indices."""
        component_type = integer(self.accessors[number], "componentType",
                                 f"accessor {number}")
        if component_type not in INDEX_TYPES:
            raise GltfError(f"accessor {number} is used for indices but its componentType "
                            f"{component_type} is not an unsigned byte, short or int")
        return self.raw(number, ("SCALAR",)).reshape(-1).astype(np.int64)

    def raw(self, number: int, types: tuple[str, ...]) -> np.ndarray:
        """(count, n) in the accessor's own component type."""
        accessor = self.accessors[number]
        element_type = text(accessor, "type")
        if element_type not in types:
            raise GltfError(f"accessor {number} has type {accessor.get('type')!r} where "
                            f"{' or '.join(types)} is needed")
        if number not in self._cache:
            self._cache[number] = self._read(number, ELEMENT_SIZES[element_type])
        return self._cache[number]

    def _read(self, number: int, width: int) -> np.ndarray:
        what = f"accessor {number}"
        accessor = self.accessors[number]
        dtype = _component_type(accessor, what)
        count = self.count(number)
        view = index(accessor, "bufferView", what, len(self.views), "bufferView",
                     required=False)
        if view is None:
            if count > MAX_UNBACKED_ELEMENTS:
                raise GltfError(f"{what} has no bufferView (no data in the file) but a count "
                                f"of {shown(count)}; shadelab reads at most "
                                f"{MAX_UNBACKED_ELEMENTS} such elements")
            values = np.zeros((count, width), dtype)
        else:
            offset = integer(accessor, "byteOffset", what, default=0)
            values = self._elements(view, offset, count, width, dtype, what)
        if "sparse" in accessor:
            values = self._sparse(as_object(accessor["sparse"], f"{what} sparse"), values,
                                  dtype, what)
        return values

    def _elements(self, view_number: int, offset: int, count: int, width: int,
                  dtype: np.dtype, what: str) -> np.ndarray:
        data, stride = self._view(view_number)
        element = width * dtype.itemsize
        stride = stride or element
        if stride < element:
            raise GltfError(f"{what}: bufferView {view_number} has byteStride {stride}, "
                            f"less than the {element} bytes of one element")
        needed = offset + stride * (count - 1) + element
        if needed > len(data):
            raise GltfError(f"{what} needs {shown(needed)} bytes of bufferView {view_number}, "
                            f"which has {len(data)} (its count {shown(count)} or byteOffset "
                            f"{shown(offset)} is too large)")
        if stride == element:  # tightly packed: read in place
            return np.frombuffer(data, dtype, count=count * width, offset=offset).reshape(
                count, width)
        raw = np.frombuffer(data, np.uint8, count=needed - offset, offset=offset)
        rows = np.lib.stride_tricks.as_strided(raw, (count, element), (stride, 1))
        return np.ascontiguousarray(rows).view(dtype).reshape(count, width)

    def _view(self, number: int) -> tuple[memoryview, int]:
        what = f"bufferView {number}"
        view = self.views[number]
        extensions = as_object(view.get("extensions", {}), f"{what} extensions")
        buffer_number = index(view, "buffer", what, len(self.document.items("buffers")),
                              "buffer")
        if MESHOPT in extensions:
            try:
                self.document.buffer(buffer_number)
            except GltfError:
                # the fallback buffer has no data: only the compressed stream holds it
                raise GltfUnsupported(meshopt_message(what)) from None
        offset = integer(view, "byteOffset", what, default=0)
        length = integer(view, "byteLength", what, lo=1)
        stride = integer(view, "byteStride", what, default=0, lo=0, hi=252)
        data = self.document.buffer(buffer_number)
        if offset + length > len(data):
            raise GltfError(f"{what} (byteOffset {shown(offset)}, byteLength {shown(length)}) "
                            f"reaches beyond the {len(data)} bytes of buffer {buffer_number}")
        return memoryview(data)[offset:offset + length], stride

    def _sparse(self, sparse: dict, values: np.ndarray, dtype: np.dtype,
                what: str) -> np.ndarray:
        what = f"{what} sparse"
        count = integer(sparse, "count", what, lo=1)
        if count > len(values):
            raise GltfError(f"{what}: count {count} is more than the accessor's "
                            f"{len(values)} elements")
        where = as_object(sparse.get("indices"), f"{what} indices")
        index_type = integer(where, "componentType", f"{what} indices")
        if index_type not in INDEX_TYPES:
            raise GltfError(f"{what} indices: componentType {index_type} is not an unsigned "
                            "byte, short or int")
        positions = self._elements(
            index(where, "bufferView", f"{what} indices", len(self.views), "bufferView"),
            integer(where, "byteOffset", f"{what} indices", default=0), count, 1,
            COMPONENT_TYPES[index_type], f"{what} indices").reshape(-1).astype(np.int64)
        if positions.max() >= len(values):
            raise GltfError(f"{what}: index {int(positions.max())} is beyond the accessor's "
                            f"{len(values)} elements")
        patch = as_object(sparse.get("values"), f"{what} values")
        replacement = self._elements(
            index(patch, "bufferView", f"{what} values", len(self.views), "bufferView"),
            integer(patch, "byteOffset", f"{what} values", default=0), count,
            values.shape[1], dtype, f"{what} values")
        values = values.copy()
        values[positions] = replacement
        return values


def normalized(raw: np.ndarray) -> np.ndarray:
    """Normalized integers as the specification maps them (float64)."""
    info = np.iinfo(raw.dtype)
    scaled = raw.astype(np.float64) / info.max
    return np.maximum(scaled, -1.0) if info.min < 0 else scaled


def _component_type(accessor: dict, what: str) -> np.dtype:
    component_type = integer(accessor, "componentType", what)
    if component_type not in COMPONENT_TYPES:
        raise GltfError(f"{what}: componentType {component_type} is not a glTF 2.0 "
                        "component type (5120-5123, 5125, 5126)")
    return COMPONENT_TYPES[component_type]
