"""Preparing a Scene: its objects made render-ready (meshes with normals, layouts, model
matrices, bounds) as a PreparedScene.

"Prepare" means this and only this in shadelab: both back ends (GPU and reference) and every
front end (capture, viewer, bench) start from a PreparedScene.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from app.errors import ShadelabError
from app.inputs import out_of_memory_names
from app.layout import Layout
from app.layout.per_mode import MeshLayouts
from app.layout.shared import SharedLayout
from app.meshes import MeshData, MeshWithNormals, with_normals
from app.meshes.load import read_mesh_parts
from app.meshes.mesh_file import MeshFile, builtin_file
from app.native import passes
from app.scene import TWO_SIDED_AUTO, Scene, SceneObject
from app.transforms import model_matrix


@dataclass(frozen=True)
class PreparedObject:
    spec: SceneObject
    mesh: MeshWithNormals
    layouts: MeshLayouts  # built per mode on first use, shared by every object of the mesh
    model: np.ndarray  # (4, 4) float64: world from recentred model coordinates
    face_offset: int  # face id of this object's first triangle
    radius: float  # bounding-sphere radius about the recentred origin, model units

    @property
    def layout(self) -> Layout:
        """The provoking-vertex layout (flat's buffers; built now if it was not yet)."""
        return self.layouts.provoking

    def layout_for(self, mode: str) -> Layout | SharedLayout:
        """The buffers `mode` draws (the GPU and the reference alike)."""
        return self.layouts.for_mode(mode)

    @property
    def mirrored(self) -> bool:
        """A negative-determinant transform flips the winding, and with it front/back."""
        return bool(np.linalg.det(self.model[:3, :3]) < 0)

    @property
    def warnings(self) -> tuple[str, ...]:
        """The mesh's warnings and what resolving the object's parts said, once each."""
        return tuple(dict.fromkeys((*self.mesh.warnings, *self.spec.notes)))

    @property
    def vertex_colors(self) -> bool:
        """Whether this object's kd is its per-vertex colours (app/scene_parts.py decides)."""
        return bool(self.spec.vertex_colors) and self.mesh.colors is not None

    @property
    def two_sided(self) -> bool:
        """Back faces lit with -N: the scene says so, the object does, or it is "auto" and
        not closed (an open surface shows its back; docs/model.md#two-sided-lighting)."""
        sides = self.spec.two_sided
        return sides is True or (sides == TWO_SIDED_AUTO and not self.mesh.closed)


@dataclass
class MeshCache:
    """Loaded meshes and their normals and layouts, reused across scenes (the viewer edits them
    live).

    With a `limit`, each table keeps at most that many entries, least recently used out
    first, so a long-lived process rendering many meshes does not grow without bound."""

    loaded: dict[str, MeshFile] = field(default_factory=dict)  # spec -> the file as read
    meshes: dict[tuple, MeshData] = field(default_factory=dict)  # (spec, parts) -> validated
    laid_out: dict[tuple, tuple[MeshWithNormals, MeshLayouts]] = field(default_factory=dict)
    limit: int | None = None

    def load(self, spec: str) -> MeshFile:
        if spec not in self.loaded:
            with out_of_memory_names(spec):
                self.loaded[spec] = read_mesh_parts(spec)
        return self._used(self.loaded, spec)

    def put_arrays(self, spec: str, positions, faces) -> None:
        """A mesh made in memory, drawn wherever a scene names `spec` (as a builtin is)."""
        self.loaded[spec] = builtin_file(spec, positions, faces)
        self._used(self.loaded, spec)

    def part_mesh(self, spec: str, parts: tuple[int, ...] | None = None) -> MeshData:
        """Parts `parts` (1-based; None: every part) of a file, merged and validated."""
        key = (spec, None if parts is None else tuple(parts))
        if key not in self.meshes:
            file = self.load(spec)
            with out_of_memory_names(spec):
                self.meshes[key] = file.mesh(file.every_part if parts is None
                                             else tuple(parts))
        return self._used(self.meshes, key)

    def mesh_and_layouts(self, spec: str, normals: str, crease_angle: float,
                         parts: tuple[int, ...] | None = None,
                         winding: str = SceneObject.winding
                         ) -> tuple[MeshWithNormals, MeshLayouts]:
        """The mesh (parts `parts` of the file, None: all) with its normals and its layouts
        (each built when a mode first asks for it), for one object's mesh settings."""
        key = (spec, None if parts is None else tuple(parts), normals, float(crease_angle),
               winding)
        if key not in self.laid_out:
            source = self.part_mesh(spec, parts)
            with out_of_memory_names(spec):
                mesh = with_normals(source, normals=normals, crease_angle=crease_angle,
                                    winding=winding)
                self.laid_out[key] = (mesh, MeshLayouts(mesh))
        return self._used(self.laid_out, key)

    def let_prepared_go(self) -> None:
        """The prepared meshes and their layouts let go too (scenes prepared from them keep
        what they hold): for a command whose scenes are all prepared."""
        self.laid_out.clear()

    def let_sources_go(self) -> None:
        """The files as read and their validated meshes let go; the prepared meshes and their
        layouts stay. For a command that has prepared everything it will draw: the file's
        arrays (120 MB at 5M faces) are free before the driver copies the buffers."""
        self.loaded.clear()
        self.meshes.clear()

    def _used(self, table: dict, key):
        table[key] = table.pop(key)  # most recently used last
        while self.limit is not None and len(table) > self.limit:
            del table[next(iter(table))]
        return table[key]


@dataclass(frozen=True)
class PreparedScene:
    scene: Scene
    objects: tuple[PreparedObject, ...]
    center: np.ndarray  # (3,) float64 world bounding-sphere centre
    radius: float  # world bounding-sphere radius

    @property
    def face_count(self) -> int:
        return sum(len(obj.mesh.faces) for obj in self.objects)

    def vertex_count(self, mode: str) -> int:
        """Vertices `mode` draws (its layouts are built if they were not yet)."""
        return sum(obj.layout_for(mode).vertex_count for obj in self.objects)


def without_arrays(scenes: list[PreparedScene]) -> list[PreparedScene]:
    """The scenes with each mesh's arrays let go (MeshWithNormals.without_arrays), each mesh
    once, its layouts told so (the same layout objects, whose GPU buffers stay uploaded).
    For a capture that has uploaded everything it will draw: only its counts, flags,
    transforms and materials are read after this
    (docs/scale.md#host-arrays-let-go-once-uploaded)."""
    hollow: dict[int, MeshWithNormals] = {}

    def thin(obj: PreparedObject) -> PreparedObject:
        mesh = hollow.get(id(obj.mesh))
        if mesh is None:
            mesh = hollow[id(obj.mesh)] = obj.mesh.without_arrays()
            obj.layouts.let_arrays_go(mesh)
        return replace(obj, mesh=mesh)

    return [replace(prepared, objects=tuple(thin(obj) for obj in prepared.objects))
            for prepared in scenes]


def _enclosing_sphere(centers: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, float]:
    lo = (centers - radii[:, None]).min(axis=0)
    hi = (centers + radii[:, None]).max(axis=0)
    center = (lo + hi) / 2
    radius = float(np.max(np.linalg.norm(centers - center, axis=1) + radii))
    return center, radius


def _largest_norm(positions: np.ndarray) -> float:
    """max |p| over (V, 3) rows, column by column: the same sums as `(p ** 2).sum(axis=1)`
    (x² + y², then + z²) at a third of its time and without its (V, 3) temporary; big meshes
    take the compiled pass (the same sums, no temporaries at all)."""
    native = passes(len(positions))
    if native is not None:
        return native.largest_norm(positions)
    x, y, z = positions.T
    return float(np.sqrt((x * x + y * y + z * z).max()))


def object_parts(spec: SceneObject) -> tuple[int, ...] | None:
    """The part numbers a resolved object draws (None: every part of its mesh)."""
    return spec.parts if isinstance(spec.parts, tuple) else None


def prepare_scene(scene: Scene, cache: MeshCache | None = None) -> PreparedScene:
    """The scene's objects resolved to what they draw (app/scene_parts.py: a file's parts,
    their materials) and made render-ready."""
    from app.scene_parts import resolve_parts

    cache = cache or MeshCache()
    scene = resolve_parts(scene, cache)
    objects = []
    offset = 0
    for index, spec in enumerate(scene.objects):
        try:
            mesh, layouts = cache.mesh_and_layouts(spec.mesh, spec.normals, spec.crease_angle,
                                                   object_parts(spec), spec.winding)
        except ShadelabError as exc:  # name the scene file too, not only the mesh
            if scene.source is None or scene.source == spec.mesh:
                raise
            raise ShadelabError(f"[[object]] #{index + 1} mesh: {exc}", scene.source) from None
        model = model_matrix(spec.translate, spec.rotate, spec.scale, mesh.center)
        radius = _largest_norm(mesh.positions)
        objects.append(PreparedObject(spec, mesh, layouts, model, offset, radius))
        offset += len(mesh.faces)
    centers = np.array([obj.model[:3, 3] for obj in objects])
    radii = np.array([obj.radius * np.max(np.abs(obj.spec.scale)) for obj in objects])
    center, radius = _enclosing_sphere(centers, radii)
    return PreparedScene(scene, tuple(objects), center, radius)
