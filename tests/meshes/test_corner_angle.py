"""The corner angle of the angle-weighted normals (app/meshes/normals.py corner_angle, and its
compiled twin in app/native/prep.c): atan2(y, x) for y >= 0 from Cephes' arctangent.

Why 2 ulp: the rational approximation is good to about 1 ulp of atan on its range, and the
range reduction and the final addition of pi/2 or pi each round once more; np.arctan2 (the
C library's) is itself within an ulp of the exact value. Differences of two doubles in one
binade are whole multiples of the spacing, so "at most 2" is what the code may reach and a
third ulp would be a defect. The inputs are fixed (seeded), so the measured maximum cannot
drift from run to run.
"""

from __future__ import annotations

import numpy as np
import pytest

import app.native.kernels as kernels
from app.meshes import normals as normals_module
from app.meshes.normals import corner_angle
from tests.meshes.test_native import native  # noqa: F401  (the fixture)

ULPS = 2


def _ulps(got: np.ndarray, want: np.ndarray) -> np.ndarray:
    return np.abs(got - want) / np.spacing(np.abs(want))


def _wide_range(count: int, seed: int):
    """y >= 0 and x of either sign over 16 decades each, independently."""
    rng = np.random.default_rng(seed)
    y = np.abs(rng.standard_normal(count)) * 10.0 ** rng.uniform(-8, 8, count)
    x = rng.standard_normal(count) * 10.0 ** rng.uniform(-8, 8, count)
    return y, x


def _near_the_splits(count: int, seed: int):
    """|x| / y and y / |x| near 1 (where the reduction switches between atan(t) and
    pi/2 - atan(t)) and near 0.66 (where atan(t) switches to atan((t - 1) / (1 + t)))."""
    rng = np.random.default_rng(seed)
    y = rng.uniform(0.5, 2.0, count)
    ratio = np.concatenate([rng.uniform(0.999, 1.001, count // 4),
                            rng.uniform(0.659, 0.661, count // 4),
                            1 / rng.uniform(0.659, 0.661, count // 4),
                            np.nextafter(0.66, np.array([0.0, 1.0]).repeat(count // 8))])
    sign = rng.choice([-1.0, 1.0], len(ratio))
    return y[:len(ratio)], sign * ratio * y[:len(ratio)]


@pytest.mark.parametrize("inputs", [_wide_range(1_000_000, 1), _near_the_splits(400_000, 2)],
                         ids=["wide range", "near the splits"])
def test_within_two_ulp_of_arctan2(inputs):
    y, x = inputs
    errors = _ulps(corner_angle(y, x), np.arctan2(y, x))
    assert errors.max() <= ULPS
    # most angles are arctan2's to the last bit (measured: 94 % of the wide range, 79 % near
    # the splits); a coarser approximation within 2 ulp would show here first
    assert (errors == 0).mean() > 0.75


@pytest.mark.parametrize("y, x", [
    (0.0, 0.0), (0.0, -0.0), (0.0, 1.0), (0.0, -1.0), (0.0, 5e-324), (0.0, -5e-324),
    (1.0, 0.0), (1.0, -0.0), (1.0, 1.0), (1.0, -1.0), (1e-300, 1.0), (1e-300, -1.0),
    (1.0, 1e-300), (1.0, -1e-300), (1e300, 1.0), (1.0, 1e300), (1.0, -1e300),
    (np.sqrt(3.0), 1.0), (1.0, np.sqrt(3.0)), (0.66, 1.0), (1.0, 0.66)])
def test_exact_where_the_answer_is_a_reduction_s_end(y, x):
    """Zeros of either sign, the axes, the diagonals, tiny and huge ratios: the same double
    as np.arctan2 (the signs of zero included: atan2(0, -0.0) is pi)."""
    got = float(corner_angle(np.array([y]), np.array([x]))[0])
    assert abs(got - np.arctan2(y, x)) <= ULPS * np.spacing(np.arctan2(y, x))
    if y == 0.0 or x == 0.0 or abs(x) == y:
        assert got == np.arctan2(y, x)


def _lone_triangles(angles: np.ndarray, scale: np.ndarray):
    """Triangles sharing no vertex (their positions overlap: nothing welds them here), corner
    0 of each with the given angle between edges of lengths 1 and `scale`: each vertex
    belongs to one corner, so a vertex's total weight is that corner's angle."""
    count = len(angles)
    positions = np.zeros((3 * count, 3))
    positions[1::3, 0] = 1.0
    positions[2::3, 0] = scale * np.cos(angles)
    positions[2::3, 1] = scale * np.sin(angles)
    return positions, np.arange(3 * count, dtype=np.int32).reshape(-1, 3)


def test_the_compiled_pass_computes_the_same_angles(native, monkeypatch):  # noqa: F811
    """Every corner's angle from the compiled normals' pass is the NumPy code's, bit for bit,
    over angles from 1e-7 rad to pi - 1e-7 and edges 1e-4 to 1e4 times as long as each other,
    and the angles are the triangles' own (to the rounding of their vertices)."""
    rng = np.random.default_rng(3)
    angles = np.concatenate([rng.uniform(1e-7, np.pi - 1e-7, 60_000),
                             np.pi / 4 + rng.uniform(-1e-6, 1e-6, 5_000),
                             3 * np.pi / 4 + rng.uniform(-1e-6, 1e-6, 5_000),
                             np.arctan(0.66) + rng.uniform(-1e-6, 1e-6, 5_000),
                             np.pi / 2 + rng.uniform(-1e-6, 1e-6, 5_000)])
    scale = 10.0 ** rng.uniform(-4, 4, len(angles))
    positions, faces = _lone_triangles(angles, scale)
    _, _, compiled_total, _ = native.vertex_sums(positions, faces, "angle")
    monkeypatch.setattr(kernels, "MIN_FACES", 1 << 62)  # normals.vertex_sums on NumPy
    _, _, numpy_total = normals_module.vertex_sums(positions, faces, "angle")
    np.testing.assert_array_equal(compiled_total, numpy_total)
    # the rounding of cos and sin moves the angle by a few ulps of 1 over the edge's length
    assert np.abs(compiled_total[0::3] - angles).max() < 1e-12
    assert np.all(np.abs(compiled_total.reshape(-1, 3).sum(axis=1) - np.pi) < 1e-12)
