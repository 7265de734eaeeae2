"""Loop subdivision that keeps the mesh's creases (Hoppe et al. 1994, "Piecewise smooth
surface reconstruction"), vectorised over corners and edges.

Crease edges are the edges smooth shading does not join (app/meshes/topology.py,
smooth_edge_pairs): boundary edges, edges shared by three or more faces or by inconsistently
wound faces, and edges whose dihedral angle exceeds the crease angle. Each level splits every
triangle into four (the children in trimesh's order) and moves the points:

- edge points: a crease edge's new vertex is its midpoint; any other edge's is
  3/8 (a + b) + 1/8 (c + d), c and d the vertices opposite it;
- vertex points, by the number of crease edges at the vertex: 0 or 1 (smooth, dart) Loop's
  rule (1 - k beta) v + beta * (sum of its k neighbours), with Loop's
  beta = (5/8 - (3/8 + 1/4 cos(2 pi / k))^2) / k, the one trimesh.remesh.subdivide_loop
  uses, so a mesh without creases gives trimesh's result; 2 (crease) 3/4 v + 1/8 of each
  crease neighbour; 3 or more (corner) v itself. A vertex on two crease edges that turn
  there by more than the crease angle (a boundary's corner, say a sheet's) is a corner too:
  the angle that decides where the surface is smooth decides where its crease curves are.

The halves of a crease edge stay creases at every later level, whatever their dihedral angle
then is; the edges inside a face never are; a corner stays a corner. So a crease curve is
subdivided as a curve of its own (the cubic B-spline rule), which keeps a cube's faces flat and
a cylinder's rim in its plane (docs/error-view.md#truth).
"""

from __future__ import annotations

import numpy as np

from app.meshes.normals import face_geometry
from app.meshes.topology import ANGLE_TOLERANCE, smooth_edge_pairs, weld_rows

CREASE_RULE_EDGES = 2  # crease edges at a vertex on a crease curve (more: a corner, fixed)


def crease_edges(positions: np.ndarray, faces: np.ndarray, crease_angle: float) -> np.ndarray:
    """(3F,) whether each face's edge (edge c: corner c's vertex -> the next corner's) is a
    crease, by the rule smooth shading splits vertices with."""
    face_normals = face_geometry(positions, faces)[0]
    first, second, _ = smooth_edge_pairs(faces, face_normals, crease_angle, len(positions))
    crease = np.ones(faces.size, dtype=bool)
    crease[first] = False
    crease[second] = False
    return crease


def loop_subdivide_creased(positions, faces, levels: int, crease_angle: float):
    """(vertices (V', 3) float64, faces (4**levels * F, 3) int64) of the mesh welded by
    position and Loop-subdivided `levels` times, its creases kept. The first vertices are
    the welded input's, in order of first occurrence."""
    welded_id, welded_first = weld_rows(np.asarray(positions, dtype=np.float64))
    vertices = np.asarray(positions, dtype=np.float64)[welded_first]
    faces = welded_id[np.asarray(faces)].astype(np.int64)
    crease = crease_edges(vertices, faces, crease_angle)
    corner = sharp_turns(vertices, faces, crease, crease_angle)
    for _ in range(levels):
        vertices, faces, crease = subdivide_once(vertices, faces, crease, corner)
        corner = np.concatenate([corner, np.zeros(len(vertices) - len(corner), dtype=bool)])
    return vertices, faces


def sharp_turns(vertices, faces, corner_crease, crease_angle: float) -> np.ndarray:
    """(V,) the vertices on exactly two crease edges whose directions turn there by more
    than `crease_angle` degrees (a straight crease turns by 0)."""
    ends = np.unique(_undirected(faces)[corner_crease], axis=0)  # each crease edge once
    at = np.concatenate([ends[:, 0], ends[:, 1]])
    other = np.concatenate([ends[:, 1], ends[:, 0]])
    order = np.argsort(at, kind="stable")
    at, other = at[order], other[order]
    count = np.bincount(at, minlength=len(vertices))
    first = np.flatnonzero((count[at] == CREASE_RULE_EDGES)
                           & np.r_[True, at[1:] != at[:-1]])  # the first of each such pair
    vertex = at[first]
    incoming = vertices[vertex] - vertices[other[first]]
    outgoing = vertices[other[first + 1]] - vertices[vertex]
    turn = np.arctan2(np.linalg.norm(np.cross(incoming, outgoing), axis=1),
                      (incoming * outgoing).sum(axis=1))
    sharp = np.zeros(len(vertices), dtype=bool)
    sharp[vertex[turn > np.radians(crease_angle) + ANGLE_TOLERANCE]] = True
    return sharp


def _undirected(faces) -> np.ndarray:
    """(3F, 2) the ends of each face's edge (edge c: corner c's vertex -> the next corner's),
    the smaller first."""
    start = faces.ravel()
    end = np.roll(faces, -1, axis=1).ravel()
    return np.stack([np.minimum(start, end), np.maximum(start, end)], axis=1)


def subdivide_once(vertices, faces, corner_crease, corner=None):
    """One level, `corner_crease` (3F,) the crease flags of the faces' edges (as
    crease_edges), `corner` (V,) vertices kept fixed whatever their crease edges (as
    sharp_turns): (vertices, faces, the flags of the new faces' edges). The even vertices
    come first, in order; then one new vertex per edge."""
    vertex_count = len(vertices)
    opposite = np.roll(faces, -2, axis=1).ravel()  # the corner across from edge c
    low, high = _undirected(faces).T
    _, first_of, edge_of = np.unique(low * vertex_count + high, return_index=True,
                                     return_inverse=True)  # one key per undirected edge
    edge_of = edge_of.ravel()
    edge_count = len(first_of)
    ends = np.stack([low[first_of], high[first_of]], axis=1)  # (E, 2) its two vertices
    faces_at = np.bincount(edge_of, minlength=edge_count)
    crease = (faces_at != 2) | (np.bincount(edge_of, weights=corner_crease,
                                            minlength=edge_count) > 0)

    odd = _edge_points(vertices, ends, crease, _sums(edge_of, vertices[opposite], edge_count))
    even = _vertex_points(vertices, ends, crease)
    if corner is not None:
        even[corner] = vertices[corner]

    odd_of = edge_of.reshape(-1, 3) + vertex_count  # the new vertex on each face's edges
    v0, v1, v2 = faces.T
    o0, o1, o2 = odd_of.T  # on edges v0-v1, v1-v2, v2-v0
    new_faces = np.stack([v0, o0, o2, o0, v1, o1, o2, o1, v2, o0, o1, o2],
                         axis=1).reshape(-1, 3)
    c0, c1, c2 = crease[edge_of].reshape(-1, 3).T
    inside = np.zeros_like(c0)
    # each child's edges in corner order: the halves of a face's edges inherit its flag
    new_crease = np.stack([c0, inside, c2, c0, c1, inside, inside, c1, c2,
                           inside, inside, inside], axis=1).ravel()
    return np.vstack([even, odd]), new_faces, new_crease


def _sums(group: np.ndarray, rows: np.ndarray, count: int) -> np.ndarray:
    """(count, 3) the rows summed by group, axis by axis."""
    return np.stack([np.bincount(group, weights=rows[:, axis], minlength=count)
                     for axis in range(3)], axis=1)


def _edge_points(vertices, ends, crease, opposite_sum):
    a, b = vertices[ends[:, 0]], vertices[ends[:, 1]]
    smooth = 0.375 * a + 0.375 * b + opposite_sum / 8.0
    return np.where(crease[:, None], (a + b) / 2.0, smooth)


def _vertex_points(vertices, ends, crease):
    vertex_count = len(vertices)
    both = ends.ravel()  # each edge once from each end
    other = ends[:, ::-1].ravel()
    both_crease = np.repeat(crease, 2)
    valence = np.bincount(both, minlength=vertex_count)
    crease_valence = np.bincount(both[both_crease], minlength=vertex_count)
    neighbour_sum = _sums(both, vertices[other], vertex_count)
    crease_sum = _sums(both[both_crease], vertices[other[both_crease]], vertex_count)

    k = np.maximum(valence, 1).astype(np.float64)  # a vertex on no edge stays where it is
    beta = (40.0 - (2.0 * np.cos(2 * np.pi / k) + 3) ** 2) / (64 * k)
    smooth = beta[:, None] * neighbour_sum + (1 - k * beta)[:, None] * vertices
    on_crease = 0.75 * vertices + crease_sum / 8.0
    creases = crease_valence[:, None]
    points = np.where((creases < CREASE_RULE_EDGES) & (valence > 0)[:, None], smooth, vertices)
    return np.where(creases == CREASE_RULE_EDGES, on_crease, points)
