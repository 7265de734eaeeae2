"""The vertex stage's float32 matrix products, evaluated in the order llvmpipe evaluates them.

GLSL ``mat4 * vec4`` on llvmpipe is a column-sequential float32 sum without FMA
(docs/llvmpipe.md#vertex-stage-arithmetic): ``((c0*x + c1*y) + c2*z) + c3*w``. NumPy's ``@``
goes through BLAS (FMA, pairwise sums) and matches only ~61 % of components, so it is not used
here.
"""

from __future__ import annotations

import numpy as np


def _columns_f32(matrix, vectors, size: int) -> np.ndarray:
    """Sum of matrix columns scaled by vector components, left to right, float32 throughout."""
    matrix = np.asarray(matrix, dtype=np.float32)
    vectors = np.asarray(vectors, dtype=np.float32)
    if matrix.shape != (size, size):
        raise ValueError(f"matrix must be ({size}, {size}), got {matrix.shape}")
    if vectors.ndim != 2 or vectors.shape[1] != size:
        raise ValueError(f"vectors must be (N, {size}), got {vectors.shape}")
    result = matrix[:, 0] * vectors[:, 0:1]  # (N, size): separate multiply and add, no FMA
    for column in range(1, size):
        result = result + matrix[:, column] * vectors[:, column:column + 1]
    return result


def mat_vec_f32(matrix, vectors) -> np.ndarray:
    """(4,4) math-convention matrix times (N,4) vectors, as GLSL ``M * v`` on llvmpipe."""
    return _columns_f32(matrix, vectors, 4)


def mat3_vec_f32(matrix, vectors) -> np.ndarray:
    """(3,3) matrix times (N,3) vectors, as GLSL ``mat3 * vec3`` on llvmpipe: (N,3) float32."""
    return _columns_f32(matrix, vectors, 3)
