"""The closest approach's critical points (sweep.summary._roots) are numpy.roots, row by row.

``_roots`` groups the rows of derivative coefficients by their span of nonzero coefficients
and builds the companion matrices in numba (``_kernels.root_spans``, ``_kernels.companions``)
for one stacked ``numpy.linalg.eigvals`` call per group; the claim is numpy.roots' values,
to the bit, in its order, each row padded with NaN.
"""

from __future__ import annotations

import numpy as np
import pytest

from vibroimpact.sweep import summary


def test_roots_are_numpy_roots_of_each_row():
    """3000 random stacks of up to 6 rows of 7 ascending coefficients (scales 1e-10 .. 1e3),
    with zeros anywhere (leading, trailing, inside, whole rows): each row's roots equal
    ``np.roots`` of its descending coefficients exactly (the same LAPACK routine on the same
    matrix), NaN after them."""
    rng = np.random.default_rng(5)
    for _ in range(3000):
        n = int(rng.integers(1, 7))
        dc = rng.normal(size=(n, 7)) * 10.0 ** rng.uniform(-10, 3, size=(n, 1))
        dc[rng.random(size=dc.shape) < rng.uniform(0.0, 0.7)] = 0.0
        out = summary._roots(dc)
        assert out.shape == (n, 6)
        for r in range(n):
            nz = np.nonzero(dc[r])[0]
            want = np.roots(dc[r, : nz[-1] + 1][::-1]) if nz.size else np.empty(0)
            got = out[r, : want.size]
            assert np.array_equal(np.asarray(want, dtype=complex).view(float), got.view(float))
            assert np.all(np.isnan(out[r, want.size :]))


def _bits(a):
    """The float64 words of a complex array (NaN compared as NaN)."""
    return np.ascontiguousarray(a).view(float)


def test_fill_roots_is_roots_of_the_selected_rows():
    """``_fill_roots(k, crit, dc, todo)`` (the companion matrices built in numba when the rows
    share one span, one ``_eigvals`` call, the roots written by ``put_roots``) against
    ``crit[todo] = _roots(dc[todo])`` on 3000 random stacks of up to 8 rows (scales 1e-10 ..
    1e3; zeros anywhere, so spans differ, rows vanish or have one coefficient; random
    masks): the two arrays are equal word for word, NaN where no root was written."""
    from vibroimpact.sweep import _kernels as k

    rng = np.random.default_rng(11)
    spans_shared = 0
    for _ in range(3000):
        n = int(rng.integers(1, 9))
        dc = rng.normal(size=(n, 7)) * 10.0 ** rng.uniform(-10, 3, size=(n, 1))
        if rng.random() < 0.5:  # zeros in some rows only: the spans differ
            dc[rng.random(size=dc.shape) < rng.uniform(0.0, 0.5)] = 0.0
        elif rng.random() < 0.5:  # the same zero columns in every row: one shared span
            dc[:, rng.random(size=7) < 0.3] = 0.0
        todo = rng.random(n) < 0.6
        got = np.full((n, 6), np.nan + 0j)
        want = got.copy()
        summary._fill_roots(k, got, dc, todo)
        if todo.any():
            want[todo] = summary._roots(dc[todo])
        assert np.array_equal(_bits(got), _bits(want), equal_nan=True)
        spans_shared += k.companion_stack(dc, todo)[4] == 1
    assert spans_shared > 1000  # the fast path is the one tested, mostly


def test_fill_roots_raises_numpy_error_on_a_matrix_that_is_not_finite():
    """A coefficient that is NaN or infinite, or a leading one so small that the companion
    matrix overflows: numpy.linalg.eigvals refuses the matrix (LinAlgError), and so does
    ``_fill_roots`` (companion_stack hands such rows to ``_roots``)."""
    from vibroimpact.sweep import _kernels as k

    base = np.array([[1.0, -2.0, 0.5, 3.0, -1.0, 0.25, 2.0]] * 2)
    for r, c, x in ((0, 3, np.nan), (1, 0, np.inf), (1, 6, 1e-320)):
        dc = base.copy()
        dc[r, c] = x
        crit = np.full((2, 6), np.nan + 0j)
        with pytest.raises(np.linalg.LinAlgError):
            summary._roots(dc)
        with pytest.raises(np.linalg.LinAlgError):
            summary._fill_roots(k, crit, dc, np.array([True, True]))


def test_eigvals_is_numpy_eigvals():
    """``summary._eigvals`` (numpy's LAPACK call without its checks) against
    ``numpy.linalg.eigvals`` on 2000 random stacks of companion-like and dense matrices, with
    real and complex eigenvalues: equal word for word, as complex."""
    rng = np.random.default_rng(12)
    for _ in range(2000):
        n = int(rng.integers(1, 7))
        m = int(rng.integers(1, 5))
        A = rng.normal(size=(m, n, n)) * 10.0 ** rng.uniform(-5, 5)
        if rng.random() < 0.5:  # companion matrices, as numpy.roots builds them
            A[:, 1:, :] = 0.0
            A[:, np.arange(1, n), np.arange(n - 1)] = 1.0
        want = np.asarray(np.linalg.eigvals(A), dtype=complex)
        assert np.array_equal(_bits(summary._eigvals(A)), _bits(want))
