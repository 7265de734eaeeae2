"""What a mesh file holds, part by part: geometry, optional per-vertex colours and material.

Every reader returns its file as a list of parts (an OBJ object or group with its `usemtl`, a
glTF primitive with its node transform applied, a single-part PLY/STL/OFF). The file's parts
merged into one mesh are what a scene object made from the whole file draws.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

RGB = tuple[float, float, float]

# How much of the equation a file's material asks for.
LIGHTING_KINDS = (
    "full",             # every term (MTL illum 2; glTF metallic-roughness)
    "ambient+diffuse",  # no specular term (MTL illum 1)
    "unlit",            # the colour itself, no lighting (MTL illum 0; KHR_materials_unlit)
)


@dataclass(frozen=True)
class FileMaterial:
    """A part's material as its file states it, already mapped to the Phong model's
    coefficients (each format's reader documents its mapping)."""

    name: str
    ka: RGB
    kd: RGB
    ks: RGB
    shininess: float  # alpha >= 0
    lighting: str = "full"  # one of LIGHTING_KINDS
    origin: str = ""  # what it was mapped from, e.g. "mtl", "gltf-pbr", "gltf-unlit"
    ka_mapped: bool = False  # ka is the reader's mapping (the format has no ambient
    #                          coefficient), not a value the file wrote


@dataclass
class RawPart:
    """One part of a file, in the file's coordinates (node transforms already applied)."""

    name: str  # the file's name for it ("" when the file names none)
    positions: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) integer, indices into this part's positions
    normals: np.ndarray | None = None  # (V, 3) per-vertex normals from the file; NaN rows
    #                                    mean "none for this vertex" (recomputed)
    colors: np.ndarray | None = None  # (V, 3) float64 in [0, 1]: per-vertex kd, as displayed
    #                                   intensities (glTF's linear colours are encoded first:
    #                                   docs/materials.md#colours-are-displayed-intensities)
    material: FileMaterial | None = None


@dataclass
class RawMesh:
    """A whole file: its parts, and warnings about what was skipped or repaired."""

    parts: list[RawPart]
    warnings: list[str] = field(default_factory=list)

    @property
    def positions(self) -> np.ndarray:
        if len(self.parts) == 1:  # no copy of a single part's arrays
            return np.asarray(self.parts[0].positions)
        return np.concatenate([part.positions for part in self.parts])

    @property
    def faces(self) -> np.ndarray:
        if len(self.parts) == 1:  # the reader's own index type (validation narrows it)
            faces = np.asarray(self.parts[0].faces)
            return faces if faces.dtype.kind in "iu" else faces.astype(np.int64)
        offsets = np.cumsum([0] + [len(part.positions) for part in self.parts[:-1]])
        return np.concatenate([np.asarray(part.faces, np.int64) + offset
                               for part, offset in zip(self.parts, offsets, strict=True)])

    @property
    def normals(self) -> np.ndarray | None:
        """Merged file normals; parts without any get NaN rows (recomputed), None if no part
        has normals."""
        if all(part.normals is None for part in self.parts):
            return None
        return np.concatenate([np.full((len(part.positions), 3), np.nan)
                               if part.normals is None else np.asarray(part.normals, np.float64)
                               for part in self.parts])


@dataclass(frozen=True)
class PartSummary:
    """What `shadelab info` reports of one part of a file."""

    name: str
    faces: int  # triangles, as read (before zero-area ones are dropped)
    vertices: int
    material: FileMaterial | None
    vertex_colors: bool


def part_summaries(raw: RawMesh) -> tuple[PartSummary, ...]:
    return tuple(PartSummary(part.name, len(part.faces), len(part.positions), part.material,
                             part.colors is not None) for part in raw.parts)


def single_part(positions, faces, normals=None, colors=None) -> RawMesh:
    """A file that holds one unnamed part (PLY, STL, OFF, patches)."""
    return RawMesh([RawPart("", np.asarray(positions, np.float64), np.asarray(faces),
                            None if normals is None else np.asarray(normals), colors)])
