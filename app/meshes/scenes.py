"""Files read through trimesh's scene loaders (3MF, DAE/ZAE, 3DXML, XAML, CTM, STEP, Draco
glTF): every mesh instance of the scene graph, with its node transform, as a part."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import trimesh

from app.errors import ShadelabError
from app.limits import MAX_MESH_FACES
from app.meshes.ctm import check_ctm
from app.meshes.parts import RawMesh, RawPart
from app.meshes.placement import placed
from app.meshes.threemf import (
    ComponentGraphError,
    check_component_graph,
    with_root_build_paths_resolved,
)


def read_scene(data: bytes, path: Path, kind: str) -> RawMesh:
    if kind == "ctm":
        check_ctm(data)
    if kind == "3mf":  # self-contained (a ZIP archive): read from the bytes, repaired
        try:
            check_component_graph(data)
        except ComponentGraphError as exc:
            raise ShadelabError(str(exc), str(path)) from None
        source = io.BytesIO(with_root_build_paths_resolved(data))
    else:  # from the path, so a file finds the files it refers to beside it
        source = str(path)
    scene = trimesh.load_scene(source, file_type=kind, process=False, skip_materials=True)
    return scene_mesh(scene, str(path))


def scene_mesh(scene: trimesh.Scene, spec: str) -> RawMesh:
    """Every mesh instance in the scene graph, with its node transform applied, as a part."""
    instances = []
    others: dict[str, int] = {}
    for node in scene.graph.nodes_geometry:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry.get(geometry_name)
        if isinstance(geometry, trimesh.Trimesh) and len(geometry.faces):
            instances.append((node, np.asarray(transform, dtype=np.float64), geometry))
        elif geometry is not None:
            others[type(geometry).__name__] = others.get(type(geometry).__name__, 0) + 1
    if not instances:
        if not others:
            raise ShadelabError("has no faces to draw (no mesh found in it)", spec)
        found = ", ".join(f"{n} {kind}" for kind, n in others.items())
        raise ShadelabError(f"has no faces to draw (found {found}: points or lines only)", spec)
    total = sum(len(geometry.faces) for _, _, geometry in instances)
    if total > MAX_MESH_FACES:
        raise ShadelabError(f"has {total} triangles after instancing; the limit is "
                            f"{MAX_MESH_FACES}", spec)
    raw = RawMesh([_instance_part(transform, geometry, node)
                   for node, transform, geometry in instances])
    if others:
        raw.warnings.append("skipped parts without faces: "
                            + ", ".join(f"{n} {kind}" for kind, n in others.items()))
    with_normals = sum("vertex_normals" in geometry._cache for _, _, geometry in instances)
    if 0 < with_normals < len(instances):
        raw.warnings.append(f"{len(instances) - with_normals} of {len(instances)} parts have no "
                            "normals in the file")
    return raw


def _instance_part(transform: np.ndarray, geometry: trimesh.Trimesh, node: str) -> RawPart:
    """One mesh instance with its node transform applied (world coordinates of the file)."""
    # only normals the file gave (in trimesh's cache), never ones trimesh would compute
    file_normals = geometry._cache["vertex_normals"] if "vertex_normals" in geometry._cache \
        else None
    positions, faces, normals = placed(geometry.vertices, geometry.faces, file_normals,
                                       transform)
    return RawPart(str(node), positions, faces, normals)
