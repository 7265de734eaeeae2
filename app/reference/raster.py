"""The reference rasteriser: clip, snap, cover, depth-test and interpolate, as llvmpipe does.

A RasterTarget holds a 24-bit depth buffer and a face-id buffer in GL orientation (row 0 at
the bottom). ``draw`` resolves visibility first (coverage and depth only, over all candidate
pixels) and interpolates varyings only for the fragments that won, so the cost of
interpolation grows with the image, not with overdraw.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from app.depth import DEPTH_MAX, quantize_depth
from app.layout import PROVOKING_CORNER
from app.reference.clip import Primitives, assemble
from app.reference.coverage import Setup, covered_pixels, triangle_setup

_NO_FRAGMENT = np.iinfo(np.int64).max
CHUNK_FRAGMENTS = 1 << 17  # winning fragments interpolated per batch: bounded temporaries


@dataclass(frozen=True)
class Fragments:
    """The fragments of one draw that are visible after it, in pixel order (row-major, y up)."""

    x: np.ndarray  # (M,) int64 pixel column
    y: np.ndarray  # (M,) int64 pixel row, 0 = bottom
    face: np.ndarray  # (M,) int32 face_offset + triangle index
    z: np.ndarray  # (M,) float64 window depth, unquantised
    inv_w: np.ndarray  # (M,) float64 interpolated 1/w_clip (gl_FragCoord.w)
    front_facing: np.ndarray  # (M,) bool, from the snapped signed area
    smooth: dict[str, np.ndarray] = field(default_factory=dict)  # (M, k) float64
    flat: dict[str, np.ndarray] = field(default_factory=dict)  # (M, k) float32

    def __len__(self) -> int:
        return len(self.x)


class RasterTarget:
    """Depth (24-bit values, cleared to 1.0) and face-id (-1) buffers, row 0 at the bottom."""

    def __init__(self, width: int, height: int):
        if int(width) <= 0 or int(height) <= 0:
            raise ValueError(f"target size must be positive, got {width}x{height}")
        self.width, self.height = int(width), int(height)
        self.depth = np.ones((self.height, self.width), dtype=np.float64)
        self.face = np.full((self.height, self.width), -1, dtype=np.int32)

    def clear(self) -> None:
        self.depth.fill(1.0)
        self.face.fill(-1)

    def draw(self, clip, indices, *, smooth=None, flat=None, face_offset: int = 0,
             cull: str | None = None) -> Fragments:
        """Rasterise triangles given gl_Position per vertex; returns this draw's winners."""
        clip, indices, smooth, flat = _checked_inputs(clip, indices, smooth or {}, flat or {})
        names = list(smooth)
        widths = [smooth[n].shape[1] for n in names]
        varyings = (np.hstack([smooth[n] for n in names]) if names
                    else np.zeros((len(clip), 0), dtype=np.float32))
        prims = assemble(clip, indices, varyings, self.width, self.height)
        setup = triangle_setup(prims.window, prims.corners, self.width, self.height, cull)
        geometry = _interpolation_geometry(prims, setup)
        depth_plane = _depth_planes(prims, setup, geometry)

        row, pixel, depth_q = self._resolve(setup, depth_plane)
        self.depth.flat[pixel] = depth_q / DEPTH_MAX
        triangle = prims.triangle[setup.piece[row]]
        face = (face_offset + triangle).astype(np.int32)
        self.face.flat[pixel] = face

        y, x = np.divmod(pixel, self.width)
        z, inv_w, values = _interpolate(prims, setup, geometry, depth_plane, row, x, y)
        smooth_out, start = {}, 0
        for name, k in zip(names, widths, strict=True):
            smooth_out[name] = values[:, start:start + k]
            start += k
        provoking = indices[triangle, PROVOKING_CORNER]
        flat_out = {name: value[provoking] for name, value in flat.items()}
        return Fragments(x, y, face, z, inv_w, setup.front[row], smooth_out, flat_out)

    def _resolve(self, setup: Setup, depth_plane: np.ndarray):
        """Per pixel, the minimum (quantised depth, piece) among fragments passing `<`."""
        stored = quantize_depth(self.depth.ravel())  # the steps stored before this draw
        best = np.full(self.width * self.height, _NO_FRAGMENT, dtype=np.int64)
        pieces = max(len(setup.piece), 1)
        for row, x, y in covered_pixels(setup):
            pixel = y * self.width + x
            depth_q = quantize_depth(_eval_plane(depth_plane[row], x, y))
            passed = depth_q < stored[pixel]
            # One int64 key orders by depth, then by primitive order (GL_LESS: first wins ties).
            np.minimum.at(best, pixel[passed], depth_q[passed] * pieces + row[passed])
        pixel = np.nonzero(best != _NO_FRAGMENT)[0]
        depth_q, row = np.divmod(best[pixel], pieces)
        return row, pixel, depth_q


def _checked_inputs(clip, indices, smooth, flat):
    clip = np.asarray(clip, dtype=np.float32)
    if clip.ndim != 2 or clip.shape[1] != 4:
        raise ValueError(f"clip must be (N, 4) gl_Position values, got shape {clip.shape}")
    indices = np.asarray(indices)
    if indices.size == 0:
        indices = indices.reshape(0, 3)
    if indices.ndim != 2 or indices.shape[1] != 3 or not np.issubdtype(indices.dtype, np.integer):
        raise ValueError(f"indices must be (F, 3) integers, got {indices.dtype} {indices.shape}")
    indices = indices.astype(np.int64)
    if indices.size and (indices.min() < 0 or indices.max() >= len(clip)):
        raise ValueError(f"indices must lie in [0, {len(clip)}), got "
                         f"[{indices.min()}, {indices.max()}]")

    def per_vertex(kind, arrays):
        out = {}
        for name, value in arrays.items():
            value = np.asarray(value, dtype=np.float32)
            value = value.reshape(len(value), -1) if value.ndim == 1 else value
            if value.ndim != 2 or len(value) != len(clip):
                raise ValueError(f"{kind} varying {name!r} must be (N={len(clip)}, k), "
                                 f"got {value.shape}")
            out[name] = value
        return out

    return clip, indices, per_vertex("smooth", smooth), per_vertex("flat", flat)


def _interpolation_geometry(prims: Primitives, setup: Setup) -> np.ndarray:
    """(S, 3, 2) float64 window x, y per piece corner: unsnapped, as llvmpipe's plane setup."""
    return prims.window[prims.corners[setup.piece], :2].astype(np.float64)


def _edges(corner_xy: np.ndarray):
    """Edge vectors corner0->1, corner0->2 and the signed double area, float64."""
    edge1 = corner_xy[:, 1] - corner_xy[:, 0]
    edge2 = corner_xy[:, 2] - corner_xy[:, 0]
    return edge1, edge2, edge1[:, 0] * edge2[:, 1] - edge1[:, 1] * edge2[:, 0]


def _depth_planes(prims: Primitives, setup: Setup, geometry: np.ndarray) -> np.ndarray:
    """(S, 5) float64 [z0, dz/dx, dz/dy, x0, y0]: window z is affine in window x, y."""
    z = prims.window[prims.corners[setup.piece], 2].astype(np.float64)
    edge1, edge2, area = _edges(geometry)
    dz1, dz2 = z[:, 1] - z[:, 0], z[:, 2] - z[:, 0]
    dzdx = (dz1 * edge2[:, 1] - dz2 * edge1[:, 1]) / area
    dzdy = (edge1[:, 0] * dz2 - edge2[:, 0] * dz1) / area
    return np.stack([z[:, 0], dzdx, dzdy, geometry[:, 0, 0], geometry[:, 0, 1]], axis=1)


def _eval_plane(plane: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Plane value at pixel centres (x + 0.5, y + 0.5); the same arithmetic in every pass."""
    dx, dy = x + 0.5 - plane[:, 3], y + 0.5 - plane[:, 4]
    return plane[:, 0] + plane[:, 1] * dx + plane[:, 2] * dy


def _interpolate(prims, setup, geometry, depth_plane, row, x, y):
    """Window z, 1/w and perspective-correct varyings of the winning fragments, in batches."""
    z = np.empty(len(row))
    inv_w = np.empty(len(row))
    values = np.empty((len(row), prims.varyings.shape[1]))
    for start in range(0, len(row), CHUNK_FRAGMENTS):
        part = slice(start, start + CHUNK_FRAGMENTS)
        r, px, py = row[part], x[part], y[part]
        z[part] = _eval_plane(depth_plane[r], px, py)
        weights, inv_w[part] = _perspective_weights(prims, setup, geometry, r, px, py)
        corner_values = prims.varyings[prims.corners[setup.piece[r]]].astype(np.float64)
        values[part] = np.einsum("mc,mck->mk", weights, corner_values)
    return z, inv_w, values


def _perspective_weights(prims, setup, geometry, row, x, y):
    """Per-fragment corner weights l_k/w_k / sum(l_j/w_j) and the interpolated 1/w."""
    corner_xy = geometry[row]  # (M, 3, 2)
    edge1, edge2, area = _edges(corner_xy)
    px = x + 0.5 - corner_xy[:, 0, 0]
    py = y + 0.5 - corner_xy[:, 0, 1]
    l1 = (px * edge2[:, 1] - py * edge2[:, 0]) / area
    l2 = (edge1[:, 0] * py - edge1[:, 1] * px) / area
    bary = np.stack([1.0 - l1 - l2, l1, l2], axis=1)  # window-space (affine) barycentrics
    corner_inv_w = prims.inv_w[prims.corners[setup.piece[row]]].astype(np.float64)
    weighted = bary * corner_inv_w
    inv_w = weighted.sum(axis=1)
    return weighted / inv_w[:, None], inv_w
