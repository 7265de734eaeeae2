"""Mesh topology, vectorised over corners: welding by position, edges shared by two faces,
and crease grouping (the fans of corners around a vertex that smooth shading joins).

A corner is one (face, slot) pair: corner c = 3 * face + slot. With crease splitting, a group
is the fan of corners around one welded vertex that are joined across edges whose dihedral
angle is at most the crease angle; each group becomes one output vertex. Edges shared by
three or more faces, boundary edges and edges between inconsistently wound faces join nothing.

Costs are linear in the corners apart from one int64 sort (the edge keys); elementwise work
runs in blocks of BLOCK corners so that its temporaries stay in cache (docs/scale.md#preparation).
"""

from __future__ import annotations

import numpy as np

from app.native import passes

# Unit face normals carry a few ulps of rounding, so coplanar faces can differ by ~1e-15 rad;
# this keeps crease_angle=0 from splitting them while being far below any visible angle.
ANGLE_TOLERANCE = 1e-9  # radians
BLOCK = 1 << 16  # corners (or edge pairs) per block of elementwise work
COUNT_BLOCK = 1 << 22  # corners per block of corner_counts: each pass also costs O(V)
PACKED_BITS = 63  # bits of a non-negative int64 sort key (tests lower it to force collisions)


def weld_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group exactly equal rows -> (group of each row, first row of each group).

    Groups are numbered in order of first occurrence, so the result follows the input order.
    """
    count = len(rows)
    native = passes(count)
    if native is not None and rows.dtype == np.float64:  # the hashes without a copy first
        if not _hashes_repeat(native.row_hashes(rows)):
            identity = np.arange(count)
            return identity, identity
    rows = np.ascontiguousarray(rows + 0.0)  # -0.0 + 0.0 is +0.0: equal positions, equal bits
    if not _may_repeat(rows):
        identity = np.arange(count)
        return identity, identity
    order = np.lexsort(rows.T[::-1])  # stable: each group starts at its first occurrence
    ordered = rows[order]
    starts = np.ones(count, dtype=bool)
    starts[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    group_in_order = np.cumsum(starts) - 1
    first = order[starts]
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    group = np.empty(count, dtype=np.int64)
    group[order] = rank[group_in_order]
    return group, np.sort(first)


def _may_repeat(rows: np.ndarray) -> bool:
    """False only if no two rows are equal: distinct 64-bit hashes prove it, cheaply."""
    bits = rows.view(np.uint64).reshape(len(rows), -1)
    hashed = np.zeros(len(rows), dtype=np.uint64)
    for column in bits.T:  # a few columns; the multiply wraps, as a hash should
        hashed = (hashed ^ column) * np.uint64(0x100000001B3)
        hashed ^= hashed >> np.uint64(29)
    return _hashes_repeat(hashed)


def _hashes_repeat(hashed: np.ndarray) -> bool:
    """Whether two of the hashes are equal (sorts them in place)."""
    hashed.sort()
    return bool((hashed[1:] == hashed[:-1]).any())


class EdgePairing:
    """The directed edges paired as edge_pairs pairs them, in the form crease grouping takes.
    Big meshes (the compiled passes) get the rotation about each vertex across the pairs
    (see _rotation) written by the pairing itself, with no pair arrays: a 5.2M-face mesh's
    preparation then peaks 63 MB lower, and every MB first touched costs about a millisecond
    on a virtual machine (docs/scale.md#the-rotation-written-by-the-pairing). Smaller ones get
    edge_pairs' (first, second). Crease grouping consumes it: the rotation is tested in place.
    """

    __slots__ = ("count", "watertight", "closed", "first", "second", "rotation")

    def __init__(self, faces: np.ndarray, count: int, watertight: bool, first=None,
                 second=None, rotation=None):
        self.count = count  # pairs
        self.watertight = bool(watertight)  # every edge shared by exactly two faces
        # and each in opposite directions: the faces enclose a volume
        self.closed = self.watertight and 2 * count == faces.size
        self.first, self.second, self.rotation = first, second, rotation


def edge_pairing(faces: np.ndarray, vertex_count: int) -> EdgePairing:
    native = passes(len(faces))
    if native is not None:
        rotation, count, watertight = native.edge_rotation(faces, vertex_count)
        return EdgePairing(faces, count, watertight, rotation=rotation)
    first, second, watertight = edge_pairs(faces, vertex_count)
    return EdgePairing(faces, len(first), watertight, first, second)


def edge_pairs(faces: np.ndarray, vertex_count: int):
    """Directed edges grouped by undirected edge.

    Edge c runs from corner c's vertex to the next corner's. Returns (first, second) edge
    ids of every edge shared by exactly two faces in opposite directions (consistently
    wound), first < second, in no particular order; and whether every edge is shared by
    exactly two faces (watertight). Big meshes take the compiled pass (app/native/): the
    same pairs without a sort.
    """
    native = passes(len(faces))
    if native is not None:
        return native.edge_pairs(faces, vertex_count)
    order, same, backward = sorted_edges(faces, vertex_count)
    watertight = len(order) % 2 == 0 and bool(same[0::2].all()) and not same[1::2].any()
    if watertight:  # every edge a pair, so pairs are sorted positions (0, 1), (2, 3), ...
        count = len(order) // 2
        def pair(lo, hi):
            return slice(2 * lo, 2 * hi, 2), slice(2 * lo + 1, 2 * hi, 2)
    else:
        alone = np.ones(len(same) + 2, dtype=bool)  # a pair: same here, not before or after
        alone[1:-1] = ~same
        at = np.flatnonzero(same & alone[:-2] & alone[2:])
        count = len(at)
        def pair(lo, hi):
            return at[lo:hi], at[lo:hi] + 1
    del same
    index_type = np.int32 if len(order) < 2**31 else np.int64  # half the bytes of the ids
    first = np.empty(count, dtype=index_type)
    second = np.empty(count, dtype=index_type)
    opposite = np.empty(count, dtype=bool)
    for lo in range(0, count, BLOCK):  # in blocks: the sort's buffer is the only big one
        hi = min(lo + BLOCK, count)
        one, other = pair(lo, hi)
        a, b = order[one], order[other]
        first[lo:hi] = np.minimum(a, b)
        second[lo:hi] = np.maximum(a, b)
        opposite[lo:hi] = backward[one] != backward[other]  # one runs a->b, the other b->a
    if not opposite.all():
        first, second = first[opposite], second[opposite]
    return first, second, watertight


def sorted_edges(faces: np.ndarray, vertex_count: int):
    """The directed edges (edge c: corner c's vertex -> the next corner's, slot 0 -> 1 ->
    2 -> 0) sorted by undirected edge: (order, same, backward).

    order lists the edge ids so that each undirected edge's directed edges are consecutive;
    same[i] says sorted edges i and i + 1 are one undirected edge; backward[i] that sorted
    edge i runs from its larger vertex to its smaller. (Within an undirected edge the forward
    edges come first, each direction in ascending id; the undirected edges come in no
    particular order.)

    One int64 sort of packed keys (smaller vertex, larger vertex, direction, edge id). Where
    they need more than 63 bits (above ~370k vertices), only the low bits of the larger vertex
    are packed; edges whose packed keys then collide (the smaller vertex equal, the larger
    equal in its low bits: rare) are told apart by the high bits, their runs re-sorted."""
    count = faces.size
    index_bits = max(int(count - 1).bit_length(), 1) + 1  # the edge id, then the direction
    vertex_bits = max(int(vertex_count - 1).bit_length(), 1)
    low_bits = min(vertex_bits, PACKED_BITS - index_bits - vertex_bits)
    if low_bits < 0:  # not reachable within app.limits (at most 53 bits are needed)
        raise ValueError(f"{count} edges of {vertex_count} vertices do not fit a sort key")
    hashed = low_bits < vertex_bits
    packed = np.empty(count, dtype=np.int64)
    high = np.empty(count, np.min_scalar_type(vertex_count >> low_bits)) if hashed else None
    face_block = max(BLOCK // 3, 1)
    for face_lo in range(0, len(faces), face_block):  # keys built in cache-sized blocks
        lo, hi = 3 * face_lo, 3 * min(face_lo + face_block, len(faces))
        a, b = _edge_ends(faces[face_lo:face_lo + face_block])
        small, large = np.minimum(a, b), np.maximum(a, b)
        if hashed:
            high[lo:hi] = large >> low_bits
            large &= (1 << low_bits) - 1
        small <<= low_bits
        small |= large
        small <<= 1
        small |= a > b
        small <<= index_bits - 1
        small |= np.arange(lo, hi, dtype=np.int64)
        packed[lo:hi] = small
    packed.sort()
    same = np.empty(max(count - 1, 0), dtype=bool)
    backward = np.empty(count, dtype=bool)
    for lo in range(0, count, BLOCK):
        hi = min(lo + BLOCK, count)
        key = packed[lo:hi + 1] >> (index_bits - 1)  # one past the block, for `same`
        backward[lo:hi] = (key[:hi - lo] & 1).astype(bool)
        key >>= 1
        same[lo:hi - (hi == count)] = key[1:] == key[:-1]
    packed &= (1 << (index_bits - 1)) - 1
    order = packed  # the edge ids, in place
    if hashed:
        sorted_high = np.take(high, order)
        differ = sorted_high[1:] != sorted_high[:-1]
        if (same & differ).any():
            _resort_collisions(order, backward, sorted_high, same, differ)
            differ = sorted_high[1:] != sorted_high[:-1]
        same &= ~differ
    return order, same, backward


def _edge_ends(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(start, end) int64 vertices of the directed edges of a block of faces, corner order.
    Built per block, never for the whole mesh (docs/scale.md#memory-per-face); slice copies
    are far faster than fancy indexing with [1, 2, 0]."""
    start = faces.astype(np.int64)
    end = np.empty_like(start)
    end[:, :2] = start[:, 1:]
    end[:, 2] = start[:, 0]
    return start.ravel(), end.ravel()


def corner_counts(corner_vertex: np.ndarray, vertex_count: int) -> np.ndarray:
    """(V,) how many corners each vertex has: np.bincount's counts, counted in large blocks
    so that its index copy (intp, twice an int32 array's bytes) stays a small part of the
    corners (docs/scale.md#memory-per-face)."""
    counts = np.zeros(vertex_count, dtype=np.intp)
    block = max(COUNT_BLOCK, 1)
    for lo in range(0, len(corner_vertex), block):
        counts += np.bincount(corner_vertex[lo:lo + block], minlength=vertex_count)
    return counts


def _resort_collisions(order, backward, sorted_high, same, differ) -> None:
    """Re-sort (in place, stably, by the high bits) the runs of equal packed keys that hold
    more than one undirected edge, so that each edge's members become consecutive. Work in
    proportion to those runs: each is found by stepping out from a collision to its ends."""
    collision = np.flatnonzero(same & differ)
    left, right = collision, collision + 1  # sorted edges left..right share a packed key
    while True:
        grow = same[np.maximum(left - 1, 0)] & (left > 0)
        if not grow.any():
            break
        left = left - grow
    while True:
        grow = same[np.minimum(right, len(same) - 1)] & (right < len(same))
        if not grow.any():
            break
        right = right + grow
    left, first = np.unique(left, return_index=True)  # one entry per run
    right = right[first]
    length = right - left + 1
    run = np.repeat(left, length)
    members = run + (np.arange(len(run)) - np.repeat(np.cumsum(length) - length, length))
    resorted = members[np.lexsort((sorted_high[members], run))]  # stable: ids stay ascending
    for values in (order, backward, sorted_high):
        values[members] = values[resorted]


def crease_groups(positions, faces, face_normals, crease_angle, pairing=None):
    """(group id per corner, group count, watertight, welded vertex of each group), for the
    welded `positions` and the unit face normals made from them (vertex_sums').

    Group v < vertex_count is (the first fan of) welded vertex v; fans split off by creases
    follow as groups vertex_count, vertex_count + 1, ... With crease_angle 180 (never split)
    the groups are exactly the welded vertices. `pairing`: edge_pairing(faces, vertex_count),
    where the caller has it already (it is consumed).
    """
    vertex_count = len(positions)
    native = passes(len(faces))
    pairing = pairing or edge_pairing(faces, vertex_count)
    watertight = pairing.watertight
    if native is None:
        first, second, _ = smooth_edge_pairs(faces, face_normals, crease_angle, vertex_count,
                                             (pairing.first, pairing.second, watertight))
    corner_vertex = faces.ravel()
    unsplit = corner_vertex, vertex_count, watertight, np.arange(vertex_count)
    if crease_angle >= 180.0:
        return unsplit
    if native is not None:  # the chord test, the rotation and the walk as one compiled pass
        successor, valence, several, split = native.fans(
            positions, faces, pairing.first, pairing.second, face_normals,
            _chord_limit_squared(crease_angle), WALK_LIMIT, pairing.rotation)
        pairing.rotation = None  # tested in place: it is the fans' successor now
    else:
        # Across edge `first` (a->b) the corner at a continues as the corner at a in the
        # other face, next(second); likewise the corner at b, next(first), continues as
        # `second`. This rotation about each vertex is one-to-one, so the fans are its paths
        # and cycles.
        successor = _rotation(first, second, faces.size)
        valence = corner_counts(corner_vertex, vertex_count)
        several = ~_one_fan_vertices(successor, corner_vertex, valence)
        split = several.any()
    if not split:  # every vertex is one closed fan (a smooth closed mesh): no split
        return unsplit
    return _split_fans(successor, corner_vertex, valence, several, watertight)


def smooth_edge_pairs(faces, face_normals, crease_angle, vertex_count, pairs=None):
    """edge_pairs' (first, second, watertight), keeping only the pairs whose faces meet at
    a dihedral angle of at most `crease_angle` degrees: the edges smooth shading joins.
    Every other edge (boundary, shared by three or more faces, inconsistently wound, or
    sharper) is a crease. `pairs`: edge_pairs(faces, vertex_count), where the caller has it
    already."""
    first, second, watertight = pairs or edge_pairs(faces, vertex_count)
    if crease_angle >= 180.0:
        return first, second, watertight
    joined = _within_chord(first, second, face_normals, _chord_limit_squared(crease_angle))
    if not joined.all():
        first, second = first[joined], second[joined]
    return first, second, watertight


def _chord_limit_squared(crease_angle: float) -> float:
    """|n1 - n2|^2 of unit normals crease_angle degrees apart (plus ANGLE_TOLERANCE)."""
    # angle <= crease  <=>  chord |n1 - n2| <= 2 sin(crease / 2) for unit normals; the chord
    # (unlike the dot product) is accurate for nearly parallel normals
    limit = 2 * np.sin(min(np.radians(crease_angle) + ANGLE_TOLERANCE, np.pi) / 2)
    return limit**2


def _within_chord(first, second, face_normals, limit_squared) -> np.ndarray:
    """Whether the unit normals of each pair's two faces are within the chord limit:
    |n_a - n_b|^2 summed axis by axis (x, then y, then z), in blocks of pairs."""
    columns = [np.ascontiguousarray(face_normals[:, axis]) for axis in range(3)]
    joined = np.empty(len(first), dtype=bool)
    for lo in range(0, len(first), BLOCK):
        hi = min(lo + BLOCK, len(first))
        face_a, face_b = first[lo:hi] // 3, second[lo:hi] // 3
        chord_squared = None
        for column in columns:  # 1-D gathers from contiguous columns: faster than rows
            difference = np.take(column, face_a)
            difference -= np.take(column, face_b)
            difference *= difference
            chord_squared = difference if chord_squared is None else chord_squared + difference
        joined[lo:hi] = chord_squared <= limit_squared
    return joined


def _rotation(first, second, corner_count: int) -> np.ndarray:
    """(3F,) successor of each corner in the rotation about its vertex (itself where its edge
    joins nothing): successor[first] = next(second), successor[second] = next(first)."""
    index_type = np.int32 if corner_count < 2**31 else np.int64
    if 2 * len(first) == corner_count:  # every corner is written below
        successor = np.empty(corner_count, dtype=index_type)
    else:
        successor = np.arange(corner_count, dtype=index_type)
    for lo in range(0, len(first), BLOCK):
        hi = min(lo + BLOCK, len(first))
        a, b = first[lo:hi], second[lo:hi]
        successor[a] = _next_corner(b)
        successor[b] = _next_corner(a)
    return successor


def _next_corner(corner: np.ndarray) -> np.ndarray:
    """The next corner of the same face (slot 0 -> 1 -> 2 -> 0), by arithmetic."""
    following = corner + 1
    following[corner % 3 == 2] -= 3
    return following


WALK_LIMIT = 16  # vertices with more corners go straight to the general fan search


def _one_fan_vertices(successor, corner_vertex, valence):
    """Vertices whose corners form a single closed fan, found by walking the rotation from
    one corner of every vertex at once: first back at the start after `valence` steps."""
    vertex_count = len(valence)
    start = np.empty(vertex_count, dtype=np.int64)
    for lo in range(0, len(corner_vertex), BLOCK):  # any one corner per vertex
        start[corner_vertex[lo:lo + BLOCK]] = np.arange(lo, min(lo + BLOCK, len(corner_vertex)))
    one_fan = np.zeros(vertex_count, dtype=bool)
    returned = valence > WALK_LIMIT  # those are left to the general search
    current = start
    for step in range(1, min(int(valence.max()), WALK_LIMIT) + 1):
        current = np.take(successor, current)
        back = current == start
        one_fan |= back & ~returned & (valence == step)
        returned |= back
    return one_fan


def _split_fans(successor, corner_vertex, valence, several, watertight):
    """Fans of the vertices that are not one closed fan, by pointer doubling on their
    corners only; each such vertex keeps its id for its first fan, the others are added."""
    vertex_count = len(valence)
    subset = np.flatnonzero(several[corner_vertex])  # their corners; fans never leave them
    local = np.empty(len(corner_vertex), dtype=np.int64)
    local[subset] = np.arange(len(subset))
    successor = np.take(local, np.take(successor, subset))
    own = np.arange(len(subset))
    linked = successor != own
    predecessor = own.copy()
    predecessor[successor[linked]] = own[linked]
    longest = int(valence[several].max())
    label = _fan_minimum(successor, predecessor, longest, all_cycles=bool(linked.all()))
    roots = np.flatnonzero(label == own)  # each fan's smallest corner, ascending
    root_vertex = np.take(corner_vertex, np.take(subset, roots))
    primary = np.zeros(len(roots), dtype=bool)
    primary[np.unique(root_vertex, return_index=True)[1]] = True  # smallest root per vertex
    root_group = np.where(primary, root_vertex, vertex_count + np.cumsum(~primary) - 1)
    group = corner_vertex.astype(np.int64)
    group[subset] = np.take(root_group, np.searchsorted(roots, label))
    added = root_vertex[~primary]
    return (group, vertex_count + len(added), watertight,
            np.concatenate([np.arange(vertex_count), added]))


def _fan_minimum(successor, predecessor, longest: int, all_cycles: bool):
    """Smallest corner id in each corner's fan, by pointer doubling in both directions.

    After j rounds each corner has seen 2**j - 1 steps either way. A fan has at most
    `longest` corners: a path of L corners needs L - 1 steps, a cycle L // 2.
    """
    label = np.arange(len(successor))
    steps = longest // 2 if all_cycles else longest - 1
    reach = 0
    while reach < steps:
        np.minimum(label, np.take(label, successor), out=label)
        np.minimum(label, np.take(label, predecessor), out=label)
        reach = 2 * reach + 1
        if reach < steps:
            successor = np.take(successor, successor)
            predecessor = np.take(predecessor, predecessor)
    return label


def first_occurrence(keys: np.ndarray, count: int) -> np.ndarray:
    """(count,) the first index at which each key 0..count-1 occurs (keys cover them all)."""
    order = np.argsort(keys, kind="stable")
    ordered = keys[order]
    starts = np.ones(len(keys), dtype=bool)
    starts[1:] = ordered[1:] != ordered[:-1]
    first = np.empty(count, dtype=np.int64)
    first[ordered[starts]] = order[starts]
    return first
