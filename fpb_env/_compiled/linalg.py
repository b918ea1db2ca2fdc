"""Small dense products as compiled loops.

Histories here are long and thin (n_steps x 2 n_dof with n_dof ~ 10): multithreaded BLAS starts
threads for them and, on a loaded machine, costs milliseconds per call; a plain loop does not.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _mul(A, B, out):
    n, k = A.shape
    m = B.shape[1]
    for i in range(n):
        for j in range(m):
            s = 0.0
            for p in range(k):
                s += A[i, p] * B[p, j]
            out[i, j] = s


def mul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` for 2-D float arrays, single-threaded."""
    A = np.ascontiguousarray(A, dtype=float)
    B = np.ascontiguousarray(B, dtype=float)
    if A.ndim != 2 or B.ndim != 2 or A.shape[1] != B.shape[0]:
        raise ValueError(f"shapes {A.shape} and {B.shape} do not multiply")
    out = np.empty((A.shape[0], B.shape[1]))
    _mul(A, B, out)
    return out
