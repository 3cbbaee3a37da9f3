"""Detection of special points along a branch.

Fold, branch point, period doubling, Neimark-Sacker, grazing and changes of the delayed
stability.

The test functions are evaluated at every branch point (:func:`test_values`); a sign change
between two accepted points is located by Brent's method on the arclength within the step,
each intermediate point being corrected onto the branch (:func:`events`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ...errors import NoOrbitError
from ..delayed import DelayedSpectrum
from ..flow import LinearFlow
from ..orbits import PeriodicOrbit
from .corrector import NoConvergence

if TYPE_CHECKING:
    from .family import OrbitProblem

__all__ = [
    "KINDS",
    "VERIFY_TOL",
    "Node",
    "ns_test",
    "test_values",
    "grazing_detail",
    "interior_minimum",
    "events",
    "point_at",
]

#: Multipliers beyond this distance from +-1 (or |mu| = 1) at a root of a test function mean the
#: test function crossed a pole, not a bifurcation.
VERIFY_TOL = 1e-6
#: Kinds of special points.
KINDS = (
    "fold",
    "branch_point",
    "period_doubling",
    "neimark_sacker",
    "grazing",
    "delayed_stability",
)


@dataclass
class Node:
    """A point of a branch under construction (scaled unknowns, tangent, orbit, tests)."""

    x: np.ndarray
    T: np.ndarray
    s: float
    p: float
    orbit: PeriodicOrbit
    mu: np.ndarray
    spec: DelayedSpectrum | None
    test: dict
    kind: str | None = None
    info: dict = field(default_factory=dict)
    stable_as: bool | None = None

    @property
    def stable(self) -> bool:
        """The delayed rate < 1 where computed, else max |multiplier| < 1 (or ``stable_as``)."""
        if self.stable_as is not None:
            return self.stable_as
        if self.spec is not None:
            return bool(self.spec.rate < 1.0)
        return bool(np.max(np.abs(self.mu)) < 1.0)


def ns_test(mu: np.ndarray) -> float:
    """Return prod_{i<j} (mu_i mu_j - 1): zero where two multipliers have product 1."""
    out = 1.0 + 0j
    for i in range(mu.size):
        for j in range(i + 1, mu.size):
            out *= mu[i] * mu[j] - 1.0
    return float(out.real)


def test_values(orbit: PeriodicOrbit, M: np.ndarray, mu: np.ndarray, turning: float) -> dict:
    """Return the test functions of the special points at one branch point.

    Parameters
    ----------
    orbit : PeriodicOrbit
        The orbit there.
    M : ndarray, shape (2 n, 2 n)
        Its monodromy matrix.
    mu : ndarray, shape (2 n,)
        Its multipliers, sorted.
    turning : float
        The parameter component of the tangent.

    Returns
    -------
    dict
        'fold' det(M - I), 'period_doubling' det(M + I), 'neimark_sacker' :func:`ns_test`,
        'margin' the gap margin, 'v_minus' the smallest incoming velocity, 'turning'.
    """
    I2 = np.eye(M.shape[0])
    return {
        "fold": float(np.linalg.det(M - I2)),
        "period_doubling": float(np.linalg.det(M + I2)),
        "neimark_sacker": ns_test(mu),
        "margin": float(orbit.margin),
        "v_minus": float(np.min(orbit.v_minus)),
        "turning": float(turning),
    }


def grazing_detail(orbit: PeriodicOrbit, kind: str) -> dict:
    """Return where ``orbit`` grazes: a zero-velocity impact or an interior gap minimum."""
    if kind == "v_minus":
        return {"type": "v_minus", "impact": int(np.argmin(orbit.v_minus))}
    val, j, js, tau = interior_minimum(orbit)
    return {"type": "interior", "flight": j, "stop": js, "time": tau, "margin": val}


def interior_minimum(orbit: PeriodicOrbit, samples: int = 400) -> tuple[float, int, int, float]:
    """Return (value, flight, stop, absolute time) of the smallest interior local gap minimum."""
    flow = LinearFlow(orbit.system)
    best = (math.inf, -1, -1, math.nan)
    for j in range(orbit.n_impacts):
        t0, y0, dur = orbit.t[j], orbit.y_plus[j], orbit.durations[j]
        tau = np.linspace(0.0, dur, samples)
        ys = flow.propagate(t0, y0, t0 + tau)
        for js, st in enumerate(orbit.system.stops):
            g = st.side * (st.position - ys[:, st.dof])
            idx = [i for i in range(1, samples - 1) if g[i] <= g[i - 1] and g[i] <= g[i + 1]]
            for i in idx:
                res = minimize_scalar(
                    lambda q, st=st, t0=t0, y0=y0: (
                        st.side * (st.position - flow.propagate(t0, y0, t0 + q)[st.dof])
                    ),
                    bounds=(tau[i - 1], tau[i + 1]),
                    method="bounded",
                    options={"xatol": 1e-14 * max(1.0, dur)},
                )
                if res.fun < best[0]:
                    best = (float(res.fun), j, js, float(t0 + res.x))
    return best


def _sign_change(ga: float, gb: float) -> bool:
    return bool(np.isfinite(ga) and np.isfinite(gb) and ga != 0.0 and ga * gb <= 0.0)


def _verify(kind: str, mu: np.ndarray) -> bool:
    if kind in ("fold", "branch_point"):
        return bool(np.min(np.abs(mu - 1.0)) < VERIFY_TOL)
    if kind == "period_doubling":
        return bool(np.min(np.abs(mu + 1.0)) < VERIFY_TOL)
    if kind == "neimark_sacker":
        cplx = np.abs(mu.imag) > 1e-9
        return bool(np.any(cplx & (np.abs(np.abs(mu) - 1.0) < VERIFY_TOL)))
    return True


def _candidates(a: Node, b: Node, lo: float, hi: float) -> list[tuple[str, str]]:
    """(kind, test name) of each test function that changes sign between a and b."""
    cands = []
    ta, tb = a.test, b.test
    fold_sc = _sign_change(ta["fold"], tb["fold"])
    turn_sc = _sign_change(ta["turning"], tb["turning"])
    if fold_sc:
        cands.append(("fold" if turn_sc else "branch_point", "fold"))
    elif turn_sc:
        cands.append(("fold", "turning"))
    if _sign_change(ta["period_doubling"], tb["period_doubling"]):
        cands.append(("period_doubling", "period_doubling"))
    if _sign_change(ta["neimark_sacker"], tb["neimark_sacker"]):
        cands.append(("neimark_sacker", "neimark_sacker"))
    if ta["margin"] > 0 and tb["margin"] <= 0 and np.isfinite(ta["margin"]):
        cands.append(("grazing", "margin"))
    if ta["v_minus"] > 0 and tb["v_minus"] <= 0:
        cands.append(("grazing", "v_minus"))
    if b.p > hi or b.p < lo:
        cands.append(("_end", "param"))
    return cands


def _locate(prob: OrbitProblem, a: Node, b: Node, h: float, kind: str, test: str, target: float):
    """(sigma, node) of the root of test function ``test`` in the step, or None."""

    def g(sigma):
        x = point_at(prob, a, b, h, sigma)
        if test == "param":
            return prob.param(x) - target
        if test == "turning":
            return float(prob.tangent(x, a.T)[-1])
        node = prob.node(x, prob.tangent(x, a.T), a.s + sigma)
        return node.test[test]

    try:
        sig = brentq(
            g, 0.0, h, xtol=1e-14 * max(h, 1e-300), rtol=4 * np.finfo(float).eps, maxiter=200
        )
        x = point_at(prob, a, b, h, sig)
        node = prob.node(x, prob.tangent(x, a.T), a.s + sig)
    except (NoConvergence, NoOrbitError, ValueError, np.linalg.LinAlgError):
        return None
    if test == "param":
        node.p = target
    if not _verify(kind, node.mu):
        return None
    node.kind = kind
    if kind == "grazing":
        node.info = grazing_detail(node.orbit, test)
    return sig, node


def events(prob: OrbitProblem, a: Node, b: Node, h: float, lo: float, hi: float) -> list[Node]:
    """Return the special points within the step a -> b, as nodes in arclength order.

    Parameters
    ----------
    prob : OrbitProblem
        The branch's problem.
    a, b : Node
        The accepted points at both ends of the step.
    h : float
        The step's arclength.
    lo, hi : float
        The parameter range; leaving it gives a node of kind '_end'.

    Returns
    -------
    list of Node
        Located special points, each with its ``kind`` (and ``info`` for grazing).
    """
    out = []
    for kind, test in _candidates(a, b, lo, hi):
        target = (hi if b.p > hi else lo) if test == "param" else 0.0
        found = _locate(prob, a, b, h, kind, test, target)
        if found is not None:
            out.append(found)
    # a stability change of the delayed spectrum (not located precisely: see the package doc)
    if a.spec is not None and b.spec is not None:
        ra, rb = a.spec.rate - 1.0, b.spec.rate - 1.0
        if ra * rb < 0:
            sig = h * ra / (ra - rb)
            try:
                x = point_at(prob, a, b, h, sig)
                node = prob.node(x, prob.tangent(x, a.T), a.s + sig)
                node.kind = "delayed_stability"
                node.info = {"interpolated": True}
                out.append((sig, node))
            except (NoConvergence, NoOrbitError):
                pass
    out.sort(key=lambda item: item[0])
    return [n for _, n in out]


def point_at(prob: OrbitProblem, a: Node, b: Node, h: float, sigma: float) -> np.ndarray:
    """Return the branch point at arclength ``sigma`` within the step a -> b (corrected)."""
    if sigma <= 0.0:
        return a.x
    if sigma >= h:
        return b.x
    guess = a.x + (sigma / h) * (b.x - a.x)
    return prob.on_frame(a.x, a.T, sigma, guess)[0]
