"""The sweep's closest approach computes the roots of few steps: its bounds and its search.

:func:`vibroimpact.sweep.summary.closeness` skips the eigenvalues of a step when a rigorous
lower bound of every minimum analysis.grazing can compute on it (``_kernels.gap_plan``) shows
that the step cannot hold a smaller one than the best found. The claims checked here, each
against an independent computation:

* the bound is below every minimum of the step as analysis.grazing computes it (numpy's
  ``roots`` of the derivative, its tests of each root, ``polyval``), on the steps of runs of
  every kind and on random polynomials built to be hard (double minima, minima at the ends,
  large cancelling coefficients), and within ``64 u sum|g|`` of the step's smallest minimum on
  the runs (u the unit roundoff; the bound's own widening is ~33 u sum|g|): a bound too low
  skips nothing, one too high gives a wrong answer;
* the search with the bounds gives the closest approach and the near-grazing verdict of the
  search over every step's roots, to the bit, on sweeps through period-1, period-n, chatter,
  contact and the loop, also when its first guess of the best step is wrong;
* it computes the roots of one or two steps of a settled period-1 window (of 32 with a
  minimum) and falls back to every step where the search by lower bounds would not find the
  smallest minimum.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS, summary
from vibroimpact.sweep import _kernels as k

U = 2.0**-53


def _run(name, periods, x0=None, **params):
    model = vi.preset(name, **params)
    period = model.system().period
    traj = vi.simulate(model, periods * period, x0=x0, options=DEFAULT_OPTIONS)
    return traj, (periods - 32) * period


RUNS = {
    "1dof omega 0.6": lambda: _run("paper-1dof", 120, omega_ratio=0.6),
    "1dof omega 0.9": lambda: _run("paper-1dof", 120, omega_ratio=0.9),
    "1dof omega 1.1": lambda: _run("paper-1dof", 120, omega_ratio=1.1),
    "1dof omega 1.3": lambda: _run("paper-1dof", 120, omega_ratio=1.3),
    "1dof loop": lambda: _run("paper-1dof", 100, q=-0.03),
    "1dof chatter": lambda: _run("paper-1dof", 80, x0=[-0.002], s=-0.0015),
    "1dof s -0.001": lambda: _run("paper-1dof", 80, x0=[-0.002], s=-0.001),
    "1dof rest": lambda: _run("paper-1dof", 60, x0=[-0.002], s=-0.002),
    "2dof 0.7": lambda: _run("paper-2dof", 80, omega=0.7),
    "2dof 0.9": lambda: _run("paper-2dof", 80, omega=0.9),
}


@pytest.fixture(scope="module", params=sorted(RUNS))
def run(request):
    return RUNS[request.param]()


def _grazing_minima(c):
    """analysis.grazing's minima of the gap polynomial c (ascending): numpy throughout."""
    P = np.polynomial.polynomial
    dc = P.polyder(c)
    nz = np.nonzero(dc)[0]
    if nz.size == 0:
        return []
    ddc = P.polyder(dc)
    crit = np.roots(dc[: nz[-1] + 1][::-1])
    real = (np.abs(crit.imag) < 1e-10) & (crit.real >= -1e-12) & (crit.real < 1.0)
    out = []
    for th in np.clip(crit.real[real], 0.0, 1.0):
        gm = float(P.polyval(th, c))
        if gm >= 0.0 and float(P.polyval(th, ddc)) > 0.0:
            out.append(gm)
    return out


def _bounds(g):
    """gap_plan's bounds of the rows of g, and which rows are concave (no bound needed)."""
    _, _, concave = k.gap_derivatives(g, summary._BERNSTEIN_5)
    n = g.shape[0]
    _, bound = k.gap_plan(g, concave, np.zeros(n), np.ones(n), 0.0, 0.0, summary._BERNSTEIN_7)
    return bound, concave


def test_the_bound_is_below_every_minimum_and_tight_on_the_runs(run):
    """On every candidate step of the run (the whole run: transients, impacts, contact), each
    minimum numpy's search finds is >= the step's bound, and the smallest is within
    64 u sum|g| of it (measured 35-41 u sum|g| on these runs: the bound's widening for the
    rounding of the Taylor shift, of Horner's value at the root and of its own sums)."""
    traj, _ = run
    checked = 0
    for st in traj.stops:
        _, g, _ = summary._candidates(traj, st, traj.t_start)
        if g.shape[0] == 0:
            continue
        bound, concave = _bounds(g)
        for r in range(g.shape[0]):
            minima = _grazing_minima(g[r])
            if concave[r]:
                assert minima == []  # the concavity test needs no bound
                continue
            if minima:
                assert min(minima) >= bound[r]
                assert min(minima) - bound[r] <= 64 * U * np.sum(np.abs(g[r]))
                checked += 1
    if vi.analysis.closest_approach(traj) is not None:
        assert checked > 0  # not vacuous: a run with a closest approach has steps with minima


def _hard_polynomials(rng, n):
    """Random gap polynomials (ascending, degree 7) of the shapes that strain a bound."""
    P = np.polynomial.polynomial
    out = []
    for i in range(n):
        kind = i % 4
        if kind == 0:  # a bowl of random depth and width, a small random perturbation
            a = rng.uniform(0.02, 0.98)
            c = P.polymul([a * a, -2 * a, 1.0], [rng.uniform(0.1, 2.0)])
            c = np.concatenate([c, np.zeros(5)]) * 10.0 ** rng.uniform(-6, 0)
            c = c + rng.normal(size=8) * 10.0 ** rng.uniform(-12, -2) * np.abs(c).max()
            c[0] += rng.uniform(0, 1) * 10.0 ** rng.uniform(-8, -3)
        elif kind == 1:  # two minima of nearly equal depth
            a, b = np.sort(rng.uniform(0.0, 1.0, size=2))
            c = P.polymul(P.polymul([-a, 1.0], [-a, 1.0]), P.polymul([-b, 1.0], [-b, 1.0]))
            c = np.concatenate([c, np.zeros(3)]) + rng.normal(size=8) * 1e-9
        elif kind == 2:  # large coefficients that cancel (a small gap from big terms)
            c = rng.normal(size=8) * 10.0 ** rng.uniform(0, 4)
            c[0] -= P.polyval(rng.uniform(0, 1), c) - rng.uniform(0, 1e-3)
        else:  # any degree-7 polynomial, its minimum at an end or inside
            c = rng.normal(size=8)
        out.append(np.asarray(c, dtype=float))
    return np.array(out)


def test_the_bound_is_below_every_minimum_of_hard_polynomials():
    """4000 random polynomials: bowls with perturbations, two nearly equal minima, large
    cancelling coefficients, arbitrary shapes; every minimum numpy's search finds is >= the
    bound (no tolerance: the bound must hold for every floating-point value the search can
    compute), and the families reach the bound's interesting cases (minima found on most
    rows, some within 100 u sum|g| of the bound)."""
    rng = np.random.default_rng(2026)
    g = _hard_polynomials(rng, 4000)
    bound, concave = _bounds(g)
    found = tight = 0
    for r in range(g.shape[0]):
        minima = _grazing_minima(g[r])
        if concave[r]:
            assert minima == []
            continue
        if minima:
            found += 1
            assert min(minima) >= bound[r]
            tight += min(minima) - bound[r] <= 100 * U * np.sum(np.abs(g[r]))
    assert found > 1500 and tight > 900


def _exact_minimum(c):
    """The smallest value of the polynomial c (ascending, float coefficients taken exactly) on
    [0, 1], in 50-digit arithmetic (mpmath): at the real roots of its derivative there or at
    an end."""
    mp = pytest.importorskip("mpmath")
    with mp.workdps(50):
        coeffs = [mp.mpf(float(x)) for x in c]
        d = [i * coeffs[i] for i in range(1, len(coeffs))]
        while d and d[-1] == 0:
            d.pop()
        points = [mp.mpf(0), mp.mpf(1)]
        if len(d) > 1:
            for z in mp.polyroots(d[::-1], maxsteps=400, extraprec=300):
                z = mp.mpc(z)
                if abs(z.imag) < mp.mpf(10) ** -35 and 0 <= z.real <= 1:
                    points.append(z.real)
        return min(mp.polyval(coeffs[::-1], x) for x in points)


def test_the_floor_is_below_the_exact_minimum():
    """_gap_floor's bound of the polynomial itself (before Horner's rounding at a root is
    subtracted) against the exact minimum on [0, 1] (50 digits): never above it, on the
    candidate steps of three runs (every sixth step) and 160 hard random polynomials; on the
    runs' steps within 32 u sum|g| of it (measured 15-21: the widening of the Taylor shift's
    rounding), and on some random bowls within 1 u sum|g| (so a bound without its widening
    would be caught above the minimum)."""
    mp = pytest.importorskip("mpmath")
    rows = []
    for name in ("1dof omega 0.6", "1dof loop", "2dof 0.7"):
        traj, _ = RUNS[name]()
        for st in traj.stops:
            _, g, _ = summary._candidates(traj, st, traj.t_start)
            rows += [(True, c) for c in g[::6]]
    rows += [(False, c) for c in _hard_polynomials(np.random.default_rng(2026), 160)]
    g = np.array([c for _, c in rows])
    _, _, concave = k.gap_derivatives(g, summary._BERNSTEIN_5)
    close = 0
    for r, (from_run, c) in enumerate(rows):
        if concave[r]:
            continue
        floor, s, _, _, _ = k._gap_floor(g, r, summary._BERNSTEIN_7)
        exact = _exact_minimum(c)
        assert mp.mpf(float(floor)) <= exact
        slack = float(exact - mp.mpf(float(floor))) / (U * s)
        if from_run and _grazing_minima(c):
            assert slack <= 32
        close += slack <= 1
    assert close >= 2


class _Kernels:
    """sweep._kernels with some functions replaced (the test's faults and probes)."""

    def __init__(self, **replaced):
        self.replaced = replaced

    def __getattr__(self, name):
        return self.replaced.get(name, getattr(k, name))


def _full(traj, t_from):
    """closeness with the roots of every candidate step (the search without the bounds): the
    bounded verdict declined, so that closeness computes every step's minima."""

    def declined(*args):
        b, near, more, _ = k.gap_verdict(*args)
        return b, near, np.zeros_like(more), False

    saved = summary._kernels
    summary._kernels = lambda: _Kernels(gap_verdict=declined)
    try:
        return summary.closeness(traj, t_from)
    finally:
        summary._kernels = saved


def _same(a, b):
    gap_a, gap_b = a[0], b[0]
    return a[1] == b[1] and (gap_a == gap_b or (math.isnan(gap_a) and math.isnan(gap_b)))


SWEEPS = [
    ("paper-1dof", "omega_ratio", np.linspace(0.5, 1.5, 13), None, 150),
    ("paper-1dof", "s", np.linspace(-0.002, 0.0005, 7), [-0.002], 100),
    ("paper-1dof", "q", np.linspace(-0.05, 0.05, 5), None, 120),
    ("paper-2dof", "omega", np.linspace(0.64, 0.96, 5), None, 100),
]


@pytest.mark.parametrize("preset,param,values,x0,periods", SWEEPS)
def test_the_bounded_search_is_the_search_over_every_step(preset, param, values, x0, periods):
    """Along sweeps of the benchmark's kinds (period-1 and period-n motion, chatter and rest
    on the stop, the loop, the 2-DOF model), for the kept window, the run from the start and
    a window from its middle: the same closest approach (to the bit, or NaN for both) and the
    same near-grazing verdict as the search over every candidate step's roots."""
    model = vi.preset(preset)
    for v in values:
        m = model.replace(**{param: float(v)})
        period = m.system().period
        traj = vi.simulate(m, periods * period, x0=x0, options=DEFAULT_OPTIONS)
        for t_from in ((periods - 32) * period, traj.t_start, periods * period / 2):
            assert _same(summary.closeness(traj, t_from), _full(traj, t_from)), (v, t_from)


def test_a_wrong_first_guess_still_gives_the_search_over_every_step(monkeypatch):
    """gap_plan's first step (the smallest approximate minimum) replaced by a random step with
    a minimum: the second round must then compute every step whose bound is below the
    minimum found, and the result is still the full search's, to the bit."""
    rng = np.random.default_rng(5)

    def wrong(*args):
        out = list(k.gap_prepare(*args))
        need, bound, tol = out[7], out[8], args[7]
        rows = np.nonzero(np.isfinite(bound))[0]  # the steps that are not concave
        if rows.size:
            need = bound <= tol  # gap_plan's first step dropped, a random one instead
            need[rng.choice(rows)] = True
            out[7] = need
        return tuple(out)

    checked = 0
    for w in (0.6, 0.9, 1.1, 1.3):
        traj, t_window = _run("paper-1dof", 120, omega_ratio=w)
        want = _full(traj, t_window)
        monkeypatch.setattr(summary, "_kernels", lambda: _Kernels(gap_prepare=wrong))
        got = summary.closeness(traj, t_window)
        monkeypatch.undo()
        assert _same(got, want)
        checked += not math.isnan(want[0])
    assert checked >= 2


def test_few_roots_on_a_settled_period_1_window(monkeypatch):
    """A settled period-1 window of 32 periods has 32 steps with a minimum (their gaps agree
    to ~1e-16 m, far above the bound's widening of ~1e-17 m): the bounded search computes
    the roots of at most two of them; the full search of all 32."""
    traj, t_window = _run("paper-1dof", 300, omega_ratio=0.9)
    rows = []
    roots = summary._roots
    monkeypatch.setattr(summary, "_roots", lambda dc: rows.append(dc.shape[0]) or roots(dc))
    eig = summary._eigvals  # the rows whose matrices _fill_roots stacks itself
    monkeypatch.setattr(summary, "_eigvals", lambda A: rows.append(A.shape[0]) or eig(A))
    fast = summary.closeness(traj, t_window)
    n_fast = sum(rows)
    rows.clear()
    assert _same(fast, _full(traj, t_window))
    assert sum(rows) >= 32 and 1 <= n_fast <= 2


def test_gap_verdict_declines_where_the_search_by_lower_bounds_would_stop_early():
    """Two steps with one minimum each (0.3 and 0.2, at theta = 0.5): with the second step's
    lower bound 0.35, above its minimum (an invalid bound), analysis.grazing's search visits
    the first step, finds 0.3 and stops before the second (closest_search says 0.3), so the
    smallest minimum is not its answer and gap_verdict must say 'not valid'; with a valid
    lower bound (0.1) it returns 0.2, as the search does."""
    base = np.array([0.25, -1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # (theta - 0.5)^2
    g = np.array([base + [0.3, *[0.0] * 7], base + [0.2, *[0.0] * 7]])
    _, ddc, _ = k.gap_derivatives(g, summary._BERNSTEIN_5)
    crit = np.full((2, 6), np.nan, dtype=complex)
    crit[:, 0] = 0.5
    done = np.ones(2, dtype=bool)
    args = (crit, g, ddc, np.zeros(2), np.ones(2), np.zeros(0), done, np.full(2, np.inf))
    row, t, gm = k.gap_minima(crit, g, ddc, np.zeros(2), np.ones(2), np.zeros(0))
    first, second = gm[row == 0][0], gm[row == 1][0]  # 0.3 and 0.2 to rounding
    assert abs(first - 0.3) < 1e-15 and abs(second - 0.2) < 1e-15
    for lower, want_valid in ((np.array([0.1, 0.35]), False), (np.array([0.1, 0.1]), True)):
        order = np.argsort(lower, kind="stable")
        search, _ = k.closest_search(order, lower, row, t, gm, 0.0, 0.0, math.inf)
        assert search == (second if want_valid else first)
        b, _, more, valid = k.gap_verdict(*args, lower, 0.0, 0.0, math.inf)
        assert valid == want_valid and b == second and not more.any()


def test_a_near_grazing_flight_counts_whatever_the_other_stops_gave():
    """A free flight whose apex stays 1e-10 m short of the stop (within the run's tolerance
    5e-10 m there): whatever closest approach the other stops of a run gave before (inf,
    1e-20, 3e-10, 1.0), the bounded search says 'near-grazing' as the search over every step
    does, and keeps the smaller closest approach. (Another stop's closest approach may lie
    within its own tolerance but outside this one's: the flight's step must be searched even
    when its bound is above that approach.)"""
    sysm = vi.LinearSystem(
        M=[[1.0]], C=[[0.0]], K=[[0.0]], f_cos=[-1.0], f_sin=[0.0], omega=1e-12,
        stops=(vi.Stop(0, 0.5, 1, 0.8),),
    )  # fmt: skip
    traj = vi.simulate(sysm, 1.5, v0=[math.sqrt(1.0 - 2e-10)], options=DEFAULT_OPTIONS)
    st = traj.stops[0]
    steps, g, lower = summary._candidates(traj, st, 0.0)  # the search over every step
    tol = DEFAULT_OPTIONS.atol + DEFAULT_OPTIONS.rtol * abs(st.position)
    row, t, gm = summary._minima(traj, g, steps, set())
    order = np.argsort(lower, kind="stable")
    assert gm.size and 0 < gm.min() <= tol
    for before in (math.inf, 1e-20, 3e-10, 1.0):
        want = k.closest_search(order, lower, row, t, gm, 0.0, tol, before)
        got = summary._closest_compiled(traj, k, st, 0.0, set(), tol, before)
        assert got == want and want[1]
