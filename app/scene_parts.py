"""A scene's objects resolved to what they draw: a file's parts as objects, with their
materials (docs/materials.md#from-the-file-to-the-screen).

An object whose `parts` is "all" becomes one object per part of its file (same placement,
mesh settings and material keys), "merged" one object of every part, a list one object per
part it picks. Each resolved object takes the keys `material_from_file` names from its part's
file material (where the part has one) and keeps its own for the rest; its vertex colours are
used when the part has them and kd comes from the file. Resolving is idempotent: a resolved
object has a tuple of part numbers and nothing left to take from the file.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from app.errors import ShadelabError
from app.meshes.mesh_file import MeshFile
from app.prepared import MeshCache
from app.scene import ALL_PARTS, MERGED_PARTS, Scene, SceneObject

# A file with more parts than this is drawn one object per material (each draw call and
# program switch costs the CPU; a glTF can have thousands of primitives).
MAX_PART_OBJECTS = 256


def is_resolved(obj: SceneObject) -> bool:
    return (isinstance(obj.parts, tuple) and all(isinstance(n, int) for n in obj.parts)
            and not obj.material_from_file and obj.vertex_colors is not None)


def resolve_parts(scene: Scene, cache: MeshCache) -> Scene:
    """The scene with every object resolved (unchanged if all already are)."""
    if all(is_resolved(obj) for obj in scene.objects):
        return scene
    objects = []
    for index, obj in enumerate(scene.objects):
        if is_resolved(obj):
            objects.append(obj)
            continue
        try:
            objects += _resolved(obj, cache)
        except ShadelabError as exc:  # name the scene file too, not only the mesh
            if scene.source is None or scene.source == obj.mesh:
                raise
            raise ShadelabError(f"[[object]] #{index + 1} mesh: {exc}", scene.source) from None
    return replace(scene, objects=tuple(objects))


def _resolved(obj: SceneObject, cache: MeshCache) -> list[SceneObject]:
    """The objects `obj` becomes; what had to be said about it goes in their `notes`
    (PreparedObject.warnings shows them with the mesh's own)."""
    file = cache.load(obj.mesh)
    sets, notes = _part_sets(obj, file)
    if len(sets) == 1:  # one object: its mesh must load (the error names what is wrong)
        cache.part_mesh(obj.mesh, sets[0])
        return [_with_material(obj, file, sets[0], notes)]
    usable, refused = [], []
    for numbers in sets:
        try:
            cache.part_mesh(obj.mesh, numbers)
        except ShadelabError as exc:
            refused.append((numbers, exc.detail))
            continue
        usable.append(numbers)
    if not usable:
        raise ShadelabError(f"no part can be drawn (part {refused[0][0][0]}: "
                            f"{refused[0][1]})", obj.mesh)
    if refused:
        notes.append(f"{Path(obj.mesh).name}: {len(refused)} of {len(sets)} parts not drawn "
                     f"(part {refused[0][0][0]}: {refused[0][1]})")
    return [_with_material(obj, file, numbers, notes) for numbers in usable]


def _part_sets(obj: SceneObject, file: MeshFile) -> tuple[list[tuple[int, ...]], list[str]]:
    if obj.parts == MERGED_PARTS or file.part_count == 1 and obj.parts == ALL_PARTS:
        return [file.every_part], []
    if obj.parts != ALL_PARTS:
        return [(number,) for number in file.numbers(obj.parts)], []
    if file.part_count <= MAX_PART_OBJECTS:
        return [(number,) for number in file.every_part], []
    by_material: dict[object, list[int]] = {}
    for number in file.every_part:
        by_material.setdefault(file.part(number).material, []).append(number)
    name = Path(obj.mesh).name
    if len(by_material) > MAX_PART_OBJECTS:
        return [file.every_part], [f"{name}: {file.part_count} parts with "
                                   f"{len(by_material)} materials: drawn as one object"]
    return [tuple(numbers) for numbers in by_material.values()], [
        f"{name}: {file.part_count} parts: drawn as {len(by_material)} objects, one per "
        "material"]


def _with_material(obj: SceneObject, file: MeshFile, numbers: tuple[int, ...],
                   notes: list[str]) -> SceneObject:
    parts = [file.part(n) for n in numbers]
    source = parts[0].material
    if any(part.material != source for part in parts[1:]):
        source = None  # parts of different materials drawn as one: the object's own
    material = obj.material
    ka_mapped = False
    if source is not None:
        material = replace(material, **{key: getattr(source, key)
                                        for key in obj.material_from_file})
        ka_mapped = source.ka_mapped and "ka" in obj.material_from_file
    colors = obj.vertex_colors
    if colors is None:
        colors = "kd" in obj.material_from_file and any(p.colors is not None for p in parts)
    return replace(obj, parts=numbers, material=material, material_from_file=frozenset(),
                   vertex_colors=bool(colors), notes=(*obj.notes, *notes), ka_mapped=ka_mapped)
