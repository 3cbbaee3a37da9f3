"""The closest approach's critical points (sweep.summary._roots) are numpy.roots, row by row.

``_roots`` groups the rows of derivative coefficients by their span of nonzero coefficients
and builds the companion matrices in numba (``_kernels.root_spans``, ``_kernels.companions``)
for one stacked ``numpy.linalg.eigvals`` call per group; the claim is numpy.roots' values,
to the bit, in its order, each row padded with NaN.
"""

from __future__ import annotations

import numpy as np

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
