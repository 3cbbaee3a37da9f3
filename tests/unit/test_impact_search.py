"""The impact search's eigenvalue-free routes against the eigenvalue route (np.roots' LAPACK).

``_kernels._search_route`` decides from Bernstein coefficients that a gap polynomial g of degree
7 has no crossing on [0, 1] (_ROUTE_CLEAR) or no critical point inside (_ROUTE_MONOTONE); the
impact search then skips the companion-matrix eigenvalues, which the Python twin always
computes. The claim is exact: the same crossing (theta to the bit, stop, flag) as with the
eigenvalues. The oracle here is the eigenvalue route itself (``shortcut=False``, the Python
twin's np.roots; ``tests/unit/test_compiled_engine.py`` checks that route against the twin), on
random and adversarial polynomials: near-grazing minima at the subdivision points, double
roots, derivatives with a near-double root at an end, crossings at the ends, tiny and huge
scales, the graded coefficients of real steps.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine import _kernels as K
from vibroimpact.engine.compiled import integrate_compiled

#: P of the kernel's c = P [y0; F] made the identity on F, so the tests choose c directly
_P = np.zeros((8, 8))
for _r in range(1, 8):
    _P[_r, _r] = 1.0


def _search(c, shortcut, grounded=False):
    """first_impact on the one-stop gap polynomial c (ascending): (theta, stop, flag)."""
    y0 = np.zeros(2)
    F = np.zeros((7, 2))
    F[:, 0] = -c[1:]  # c[r] = -side * F[r - 1, 0] with side = 1
    return K.first_impact(
        y0,
        F,
        np.array([0]),
        np.array([c[0]]),  # c[0] = side * (position - x) with x = 0
        np.array([1.0]),
        _P,
        shortcut,
        np.int64(0),
        np.array([grounded]),
    )


def _route(c):
    dc = np.array([(k + 1) * c[k + 1] for k in range(7)])[::-1].copy()
    return K._search_route(np.asarray(c, float), dc, np.empty(40)), dc


def _eig_points(dc):
    """The eigenvalue route's points: [0, the real roots of g' in (0, 1), 1]."""
    pts = np.empty(8)
    pts[0] = 0.0
    n, flag = K._critical_points(dc, pts, np.int64(1))
    assert flag == 0
    return np.concatenate([pts[:n], [1.0]])


def _taylor(k, a):
    """Ascending coefficients of a cos(r x + p) + b to degree 7 (k = (r, p, b))."""
    r, p, b = k
    c = np.array([a * r**i / math.factorial(i) * math.cos(p + i * math.pi / 2) for i in range(8)])
    c[0] += b
    return c


def _from_roots(roots, lead):
    """Ascending coefficients of lead * prod (x - root) (complex pairs give real coefficients)."""
    return np.real(np.polynomial.polynomial.polyfromroots(roots)) * lead


def _integral(dc_asc, c0):
    """Ascending coefficients of c0 + integral of the polynomial dc_asc (degree 6)."""
    return np.concatenate([[c0], [dc_asc[k] / (k + 1) for k in range(7)]])


def _polynomials(seed, n):
    """Random and adversarial degree-7 gaps (ascending coefficients)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        kind = rng.integers(8)
        scale = 10.0 ** rng.uniform(-250, 250) if rng.random() < 0.3 else 10.0 ** rng.uniform(-6, 2)
        if kind == 0:  # random coefficients of mixed magnitudes
            c = rng.normal(size=8) * 10.0 ** rng.uniform(-8, 0, size=8)
        elif kind == 1:  # near-grazing minimum, often at a subdivision point or an end
            x0 = rng.choice([0.0, 0.25, 0.5, 0.75, 1.0]) if rng.random() < 0.6 else rng.random()
            q = _from_roots(rng.normal(size=2) + 1j * rng.uniform(0.5, 2, size=2), 1.0)
            q = np.polynomial.polynomial.polymul(q, _from_roots([x0, x0], 1.0))
            c = np.zeros(8)
            c[: q.size] = q
            c[0] += rng.choice([0.0, 1.0, -1.0]) * 10.0 ** rng.uniform(-18, -10) * abs(c).sum()
        elif kind == 2:  # a double root of g inside or at an end, and other real roots
            x0 = rng.choice([0.0, 1.0, rng.random()])
            others = list(rng.uniform(-3, 4, size=rng.integers(0, 6)))
            c = np.zeros(8)
            p = _from_roots([x0, x0, *others], rng.choice([-1.0, 1.0]))
            c[: p.size] = p
        elif kind == 3:  # g' with a near-double root (complex pair) at or near an end
            x0 = rng.choice([0.0, 1.0, -1e-9, 1.0 + 1e-9, rng.random()])
            y = 10.0 ** rng.uniform(-14, -6)
            rest = list(rng.uniform(-4, 5, size=4))
            dc = _from_roots([x0 + 1j * y, x0 - 1j * y, *rest], rng.choice([-1.0, 1.0]))
            c = _integral(dc, rng.normal() * 10.0 ** rng.uniform(-12, 0))
        elif kind == 4:  # crossings at the ends: g(0) = 0, or g(1) = 0 to rounding
            c = rng.normal(size=8) * 10.0 ** rng.uniform(-6, 0, size=8)
            if rng.random() < 0.5:
                c[0] = 0.0
            else:
                c[0] = -c[1:].sum()
        elif kind == 5:  # the graded coefficients of a step: a cosine near the stop
            r = 10.0 ** rng.uniform(-6, 0.5)
            a = rng.uniform(0.5, 2)
            c = _taylor(
                (r, rng.uniform(0, 2 * np.pi), a + rng.normal() * 10.0 ** rng.uniform(-12, -1)), a
            )
        elif kind == 6:  # g monotone, crossing zero inside
            dc = _from_roots(rng.uniform(1.0 + 1e-6, 3, size=6) * rng.choice([-1, 1], size=6), 1.0)
            c = _integral(dc, 0.0)
            c[0] = -np.polynomial.polynomial.polyval(rng.random(), c)
        else:  # leading coefficients zero (lower degree)
            c = rng.normal(size=8)
            c[rng.integers(2, 8) :] = 0.0
        out.append(np.asarray(c, float) * scale)
    return out


_ADVERSARIAL = [
    # min exactly at the subdivision point 1/2, depth around the rounding
    np.polynomial.polynomial.polymul([0.25, -1.0, 1.0], [1.0, 0.3, 0.2, 0.1, 0.05, 0.01])
    + np.array([e, 0, 0, 0, 0, 0, 0, 0])
    for e in (0.0, 1e-17, 3e-17, -1e-17, 1e-16)
] + [
    np.array([0.0, -1.0, 0.5, 0.1, 0.0, 0.0, 0.0, 0.0]),  # a crossing at theta = 0
    np.array([0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),  # touching at 0, leaving
    np.array([1.0, -2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),  # (1 - x)^2: grazing at 1
    np.array([1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),  # 1 - x: zero at 1
    np.array([1e-300, 1e-300, 0, 0, 0, 0, 0, 1e-310]),  # subnormal coefficients
    np.array([1e300, -1.5e300, 1e299, 0, 0, 0, 0, 1e290]),  # huge ones
    np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2e307]),  # g' overflows (R_NONFINITE)
    np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-320]),  # ratio of g' coefficients overflows
]


@pytest.mark.parametrize("grounded", [False, True])
def test_the_routes_without_eigenvalues_find_what_the_eigenvalues_find(grounded):
    """Same theta (to the bit), stop and flag as the eigenvalue route, on 6000 gaps.

    Exact equality is the claim (no tolerance): the shortcut must not move a crossing by a bit.
    The cases are chosen where a bound too weak or a margin too small would show: minima of
    depth 1e-18..1e-10 relative at the points of the de Casteljau subdivision, double roots,
    near-double roots of g' at the ends (which the eigenvalue route keeps or drops by
    |imag| < 1e-10, 0 < real < 1), crossings at the ends, scales 1e-250..1e250.
    """
    decided = np.zeros(3, int)
    for c in _ADVERSARIAL + _polynomials(7 + grounded, 3000):
        route, dc = _route(c)
        decided[route] += 1
        fast = _search(c, True, grounded)
        ref = _search(c, False, grounded)
        assert fast[2] == ref[2], c
        assert fast[1] == ref[1], c
        assert np.array_equal(np.float64(fast[0]), np.float64(ref[0])), c
    assert decided.min() > 200  # every route taken often enough for the check to mean something


def test_the_eigenvalue_free_routes_give_the_eigenvalue_routes_points():
    """Where the shortcut decides, the eigenvalue route's points say the same (exact checks).

    _ROUTE_MONOTONE: np.roots (the kernel's LAPACK call) finds no critical point in (0, 1), so
    both routes bracket with [0, 1]. _ROUTE_CLEAR: polyval is >= 0 at every point the
    eigenvalue route evaluates. This checks the decisions themselves, not only the crossing they
    lead to (a wrong decision can give the same crossing by chance).
    """
    for c in _ADVERSARIAL + _polynomials(11, 4000):
        route, dc = _route(c)
        if route == 0 or K._eig_nonfinite(dc):
            continue
        pts = _eig_points(dc)
        if route == 2:
            assert pts.size == 2, (c, pts)
        else:
            assert all(K.polyval(x, c) >= 0.0 for x in pts[1:]), (c, pts)


def test_the_halves_are_the_bernstein_coefficients_of_g_on_each_half():
    """de Casteljau's halves evaluate to g on [0, 1/2] and [1/2, 1] (to 1e-14 relative).

    The Bernstein sums are evaluated directly (sum b_i C(7, i) t^i (1 - t)^(7 - i)) and compared
    with numpy's polyval at (t / 2) and (1 + t) / 2: an independent evaluation of the same
    polynomial; 1e-14 is some 50 roundings of terms of size sum |c_k| <= 8.
    """
    rng = np.random.default_rng(3)
    for _ in range(50):
        c = rng.normal(size=8)
        b = K._BERN7 @ c
        left, right = np.empty(8), np.empty(8)
        K._halves(b, left, right)
        for t in np.linspace(0, 1, 9):
            basis = np.array([math.comb(7, i) * t**i * (1 - t) ** (7 - i) for i in range(8)])
            assert basis @ b == pytest.approx(np.polynomial.polynomial.polyval(t, c), abs=1e-14)
            for half, x in ((left, t / 2), (right, (1 + t) / 2)):
                g = np.polynomial.polynomial.polyval(x, c)
                assert basis @ half == pytest.approx(g, abs=1e-14)


CASES = [("paper-1dof", -0.01, 150.0), ("paper-2dof", -0.05, 200.0)]


@pytest.mark.parametrize("name, q, t_end", CASES)
@pytest.mark.parametrize("rtol", [1e-6, 1e-7, 1e-8, 1e-11])
def test_the_paper_runs_are_the_eigenvalue_routes_runs(name, q, t_end, rtol):
    """The paper cases at the tolerances where long steps near the stop took the eigenvalues.

    With and without the shortcut: the same steps, impacts and counters, to the bit (the
    compiled engine with ``_shortcut=False`` computes the eigenvalues on every step, as the
    Python twin does).
    """
    system = vi.preset(name, q=q).system()
    n = system.n_dof
    opts = dataclasses.replace(vi.SolverOptions(), rtol=rtol, atol=1e-3 * rtol)
    args = dict(x0=np.zeros(n), v0=np.zeros(n), y_hist=np.zeros(2 * n), options=opts)
    a = integrate_compiled(system, t_end, **args)
    b = integrate_compiled(system, t_end, _shortcut=False, **args)
    assert a.impacts.t.size > 10
    assert (a.status, a.n_steps, a.t_end, a.events) == (b.status, b.n_steps, b.t_end, b.events)
    assert (a.info["n_rejected"], a.info["n_fev"]) == (b.info["n_rejected"], b.info["n_fev"])
    for field in ("t0", "h", "y0", "F"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    for field in ("t", "dof", "stop", "v_minus", "v_plus"):
        np.testing.assert_array_equal(getattr(a.impacts, field), getattr(b.impacts, field))


def test_the_overflow_test_is_the_eigenvalue_routes():
    """_eig_nonfinite(p) is True exactly where _eig_companion(p) fails with R_NONFINITE.

    Coefficient vectors around the shortcut's threshold (ratios 1e300 and past DBL_MAX),
    with infinities, NaN, zeros at either end and subnormals; the oracle is the eigenvalue
    route's own test (the flag it returns).
    """
    rng = np.random.default_rng(5)
    values = [0.0, 1.0, -2.5, 1e-320, 5e-324, 1e-8, 1e8, 1e290, 1e300, 1.7e308, np.inf, np.nan]
    for _ in range(3000):
        p = rng.choice(values, size=7) * rng.choice([1.0, -1.0, 1.0 + 1e-15], size=7)
        expected = K._eig_companion(p)[2] == K.R_NONFINITE
        assert bool(K._eig_nonfinite(p)) == expected, p
