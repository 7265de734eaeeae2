"""Primitive assembly: frustum clipping in homogeneous space and the viewport transform.

Mirrors Mesa's draw module as llvmpipe uses it (docs/llvmpipe.md#clipping): all six planes,
no guard band; a triangle is clipped only if a vertex is outside, against only the planes some
vertex is outside of, in Mesa's plane order; every new vertex is interpolated from the endpoint
nearer the plane (so an edge shared by two triangles is cut identically), in float32, and
projected by the clipper's own C code. Unclipped vertices keep the LLVM viewport path's values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# (axis, sign) per plane in Mesa's order (draw_context.c draw_init): the plane distance is
# sign*coord + w, and the outcode bit of plane k is set when that distance is negative
# (draw_llvm.c generate_clipmask tests x > w, x + w < 0, ..., z + w < 0, z > w).
PLANES = ((0, -1), (0, 1), (1, -1), (1, 1), (2, 1), (2, -1))

# The LLVM viewport path computes the multiply-add with lp_build_fmuladd, which LLVM fuses
# into an FMA on FMA-capable CPUs (tests/reference/test_raster_vs_gl.py probes it); the
# clipper's C code (draw_pipe_clip.c interp, built without -mfma) rounds twice. Either only
# decides a vertex that lands within one rounding of a half-subpixel boundary.
VIEWPORT_FMA = True
CLIPPER_FMA = False


@dataclass(frozen=True)
class Primitives:
    """Triangles ready for setup: clipped pieces in primitive order over a shared vertex table."""

    window: np.ndarray  # (V, 3) float32 window x, y, z (unsnapped), y up
    inv_w: np.ndarray  # (V,) float32 1/w_clip, as gl_FragCoord.w
    varyings: np.ndarray  # (V, K) float32 smooth varyings, lerped in clip space for new vertices
    corners: np.ndarray  # (P, 3) int64 vertex-table rows of each piece, original winding
    triangle: np.ndarray  # (P,) int64 index of the source triangle of each piece


def viewport_scale(width: int, height: int) -> np.ndarray:
    """glViewport(0, 0, W, H) with depth range [0, 1]: scale == translate == (W/2, H/2, 1/2)."""
    return np.array([width / 2, height / 2, 0.5], dtype=np.float32)


def project(clip: np.ndarray, width: int, height: int, fused: bool) -> tuple:
    """Clip (N,4) float32 -> window (N,3) float32 and 1/w (N,) float32, as llvmpipe rounds it."""
    scale = viewport_scale(width, height)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        inv_w = np.float32(1.0) / clip[:, 3]  # one IEEE division, then a multiply
        ndc = clip[:, :3] * inv_w[:, None]
        if fused:  # float32*float32 is exact in float64: one rounding, as an FMA
            window = (ndc.astype(np.float64) * scale + scale).astype(np.float32)
        else:
            window = ndc * scale + scale
    return window, inv_w


def plane_distance(clip: np.ndarray, plane: int) -> np.ndarray:
    """Signed distance of (..., 4) float32 clip positions to frustum plane `plane` (>= 0: in)."""
    axis, sign = PLANES[plane]
    coord = clip[..., axis]
    return (coord + clip[..., 3]) if sign > 0 else (clip[..., 3] - coord)


def outcodes(clip: np.ndarray) -> np.ndarray:
    """(N,) uint8 bit k set where the vertex is outside plane k."""
    codes = np.zeros(len(clip), dtype=np.uint8)
    for plane in range(len(PLANES)):
        codes |= (plane_distance(clip, plane) < 0).astype(np.uint8) << plane
    return codes


def assemble(clip, indices, varyings, width: int, height: int) -> Primitives:
    """Cull, clip and project triangles; unclipped ones take the fast path untouched."""
    finite = np.isfinite(clip).all(axis=1)[indices].all(axis=1)  # non-finite: dropped, as GL
    codes = outcodes(clip)[indices]
    outside_one = codes[:, 0] & codes[:, 1] & codes[:, 2]  # all corners beyond one plane
    needs_clip = codes[:, 0] | codes[:, 1] | codes[:, 2]
    fast = np.nonzero(finite & (needs_clip == 0))[0]
    slow = np.nonzero(finite & (needs_clip != 0) & (outside_one == 0))[0]

    window, inv_w = project(clip, width, height, VIEWPORT_FMA)
    corners, triangle = indices[fast], fast
    if slow.size:
        table_clip, table_vary, poly, count = _clip_polygons(
            clip, varyings, indices[slow], needs_clip[slow])
        new_window, new_inv_w = project(table_clip[len(clip):], width, height, CLIPPER_FMA)
        window = np.concatenate([window, new_window])
        inv_w = np.concatenate([inv_w, new_inv_w])
        varyings = table_vary
        fan_corners, fan_poly = _fan(poly, count)
        corners = np.concatenate([corners, fan_corners])
        triangle = np.concatenate([triangle, slow[fan_poly]])
        order = np.argsort(triangle, kind="stable")  # primitive order decides depth ties
        corners, triangle = corners[order], triangle[order]
    # A corner inside every plane can still project to inf/NaN (w = 0 at the origin): drop.
    projected = (np.isfinite(window).all(axis=1) & np.isfinite(inv_w))[corners].all(axis=1)
    if not projected.all():
        corners, triangle = corners[projected], triangle[projected]
    return Primitives(window, inv_w, varyings, corners, triangle)


def _clip_polygons(clip, varyings, triangles, masks):
    """Sutherland-Hodgman over a batch of triangles, one plane at a time, as do_clip_tri.

    Returns the grown vertex table (clip positions, varyings), each polygon's vertex rows
    (T, width) and its vertex count (0 where Mesa discards it: a non-finite plane distance).
    """
    table_clip, table_vary = clip, varyings
    poly = triangles.astype(np.int64)
    count = np.full(len(poly), 3, dtype=np.int64)
    for plane in range(len(PLANES)):
        rows = np.nonzero((((masks >> plane) & 1) == 1) & (count >= 3))[0]
        if rows.size == 0:
            continue
        width = poly.shape[1]
        slot = np.arange(width)
        n = count[rows, None]
        valid = slot < n
        prev = np.where(valid, poly[rows], 0)
        cur = np.take_along_axis(prev, np.where(slot + 1 < n, slot + 1, 0), axis=1)
        dist_prev = plane_distance(table_clip[prev], plane)
        dist_cur = plane_distance(table_clip[cur], plane)
        inside_prev, inside_cur = dist_prev >= 0, dist_cur >= 0
        keep = valid & inside_prev
        cross = valid & (inside_prev != inside_cur)
        r, s = np.nonzero(cross)
        new_clip, new_vary = _cut_edges(table_clip, table_vary, prev[r, s], cur[r, s],
                                        dist_prev[r, s], dist_cur[r, s])
        new_ids = len(table_clip) + np.arange(len(r))
        table_clip = np.concatenate([table_clip, new_clip])
        table_vary = np.concatenate([table_vary, new_vary])

        # Each edge emits [its start vertex if inside] then [the cut point if it crosses].
        emitted = np.full((len(rows), 2 * width), -1, dtype=np.int64)
        emitted[:, 0::2] = np.where(keep, prev, -1)
        odd = np.full((len(rows), width), -1, dtype=np.int64)
        odd[r, s] = new_ids
        emitted[:, 1::2] = odd
        order = np.argsort(emitted < 0, axis=1, kind="stable")  # compact, keeping the order
        emitted = np.take_along_axis(emitted, order, axis=1)
        new_count = (emitted >= 0).sum(axis=1)
        new_count[~np.isfinite(np.where(valid, dist_prev, 0)).all(axis=1)] = 0  # Mesa: discard
        grown = max(width, int(new_count.max()))
        if grown > width:
            poly = np.pad(poly, ((0, 0), (0, grown - width)), constant_values=-1)
        poly[rows] = emitted[:, :grown]
        count[rows] = new_count
    return table_clip, table_vary, poly, count


def _cut_edges(table_clip, table_vary, a, b, dist_a, dist_b):
    """New vertices where edges a->b cross the plane, lerped in float32 from the nearer end."""
    a_outside = dist_a < 0
    # draw_pipe_clip.c: base on the outside end only if it is strictly nearer the plane.
    base_is_a = np.where(a_outside, -dist_a < dist_b, ~(-dist_b < dist_a))
    denom = dist_b - dist_a
    t = np.where(base_is_a, -dist_a / denom, dist_b / denom).astype(np.float32)[:, None]
    base = np.where(base_is_a, a, b)
    other = np.where(base_is_a, b, a)
    new_clip = table_clip[base] + t * (table_clip[other] - table_clip[base])
    new_vary = table_vary[base] + t * (table_vary[other] - table_vary[base])
    return new_clip.astype(np.float32), new_vary.astype(np.float32)


def _fan(poly, count):
    """Fan-triangulate polygons as emit_poly does under the last-vertex convention.

    Triangle i is (v[i-1], v[i], v[0]): a rotation of (v[0], v[i-1], v[i]), so the winding of
    the polygon is kept.
    """
    if poly.shape[1] < 3:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    fan_slot = np.arange(2, poly.shape[1])
    r, i = np.nonzero(fan_slot < count[:, None])
    i = fan_slot[i]
    corners = np.stack([poly[r, i - 1], poly[r, i], poly[r, 0]], axis=1)
    return corners, r
