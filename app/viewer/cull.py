"""When the viewer may skip back faces: where that changes no pixel of a mesh that does not
pass through itself (docs/model.md#back-faces).

A closed mesh each of whose connected parts is consistently and outwardly wound, seen from
outside, shows only front faces: every ray meets a front face before any back face. Back
faces are then pure cost (half the triangles, and the overdraw of those drawn before the
front faces that hide them: measured ~1.8x on Phong at 1280x720 for a 20k-face sphere on
llvmpipe). Each part is judged by its own volume: a part wound inwards beside an outward one
(their total volume still positive) shows its back faces in plain view. Two things can open
such a mesh to the eye: the near plane cutting it, and the eye inside it; both are excluded
by requiring every object's bounding sphere to lie wholly beyond the near plane. What no
cheap test excludes is a mesh that passes through itself (a dent pushed out through the far
wall faces away from the eye where it pokes out); the viewer's overlay says when back faces
are skipped, and a capture always draws them.
"""

from __future__ import annotations

import numpy as np

from app.meshes import MeshWithNormals
from app.prepared import PreparedScene
from app.uniforms import FrameUniforms


def closed_outward(mesh: MeshWithNormals) -> bool:
    """Every edge of the position-welded mesh used exactly once in each direction (closed and
    consistently wound), and a positive enclosed volume (wound outward) for each of its
    connected parts (triangles joined through shared edges)."""
    if not mesh.watertight:
        return False
    # Crease splitting duplicates vertices at equal positions: weld them back for topology.
    _, welded = np.unique(mesh.positions, axis=0, return_inverse=True)
    faces = welded.reshape(-1)[mesh.faces]
    count = int(welded.max()) + 1
    start, end = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    keys, reversed_keys = start * count + end, end * count + start
    order = np.argsort(keys)
    directed = keys[order]
    if np.any(directed[1:] == directed[:-1]):
        return False  # an edge run twice the same way: inconsistent winding
    if not np.array_equal(directed, np.sort(reversed_keys)):
        return False
    # every edge a->b now has its twin b->a: where it lies among the sorted edges
    twin = order[np.searchsorted(directed, reversed_keys)]
    p = mesh.positions[mesh.faces]
    volumes = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0
    parts = _parts(twin)
    return bool((np.bincount(parts, weights=volumes)[np.unique(parts)] > 0).all())


def _parts(twin: np.ndarray) -> np.ndarray:
    """Each triangle's connected part, as the smallest triangle index in it: triangles are
    joined where edge e of one is the twin (the same edge run the other way) of an edge of
    the other. Hooking and pointer jumping, vectorised: each round hooks every part's root
    to the smallest root it touches, then follows parents to the roots; a few rounds join a
    mesh (no SciPy: its import alone took 0.55 s of a viewer's start)."""
    edges = np.arange(len(twin))
    one = edges < twin  # each joined pair of edges once
    a, b = edges[one] // 3, twin[one] // 3
    parent = np.arange(len(twin) // 3)
    while True:
        root_a, root_b = parent[a], parent[b]
        apart = root_a != root_b
        if not apart.any():
            return parent
        root_a, root_b = root_a[apart], root_b[apart]
        # each larger root hooked to the smallest root it meets (parent[x] <= x throughout:
        # no cycle can form, and every round leaves fewer roots)
        np.minimum.at(parent, np.maximum(root_a, root_b), np.minimum(root_a, root_b))
        while True:  # every triangle to its root
            grand = parent[parent]
            if np.array_equal(grand, parent):
                break
            parent = grand


def beyond_near_plane(prepared: PreparedScene, uniforms: FrameUniforms) -> bool:
    """Every object's bounding sphere wholly in front of the near plane (so the eye is
    outside every object and the near plane cuts none)."""
    for obj in prepared.objects:
        center_view = uniforms.view @ np.r_[obj.model[:3, 3], 1.0]
        radius = obj.radius * float(np.max(np.abs(obj.spec.scale)))
        if not -center_view[2] - radius > uniforms.near:
            return False
    return True


class CullPolicy:
    """Remembers which prepared meshes are closed (computed once per mesh)."""

    def __init__(self):
        self._closed: dict[int, tuple[MeshWithNormals, bool]] = {}

    def update(self, prepared: PreparedScene) -> None:
        closed = {}
        for obj in prepared.objects:
            key = id(obj.mesh)
            entry = self._closed.get(key)
            closed[key] = entry if entry is not None else (obj.mesh, closed_outward(obj.mesh))
        self._closed = closed  # only the current meshes: no growth over reloads

    def all_closed(self, prepared: PreparedScene) -> bool:
        return all(self._closed[id(obj.mesh)][1] for obj in prepared.objects)

    def may_cull(self, prepared: PreparedScene, uniforms: FrameUniforms) -> bool:
        return self.all_closed(prepared) and beyond_near_plane(prepared, uniforms)
