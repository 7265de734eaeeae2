"""Which buffers each mode draws, built on first use (docs/buffers.md).

A mode's `face_slot` in the Mode table says what it reads per face: "always" (flat: the face
normal and centroid) draws the provoking layout; "never" (Gouraud) the shared-vertex layout;
"fallback" (Phong: the face normal only where interpolated vertex normals vanish) the shared
layout when the mesh's normals provably never vanish, else the provoking layout. Nothing is
built until a mode asks for it, so a Phong capture never computes the provoking layout.
"""

from __future__ import annotations

from functools import cached_property

from app.layout import Layout, build_layout
from app.layout.shared import SharedLayout, build_shared_layout, normals_never_vanish
from app.meshes import MeshWithNormals
from app.shading import MODES


class MeshLayouts:
    """The layouts of one prepared mesh, each built once, when first needed."""

    def __init__(self, mesh: MeshWithNormals):
        self.mesh = mesh

    @cached_property
    def provoking(self) -> Layout:
        return build_layout(self.mesh)

    @cached_property
    def shared(self) -> SharedLayout:
        return build_shared_layout(self.mesh)

    @cached_property
    def normals_never_vanish(self) -> bool:
        return normals_never_vanish(self.shared)

    def let_arrays_go(self, mesh: MeshWithNormals) -> None:
        """Hold `mesh` (self.mesh without_arrays) from now on, and the shared layout too (the
        same layout objects: their uploaded buffers stay). The provoking layout keeps its
        own arrays; nothing is built from the mesh after this."""
        self.mesh = mesh
        if "shared" in self.__dict__:
            self.shared.let_arrays_go(mesh)

    def built(self) -> list:
        """The layouts built so far."""
        return [self.__dict__[name] for name in ("provoking", "shared") if name in self.__dict__]

    def for_mode(self, mode: str) -> Layout | SharedLayout:
        face_slot = MODES[mode].face_slot
        if face_slot == "always" or (face_slot == "fallback" and not self.normals_never_vanish):
            return self.provoking
        return self.shared
