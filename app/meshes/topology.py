"""Mesh topology, vectorised over corners: welding by position, edges shared by two faces,
and crease grouping (the fans of corners around a vertex that smooth shading joins).

A corner is one (face, slot) pair: corner c = 3 * face + slot. With crease splitting, a group
is the fan of corners around one welded vertex that are joined across edges whose dihedral
angle is at most the crease angle; each group becomes one output vertex. Edges shared by
three or more faces, boundary edges and edges between inconsistently wound faces join nothing.
"""

from __future__ import annotations

import numpy as np

# Unit face normals carry a few ulps of rounding, so coplanar faces can differ by ~1e-15 rad;
# this keeps crease_angle=0 from splitting them while being far below any visible angle.
ANGLE_TOLERANCE = 1e-9  # radians


def weld_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group exactly equal rows -> (group of each row, first row of each group).

    Groups are numbered in order of first occurrence, so the result follows the input order.
    """
    rows = np.ascontiguousarray(rows + 0.0)  # -0.0 + 0.0 is +0.0: equal positions, equal bits
    count = len(rows)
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
    hashed.sort()
    return bool((hashed[1:] == hashed[:-1]).any())


def edge_pairs(faces: np.ndarray, vertex_count: int):
    """Directed edges grouped by undirected edge.

    Edge c runs from corner c's vertex to the next corner's. Returns (first, second) edge
    ids of every edge shared by exactly two faces in opposite directions (consistently
    wound), and whether every edge is shared by exactly two faces (watertight).
    """
    start = faces.ravel()
    end = np.empty_like(faces)  # the next corner's vertex; slices copy far faster than
    end[:, :2] = faces[:, 1:]  # fancy indexing with [1, 2, 0]
    end[:, 2] = faces[:, 0]
    end = end.ravel()
    key = np.minimum(start, end) * vertex_count + np.maximum(start, end)
    order, ordered = _sorted_with_order(key, vertex_count**2)
    same = ordered[1:] == ordered[:-1]  # same[i]: sorted edges i and i+1 are one edge
    watertight = len(key) % 2 == 0 and bool(same[0::2].all()) and not same[1::2].any()
    if watertight:  # every edge a pair, so pairs are sorted positions (0, 1), (2, 3), ...
        first, second = order[0::2], order[1::2]
    else:
        alone = np.ones(len(same) + 2, dtype=bool)  # a pair: same here, not before or after
        alone[1:-1] = ~same
        pair_start = np.flatnonzero(same & alone[:-2] & alone[2:])
        first, second = order[pair_start], order[pair_start + 1]
    opposite = np.take(start, first) == np.take(end, second)
    if opposite.all():
        return first, second, watertight
    return first[opposite], second[opposite], watertight


def _sorted_with_order(key: np.ndarray, key_limit: int) -> tuple[np.ndarray, np.ndarray]:
    """(stable sorting order, sorted keys) of non-negative keys below key_limit.

    A plain sort of int64 is several times faster than argsort, so the index is packed under
    the key. Where key and index need more than 63 bits, the keys are first partitioned by
    their top bits (a stable 8-bit radix pass, linear time) into 2**k buckets whose keys then
    fit; buckets are sorted one by one and laid end to end. The result is the same as a
    stable argsort's in every case."""
    index_bits = max(int(len(key) - 1).bit_length(), 1)
    key_bits = max(int(key_limit - 1).bit_length(), 1)
    spill = key_bits + index_bits - 63
    if spill <= 0:
        return _packed_sort(key, index_bits)
    if spill > 8:  # beyond any mesh shadelab accepts; kept correct all the same
        order = np.argsort(key, kind="stable")
        return order, key[order]
    low_bits = key_bits - spill
    bucket = (key >> low_bits).astype(np.uint8)
    by_bucket = np.argsort(bucket, kind="stable")  # radix sort for 8-bit keys: linear
    bounds = np.searchsorted(bucket[by_bucket], np.arange((1 << spill) + 1), side="left")
    order, ordered = np.empty_like(by_bucket), np.empty_like(key)
    for b in range(1 << spill):  # a few buckets, not a loop over edges
        lo, hi = bounds[b], bounds[b + 1]
        if lo == hi:
            continue
        members = by_bucket[lo:hi]  # ascending: the radix pass is stable
        local_order, local_sorted = _packed_sort(np.take(key, members) & ((1 << low_bits) - 1),
                                                 max(int(hi - lo - 1).bit_length(), 1))
        order[lo:hi] = np.take(members, local_order)
        ordered[lo:hi] = local_sorted | (np.int64(b) << low_bits)
    return order, ordered


def _packed_sort(key: np.ndarray, index_bits: int) -> tuple[np.ndarray, np.ndarray]:
    packed = (key << index_bits) | np.arange(len(key), dtype=np.int64)
    packed.sort()
    return packed & ((1 << index_bits) - 1), packed >> index_bits


def crease_groups(faces, face_normals, crease_angle, vertex_count, pairs=None):
    """(group id per corner, group count, watertight, welded vertex of each group).

    Group v < vertex_count is (the first fan of) welded vertex v; fans split off by creases
    follow as groups vertex_count, vertex_count + 1, ... With crease_angle 180 (never split)
    the groups are exactly the welded vertices. `pairs`: edge_pairs(faces, vertex_count),
    where the caller has it already.
    """
    first, second, watertight = pairs or edge_pairs(faces, vertex_count)
    corner_vertex = faces.ravel()
    unsplit = corner_vertex, vertex_count, watertight, np.arange(vertex_count)
    if crease_angle >= 180.0:
        return unsplit
    # angle <= crease  <=>  chord |n1 - n2| <= 2 sin(crease / 2) for unit normals; the chord
    # (unlike the dot product) is accurate for nearly parallel normals
    face_a, face_b = first // 3, second // 3
    chord_squared = np.zeros(len(first))
    for axis in range(3):  # 1-D gathers from contiguous columns: faster than (n, 3) rows
        column = np.ascontiguousarray(face_normals[:, axis])
        difference = np.take(column, face_a)
        difference -= np.take(column, face_b)
        difference *= difference
        chord_squared += difference
    limit = 2 * np.sin(min(np.radians(crease_angle) + ANGLE_TOLERANCE, np.pi) / 2)
    joined = chord_squared <= limit**2
    if not joined.all():
        first, second = first[joined], second[joined]
    # Across edge `first` (a->b) the corner at a continues as the corner at a in the other
    # face, next(second); likewise the corner at b, next(first), continues as `second`. This
    # rotation about each vertex is one-to-one, so the fans are its paths and cycles.
    successor = np.arange(faces.size)
    successor[first] = _next_corner(second)
    successor[second] = _next_corner(first)
    valence = np.bincount(corner_vertex, minlength=vertex_count)
    several = ~_one_fan_vertices(successor, corner_vertex, valence)
    if not several.any():  # every vertex is one closed fan (a smooth closed mesh): no split
        return unsplit
    return _split_fans(successor, corner_vertex, valence, several, watertight)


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
    start[corner_vertex] = np.arange(len(corner_vertex))  # any one corner per vertex
    one_fan = np.zeros(vertex_count, dtype=bool)
    returned = valence > WALK_LIMIT  # those are left to the general search
    current = start.copy()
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
    group = corner_vertex.copy()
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
