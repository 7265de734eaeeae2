"""Match triangles to distinct corner vertices (maximum bipartite matching, vectorised NumPy).

Triangle t may be matched to one of its three corners; no vertex is matched twice. Every
unmatched triangle costs the layout one duplicated vertex, so the matching is made as large as
possible: greedy proposal rounds first (they leave few gaps on real meshes), then phases of
vertex-disjoint shortest augmenting paths grown from every free vertex at once.

Ties are broken by array order, so the same input always gives the same matching. Scatters
with repeated indices (`a[idx] = vals`) keep the last value written, as NumPy's sequential
1-D assignment does.
"""

from __future__ import annotations

import numpy as np

UNMATCHED = -1
# Greedy rounds before the augmenting phases take over (they find length-1 paths too).
GREEDY_ROUNDS = 8
# Bound on whole-mesh BFS levels: it stops pathological inputs; real meshes need a handful.
MAX_SCANS = 256
_NO_KEY = np.iinfo(np.intp).max  # key of a corner that is already taken
# Index arrays are intp: NumPy's fancy indexing casts anything else first (~1.5x slower).


def match_corners(faces: np.ndarray, valence: np.ndarray) -> np.ndarray:
    """(F,) int8: the corner (0, 1, 2) matched to each triangle, or UNMATCHED.

    valence is np.bincount(faces.ravel(), minlength=V): triangles around each vertex.
    """
    faces = np.ascontiguousarray(faces, dtype=np.intp)
    tri_corner = np.full(len(faces), UNMATCHED, dtype=np.int8)
    vert_tri = np.full(len(valence), UNMATCHED, dtype=np.intp)  # the triangle each vertex serves
    _greedy(faces, valence, tri_corner, vert_tri)
    _augment(faces, valence > 0, tri_corner, vert_tri)
    return tri_corner


def _lowest_key_corner(corners: np.ndarray, keys: list[np.ndarray]):
    """Per row, the corner with the smallest key (first on ties) and its vertex."""
    take_1 = keys[1] < keys[0]
    take_2 = keys[2] < np.where(take_1, keys[1], keys[0])
    choice = take_1.astype(np.int8)
    choice[take_2] = 2
    vertex = np.where(take_2, corners[:, 2], np.where(take_1, corners[:, 1], corners[:, 0]))
    return choice, vertex


def _greedy(faces, valence, tri_corner, vert_tri) -> None:
    """Rounds in which each open triangle proposes its scarcest free corner; one wins per vertex."""
    vertex_count = len(vert_tri)
    owner = np.empty(vertex_count, dtype=np.intp)
    open_tris = None  # None: every triangle, all corners free (round 0 skips the gathers)
    for round_no in range(GREEDY_ROUNDS):
        if open_tris is None:
            corners, corner_free, free_count = faces, None, None
        else:
            corners = faces[open_tris]
            corner_free = vert_tri[corners] == UNMATCHED
            free_count = corner_free.sum(axis=1, dtype=np.int8)
            alive = free_count > 0
            open_tris, corners = open_tris[alive], corners[alive]
            corner_free, free_count = corner_free[alive], free_count[alive]
            if len(open_tris) == 0:
                return
        # Scarce corners first: a vertex with few open triangles around it is easily lost.
        # Rotating the tie-break lane between rounds keeps ties from piling onto one corner.
        if corner_free is None:
            open_degree = valence
        else:
            open_degree = np.bincount(corners[corner_free], minlength=vertex_count)
        keys = [open_degree[corners[:, c]] * 3 + (c + round_no) % 3 for c in range(3)]
        if corner_free is not None:
            keys = [np.where(corner_free[:, c], key, _NO_KEY) for c, key in enumerate(keys)]
        choice, proposed = _lowest_key_corner(corners, keys)
        # One winner per vertex: the most constrained proposer (fewest free corners), written last.
        row = np.arange(len(corners), dtype=np.intp)
        if free_count is None:
            owner[proposed] = row
        else:
            for free in (3, 2, 1):
                pick = free_count == free
                owner[proposed[pick]] = row[pick]
        won = owner[proposed] == row
        winners = row[won] if open_tris is None else open_tris[won]
        tri_corner[winners] = choice[won]
        vert_tri[proposed[won]] = winners
        open_tris = row[~won] if open_tris is None else open_tris[~won]


def _first_per_key(keys: np.ndarray, size: int) -> np.ndarray:
    """Mask keeping one entry per distinct key (the last one, by the scatter rule)."""
    slot = np.full(size, -1, dtype=np.intp)
    row = np.arange(len(keys), dtype=np.intp)
    slot[keys] = row
    return slot[keys] == row


def _augment(faces, used, tri_corner, vert_tri) -> None:
    """Augment along vertex-disjoint shortest alternating paths until none is left."""
    face_count, vertex_count = len(faces), len(vert_tri)
    scans = 0
    while scans < MAX_SCANS:
        roots = np.flatnonzero((vert_tri == UNMATCHED) & used)
        if len(roots) == 0 or (tri_corner != UNMATCHED).all():
            return  # one side is saturated: the matching is maximum
        # BFS forest over alternating paths: free vertex -> triangle -> its matched vertex -> ...
        visited = np.zeros(face_count, dtype=bool)
        parent_corner = np.zeros(face_count, dtype=np.int8)  # corner the path entered through
        vert_root = np.zeros(vertex_count, dtype=np.intp)
        vert_root[roots] = roots
        frontier = np.zeros(vertex_count, dtype=bool)
        frontier[roots] = True
        found = None
        while frontier.any() and scans < MAX_SCANS:
            scans += 1
            hit_tri, hit_corner = np.nonzero(frontier[faces])
            # A frontier vertex's own matched triangle is already visited, so this keeps only
            # non-matching edges into triangles no tree has claimed.
            fresh = ~visited[hit_tri]
            hit_tri, hit_corner = hit_tri[fresh], hit_corner[fresh].astype(np.int8)
            at_free = tri_corner[hit_tri] == UNMATCHED
            if at_free.any():
                found = hit_tri[at_free], hit_corner[at_free]
                break
            keep = _first_per_key(hit_tri, face_count)
            hit_tri, hit_corner = hit_tri[keep], hit_corner[keep]
            visited[hit_tri] = True
            parent_corner[hit_tri] = hit_corner
            next_vertices = faces[hit_tri, tri_corner[hit_tri]]
            vert_root[next_vertices] = vert_root[faces[hit_tri, hit_corner]]
            frontier[:] = False
            frontier[next_vertices] = True
        if found is None:
            return  # no augmenting path: maximum
        _flip_paths(faces, tri_corner, vert_tri, parent_corner, vert_root, *found)


def _flip_paths(faces, tri_corner, vert_tri, parent_corner, vert_root, end_tri, end_corner):
    """Flip one path per free triangle and per tree; distinct trees make the paths disjoint."""
    keep = _first_per_key(end_tri, len(faces))
    end_tri, end_corner = end_tri[keep], end_corner[keep]
    keep = _first_per_key(vert_root[faces[end_tri, end_corner]], len(vert_tri))
    tri, corner = end_tri[keep], end_corner[keep]
    while len(tri):
        vertex = faces[tri, corner]
        previous = vert_tri[vertex]  # the triangle this vertex served before the flip
        tri_corner[tri] = corner
        vert_tri[vertex] = tri
        more = previous != UNMATCHED  # UNMATCHED: the vertex was the path's free root
        tri = previous[more]
        corner = parent_corner[tri]
