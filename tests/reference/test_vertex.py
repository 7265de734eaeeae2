"""The float32 vertex-stage products: column-sequential order, no FMA, shape checks."""

from __future__ import annotations

import numpy as np
import pytest

from app.reference.vertex import mat3_vec_f32, mat_vec_f32


def _scalar_column_sum(matrix, vector):
    """((c0*x + c1*y) + c2*z) + c3*w with NumPy float32 scalars: one rounding per operation."""
    size = len(vector)
    out = []
    for row in range(size):
        acc = np.float32(matrix[row, 0]) * np.float32(vector[0])
        for col in range(1, size):
            acc = np.float32(acc + np.float32(matrix[row, col]) * np.float32(vector[col]))
        out.append(acc)
    return np.array(out, dtype=np.float32)


@pytest.mark.parametrize("size, func", [(4, mat_vec_f32), (3, mat3_vec_f32)])
def test_matches_scalar_column_order_bit_for_bit(size, func):
    rng = np.random.default_rng(3)
    matrix = rng.normal(size=(size, size)).astype(np.float32)
    vectors = rng.normal(scale=100, size=(50, size)).astype(np.float32)
    result = func(matrix, vectors)
    expected = np.array([_scalar_column_sum(matrix, v) for v in vectors])
    assert result.dtype == np.float32
    assert np.array_equal(result.view(np.int32), expected.view(np.int32))


def test_no_fused_multiply_add():
    # a*a = 1 + 2^-11 + 2^-24 rounds (half to even) to 1 + 2^-11 in float32; adding
    # -(1 + 2^-11) then gives exactly 0. An FMA keeps the 2^-24 and would return 2^-24.
    a = np.float32(1 + 2.0 ** -12)
    matrix = np.zeros((4, 4), np.float32)
    matrix[0, 0], matrix[0, 1] = a, -1.0
    vector = np.array([[a, 1 + 2.0 ** -11, 0, 0]], np.float32)
    assert mat_vec_f32(matrix, vector)[0, 0] == 0.0
    assert (np.float64(a) * np.float64(a) - (1 + 2.0 ** -11)) == 2.0 ** -24  # the fused value


def test_column_vector_convention():
    translate = np.eye(4, dtype=np.float32)
    translate[:3, 3] = (1, 2, 3)  # math convention: translation in the last column
    moved = mat_vec_f32(translate, np.array([[0, 0, 0, 1]], np.float32))
    assert moved.tolist() == [[1, 2, 3, 1]]


@pytest.mark.parametrize("matrix, vectors", [
    (np.eye(3), np.zeros((2, 4))),
    (np.eye(4), np.zeros((2, 3))),
    (np.eye(4), np.zeros(4)),
])
def test_bad_shapes_are_rejected(matrix, vectors):
    with pytest.raises(ValueError):
        mat_vec_f32(matrix, vectors)
