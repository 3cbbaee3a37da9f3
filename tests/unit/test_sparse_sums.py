"""The sums that leave out zero coefficients give the full sums' values (issue 15).

The stages, the error estimate and the dense output sum only the tableau terms of
``tableau.STAGE_TERMS``, ``B_TERMS``, ``ERROR_TERMS`` and ``DENSE_TERMS``, and the delayed
coupling only its nonzero coefficients (``dynamics.delayed_matvec``). Left out are products
0 * K[i], so the value of each sum must be that of the full sum in ``arith``'s order, to the
bit, for any finite K whose sum is not zero (the only difference allowed is the sign of a
zero sum): checked here against the full sums on random data, exactly (tolerance 0). A span
that dropped a nonzero coefficient would differ by that term.
"""

from __future__ import annotations

import numpy as np

from vibroimpact.engine import tableau as tb
from vibroimpact.engine.arith import lincomb, lincomb_rows, matvec
from vibroimpact.engine.dynamics import delayed_matvec


def _samples(rng, dim):
    for _ in range(200):
        yield rng.standard_normal((tb.N_STAGES_EXTENDED, dim)) * 10.0 ** rng.integers(-8, 8)


def test_tableau_terms_keep_every_nonzero_coefficient():
    """Every coefficient left out of a span is an exact zero."""
    for s in range(1, tb.N_STAGES_EXTENDED):
        out = np.setdiff1d(np.arange(s), tb.STAGE_TERMS[s])
        assert np.all(tb.A[s, out] == 0.0)
    assert np.all(tb.B[np.setdiff1d(np.arange(tb.B.size), tb.B_TERMS)] == 0.0)
    left = np.setdiff1d(np.arange(tb.E5.size), tb.ERROR_TERMS)
    assert np.all(tb.E5[left] == 0.0) and np.all(tb.E3[left] == 0.0)
    assert np.all(tb.D[:, np.setdiff1d(np.arange(tb.D.shape[1]), tb.DENSE_TERMS)] == 0.0)
    # DOP853 has zeros to leave out (k2 .. k5 in the later stages), so the spans are shorter
    assert sum(t.size for t in tb.STAGE_TERMS) < sum(range(tb.N_STAGES_EXTENDED))


def test_tableau_sums_equal_the_full_sums():
    """The sums over the spans equal arith's full sums to the bit on random stages."""
    rng = np.random.default_rng(15)
    for dim in (2, 4, 6):
        for K in _samples(rng, dim):
            for s in range(1, tb.N_STAGES_EXTENDED):
                t = tb.STAGE_TERMS[s]
                np.testing.assert_array_equal(
                    lincomb(tb.A[s, t], K[t]), lincomb(tb.A[s, :s], K[:s])
                )
            t = tb.B_TERMS
            np.testing.assert_array_equal(lincomb(tb.B[t], K[t]), lincomb(tb.B, K[: tb.N_STAGES]))
            t = tb.ERROR_TERMS
            for E in (tb.E5, tb.E3):
                np.testing.assert_array_equal(lincomb(E[t], K[t]), lincomb(E, K[: tb.N_STAGES + 1]))
            t = tb.DENSE_TERMS
            np.testing.assert_array_equal(lincomb_rows(tb.D[:, t], K[t]), lincomb_rows(tb.D, K))


def test_delayed_matvec_equals_matvec():
    """delayed_matvec is arith.matvec's value on coupling matrices with zeros, to the bit."""
    rng = np.random.default_rng(7)
    for _ in range(500):
        n = int(rng.integers(1, 5))
        M = rng.standard_normal((n, n)) * (rng.random((n, n)) < 0.5)
        d = rng.standard_normal(n) * 10.0 ** rng.integers(-10, 10)
        full = matvec(M, d)
        np.testing.assert_array_equal(delayed_matvec(M, d), full)
        # a zero row: the sum is a zero (its sign may differ), never anything else
        Z = np.zeros((n, n))
        assert np.all(delayed_matvec(Z, d) == 0.0)
    # the components no nonzero coefficient multiplies are not read: NaN there changes nothing
    M = np.array([[0.0, 0.0], [0.0, -0.1389]])
    np.testing.assert_array_equal(
        delayed_matvec(M, np.array([np.nan, 2.0])), matvec(M, np.array([0.5, 2.0]))
    )
