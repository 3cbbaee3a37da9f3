"""The few sums of products the engine does, in one fixed order (left to right).

The Python engine and the compiled kernels (:mod:`vibroimpact.engine._kernels`) do the same
floating-point operations in the same order, so they agree to the last bit on any machine (why
not BLAS: docs/design-notes.md, "A fixed summation order instead of BLAS"). Every sum is

    acc = a[0] b[0];  acc = acc + a[i] b[i]  for i = 1, 2, ...,

each product rounded on its own (numpy's ufuncs never fuse into FMA, and numba does not
contract without ``fastmath``); ``np.add.accumulate`` is sequential by definition, so these
numpy forms and the kernels' loops give the same bits.
"""

from __future__ import annotations

import numpy as np

__all__ = ["lincomb", "lincomb_rows", "matvec", "sumsq"]


def lincomb(a: np.ndarray, K: np.ndarray) -> np.ndarray:
    """sum_i a[i] K[i] for a (m,) and K (m, dim), left to right: shape (dim,)."""
    return np.add.accumulate(a[:, None] * K, axis=0)[-1]


def lincomb_rows(A: np.ndarray, K: np.ndarray) -> np.ndarray:
    """[lincomb(A[r], K) for each row r] for A (p, m) and K (m, dim): shape (p, dim)."""
    return np.add.accumulate(A[:, :, None] * K[None, :, :], axis=1)[:, -1, :]


def matvec(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """M v for M (p, m) and v (m,), each row summed left to right: shape (p,)."""
    if M.shape[1] == 0:
        return np.zeros(M.shape[0])
    return np.add.accumulate(M * v[None, :], axis=1)[:, -1]


def sumsq(u: np.ndarray) -> float:
    """sum_i u[i]^2, left to right."""
    return float(np.add.accumulate(u * u)[-1])
