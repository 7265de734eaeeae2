"""A mesh file (or builtin) read once, and any set of its parts as one validated mesh.

A scene object draws one set of parts (app/scene_parts.py decides which): its faces are the
set's faces, merged with their node transforms already applied, validated like any mesh
(app/meshes/mesh_data.py). The set's material is its parts' file material when they all
share one; its per-vertex colours are the parts' own, a part without colours filled with
its material's kd (docs/materials.md#vertex-colours-in-the-equation).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from app.errors import ShadelabError
from app.meshes.mesh_data import MeshData, validated
from app.meshes.parts import PartSummary, RawMesh, RawPart, part_summaries, single_part
from app.scene import Material

DEFAULT_KD = Material().kd  # a part without colours in a set that has them


@dataclass(frozen=True)
class MeshFile:
    """A file's parts as read (not yet validated), with the file's warnings."""

    spec: str
    raw: RawMesh
    builtin: bool = False

    @property
    def part_count(self) -> int:
        return len(self.raw.parts)

    @property
    def every_part(self) -> tuple[int, ...]:
        return tuple(range(1, len(self.raw.parts) + 1))

    def summaries(self) -> tuple[PartSummary, ...]:
        return () if self.builtin else part_summaries(self.raw)

    def part(self, number: int) -> RawPart:
        return self.raw.parts[number - 1]

    def numbers(self, selection) -> tuple[int, ...]:
        """The part numbers (1-based, file order, each once) a selection of names and
        numbers picks; a name picks every part of that name. Raises ShadelabError."""
        names = [part.name for part in self.raw.parts]
        chosen: dict[int, None] = {}
        for item in selection:
            if isinstance(item, str):
                matches = [i + 1 for i, name in enumerate(names) if name == item]
                if not matches:
                    raise ShadelabError(f"has no part named {item!r} (its parts: "
                                        f"{_listed(names)})", self.spec)
                chosen.update(dict.fromkeys(matches))
            else:
                if not 1 <= item <= len(names):
                    raise ShadelabError(f"has no part {item} (it has {len(names)} parts)",
                                        self.spec)
                chosen[item] = None
        return tuple(sorted(chosen))

    def mesh(self, numbers: tuple[int, ...]) -> MeshData:
        """The parts `numbers` as one validated mesh (ShadelabError if nothing is left)."""
        parts = [self.part(n) for n in numbers]
        material = parts[0].material
        if any(part.material != material for part in parts[1:]):
            material = None
        positions, faces, normals = _merged(parts)
        # the parts' arrays are the reader's own, never written to: MeshData may keep them
        mesh = validated(positions, faces, normals, self.spec, self.raw.warnings,
                         _colors(parts), material, copy=False)
        return replace(mesh, parts=self.summaries())


def builtin_file(spec: str, positions, faces) -> MeshFile:
    return MeshFile(spec, single_part(positions, faces), builtin=True)


def _listed(names: list[str], limit: int = 8) -> str:
    shown = [repr(name) if name else "(unnamed)" for name in names[:limit]]
    return ", ".join(shown) + (f" and {len(names) - limit} more" if len(names) > limit else "")


def _merged(parts: list[RawPart]):
    if len(parts) == 1:  # no copy of a single part's arrays
        part = parts[0]
        return part.positions, part.faces, part.normals
    raw = RawMesh(parts)
    return raw.positions, raw.faces, raw.normals


def _colors(parts: list[RawPart]) -> np.ndarray | None:
    if all(part.colors is None for part in parts):
        return None
    if len(parts) == 1:
        return parts[0].colors
    return np.concatenate([
        np.asarray(part.colors, np.float64) if part.colors is not None
        else np.broadcast_to(np.asarray(part.material.kd if part.material else DEFAULT_KD,
                                        np.float64), (len(part.positions), 3))
        for part in parts])
