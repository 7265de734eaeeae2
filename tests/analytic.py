"""An independent float64 statement of the model (docs/model.md), written from the text, not from
the GLSL, plus exact per-pixel ray/triangle geometry for flat, Gouraud and Phong checks."""

from __future__ import annotations

import numpy as np


def unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def equation(P, N, *, ka, kd, ks, alpha, ambient, lights, model="phong"):
    """I at view-space points P (M,3) with unit normals N (M,3).

    lights: list of (kind, vector_view, i_d, i_s), vector = position (point) or unit
    direction towards the light (directional). Terms only where their dots are positive.
    model: "phong", (R·V)^alpha; "blinn", (N·H)^alpha with H the unit halfway vector."""
    P, N = np.atleast_2d(P).astype(np.float64), np.atleast_2d(N).astype(np.float64)
    I = np.zeros_like(P) + np.asarray(ka, np.float64) * np.asarray(ambient, np.float64)  # noqa: E741
    V = unit(-P)
    for kind, vector, i_d, i_s in lights:
        L = unit(np.asarray(vector, np.float64) - P) if kind == "point" else \
            np.broadcast_to(unit(vector), P.shape)
        ln = np.sum(L * N, axis=1)
        if model == "phong":
            R = 2 * ln[:, None] * N - L
            rv = np.sum(R * V, axis=1)
        else:  # blinn: the lobe about the halfway vector (none where L = -V)
            halfway = L + V
            length = np.linalg.norm(halfway, axis=1)
            rv = np.sum(halfway * N, axis=1) / np.where(length > 0, length, np.inf)
        diffuse = np.where(ln > 0, ln, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            spec = np.where((ln > 0) & (rv > 0), np.power(np.clip(rv, 1e-300, 1), alpha), 0.0)
        I += np.asarray(kd) * np.asarray(i_d) * diffuse[:, None]
        I += np.asarray(ks) * np.asarray(i_s) * spec[:, None]
    return I


def pixel_rays(size, fov_y_degrees):
    """Unit view-space ray directions through every pixel centre, (H, W, 3), row 0 at the top."""
    w, h = size
    t = np.tan(np.radians(fov_y_degrees) / 2)
    x = ((np.arange(w) + 0.5) / w * 2 - 1) * t * w / h
    y = ((np.arange(h) + 0.5) / h * 2 - 1) * t
    X, Y = np.meshgrid(x, y[::-1])
    return unit(np.stack([X, Y, -np.ones_like(X)], axis=-1))


def ray_barycentrics(rays, tri_view):
    """Hit points and barycentrics of rays from the eye (origin) against a view-space triangle."""
    a, b, c = (np.asarray(v, np.float64) for v in tri_view)
    n = np.cross(b - a, c - a)
    t = np.dot(a, n) / (rays @ n)
    P = rays * t[..., None]
    area = np.dot(n, n)
    l0 = np.cross(c - b, P - b) @ n / area
    l1 = np.cross(a - c, P - c) @ n / area
    return P, np.stack([l0, l1, 1 - l0 - l1], axis=-1)
