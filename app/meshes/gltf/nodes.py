"""The node hierarchy of a glTF scene, flattened to (node, world matrix, mesh) instances.

glTF 2.0 specification, "Nodes and Hierarchy": nodes form disjoint trees (a node has at most
one parent, no cycles); a node's local transform is its `matrix` (column-major) or
T * R * S from `translation`, `rotation` (unit quaternion x, y, z, w) and `scale`; its world
matrix is its parent's times its own. The hierarchy is walked with an explicit stack, each
node once, so a chain 10,000 nodes deep costs 10,000 matrix products and no recursion; a
cycle or a node with two parents is refused (the walk could otherwise repeat forever or
multiply instances).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from app.meshes.gltf.fields import GltfError, index, indices, integer, numbers


@dataclass(frozen=True)
class Instance:
    node: int  # -1 for a mesh drawn without a node
    world: np.ndarray  # (4, 4) float64
    mesh: int


def mesh_instances(document: dict, nodes: list[dict], mesh_count: int,
                   warnings: list[str]) -> list[Instance]:
    """Every node of the scene shown that has a mesh, in depth-first order."""
    parents = _parents(nodes)
    roots = _roots(document, nodes, parents, warnings)
    instances = []
    stack = [(root, np.eye(4)) for root in reversed(roots)]
    while stack:
        number, parent_world = stack.pop()
        node = nodes[number]
        local = local_matrix(node, f"node {number}")
        world = parent_world if local is None else parent_world @ local
        mesh = index(node, "mesh", f"node {number}", mesh_count, "mesh", required=False)
        if mesh is not None:
            instances.append(Instance(number, world, mesh))
        children = indices(node, "children", f"node {number}", len(nodes), "node")
        stack.extend((child, world) for child in reversed(children))
    if not any("mesh" in node for node in nodes) and mesh_count:
        # no node places any mesh (a minimal file): each mesh once, where it stands
        warnings.append(f"no node places the file's {mesh_count} meshes: each is drawn once, "
                        "untransformed")
        instances = [Instance(-1, np.eye(4), mesh) for mesh in range(mesh_count)]
    return instances


def local_matrix(node: dict, what: str) -> np.ndarray | None:
    """The node's local transform (4, 4); None when it has none (the identity)."""
    if "matrix" in node:
        values = numbers(node, "matrix", what, 16, ())
        return np.array(values, dtype=np.float64).reshape(4, 4).T  # column-major
    if not ("translation" in node or "rotation" in node or "scale" in node):
        return None
    tx, ty, tz = numbers(node, "translation", what, 3, (0.0, 0.0, 0.0))
    x, y, z, w = numbers(node, "rotation", what, 4, (0.0, 0.0, 0.0, 1.0))
    sx, sy, sz = numbers(node, "scale", what, 3, (1.0, 1.0, 1.0))
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not norm > 0:
        raise GltfError(f"{what}: rotation is the zero quaternion (not a rotation)")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    # T @ R @ diag(S), written out: column j of R scaled by S[j]
    return np.array([
        [(1 - 2 * (y * y + z * z)) * sx, 2 * (x * y - z * w) * sy, 2 * (x * z + y * w) * sz, tx],
        [2 * (x * y + z * w) * sx, (1 - 2 * (x * x + z * z)) * sy, 2 * (y * z - x * w) * sz, ty],
        [2 * (x * z - y * w) * sx, 2 * (y * z + x * w) * sy, (1 - 2 * (x * x + y * y)) * sz, tz],
        [0.0, 0.0, 0.0, 1.0],
    ])


def _parents(nodes: list[dict]) -> list[int]:
    """Each node's parent (-1 for none); a second parent or a cycle is an error."""
    parents = [-1] * len(nodes)
    for number, node in enumerate(nodes):
        for child in indices(node, "children", f"node {number}", len(nodes), "node"):
            if parents[child] != -1 and parents[child] != number:
                raise GltfError(f"node {child} is a child of both node {parents[child]} and "
                                f"node {number}; glTF nodes form trees")
            if child == number:
                raise GltfError(f"node {number} lists itself as its child (a cycle)")
            parents[child] = number
    # follow parent links; each node is settled once, so this is linear in the node count
    settled = [False] * len(nodes)
    for start in range(len(nodes)):
        path, on_path, number = [], set(), start
        while number != -1 and not settled[number]:
            if number in on_path:
                raise GltfError(f"the node hierarchy has a cycle through node {number}")
            path.append(number)
            on_path.add(number)
            number = parents[number]
        for visited in path:
            settled[visited] = True
    return parents


def _roots(document: dict, nodes: list[dict], parents: list[int],
           warnings: list[str]) -> list[int]:
    """The root nodes of the scene shown: `scene` (else scene 0); every parentless node when
    the file has no scenes."""
    scenes = document.get("scenes")
    if not isinstance(scenes, list) or not scenes:
        return [number for number, parent in enumerate(parents) if parent == -1]
    shown = integer(document, "scene", "the document", default=0, hi=len(scenes) - 1)
    scene = scenes[shown]
    if not isinstance(scene, dict):
        raise GltfError(f"scene {shown} is not a JSON object")
    roots = indices(scene, "nodes", f"scene {shown}", len(nodes), "node")
    children = [number for number in dict.fromkeys(roots) if parents[number] != -1]
    if children:
        warnings.append(f"scene {shown} lists {len(children)} nodes as roots that are children "
                        f"of other nodes (node {children[0]} ...): each is drawn once, under "
                        "its parent")
    return [number for number in dict.fromkeys(roots) if parents[number] == -1]
