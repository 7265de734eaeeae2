"""The shared-vertex layout: the prepared mesh's own vertices and triangles, no face slot.

Modes that read nothing per face (Gouraud always; Phong where no face-normal fallback can be
needed) draw V vertices, not the provoking layout's max(V, F): on a closed mesh F is about 2V,
and llvmpipe shades vertices on one thread. The triangles keep the prepared order and corner
order, so gl_PrimitiveID is the prepared triangle index in both layouts (docs/buffers.md).
"""

from __future__ import annotations

import numpy as np

from app.layout.build import VERTEX_ATTRIBUTES, BufferArrays
from app.meshes import MeshWithNormals
from app.meshes.with_normals import placeholder
from app.native import passes

# An interpolated normal is safe from vanishing where some direction u has u·n >= this for
# the unit vertex normals n of its triangle (relative to |u|): every weighted sum of them then
# has length >= this, which float32 interpolation (errors ~1e-6) cannot bring near the
# shaders' 1e-15 cut (UNDEFINED_LENGTH2 = 1e-30, squared). The normal matrix keeps u·n > 0
# (u' = M u), scaling the margin by at most the transform's condition number.
NORMAL_MARGIN = 1e-3
BLOCK = 1 << 16  # triangles per block of the check: its temporaries stay small


class SharedLayout(BufferArrays):
    """The mesh's vertices as float32, interleaved in one (V, components) buffer that the
    fields `position`, `normal` and `color` (None without colours) are views of, and its
    triangles `indices` (F, 3) uint32.

    The buffer is made with the layout and kept until the GPU upload takes it
    (take_interleaved): the driver then holds its own copy, and the 63 MB of a 5.2M-face
    mesh are free for what the first frame allocates
    (docs/scale.md#the-host-copy-handed-to-the-upload). Whoever reads the fields later (the
    reference renderer, the error map) gets them made again from the mesh, the same bits."""

    kinds = VERTEX_ATTRIBUTES
    has_face_slot = False

    def __init__(self, mesh: MeshWithNormals, indices: np.ndarray):
        self._mesh = mesh
        self.indices = indices  # (F, 3) uint32, the prepared triangles as they are
        self._held = [a for a in VERTEX_ATTRIBUTES if self._sources()[a[0]] is not None]
        self._buffer: np.ndarray | None = None

    def _sources(self) -> dict:
        mesh = self._mesh
        return {"in_position": mesh.positions, "in_normal": mesh.normals,
                "in_color": getattr(mesh, "colors", None)}

    @property
    def attributes(self) -> tuple:
        return tuple(self._held)

    @property
    def vertex_count(self) -> int:
        return len(self._mesh.positions)

    def interleaved(self) -> np.ndarray:
        if self._buffer is None:
            self._buffer = self._interleave()
        return self._buffer

    def take_interleaved(self) -> np.ndarray:
        """The buffer, no longer kept here: for the upload, whose driver copies it."""
        buffer, self._buffer = self.interleaved(), None
        return buffer

    def let_arrays_go(self, mesh: MeshWithNormals) -> None:
        """Hold `mesh` (this layout's mesh without_arrays) instead of the mesh, and the
        triangles' placeholder instead of their view of its faces: for a capture whose
        driver holds the uploaded buffers. The counts and attributes stay what they were."""
        self._mesh, self._buffer = mesh, None
        self.indices = placeholder(self.indices, np.iinfo(self.indices.dtype).max)

    @property
    def position(self) -> np.ndarray:
        return self._view("in_position")

    @property
    def normal(self) -> np.ndarray:
        return self._view("in_normal")

    @property
    def color(self) -> np.ndarray | None:
        return self._view("in_color")

    def _view(self, name: str) -> np.ndarray | None:
        column = 0
        for held, components, _ in self._held:
            if held == name:
                return self.interleaved()[:, column:column + components]
            column += components
        return None

    def _interleave(self) -> np.ndarray:
        sources = self._sources()
        buffer = np.empty((self.vertex_count, sum(n for _, n, _ in self._held)),
                          dtype=np.float32)
        native = passes(self.vertex_count)
        column = 0
        for name, components, _ in self._held:
            if native is not None and components == 3:  # the same rounding, on the cores
                native.interleave(sources[name], buffer, column)
            else:  # rounds float64 to nearest float32, as astype does
                buffer[:, column:column + components] = sources[name]
            column += components
        return buffer


def build_shared_layout(mesh: MeshWithNormals) -> SharedLayout:
    """The mesh's vertices in float32, interleaved, and its triangles as uint32 (a view of
    the prepared int32 faces where they are that: no copy; docs/scale.md#memory-per-face)."""
    if len(mesh.positions) + len(mesh.faces) > np.iinfo(np.int32).max:
        from app.errors import ShadelabError

        raise ShadelabError(f"too large for 32-bit indices: {len(mesh.positions)} vertices, "
                            f"{len(mesh.faces)} faces", mesh.source.name)
    faces = mesh.faces
    if faces.dtype == np.int32 and faces.flags.c_contiguous:  # non-negative: same bits
        indices = faces.view(np.uint32)
    else:
        indices = faces.astype(np.uint32)
    layout = SharedLayout(mesh, indices)
    layout.interleaved()  # made now: the preparation's cost, not the first frame's
    return layout


def normals_never_vanish(layout: SharedLayout) -> bool:
    """True when no triangle's interpolated vertex normal can come near zero: for each
    triangle, the sum s of its three unit vertex normals has s·n > NORMAL_MARGIN·|s| with each
    of them. Then a mode needs no face-normal fallback (Phong's, where normals cancel).

    Checked on the float32 normals the GPU receives (float32 rounding, ~1e-7, is far below
    the margin); s = 0, a zero normal or a NaN fails the strict test."""
    native = passes(layout.face_count)
    if native is not None:  # the same float32 arithmetic, compiled
        return native.normals_never_vanish(layout.normal, layout.indices, NORMAL_MARGIN)
    columns = [np.ascontiguousarray(layout.normal[:, axis]) for axis in range(3)]
    margin = np.float32(NORMAL_MARGIN)
    for start in range(0, layout.face_count, BLOCK):
        block = layout.indices[start:start + BLOCK]
        corners = [np.ascontiguousarray(block[:, k]) for k in range(3)]
        n = [[np.take(column, corner) for column in columns] for corner in corners]  # n[k][axis]
        s = [n[0][axis] + n[1][axis] + n[2][axis] for axis in range(3)]
        length = np.sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2])
        for k in range(3):
            dot = n[k][0] * s[0] + n[k][1] * s[1] + n[k][2] * s[2]
            if not (dot > margin * length).all():  # strict: s = 0 is not safe
                return False
    return True
