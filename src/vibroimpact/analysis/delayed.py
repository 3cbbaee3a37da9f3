"""Stability of a periodic impact orbit under the delay loop.

The spectrum of the monodromy operator of the linearised delayed hybrid system, by Chebyshev
collocation of the history.

On a T-periodic orbit (T = P) the loop force G_x [x - x(t-T)] + G_v [x' - x'(t-T)] vanishes, but
perturbations obey the linear delay equation

    d' = A_c d - B_d d(t - T),   A_c = [[0, I], [-M^-1 (K - G_x), -M^-1 (C - G_v)]],
                                 B_d = [[0, 0], [M^-1 G_x, M^-1 G_v]],

between impacts, with the saltation matrix S_j at each impact. The state of this system is a
whole history over one delay, so the spectrum is infinite; we discretise the history on each
flight by Chebyshev points (N + 1 per flight) and collocate the equation, which converges
spectrally in N.

The delayed velocity jump. With T = P the jump of x'(t - T) made by the impact one period ago
arrives at the same instant as the current impact. A perturbed motion shifts the current impact
by dt_now and the arrival of the delayed jump by dt_old; between the two instants the loop sees
x' - x'(t - T) = -(v+ - v-) (or +(v+ - v-)) instead of ~0, which gives the velocity an impulse
M^-1 G_v (v- - v+) (dt_now - dt_old), to first order. If the current impact comes first
(case 'A', dt_now < dt_old) the impulse acts after the reset; if the delayed jump comes first
(case 'B') it acts before it and is reflected by the reset matrix. The linearised map is
therefore piecewise linear, with two linear pieces. We return the spectrum of each piece and the
asymptotic contraction per period of the piecewise map, iterated with the case chosen at every
impact by the sign of dt_now - dt_old: the rate a simulation shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError, check_int
from .flow import LinearFlow
from .orbits import PeriodicOrbit, saltation_matrix
from .shooting import reset_matrix

__all__ = ["DelayedSpectrum", "delayed_spectrum", "linearised_response"]


def _cheb(N: int):
    """Chebyshev points x_k = cos(pi k / N) and the differentiation matrix (Trefethen)."""
    if N == 0:
        return np.zeros((1, 1)), np.array([1.0])
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return D, x


@dataclass(frozen=True)
class DelayedSpectrum:
    """Result of :func:`delayed_spectrum`.

    Attributes
    ----------
    multipliers : dict
        'A' and 'B': the dominant multipliers of each linear piece (sorted by modulus).
    radius : dict
        Spectral radius of each piece.
    rate : float
        Asymptotic contraction per period of the piecewise-linear map (< 1: stable).
    pattern : str
        The cases the iteration settles into, e.g. 'A', 'B' or 'AB' (alternating), over the
        last iterations.
    N : int
        Chebyshev degree per flight.
    rate_error : float
        Estimated error of ``rate``: the iteration's (two equal windows of the weighted
        average compared) plus the discretisation's (the dominant radii at N and N + 4
        compared). When the two pieces coincide (no velocity gain, e.g. p = q = 0) the map is
        linear and ``rate`` is its spectral radius; the error is then the collocation's.
    """

    multipliers: dict
    radius: dict
    rate: float
    pattern: str
    N: int
    rate_error: float = math.nan

    @property
    def stable(self) -> bool:
        """True when the asymptotic contraction per period is below 1."""
        return self.rate < 1.0


class _Linearised:
    def __init__(self, orbit: PeriodicOrbit, N: int):
        system = orbit.system
        if not math.isclose(system.delay, orbit.period, rel_tol=1e-10):
            raise ParameterError(
                "T",
                system.delay,
                f"the delay must equal the orbit period P = {orbit.period:.12g} for the loop to "
                "vanish on the orbit",
            )
        n = system.n_dof
        self.n, self.dim, self.m, self.N = n, 2 * n, orbit.n_impacts, N
        Minv = np.linalg.inv(system.M)
        MGx, MGv = Minv @ system.G_x, Minv @ system.G_v
        Z, eye = np.zeros((n, n)), np.eye(n)
        self.Ac = np.block([[Z, eye], [-Minv @ system.K + MGx, -Minv @ system.C + MGv]])
        self.Bd = np.block([[Z, Z], [MGx, MGv]])
        flow = LinearFlow(system)
        D, x = _cheb(N)
        self.seg = []
        for j in range(self.m):
            dur = orbit.durations[j]
            Dt = -2.0 / dur * D  # nodes tau = dur (1 - x) / 2 ascend from 0 to dur
            t_imp = orbit.t[j]
            st = system.stops[orbit.stops[j]]
            S = saltation_matrix(system, orbit.stops[j], t_imp, orbit.y_minus[j], flow)
            Rm = reset_matrix(system, orbit.stops[j])
            nvec = np.zeros(self.dim)
            nvec[st.dof] = -st.side
            ndotf = nvec @ flow.field(t_imp, orbit.y_minus[j])
            jump = orbit.y_plus[j] - orbit.y_minus[j]
            PA = np.concatenate([np.zeros(n), MGv @ (-jump[n:])])
            PB = Rm @ PA
            L = np.kron(Dt[1:, 1:], np.eye(self.dim)) - np.kron(np.eye(N), self.Ac)
            self.seg.append(
                {
                    "S": S,
                    "n": nvec / ndotf,
                    "PA": PA,
                    "PB": PB,
                    "lu": np.linalg.inv(L),
                    "D0": Dt[1:, 0],
                }
            )
        self.size = self.m * (N + 1) * self.dim + 1

    def split(self, u: np.ndarray):
        nodes = u[:-1].reshape(self.m, self.N + 1, self.dim)
        return nodes, u[-1]

    def step(self, u: np.ndarray, case: str | None = None, kick: np.ndarray | None = None):
        """One period of the linearised map; ``case`` None picks A/B at each impact by sign.

        ``kick`` is added to the perturbation just after the first impact of the period.
        """
        old, dt_start_old = self.split(u)
        new = np.empty_like(old)
        cases = []
        dt_start_new = 0.0
        for j, sg in enumerate(self.seg):
            pre = old[self.m - 1, -1] if j == 0 else new[j - 1, -1]
            dt_now = -(sg["n"] @ pre)
            dt_old = dt_start_old if j == 0 else -(sg["n"] @ old[j - 1, -1])
            c = case or ("A" if dt_now < dt_old else "B")
            cases.append(c)
            y0 = sg["S"] @ pre + sg["P" + c] * (dt_now - dt_old)
            if j == 0 and kick is not None:
                y0 = y0 + kick
            rhs = -np.kron(sg["D0"], y0) - (old[j, 1:] @ self.Bd.T).ravel()
            new[j, 0] = y0
            new[j, 1:] = (sg["lu"] @ rhs).reshape(self.N, self.dim)
            if j == 0:
                dt_start_new = dt_now
        return np.concatenate([new.ravel(), [dt_start_new]]), "".join(cases)

    def matrix(self, case: str) -> np.ndarray:
        Mx = np.empty((self.size, self.size))
        e = np.zeros(self.size)
        for i in range(self.size):
            e[:] = 0.0
            e[i] = 1.0
            Mx[:, i] = self.step(e, case)[0]
        return Mx


def delayed_spectrum(
    orbit: PeriodicOrbit,
    N: int = 24,
    n_iter: int = 3000,
    n_show: int = 6,
    rng: np.random.Generator | None = None,
    estimate_error: bool = True,
) -> DelayedSpectrum:
    """Dominant spectrum of the monodromy operator of the orbit under its system's delay loop.

    Parameters
    ----------
    orbit : PeriodicOrbit
        From :func:`find_periodic_orbit`; its system carries the loop gains and T = P.
    N : int
        Chebyshev degree per flight (the discretisation converges spectrally; check with 2N).
    n_iter : int
        Periods of the piecewise-linear iteration that measures the asymptotic rate.
    n_show : int
        How many dominant multipliers of each piece to return.
    rng : numpy.random.Generator, optional
        For the start vector of the iteration (default: a fixed seed, for reproducibility).
    estimate_error : bool
        Estimate ``rate_error`` (default); without, it is only the iteration's part (the
        collocation at N + 4 is not built: half the cost, for searches).

    Returns
    -------
    DelayedSpectrum
        ``rate``: the asymptotic contraction per period (< 1: stable under the loop).

    Examples
    --------
    >>> import vibroimpact as vi
    >>> from vibroimpact import analysis as an
    >>> orbit = an.find_periodic_orbit(vi.preset("paper-1dof", q=-0.01))
    >>> spectrum = an.delayed_spectrum(orbit)
    >>> round(spectrum.rate, 4), spectrum.stable
    (0.6175, True)
    """
    N = check_int("N", N, ge=2)
    lin = _Linearised(orbit, N)
    mults, radius, mats = {}, {}, {}
    for c in ("A", "B"):
        mats[c] = lin.matrix(c)
        ev = np.linalg.eigvals(mats[c])
        ev = ev[np.argsort(-np.abs(ev))]
        mults[c] = ev[:n_show]
        radius[c] = float(np.abs(ev[0]))
    disc = _discretisation_error(orbit, N, radius) if estimate_error else 0.0
    if all(not np.any(sg["PA"]) for sg in lin.seg):
        # no delayed-jump impulse: both pieces are the same linear map, whose asymptotic
        # contraction is its spectral radius (error: the collocation's, and rounding)
        rate = radius["A"]
        return DelayedSpectrum(mults, radius, rate, "A", N, disc + 1e-12 * max(rate, 1e-300))
    rng = rng or np.random.default_rng(12345)
    u = rng.standard_normal(lin.size)
    u /= np.linalg.norm(u)
    logs, pats = [], []
    if lin.m == 1:
        # one impact per period: the case is decided by the linear functional
        # dt_now - dt_old = -(n . pre) - dt_start of the state, then one matrix applies
        sel = np.zeros(lin.size)
        sel[(lin.N + 1) * lin.dim - lin.dim : (lin.N + 1) * lin.dim] = -lin.seg[0]["n"]
        sel[-1] = -1.0
        step = lambda u: (mats["A"] @ u, "A") if sel @ u < 0 else (mats["B"] @ u, "B")  # noqa: E731
    else:
        step = lin.step
    for _ in range(n_iter):
        u, pat = step(u)
        nu = np.linalg.norm(u)
        if nu == 0.0:
            return DelayedSpectrum(mults, radius, 0.0, pat, N, 0.0)
        logs.append(math.log(nu))
        pats.append(pat)
        u /= nu
    rate, err = growth_rate(np.asarray(logs))
    last = "".join(pats[-8:])
    pattern = last[0] if len(set(last)) == 1 else last
    return DelayedSpectrum(mults, radius, rate, pattern, N, err + disc)


def _bump_average(x: np.ndarray) -> float:
    """Weighted Birkhoff average of ``x`` with the bump exp(-1 / (t (1 - t))) on (0, 1).

    For a quasi-periodic sequence (the log-growth of a rotating complex mode) this converges
    faster than any power of 1 / len(x), where the plain mean converges like 1 / len(x)
    (Das and Yorke, "Super convergence of ergodic averages for quasiperiodic orbits", 2018).
    """
    t = (np.arange(x.size) + 0.5) / x.size
    w = np.exp(-1.0 / (t * (1.0 - t)))
    return float(w @ x / w.sum())


def growth_rate(logs: np.ndarray) -> tuple[float, float]:
    """The asymptotic rate from the per-period log-growth ``logs``, and its estimated error.

    The rate is the weighted average over the second half (the transient of the start vector
    left out). Its error is estimated two ways and the larger kept. (1) The same average over
    four equally long windows that start earlier (by 1/16 to 1/4 of the run): when the
    switching of the pieces is quasi-periodic the averages differ by about their (tiny) error.
    (2) The spread of the averages over four blocks of the second half, twice the standard
    error of their mean: when the switching is irregular the averages converge like a random
    mean, as 1 / sqrt(length), and (1) can be small by chance. (2) overestimates the error of
    a quasi-periodic case (short blocks converge less), which keeps the estimate safe. The
    test suite checks it against runs 25 times longer at a finer collocation.
    """
    n = logs.size
    if n < 16:
        return math.exp(float(np.mean(logs[n // 2 :]))), math.inf
    length = n - n // 2
    late = _bump_average(logs[n - length :])
    starts = (n // 4 + k * n // 16 for k in range(4))
    shifted = max(abs(_bump_average(logs[a : a + length]) - late) for a in starts)
    blocks = [_bump_average(b) for b in np.array_split(logs[n - length :], 4)]
    spread = float(np.std(blocks, ddof=1))
    rate = math.exp(late)
    return rate, rate * math.expm1(max(shifted, spread))


def _discretisation_error(orbit: PeriodicOrbit, N: int, radius: dict) -> float:
    """Twice |dominant radius at N - at N + 4| over both pieces: the collocation's error at N.

    The collocation (of the flights too, so even without gains) converges spectrally: each 4
    more nodes gain more than a decade on the paper's cases, so the difference is the error at
    N to within 10 %; the factor 2 keeps the estimate above it.
    """
    finer = _Linearised(orbit, N + 4)
    err = 0.0
    for c in ("A", "B"):
        ev = np.linalg.eigvals(finer.matrix(c))
        err = max(err, abs(float(np.max(np.abs(ev))) - radius[c]))
    return 2.0 * err


def linearised_response(
    orbit: PeriodicOrbit, kick: ArrayLike, n_periods: int, N: int = 24
) -> tuple[np.ndarray, np.ndarray]:
    """Predicted deviations of the impacts after a small kick just after the orbit's first impact.

    The run starts on the orbit (history = the orbit) and ``kick`` (2n,) is added to the state
    right after impact 0; the piecewise-linear map then gives, for each following period, the
    shift of impact 0's time (dt_k) and of its incoming velocity (dv_k = side * (d v_d(t^-) +
    a^- dt_k), plus the loop's impulse when the delayed jump precedes the impact: the change a
    simulation measures).

    Returns
    -------
    dt, dv : ndarray, shape (n_periods,)
    """
    lin = _Linearised(orbit, N)
    system = orbit.system
    n = system.n_dof
    st = system.stops[orbit.stops[0]]
    flow = LinearFlow(system)
    a_minus = flow.field(orbit.t[0], orbit.y_minus[0])[n + st.dof]
    u = np.zeros(lin.size)
    dts, dvs = [], []
    u, _ = lin.step(u, kick=np.asarray(kick, dtype=float))
    for _ in range(n_periods):
        nodes, dt_old = lin.split(u)
        pre = nodes[lin.m - 1, -1]
        dt = -(lin.seg[0]["n"] @ pre)
        dts.append(dt)
        dv = pre[n + st.dof] + a_minus * dt
        if dt > dt_old:  # case B: the delayed jump came first and its impulse precedes the impact
            dv += lin.seg[0]["PA"][n + st.dof] * (dt - dt_old)
        dvs.append(st.side * dv)
        u, _ = lin.step(u)
    return np.array(dts), np.array(dvs)
