"""glTF 2.0 (.gltf, .glb) to parts: one RawPart per primitive per node instance.

Each mesh is decoded once (its accessors, triangles, default morph weights) and placed at
every node that shows it. Part names: docs/gltf.md#part-names.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from app.limits import MAX_MESH_FACES, MAX_MESH_PARTS
from app.meshes.gltf.accessors import Accessors
from app.meshes.gltf.container import load_document
from app.meshes.gltf.fields import (
    GltfError,
    GltfUnsupported,
    as_object,
    index,
    integer,
    number,
    objects,
    text,
)
from app.meshes.gltf.materials import Materials
from app.meshes.gltf.nodes import mesh_instances
from app.meshes.gltf.primitives import MODE_NAMES, TRIANGLES, triangles
from app.meshes.parts import RawMesh, RawPart
from app.meshes.placement import placed

DRACO = "KHR_draco_mesh_compression"
GPU_INSTANCING = "EXT_mesh_gpu_instancing"
_VECTOR = ("VEC3",)
_COLOUR = ("VEC3", "VEC4")


class DracoNeeded(Exception):
    """The file's geometry is Draco-compressed: another reader must decode it."""


@dataclass
class Primitive:
    """One decoded primitive, in its mesh's coordinates."""

    label: str
    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None
    colors: np.ndarray | None
    material: int | None


class _Meshes:
    """Decodes meshes on first use, keeping count of what had to be skipped."""

    def __init__(self, document, materials: Materials):
        self.meshes = document.items("meshes")
        self.material_count = len(document.items("materials"))
        self.accessors = Accessors(document)
        self.materials = materials
        self.skipped: Counter[str] = Counter()
        self.notes: list[str] = []
        self._decoded: dict[tuple, list[Primitive]] = {}

    def primitives(self, mesh: int, weights: tuple[float, ...] | None) -> list[Primitive]:
        key = (mesh, weights)
        if key not in self._decoded:
            self._decoded[key] = self._decode(mesh, weights)
        return self._decoded[key]

    def _decode(self, number: int, node_weights) -> list[Primitive]:
        mesh = self.meshes[number]
        label = text(mesh, "name") or f"mesh#{number}"
        primitives = objects(mesh, "primitives", f"mesh {number}")
        weights = node_weights if node_weights is not None else _weights(mesh, f"mesh {number}")
        decoded = []
        for p, primitive in enumerate(primitives):
            what = f"mesh {number} primitive {p}"
            name = label if len(primitives) == 1 else f"{label}.{p}"
            part = self._primitive(primitive, what, name, weights)
            if part is not None:
                decoded.append(part)
        return decoded

    def _primitive(self, primitive: dict, what: str, name: str, weights) -> Primitive | None:
        mode = integer(primitive, "mode", what, default=TRIANGLES, hi=6)
        if mode < TRIANGLES:
            self.skipped[MODE_NAMES[mode]] += 1
            return None
        attributes = as_object(primitive.get("attributes"), f"{what} attributes")
        count = len(self.accessors.accessors)
        position = index(attributes, "POSITION", what, count, "accessor", required=False)
        if position is None:
            self.skipped["with no POSITION"] += 1
            return None
        positions = self.accessors.floats(position, _VECTOR)
        normals = self._matching(attributes, "NORMAL", _VECTOR, len(positions), what)
        positions, normals = self._morphed(primitive, weights, positions, normals, what)
        material = index(primitive, "material", what, self.material_count, "material",
                         required=False)
        colors = self._matching(attributes, "COLOR_0", _COLOUR, len(positions), what)
        if colors is not None:
            colors = self.materials.vertex_colors(material, colors[:, :3])
        faces = self._faces(primitive, mode, len(positions), what)
        if len(faces) == 0:
            self.skipped["with fewer than 3 vertices"] += 1
            return None
        return Primitive(name, positions, faces, normals, colors, material)

    def _faces(self, primitive: dict, mode: int, vertex_count: int, what: str) -> np.ndarray:
        indices_accessor = index(primitive, "indices", what, len(self.accessors.accessors),
                                 "accessor", required=False)
        if indices_accessor is None:
            vertex_indices = np.arange(vertex_count)
        else:
            vertex_indices = self.accessors.indices(indices_accessor)
            if len(vertex_indices) and vertex_indices.max() >= vertex_count:
                raise GltfError(f"{what}: index {int(vertex_indices.max())} is out of range "
                                f"(its POSITION has {vertex_count} vertices)")
        faces, left_over = triangles(mode, vertex_indices)
        if left_over and len(faces):
            self.notes.append(f"{what}: {len(vertex_indices)} indices are not a multiple of "
                              f"3: the last {left_over} ignored")
        return faces

    def _matching(self, attributes: dict, key: str, types, vertex_count: int,
                  what: str) -> np.ndarray | None:
        """An optional per-vertex attribute; one of the wrong length is ignored, said so."""
        number = index(attributes, key, what, len(self.accessors.accessors), "accessor",
                       required=False)
        if number is None:
            return None
        values = self.accessors.floats(number, types)
        if len(values) != vertex_count:
            self.notes.append(f"{what}: {key} has {len(values)} values for {vertex_count} "
                              "vertices: ignored")
            return None
        if key == "COLOR_0":
            raw = self.accessors.raw(number, types)
            if raw.dtype.kind in "ui" and self.accessors.accessors[number].get("normalized") \
                    is not True:
                values = raw.astype(np.float64) / np.iinfo(raw.dtype).max  # must be normalized
            if not np.isfinite(values).all():
                self.notes.append(f"{what}: COLOR_0 has non-finite values: ignored")
                return None
        return values

    def _morphed(self, primitive: dict, weights, positions, normals, what: str):
        """The default pose: each morph target's deltas times its weight (`weights`)."""
        targets = primitive.get("targets")
        if not weights or not isinstance(targets, list):
            return positions, normals
        positions = positions.copy()
        normals = None if normals is None else normals.copy()
        count = len(self.accessors.accessors)
        for t, (target, weight) in enumerate(zip(targets, weights, strict=False)):
            if weight == 0:
                continue
            target = as_object(target, f"{what} target {t}")
            delta = index(target, "POSITION", f"{what} target {t}", count, "accessor",
                          required=False)
            if delta is not None:
                positions += weight * self._delta(delta, len(positions), what, t)
            delta = index(target, "NORMAL", f"{what} target {t}", count, "accessor",
                          required=False)
            if delta is not None and normals is not None:
                normals += weight * self._delta(delta, len(normals), what, t)
        return positions, normals

    def _delta(self, number: int, vertex_count: int, what: str, target: int) -> np.ndarray:
        delta = self.accessors.floats(number, _VECTOR)
        if len(delta) != vertex_count:
            raise GltfError(f"{what} target {target}: {len(delta)} deltas for {vertex_count} "
                            "vertices")
        return delta


def read_gltf(data: bytes, path: Path) -> RawMesh:
    """Every primitive with faces, at every node instance of the scene shown."""
    kind = path.suffix.lower().lstrip(".")
    document = load_document(data, kind, path.parent)
    meshes = document.items("meshes")
    if _uses_draco(meshes):
        raise DracoNeeded
    warnings: list[str] = []
    nodes = document.items("nodes")
    materials = Materials(document.items("materials"))
    decoder = _Meshes(document, materials)
    instances = mesh_instances(document.json, nodes, len(meshes), warnings)
    placed_instances = []
    for instance in instances:
        node = nodes[instance.node] if instance.node >= 0 else {}
        weights = _weights(node, f"node {instance.node}") if "weights" in node else None
        placed_instances.append((instance, decoder.primitives(instance.mesh, weights)))
    _check_size(placed_instances)
    labels = _node_labels(nodes)
    parts = []
    for instance, primitives in placed_instances:
        for primitive in primitives:
            positions, faces, normals = placed(primitive.positions, primitive.faces,
                                               primitive.normals, instance.world)
            name = primitive.label if instance.node < 0 else \
                f"{labels[instance.node]}/{primitive.label}"
            material = None if primitive.material is None else \
                materials.material(primitive.material)
            parts.append(RawPart(name, positions, faces, normals, primitive.colors, material))
    if not parts:
        raise GltfUnsupported(_nothing_to_draw(decoder.skipped, len(meshes)))
    skins = sum(1 for instance, _ in placed_instances
                if instance.node >= 0 and "skin" in nodes[instance.node])
    if skins:
        warnings.append(f"skins are ignored: {skins} skinned mesh instances are drawn unposed, "
                        "with their node's transform")
    instanced = sum(1 for instance, _ in placed_instances if instance.node >= 0
                    and GPU_INSTANCING in (nodes[instance.node].get("extensions") or {}))
    if instanced:
        warnings.append(f"{GPU_INSTANCING} is not read: {instanced} instanced meshes are drawn "
                        "once each, at their node")
    if decoder.skipped:
        warnings.append(f"skipped {_skipped(decoder.skipped)}")
    return RawMesh(parts, warnings + decoder.notes + materials.warnings())


def _uses_draco(meshes: list[dict]) -> bool:
    return any(isinstance(primitive, dict) and isinstance(primitive.get("extensions"), dict)
               and DRACO in primitive["extensions"]
               for mesh in meshes if isinstance(mesh.get("primitives"), list)
               for primitive in mesh["primitives"])


def _weights(owner: dict, what: str) -> tuple[float, ...] | None:
    value = owner.get("weights")
    if value is None:
        return None
    if not isinstance(value, list):
        raise GltfError(f"{what}: weights is not an array")
    return tuple(number({"weight": w}, "weight", f"{what} weights") for w in value)


def _check_size(placed_instances) -> None:
    triangles_total = sum(len(p.faces) for _, primitives in placed_instances
                          for p in primitives)
    if triangles_total > MAX_MESH_FACES:
        raise GltfUnsupported(f"has {triangles_total} triangles after instancing; the limit is "
                        f"{MAX_MESH_FACES}")
    parts = sum(len(primitives) for _, primitives in placed_instances)
    if parts > MAX_MESH_PARTS:
        raise GltfUnsupported(f"has {parts} parts (primitives times node instances); the limit is "
                        f"{MAX_MESH_PARTS}")


def _node_labels(nodes: list[dict]) -> list[str]:
    """A node's name when no other node has it, else the name with its index."""
    names = [text(node, "name") for node in nodes]
    repeated = Counter(names)
    return [f"node#{i}" if not name else name if repeated[name] == 1 else f"{name}#{i}"
            for i, name in enumerate(names)]


def _skipped(skipped: Counter) -> str:
    total = sum(skipped.values())
    return (f"{total} primitive{'s' if total > 1 else ''} without faces ("
            + ", ".join(f"{n} {what}" for what, n in skipped.items()) + ")")


def _nothing_to_draw(skipped: Counter, mesh_count: int) -> str:
    if skipped:
        return f"has no faces to draw: it has only {_skipped(skipped)}"
    if mesh_count == 0:
        return "has no faces to draw: it holds no meshes"
    return f"has no faces to draw: its scene shows none of its {mesh_count} meshes"
