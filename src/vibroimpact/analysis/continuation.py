"""Pseudo-arclength continuation of periodic impact orbits: branches, bifurcations, grazing.

A periodic impact orbit solves the multiple-shooting equations F(z; p) = 0 of
:func:`~vibroimpact.analysis.find_periodic_orbit` (z = impact times and states just before
the impacts; F = the stop surfaces and the exact linear flights). Along a branch the unknowns are
x = (z, p), and a step of arclength ds solves

    F(z; p) = 0,   tau_a . (x - x_a) = ds          (pseudo-arclength condition)

from the tangent predictor x_a + ds tau_a (tau the unit null vector of [F_z, F_p]), by Newton's
method with F_z exact (matrix exponentials) and F_p by central differences. Unknowns are scaled
(times by the period, each state component by its amplitude on the orbit, the parameter by the
range asked for), so ``ds`` is in units of the parameter. The step size adapts to the Newton
iterations and to the turning of the tangent.

Special points along a branch are located between two accepted points by Brent's method on the
arclength within the step, each intermediate point being corrected onto the branch:

* fold: a real multiplier through +1, test det(M - I), together with the turning of the parameter
  (the parameter component of the tangent changes sign); a zero of det(M - I) without a turning
  point is reported as a 'branch_point';
* period doubling: a real multiplier through -1, test det(M + I);
* Neimark-Sacker: a complex pair through |mu| = 1, test prod_{i<j} (mu_i mu_j - 1) (the
  bialternate product), accepted only where a complex pair has |mu| = 1. It cannot happen for
  one degree of freedom: there det M = R^2 exp(-c P) < 1;
* grazing (the branch stops there): an interior local minimum of a gap touches its stop
  (:func:`~vibroimpact.analysis.gap_margin` = 0) or an incoming velocity v_minus = 0.

M is the saltation monodromy without the loop (:func:`~vibroimpact.analysis.monodromy`): the
folds, period doublings and grazings are those of the orbit family, which is the same with and
without the delay loop when T = P. With a loop and ``delayed=True`` the branch also records the
delayed spectrum (:func:`~vibroimpact.analysis.delayed_spectrum`: rate, spectral radii), and its
stability flags follow the rate; changes of that stability are reported as 'delayed_stability'
points, placed by linear interpolation of the rate (the rate comes from an iteration and is only
accurate to about 1e-4).

:func:`continue_period_doubled` switches at a period doubling to the orbit with twice the period,
:func:`continue_special_point` follows a grazing, fold, period-doubling or Neimark-Sacker point in
two parameters.
"""

from __future__ import annotations

import enum
import json
import math
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..errors import NoOrbitError, ParameterError, check_int, check_real
from .delayed import DelayedSpectrum, delayed_spectrum
from .flow import LinearFlow
from .orbits import (
    PeriodicOrbit,
    _reset_matrix,
    _residual_and_jacobian,
    _unpack,
    find_periodic_orbit,
    gap_margin,
    saltation_matrix,
)

__all__ = [
    "BranchStatus",
    "SpecialPoint",
    "Branch",
    "SpecialCurve",
    "continue_orbit",
    "continue_period_doubled",
    "continue_special_point",
    "load_branch",
]

#: Newton stops when the scaled update is below this.
_NEWTON_TOL = 1e-11
_NEWTON_MAX_ITER = 12
#: Smallest cosine between consecutive tangents of an accepted step.
_MIN_COS = 0.97
#: Multipliers beyond this distance from +-1 (or |mu| = 1) at a root of a test function mean the
#: test function crossed a pole, not a bifurcation.
_VERIFY_TOL = 1e-6
#: Kinds of special points.
KINDS = (
    "fold",
    "branch_point",
    "period_doubling",
    "neimark_sacker",
    "grazing",
    "delayed_stability",
)


class BranchStatus(enum.Enum):
    """Why a continuation stopped."""

    TO_REACHED = "to_reached"
    GRAZING = "grazing"
    LEFT_RANGE = "left_range"
    MAX_STEPS = "max_steps"
    NO_CONVERGENCE = "no_convergence"

    @property
    def ok(self) -> bool:
        """True for the ends a continuation is meant to have (to, grazing, back out of range)."""
        return self in (BranchStatus.TO_REACHED, BranchStatus.GRAZING, BranchStatus.LEFT_RANGE)


@dataclass(frozen=True)
class SpecialPoint:
    """A located special point of a branch.

    Attributes
    ----------
    kind : str
        'fold', 'branch_point', 'period_doubling', 'neimark_sacker', 'grazing' or
        'delayed_stability'.
    parameter : float
        The parameter value.
    index : int
        Its row in the branch's arrays (special points are points of the branch).
    orbit : PeriodicOrbit
        The orbit there.
    multipliers : ndarray, shape (2 n,)
        Its Floquet multipliers (no loop), by decreasing modulus.
    info : dict
        Details: for 'grazing' ``type`` ('interior': a local minimum of a gap on the stop, with
        ``flight``, ``stop`` and ``time``; 'v_minus': a zero-velocity impact, with ``impact``).
    """

    kind: str
    parameter: float
    index: int
    orbit: PeriodicOrbit
    multipliers: np.ndarray
    info: dict = field(default_factory=dict)


def _frozen(a) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _model_values(model, names) -> tuple[float, ...]:
    out = []
    for name in names:
        v = getattr(model, name, None)
        if v is None and name == "omega_ratio" and hasattr(model, "alpha"):
            v = model.w / model.alpha
        if v is None and name == "omega" and hasattr(model, "w"):
            v = model.w
        out.append(check_real(name, v))
    return tuple(out)


def _check_parameter(model, name: str) -> None:
    if not hasattr(model, "replace") or not hasattr(model, "parameter_names"):
        raise ParameterError(
            "model", type(model).__name__, "must be a model with named parameters (OneDOF, TwoDOF)"
        )
    names = model.parameter_names()
    if name not in names or name in ("k",):
        valid = ", ".join(n for n in names if n != "k")
        raise ParameterError("parameter", name, f"must be a real model parameter: {valid}")


# --- the shooting equations as a function of parameters -------------------------------------
class _Family:
    """F(z; p) for one impact sequence and k, with the model rebuilt at each parameter value."""

    def __init__(self, model, names: tuple[str, ...], k: int, seq: tuple[int, ...]):
        self.model, self.names, self.k, self.seq = model, tuple(names), int(k), tuple(seq)
        self._cache: dict[tuple[float, ...], tuple] = {}
        sysm = model.system()
        self.n = sysm.n_dof
        self.dim = 2 * self.n
        self.m = len(self.seq)
        self.nz = self.m * (1 + self.dim)

    def at(self, values):
        key = tuple(float(v) for v in values)
        hit = self._cache.get(key)
        if hit is None:
            model = self.model.replace(**dict(zip(self.names, key, strict=True)))
            system = model.system()
            flow = _FastFlow(system)
            period = 2 * math.pi * self.k / system.omega
            hit = (model, system, flow, period)
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def F(self, z, values):
        _, _, flow, period = self.at(values)
        return _residual_and_jacobian(z, flow, self.seq, period)

    def dF_dp(self, z, values, i: int, h: float) -> np.ndarray:
        """Central difference of F in parameter i (one-sided at the edge of a valid range)."""
        vals = list(values)
        try:
            up = list(vals)
            up[i] += h
            lo = list(vals)
            lo[i] -= h
            return (self.F(z, up)[0] - self.F(z, lo)[0]) / (2 * h)
        except (ParameterError, NoOrbitError):
            pass
        for sgn in (1.0, -1.0):
            try:
                up = list(vals)
                up[i] += sgn * h
                return sgn * (self.F(z, up)[0] - self.F(z, vals)[0]) / h
            except (ParameterError, NoOrbitError):
                continue
        raise NoOrbitError(f"cannot vary {self.names[i]} around {vals[i]!r}")

    def orbit(self, z, values, *, margin: bool = True) -> PeriodicOrbit:
        """The PeriodicOrbit of a solution z (as find_periodic_orbit builds it)."""
        _, system, flow, period = self.at(values)
        return _make_orbit(system, flow, self.k, self.seq, z, period, margin=margin)


class _FastFlow(LinearFlow):
    """LinearFlow whose matrix exponential uses the eigendecomposition of A when it is well
    conditioned (scipy's expm on tiny matrices can be very slow under BLAS thread contention)."""

    def __init__(self, system) -> None:
        super().__init__(system)
        lam, V = np.linalg.eig(self.A)
        self._ev = (lam, V, np.linalg.inv(V)) if np.linalg.cond(V) < 1e4 else None

    def E(self, dt: float) -> np.ndarray:
        if self._ev is None:
            return super().E(dt)
        lam, V, Vinv = self._ev
        return np.real((V * np.exp(lam * dt)) @ Vinv)


def _monodromy(orbit: PeriodicOrbit, flow: LinearFlow) -> np.ndarray:
    """:func:`~vibroimpact.analysis.monodromy` with a given flow."""
    m = orbit.n_impacts
    Mono = np.eye(2 * orbit.system.n_dof)
    for i in range(m):
        j = (i + 1) % m
        Mono = flow.E(orbit.durations[i]) @ Mono
        t_imp = orbit.t[j] + (orbit.period if j == 0 else 0.0)
        Mono = saltation_matrix(orbit.system, orbit.stops[j], t_imp, orbit.y_minus[j], flow) @ Mono
    return Mono


def _make_orbit(system, flow, k, seq, z, period, *, margin: bool = True) -> PeriodicOrbit:
    m = len(seq)
    dim = 2 * system.n_dof
    F, _ = _residual_and_jacobian(z, flow, seq, period)
    tt, ym = _unpack(np.asarray(z, float), m, dim)
    tt = tt - period * math.floor(tt[0] / period)
    yp = np.array([_reset_matrix(system, seq[j]) @ ym[j] for j in range(m)])
    dur = np.array([(tt[(j + 1) % m] + (period if j == m - 1 else 0.0)) - tt[j] for j in range(m)])
    if np.any(dur <= 0):
        raise NoOrbitError("the impacts of the orbit are not in time order")
    n = system.n_dof
    vm = np.array(
        [system.stops[seq[j]].side * ym[j, n + system.stops[seq[j]].dof] for j in range(m)]
    )
    orbit = PeriodicOrbit(
        system=system,
        period=period,
        k=k,
        stops=tuple(seq),
        t=tt,
        y_minus=np.array(ym),
        y_plus=yp,
        durations=dur,
        v_minus=vm,
        margin=math.inf,
        residual=float(np.max(np.abs(F))),
        info={"from": "continuation"},
    )
    if margin:
        orbit = PeriodicOrbit(**{**orbit.__dict__, "margin": gap_margin(orbit, flow)})
    return orbit


def _multipliers(M: np.ndarray) -> np.ndarray:
    mu = np.linalg.eigvals(M)
    return mu[np.argsort(-np.abs(mu))]


def _ns_test(mu: np.ndarray) -> float:
    """prod_{i<j} (mu_i mu_j - 1): zero where two multipliers have product 1."""
    out = 1.0 + 0j
    for i in range(mu.size):
        for j in range(i + 1, mu.size):
            out *= mu[i] * mu[j] - 1.0
    return float(out.real)


def _state_scale(orbit: PeriodicOrbit) -> np.ndarray:
    ts = orbit.t[0] + np.linspace(0.0, orbit.period, 129)[:-1]
    amp = np.max(np.abs(orbit.state(ts)), axis=0)
    return np.maximum(amp, 1e-9 * max(float(np.max(amp)), 1e-300))


def _z_of(orbit: PeriodicOrbit) -> np.ndarray:
    return np.concatenate([np.asarray(orbit.t, float), np.asarray(orbit.y_minus, float).ravel()])


# --- Newton, tangents ------------------------------------------------------------------------
class _NoConvergence(Exception):
    pass


def _newton(fun, x, tol=_NEWTON_TOL, max_iter=_NEWTON_MAX_ITER):
    """Newton on fun(x) -> (r, J) with square J; returns (x, iterations)."""
    for it in range(1, max_iter + 1):
        try:
            r, J = fun(x)
        except (NoOrbitError, ParameterError, np.linalg.LinAlgError) as exc:
            raise _NoConvergence(str(exc)) from exc
        if not np.all(np.isfinite(r)):
            raise _NoConvergence("non-finite residual")
        try:
            dx = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError as exc:
            raise _NoConvergence("singular Jacobian") from exc
        if not np.all(np.isfinite(dx)):
            raise _NoConvergence("non-finite update")
        x = x + dx
        if np.max(np.abs(dx)) < tol:
            return x, it
    raise _NoConvergence(f"Newton did not converge in {max_iter} iterations")


def _bordered_tangent(J: np.ndarray, T_prev: np.ndarray) -> np.ndarray:
    A = np.vstack([J, T_prev])
    rhs = np.zeros(A.shape[0])
    rhs[-1] = 1.0
    t = np.linalg.solve(A, rhs)
    return t / np.linalg.norm(t)


class _Problem:
    """An underdetermined system r(x) = 0 (size N - 1 in N scaled unknowns) to continue."""

    N: int

    def rj(self, x):  # pragma: no cover - interface
        raise NotImplementedError

    def on_frame(self, xa, Ta, sigma, guess):
        """The solution with Ta . (x - xa) = sigma, by Newton from ``guess``."""

        def fun(x):
            r, J = self.rj(x)
            return np.append(r, Ta @ (x - xa) - sigma), np.vstack([J, Ta])

        return _newton(fun, guess)

    def tangent(self, x, T_prev):
        _, J = self.rj(x)
        return _bordered_tangent(J, T_prev)


# --- the one-parameter problem ----------------------------------------------------------------
class _OrbitProblem(_Problem):
    def __init__(self, family: _Family, zscale, pscale: float, delayed: bool, N_cheb: int):
        self.fam = family
        self.Dz = np.asarray(zscale, float)
        self.Dp = float(pscale)
        self.D = np.append(self.Dz, self.Dp)
        self.N = family.nz + 1
        self.delayed = delayed
        self.N_cheb = N_cheb

    def unscale(self, x):
        X = x * self.D
        return X[:-1], float(X[-1])

    def scale(self, z, p):
        return np.append(z, p) / self.D

    def rj(self, x):
        z, p = self.unscale(x)
        F, Jz = self.fam.F(z, (p,))
        Fp = self.fam.dF_dp(z, (p,), 0, 1e-7 * self.Dp)
        return F, np.hstack([Jz * self.Dz, (Fp * self.Dp)[:, None]])

    def param(self, x) -> float:
        return float(x[-1] * self.Dp)

    def node(self, x, T, arclength):
        z, p = self.unscale(x)
        orbit = self.fam.orbit(z, (p,))
        M = _monodromy(orbit, self.fam.at((p,))[2])
        mu = _multipliers(M)
        I2 = np.eye(M.shape[0])
        spec = None
        system = orbit.system
        if (
            self.delayed
            and system.has_loop
            and math.isclose(system.delay, orbit.period, rel_tol=1e-10)
        ):
            spec = delayed_spectrum(orbit, N=self.N_cheb, n_show=4)
        test = {
            "fold": float(np.linalg.det(M - I2)),
            "period_doubling": float(np.linalg.det(M + I2)),
            "neimark_sacker": _ns_test(mu),
            "margin": float(orbit.margin),
            "v_minus": float(np.min(orbit.v_minus)),
            "turning": float(T[-1]),
        }
        return _Node(x=x, T=T, s=arclength, p=p, orbit=orbit, mu=mu, spec=spec, test=test)


@dataclass
class _Node:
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
        if self.stable_as is not None:
            return self.stable_as
        if self.spec is not None:
            return bool(self.spec.rate < 1.0)
        return bool(np.max(np.abs(self.mu)) < 1.0)


def _grazing_detail(orbit: PeriodicOrbit, kind: str) -> dict:
    if kind == "v_minus":
        return {"type": "v_minus", "impact": int(np.argmin(orbit.v_minus))}
    val, j, js, tau = _interior_minimum(orbit)
    return {"type": "interior", "flight": j, "stop": js, "time": tau, "margin": val}


def _interior_minimum(orbit: PeriodicOrbit, samples: int = 400):
    """(value, flight, stop, absolute time) of the smallest interior local minimum of a gap."""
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
        return bool(np.min(np.abs(mu - 1.0)) < _VERIFY_TOL)
    if kind == "period_doubling":
        return bool(np.min(np.abs(mu + 1.0)) < _VERIFY_TOL)
    if kind == "neimark_sacker":
        cplx = np.abs(mu.imag) > 1e-9
        return bool(np.any(cplx & (np.abs(np.abs(mu) - 1.0) < _VERIFY_TOL)))
    return True


def _continue(
    prob: _OrbitProblem,
    start: _Node,
    *,
    lo: float,
    hi: float,
    to: float,
    ds: float,
    ds_min: float,
    ds_max: float,
    max_steps: int,
    first: _Node | None = None,
):
    """The step loop; returns (nodes, status, message)."""
    nodes = [start]
    if first is not None:
        nodes.append(first)
    a = nodes[-1]
    name = prob.fam.names[0]
    status, message = BranchStatus.MAX_STEPS, f"stopped after max_steps = {max_steps} steps"
    steps = 0
    h = ds
    while steps < max_steps:
        pred = a.x + h * a.T
        try:
            xb, iters = prob.on_frame(a.x, a.T, h, pred)
            Tb = prob.tangent(xb, a.T)
            ok = (Tb @ a.T >= _MIN_COS and np.linalg.norm(xb - pred) <= 0.5 * h) or h <= ds_min
            b = prob.node(xb, Tb, a.s + h) if ok else None
        except (_NoConvergence, NoOrbitError, np.linalg.LinAlgError):
            ok, b = False, None
        if ok and np.isinf(a.test["margin"]) and b.test["margin"] < 0 and h > ds_min:
            ok = False  # a gap minimum appeared and crossed the stop within one step
        at_end = False
        if not ok:
            # a step that fails beyond ``to`` (``to`` at the edge of the valid range, R = 1, ...)
            b = _try_end(prob, a, h, to)
            if b is None:
                if h <= ds_min:
                    status = BranchStatus.NO_CONVERGENCE
                    message = f"no converged step down to ds_min at {name} = {a.p:.12g}"
                    break
                h = max(h / 2, ds_min)
                continue
            at_end, h, iters = True, float(a.T @ (b.x - a.x)), 99
        steps += 1
        terminal = None
        for ev in _events(prob, a, b, h, lo, hi, to):
            nodes.append(ev)
            if ev.kind in ("grazing", "_end"):
                terminal = ev
                break
        if terminal is None and at_end:
            nodes.append(b)
            status, message = BranchStatus.TO_REACHED, f"reached {to:.12g}"
            break
        if terminal is not None:
            if terminal.kind == "grazing":
                status = BranchStatus.GRAZING
                message = f"grazing ({terminal.info['type']}) at {name} = {terminal.p:.12g}"
            else:
                terminal.kind = None
                if math.isclose(terminal.p, to, rel_tol=0, abs_tol=1e-12 * max(1, abs(to))):
                    status, message = BranchStatus.TO_REACHED, f"reached {to:.12g}"
                else:
                    status = BranchStatus.LEFT_RANGE
                    message = (
                        f"the branch turned and left [{lo:.12g}, {hi:.12g}] at {terminal.p:.12g}"
                    )
            break
        nodes.append(b)
        a = b
        h = min(h * 1.6, ds_max) if iters <= 3 else (h * 0.7 if iters >= 7 else h)
        h = max(h, ds_min)
    return nodes, status, message


def _try_end(prob: _OrbitProblem, a: _Node, h: float, to: float) -> _Node | None:
    """The point at the parameter ``to`` if a step of size h along a's tangent would reach it."""
    dlam = (to - a.p) / prob.Dp
    if a.T[-1] == 0.0 or dlam / a.T[-1] < 0 or abs(dlam) > 1.5 * h * abs(a.T[-1]):
        return None
    e = np.zeros(prob.N)
    e[-1] = 1.0
    try:
        x, _ = prob.on_frame(a.x, e, dlam, a.x + (dlam / a.T[-1]) * a.T)
        x[-1] = to / prob.Dp
        node = prob.node(x, prob.tangent(x, a.T), a.s + float(np.linalg.norm(x - a.x)))
    except (_NoConvergence, NoOrbitError, np.linalg.LinAlgError, ParameterError):
        return None
    node.p = to
    return node


def _events(prob: _OrbitProblem, a: _Node, b: _Node, h: float, lo, hi, to):
    """The special points within the step a -> b, as nodes in arclength order."""
    cands = []  # (kind, test name)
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

    out = []
    for kind, test in cands:
        target = (hi if b.p > hi else lo) if test == "param" else 0.0

        def g(sigma, test=test, target=target):
            x = _point_at(prob, a, b, h, sigma)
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
            x = _point_at(prob, a, b, h, sig)
            node = prob.node(x, prob.tangent(x, a.T), a.s + sig)
        except (_NoConvergence, NoOrbitError, ValueError, np.linalg.LinAlgError):
            continue
        if test == "param":
            node.p = target
        if not _verify(kind, node.mu):
            continue
        node.kind = kind
        if kind == "grazing":
            node.info = _grazing_detail(node.orbit, test)
        out.append((sig, node))
    # a stability change of the delayed spectrum (not located precisely: see the module doc)
    if a.spec is not None and b.spec is not None:
        ra, rb = a.spec.rate - 1.0, b.spec.rate - 1.0
        if ra * rb < 0:
            sig = h * ra / (ra - rb)
            try:
                x = _point_at(prob, a, b, h, sig)
                node = prob.node(x, prob.tangent(x, a.T), a.s + sig)
                node.kind = "delayed_stability"
                node.info = {"interpolated": True}
                out.append((sig, node))
            except (_NoConvergence, NoOrbitError):
                pass
    out.sort(key=lambda item: item[0])
    return [n for _, n in out]


def _point_at(prob, a: _Node, b: _Node, h: float, sigma: float):
    if sigma <= 0.0:
        return a.x
    if sigma >= h:
        return b.x
    guess = a.x + (sigma / h) * (b.x - a.x)
    return prob.on_frame(a.x, a.T, sigma, guess)[0]


# --- results ---------------------------------------------------------------------------------
def _pad(rows, width, fill, dtype):
    out = np.full((len(rows), width), fill, dtype=dtype)
    for i, r in enumerate(rows):
        r = np.asarray(r)
        out[i, : r.size] = r
    return out


@dataclass(frozen=True)
class Branch:
    """A branch of periodic impact orbits, as data.

    Attributes
    ----------
    model : model
        The model at the start; the point i is ``model.replace(**{parameter: values[i]})``.
    parameter : str
    k : int
        Excitation periods per orbit period.
    stops : tuple of int
        The impact sequence.
    values : ndarray, shape (n,)
        Parameter values along the branch.
    arclength : ndarray, shape (n,)
        Scaled arclength from the start.
    t : ndarray, shape (n, m)
        Impact times in [0, P).
    y_minus : ndarray, shape (n, m, 2 n_dof)
        States just before the impacts.
    v_minus : ndarray, shape (n, m)
        Incoming velocities.
    impact_phase : ndarray, shape (n, m)
        omega t_j mod 2 pi.
    margin : ndarray, shape (n,)
        :func:`~vibroimpact.analysis.gap_margin` (inf: no interior minimum of a gap).
    multipliers : ndarray, shape (n, 2 n_dof), complex
        Floquet multipliers without the loop, by decreasing modulus.
    stable : ndarray, shape (n,), bool
        From the delayed rate where computed, else max |multiplier| < 1 (the branch point that
        starts a period-doubled branch, where a multiplier is exactly 1, takes its neighbour's).
    rate, radius_A, radius_B : ndarray, shape (n,)
        The delayed spectrum's rate and spectral radii (NaN where not computed).
    delayed_multipliers : ndarray, shape (n, 4), complex
        Dominant multipliers of piece A of the delayed map (NaN-padded).
    special : tuple of SpecialPoint
    status : BranchStatus
    message : str
    info : dict
    """

    model: Any
    parameter: str
    k: int
    stops: tuple[int, ...]
    values: np.ndarray
    arclength: np.ndarray
    t: np.ndarray
    y_minus: np.ndarray
    v_minus: np.ndarray
    impact_phase: np.ndarray
    margin: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    rate: np.ndarray
    radius_A: np.ndarray
    radius_B: np.ndarray
    delayed_multipliers: np.ndarray
    special: tuple[SpecialPoint, ...]
    status: BranchStatus
    message: str
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.values.size)

    def special_points(self, kind: str | None = None) -> list[SpecialPoint]:
        """The special points (of one ``kind``), in order along the branch."""
        return [sp for sp in self.special if kind is None or sp.kind == kind]

    def model_at(self, i: int):
        """The model at point i."""
        return self.model.replace(**{self.parameter: float(self.values[i])})

    def orbit(self, i: int) -> PeriodicOrbit:
        """The periodic orbit at point i (rebuilt from the stored impacts, exact)."""
        model = self.model_at(i)
        system = model.system()
        flow = _FastFlow(system)
        period = 2 * math.pi * self.k / system.omega
        z = np.concatenate([self.t[i], self.y_minus[i].ravel()])
        return _make_orbit(system, flow, self.k, self.stops, z, period)

    @property
    def max_abs_multiplier(self) -> np.ndarray:
        return np.max(np.abs(self.multipliers), axis=1)

    def to_dataset(self):
        """The branch as an :class:`xarray.Dataset` (dims point, impact, multiplier, special).

        Complex numbers are stored as ``*_real`` and ``*_imag`` pairs; ``stable`` as int8.
        """
        import xarray as xr

        from .._version import __version__
        from ..io import model_parameters

        sp = self.special
        n_state = self.y_minus.shape[2]
        data = {
            "arclength": (("point",), self.arclength),
            "t_impact": (("point", "impact"), self.t),
            "y_minus": (("point", "impact", "state"), self.y_minus),
            "v_minus": (("point", "impact"), self.v_minus),
            "impact_phase": (("point", "impact"), self.impact_phase),
            "margin": (("point",), self.margin),
            "multiplier_real": (("point", "multiplier"), self.multipliers.real),
            "multiplier_imag": (("point", "multiplier"), self.multipliers.imag),
            "max_abs_multiplier": (("point",), self.max_abs_multiplier),
            "stable": (("point",), self.stable.astype(np.int8)),
            "rate": (("point",), self.rate),
            "radius_A": (("point",), self.radius_A),
            "radius_B": (("point",), self.radius_B),
            "delayed_multiplier_real": (("point", "delayed"), self.delayed_multipliers.real),
            "delayed_multiplier_imag": (("point", "delayed"), self.delayed_multipliers.imag),
            "special_kind": (("special",), np.array([s.kind for s in sp], dtype=object)),
            "special_parameter": (("special",), np.array([s.parameter for s in sp], float)),
            "special_index": (("special",), np.array([s.index for s in sp], np.int64)),
            "special_info": (
                ("special",),
                np.array([json.dumps(_plain(s.info)) for s in sp], dtype=object),
            ),
        }
        coords = {self.parameter: (("point",), self.values), "state": np.arange(n_state)}
        attrs = {
            "format": "vibroimpact-branch",
            "format_version": 1,
            "vibroimpact_version": __version__,
            "parameter": self.parameter,
            "k": int(self.k),
            "stops": json.dumps(list(self.stops)),
            "status": self.status.value,
            "message": self.message,
            "model_class": type(self.model).__name__,
            "model_module": type(self.model).__module__,
            "model_parameters": json.dumps(model_parameters(self.model)),
            "info": json.dumps(_plain(self.info)),
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def save(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dataset` to a NetCDF file, atomically; see :func:`load_branch`."""
        from ..io import atomic_path

        path = Path(path)
        if path.suffix.lower() != ".nc":
            raise ParameterError("path", str(path), "must end in .nc")
        ds = self.to_dataset()
        enc = {k: {"_FillValue": None} for k, v in ds.variables.items() if v.dtype.kind == "f"}
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf", encoding=enc)
        return path


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else str(v)
    if isinstance(value, (bool, int, str)) or value is None:
        return value
    return repr(value)


def load_branch(path: str | os.PathLike) -> Branch:
    """Read a :class:`Branch` written by :meth:`Branch.save`."""
    import xarray as xr

    from ..io import _rebuild_model, _strings

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        ds = ds.load()
    a = ds.attrs
    if a.get("format") != "vibroimpact-branch":
        raise ParameterError("path", str(path), "not a vibroimpact branch file")
    model = _rebuild_model(a["model_class"], a["model_module"], json.loads(a["model_parameters"]))
    name = a["parameter"]
    base = dict(
        model=model,
        parameter=name,
        k=int(a["k"]),
        stops=tuple(json.loads(a["stops"])),
        values=_frozen(ds[name].values),
        arclength=_frozen(ds["arclength"].values),
        t=_frozen(ds["t_impact"].values),
        y_minus=_frozen(ds["y_minus"].values),
        v_minus=_frozen(ds["v_minus"].values),
        impact_phase=_frozen(ds["impact_phase"].values),
        margin=_frozen(ds["margin"].values),
        multipliers=_frozen(ds["multiplier_real"].values + 1j * ds["multiplier_imag"].values),
        stable=_frozen(ds["stable"].values.astype(bool)),
        rate=_frozen(ds["rate"].values),
        radius_A=_frozen(ds["radius_A"].values),
        radius_B=_frozen(ds["radius_B"].values),
        delayed_multipliers=_frozen(
            ds["delayed_multiplier_real"].values + 1j * ds["delayed_multiplier_imag"].values
        ),
        special=(),
        status=BranchStatus(a["status"]),
        message=a["message"],
        info=json.loads(a["info"]),
    )
    br = Branch(**base)
    special = []
    kinds = _strings(ds["special_kind"].values)
    infos = _strings(ds["special_info"].values)
    for kind, p, idx, inf in zip(
        kinds, ds["special_parameter"].values, ds["special_index"].values, infos, strict=True
    ):
        orb = br.orbit(int(idx))
        special.append(
            SpecialPoint(
                kind, float(p), int(idx), orb, _frozen(br.multipliers[int(idx)]), json.loads(inf)
            )
        )
    return Branch(**{**base, "special": tuple(special)})


def _build_branch(prob: _OrbitProblem, model, nodes, status, message, info) -> Branch:
    name = prob.fam.names[0]
    special = []
    for i, nd in enumerate(nodes):
        if nd.kind is not None:
            special.append(
                SpecialPoint(nd.kind, float(nd.p), i, nd.orbit, _frozen(nd.mu), dict(nd.info))
            )
    nan = math.nan
    return Branch(
        model=model,
        parameter=name,
        k=prob.fam.k,
        stops=prob.fam.seq,
        values=_frozen([nd.p for nd in nodes]),
        arclength=_frozen([nd.s for nd in nodes]),
        t=_frozen([nd.orbit.t for nd in nodes]),
        y_minus=_frozen([nd.orbit.y_minus for nd in nodes]),
        v_minus=_frozen([nd.orbit.v_minus for nd in nodes]),
        impact_phase=_frozen([nd.orbit.impact_phase for nd in nodes]),
        margin=_frozen([nd.orbit.margin for nd in nodes]),
        multipliers=_frozen(np.array([nd.mu for nd in nodes], dtype=complex)),
        stable=_frozen(np.array([nd.stable for nd in nodes], dtype=bool)),
        rate=_frozen([nd.spec.rate if nd.spec else nan for nd in nodes]),
        radius_A=_frozen([nd.spec.radius["A"] if nd.spec else nan for nd in nodes]),
        radius_B=_frozen([nd.spec.radius["B"] if nd.spec else nan for nd in nodes]),
        delayed_multipliers=_frozen(
            _pad(
                [nd.spec.multipliers["A"][:4] if nd.spec else [] for nd in nodes],
                4,
                complex(nan, nan),
                complex,
            )
        ),
        special=tuple(special),
        status=status,
        message=message,
        info=info,
    )


def _steps(lam0: float, to: float, ds, ds_min, ds_max, scale: float):
    span = abs(to - lam0)
    ds = span / 50 if ds is None else check_real("ds", ds, gt=0.0)
    ds_max = max(span / 20, ds) if ds_max is None else check_real("ds_max", ds_max, gt=0.0)
    ds_min = min(1e-6 * span, ds) if ds_min is None else check_real("ds_min", ds_min, gt=0.0)
    if not ds_min <= ds <= ds_max:
        raise ParameterError("ds", (ds_min, ds, ds_max), "must satisfy ds_min <= ds <= ds_max")
    return ds / scale, ds_min / scale, ds_max / scale


# --- public entry points ---------------------------------------------------------------------
def continue_orbit(
    model: Any,
    parameter: str,
    to: float,
    *,
    orbit: PeriodicOrbit | None = None,
    ds: float | None = None,
    ds_min: float | None = None,
    ds_max: float | None = None,
    max_steps: int = 400,
    delayed: bool = True,
    N: int = 16,
) -> Branch:
    """Follow a periodic impact orbit as ``parameter`` goes from its model value to ``to``.

    Pseudo-arclength continuation of the shooting equations of
    :func:`~vibroimpact.analysis.find_periodic_orbit` (see the module docstring). The period
    P = 2 pi k / omega follows omega; for OneDOF and TwoDOF the delay T = 2 pi k / omega follows
    through ``model.replace``.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The model at the start.
    parameter : str
        Any real model parameter ('omega_ratio', 'omega', 'R', 's', 'y0', 'p', 'q', ...).
    to : float
        The end value. The branch stops there, at a grazing point, or where it turns back out of
        the interval between the start value and ``to``.
    orbit : PeriodicOrbit, optional
        The orbit at the start (default: :func:`find_periodic_orbit` of ``model``).
    ds, ds_min, ds_max : float, optional
        Arclength steps in units of the parameter (defaults: the span |to - start| / 50,
        / 1e6 and / 20).
    max_steps : int
    delayed : bool
        Compute the delayed spectrum (rate, radii) at each point when the model has a loop.
    N : int
        Chebyshev degree of :func:`~vibroimpact.analysis.delayed_spectrum`.

    Returns
    -------
    Branch
        Points in arclength order; special points located to ~1e-12 in the parameter.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> br = continue_orbit(vi.preset("paper-1dof"), "omega_ratio", 0.95)
    >>> br.status.value, round(float(br.values[-1]), 12)
    ('to_reached', 0.95)
    """
    _check_parameter(model, parameter)
    lam0 = _model_values(model, (parameter,))[0]
    to = check_real("to", to)
    if to == lam0:
        raise ParameterError("to", to, f"must differ from the start value {parameter} = {lam0!r}")
    max_steps = check_int("max_steps", max_steps, ge=1)
    N = check_int("N", N, ge=2)
    if parameter == "omega_ratio" and getattr(model, "omega_ratio", 0) is None:
        model = model.replace(omega_ratio=lam0)
    if parameter == "omega" and getattr(model, "omega", 0) is None:
        model = model.replace(omega=lam0)
    if orbit is None:
        orbit = find_periodic_orbit(model)
    fam = _Family(model, (parameter,), orbit.k, orbit.stops)
    orbit = find_periodic_orbit(model, k=orbit.k, guess=orbit)
    if not orbit.admissible:
        warnings.warn(
            f"the start orbit is not admissible (margin {orbit.margin:.3g}, v_minus "
            f"{np.min(orbit.v_minus):.3g}): grazing cannot be detected along its branch",
            stacklevel=2,
        )
    span = abs(to - lam0)
    prob = _OrbitProblem(
        fam,
        np.concatenate([np.full(fam.m, orbit.period), np.tile(_state_scale(orbit), fam.m)]),
        span,
        delayed,
        N,
    )
    h, h_min, h_max = _steps(lam0, to, ds, ds_min, ds_max, span)
    x0 = prob.scale(_z_of(orbit), lam0)
    e = np.zeros(prob.N)
    e[-1] = 1.0
    T0 = prob.tangent(x0, e)
    T0 = T0 if T0[-1] * (to - lam0) > 0 else -T0
    start = prob.node(x0, T0, 0.0)
    nodes, status, message = _continue(
        prob,
        start,
        lo=min(lam0, to),
        hi=max(lam0, to),
        to=to,
        ds=h,
        ds_min=h_min,
        ds_max=h_max,
        max_steps=max_steps,
    )
    return _build_branch(
        prob, model, nodes, status, message, {"start": lam0, "to": to, "steps": len(nodes) - 1}
    )


def _doubled_z(orbit: PeriodicOrbit) -> tuple[np.ndarray, tuple[int, ...]]:
    t2 = np.concatenate([orbit.t, orbit.t + orbit.period])
    y2 = np.concatenate([orbit.y_minus, orbit.y_minus])
    return np.concatenate([t2, y2.ravel()]), tuple(orbit.stops) * 2


def continue_period_doubled(
    branch: Branch,
    point: SpecialPoint | None = None,
    to: float | None = None,
    *,
    amplitude: float | None = None,
    ds: float | None = None,
    ds_min: float | None = None,
    ds_max: float | None = None,
    max_steps: int = 400,
    delayed: bool = True,
    N: int = 16,
) -> Branch:
    """Switch at a period doubling of ``branch`` to the orbit of twice the period; continue it.

    At the period doubling the orbit traversed twice solves the shooting equations with 2k
    excitation periods and the doubled impact sequence, whose Jacobian is singular there: its
    kernel is the -1 eigenvector carried over the two periods, with opposite signs in the two
    halves. The guess is that orbit perturbed along the kernel by ``amplitude`` (scaled units);
    Newton with the amplitude held fixed finds the parameter on the side where the doubled
    orbit exists; the point is checked with ``find_periodic_orbit(..., k=2k, guess=(t pair,
    y_minus pair, stops pair))`` and continued towards ``to``.

    Parameters
    ----------
    branch : Branch
    point : SpecialPoint, optional
        A 'period_doubling' point of ``branch`` (default: the first).
    to : float, optional
        Where to continue the doubled branch (default: the branch's start value, i.e. back
        across the doubling's side where the doubled orbit lives, when it does).
    amplitude : float, optional
        Size of the first step along the kernel, in scaled units (default ds / span, at least
        1e-3).

    Returns
    -------
    Branch
        Starting at the period-doubling point (row 0, a 'branch_point' special point).

    Notes
    -----
    With a delay loop the doubled orbit (period 2P != T) is an orbit of the system without the
    loop only: the loop acts on it. Its stability flags then come from its own multipliers.
    """
    if point is None:
        pds = branch.special_points("period_doubling")
        if not pds:
            raise ParameterError("branch", branch.parameter, "has no period-doubling point")
        point = pds[0]
    if point.kind != "period_doubling":
        raise ParameterError("point", point.kind, "must be a 'period_doubling' point")
    name = branch.parameter
    lam_pd = float(point.parameter)
    model = branch.model.replace(**{name: lam_pd})
    if model.system().has_loop:
        warnings.warn(
            "the doubled orbit is an orbit of the system without the delay loop", stacklevel=2
        )
    to = float(branch.values[0]) if to is None else check_real("to", to)
    span = abs(to - lam_pd)
    if span == 0:
        raise ParameterError("to", to, "must differ from the period-doubling value")
    orb1 = point.orbit
    z2, seq2 = _doubled_z(orb1)
    fam = _Family(model, (name,), 2 * orb1.k, seq2)
    zscale = np.concatenate([np.full(fam.m, 2 * orb1.period), np.tile(_state_scale(orb1), fam.m)])
    prob = _OrbitProblem(fam, zscale, span, delayed, N)
    h, h_min, h_max = _steps(lam_pd, to, ds, ds_min, ds_max, span)
    x_pd = prob.scale(z2, lam_pd)
    _, Jhat = prob.rj(x_pd)
    # the kernel of the doubled shooting Jacobian (z part): the -1 eigenvector over two periods
    _, sv, Vt = np.linalg.svd(Jhat[:, :-1])
    phi = Vt[-1]
    if sv[-1] > 1e-6 * sv[0]:
        raise NoOrbitError(
            "the doubled shooting Jacobian is not singular at the point: not a period doubling"
        )
    T = np.append(phi, 0.0)
    amp = max(h, 1e-3) if amplitude is None else check_real("amplitude", amplitude, gt=0.0)
    try:
        x1, _ = prob.on_frame(x_pd, T, amp, x_pd + amp * T)
    except _NoConvergence as exc:
        raise NoOrbitError(f"no doubled orbit next to the period doubling ({exc})") from exc
    z1, lam1 = prob.unscale(x1)
    # check it with the standard solver at that parameter
    m1 = model.replace(**{name: lam1})
    t1, y1 = _unpack(z1, fam.m, fam.dim)
    try:
        checked = find_periodic_orbit(m1, k=fam.k, guess=(t1, y1, seq2))
        dist = float(np.max(np.abs(checked.y_minus - y1) / np.tile(_state_scale(orb1), (fam.m, 1))))
    except NoOrbitError:  # ill-conditioned so close to the branch point: keep the bordered one
        dist = math.nan
    if (lam1 - lam_pd) * (to - lam_pd) < 0:
        raise NoOrbitError(
            f"the doubled orbit bifurcates towards {name} {'<' if lam1 < lam_pd else '>'} "
            f"{lam_pd:.12g}, away from to = {to:.12g}"
        )
    d = x1 - x_pd
    T1 = prob.tangent(x1, d / np.linalg.norm(d))
    start = prob.node(x_pd, d / np.linalg.norm(d), 0.0)
    start.kind = "branch_point"
    start.info = {"from": "period_doubling", "parameter": lam_pd}
    first = prob.node(x1, T1, float(np.linalg.norm(d)))
    # at the branch point itself a multiplier is exactly 1: draw it as its neighbour
    start.stable_as = first.stable
    nodes, status, message = _continue(
        prob,
        start,
        lo=min(lam_pd, to),
        hi=max(lam_pd, to),
        to=to,
        ds=h,
        ds_min=h_min,
        ds_max=h_max,
        max_steps=max_steps,
        first=first,
    )
    return _build_branch(
        prob,
        model,
        nodes,
        status,
        message,
        {
            "start": lam_pd,
            "to": to,
            "from": "period_doubling",
            "steps": len(nodes) - 1,
            "check_distance": dist,
        },
    )


# --- two-parameter continuation of special points ---------------------------------------------
@dataclass(frozen=True)
class SpecialCurve:
    """A curve of special points in two parameters.

    Attributes
    ----------
    kind : str
    param1, param2 : str
    values1, values2 : ndarray, shape (n,)
        The curve.
    v_minus, impact_phase : ndarray, shape (n, m)
    grazing_time : ndarray, shape (n,)
        For interior grazing: the absolute time of the tangency (NaN otherwise).
    margin : ndarray, shape (n,)
        :func:`~vibroimpact.analysis.gap_margin` of the orbit (~0 on a grazing curve; a
        negative margin on another curve means its orbits are not admissible there).
    multipliers : ndarray, shape (n, 2 n_dof), complex
    status : BranchStatus
    message : str
    """

    model: Any
    kind: str
    param1: str
    param2: str
    k: int
    stops: tuple[int, ...]
    values1: np.ndarray
    values2: np.ndarray
    t: np.ndarray
    y_minus: np.ndarray
    v_minus: np.ndarray
    impact_phase: np.ndarray
    grazing_time: np.ndarray
    margin: np.ndarray
    multipliers: np.ndarray
    status: BranchStatus
    message: str
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.values1.size)

    def model_at(self, i: int):
        return self.model.replace(
            **{self.param1: float(self.values1[i]), self.param2: float(self.values2[i])}
        )

    def orbit(self, i: int) -> PeriodicOrbit:
        system = self.model_at(i).system()
        period = 2 * math.pi * self.k / system.omega
        z = np.concatenate([self.t[i], self.y_minus[i].ravel()])
        return _make_orbit(system, _FastFlow(system), self.k, self.stops, z, period)

    def to_dataset(self):
        import xarray as xr

        from .._version import __version__
        from ..io import model_parameters

        data = {
            self.param1: (("point",), self.values1),
            self.param2: (("point",), self.values2),
            "t_impact": (("point", "impact"), self.t),
            "y_minus": (("point", "impact", "state"), self.y_minus),
            "v_minus": (("point", "impact"), self.v_minus),
            "impact_phase": (("point", "impact"), self.impact_phase),
            "grazing_time": (("point",), self.grazing_time),
            "margin": (("point",), self.margin),
            "multiplier_real": (("point", "multiplier"), self.multipliers.real),
            "multiplier_imag": (("point", "multiplier"), self.multipliers.imag),
        }
        attrs = {
            "format": "vibroimpact-special-curve",
            "format_version": 1,
            "vibroimpact_version": __version__,
            "kind": self.kind,
            "param1": self.param1,
            "param2": self.param2,
            "k": int(self.k),
            "stops": json.dumps(list(self.stops)),
            "status": self.status.value,
            "message": self.message,
            "model_class": type(self.model).__name__,
            "model_parameters": json.dumps(model_parameters(self.model)),
        }
        return xr.Dataset(data, attrs=attrs)

    def save(self, path: str | os.PathLike) -> Path:
        from ..io import atomic_path

        path = Path(path)
        ds = self.to_dataset()
        enc = {k: {"_FillValue": None} for k, v in ds.variables.items() if v.dtype.kind == "f"}
        with atomic_path(path) as tmp:
            ds.to_netcdf(tmp, engine="h5netcdf", encoding=enc)
        return path


class _SpecialProblem(_Problem):
    """F(z; p1, p2) = 0 plus the defining condition(s) of the special point."""

    def __init__(self, fam: _Family, kind: str, detail: dict, zscale, scales, vscale):
        self.fam, self.kind, self.detail = fam, kind, detail
        self.extra_time = kind == "grazing" and detail.get("type") == "interior"
        self.Dz = np.asarray(zscale, float)
        self.D = np.concatenate([self.Dz, [zscale[0]] if self.extra_time else [], scales])
        self.N = self.D.size
        self.nz = fam.nz
        self.vscale = vscale

    def split(self, x):
        X = x * self.D
        z = X[: self.nz]
        tau = float(X[self.nz]) if self.extra_time else math.nan
        return z, tau, (float(X[-2]), float(X[-1]))

    def param(self, x) -> float:
        return float(x[-1] * self.D[-1])

    def conditions(self, x) -> np.ndarray:
        z, tau, vals = self.split(x)
        fam = self.fam
        _, system, flow, period = fam.at(vals)
        if self.kind == "grazing":
            t, ym = _unpack(z, fam.m, fam.dim)
            if not self.extra_time:
                j = self.detail["impact"]
                st = system.stops[fam.seq[j]]
                return np.array([st.side * ym[j, fam.n + st.dof] / self.vscale[st.dof]])
            j, js = self.detail["flight"], self.detail["stop"]
            st = system.stops[js]
            y0 = _reset_matrix(system, fam.seq[j]) @ ym[j]
            y = flow.propagate(t[j], y0, tau)
            return np.array(
                [
                    st.side * (st.position - y[st.dof]) / self.pscale(st.dof),
                    y[fam.n + st.dof] / self.vscale[st.dof],
                ]
            )
        orbit = _make_orbit(system, flow, fam.k, fam.seq, z, period, margin=False)
        M = _monodromy(orbit, flow)
        I2 = np.eye(M.shape[0])
        if self.kind == "fold":
            return np.array([np.linalg.det(M - I2)])
        if self.kind == "period_doubling":
            return np.array([np.linalg.det(M + I2)])
        return np.array([_ns_test(_multipliers(M))])

    def pscale(self, dof: int) -> float:
        return float(self.Dz[self.fam.m + dof])

    def rj(self, x):
        z, tau, vals = self.split(x)
        F, Jz = self.fam.F(z, vals)
        cols = [Jz * self.Dz]
        if self.extra_time:
            cols.append(np.zeros((F.size, 1)))
        for i in range(2):
            cols.append(
                (self.fam.dF_dp(z, vals, i, 1e-7 * self.D[-2 + i]) * self.D[-2 + i])[:, None]
            )
        J = np.hstack(cols)
        g = self.conditions(x)
        Jg = np.empty((g.size, self.N))
        h = 1e-7
        for c in range(self.N):
            e = np.zeros(self.N)
            e[c] = h
            Jg[:, c] = (self.conditions(x + e) - self.conditions(x - e)) / (2 * h)
        return np.concatenate([F, g]), np.vstack([J, Jg])


def continue_special_point(
    model: Any,
    kind: str,
    param1: str,
    param2: str,
    to2: float,
    *,
    point: SpecialPoint | None = None,
    to1: float | None = None,
    orbit: PeriodicOrbit | None = None,
    ds: float | None = None,
    ds_min: float | None = None,
    ds_max: float | None = None,
    max_steps: int = 200,
) -> SpecialCurve:
    """Follow a grazing, fold, period-doubling or Neimark-Sacker point in two parameters.

    The unknowns are the shooting vector, both parameters and, for a grazing at an interior
    minimum of a gap, the grazing time tau; the equations are the shooting equations and the
    defining condition: gap(tau) = 0 and gap'(tau) = 0 (interior grazing), v_minus = 0
    (zero-velocity impact), det(M - I) = 0 (fold), det(M + I) = 0 (period doubling) or
    prod (mu_i mu_j - 1) = 0 (Neimark-Sacker), with the pseudo-arclength condition as ``param2``
    goes from its value to ``to2``.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        Gives the value of ``param2`` at the start (and of ``param1`` with ``to1``).
    kind : {'grazing', 'fold', 'period_doubling', 'neimark_sacker'}
    param1 : str
        The parameter in which the point was located (solved for along the curve).
    param2 : str
        The parameter that is varied, from its model value to ``to2``.
    point : SpecialPoint, optional
        The start: a special point of a branch in ``param1`` of this model. Without it, the
        branch ``continue_orbit(model, param1, to1, orbit=orbit)`` is computed and its first
        point of ``kind`` taken.
    ds, ds_min, ds_max : float, optional
        Arclength steps in units of ``param2``.

    Returns
    -------
    SpecialCurve
    """
    if kind not in ("grazing", "fold", "period_doubling", "neimark_sacker"):
        raise ParameterError(
            "kind", kind, "must be 'grazing', 'fold', 'period_doubling' or 'neimark_sacker'"
        )
    for name in (param1, param2):
        _check_parameter(model, name)
    if param1 == param2:
        raise ParameterError("param2", param2, "must differ from param1")
    if point is None:
        if to1 is None:
            raise ParameterError("to1", None, "give point= or to1= (where to search in param1)")
        br = continue_orbit(model, param1, to1, orbit=orbit, delayed=False)
        pts = br.special_points(kind)
        if not pts:
            raise NoOrbitError(
                f"no {kind} point on the branch in {param1} up to {to1!r}: {br.message}"
            )
        point = pts[0]
    if point.kind != kind:
        raise ParameterError("point", point.kind, f"must be a {kind!r} point")
    lam2 = _model_values(model, (param2,))[0]
    to2 = check_real("to2", to2)
    if to2 == lam2:
        raise ParameterError("to2", to2, f"must differ from {param2} = {lam2!r}")
    lam1 = float(point.parameter)
    model = model.replace(**{param1: lam1})
    orb = point.orbit
    fam = _Family(model, (param1, param2), orb.k, orb.stops)
    amp = _state_scale(orb)
    zscale = np.concatenate([np.full(fam.m, orb.period), np.tile(amp, fam.m)])
    span2 = abs(to2 - lam2)
    scale1 = max(abs(lam1), 1e-300) * 0.1
    detail = dict(point.info)
    vscale = amp[fam.n :]
    prob = _SpecialProblem(fam, kind, detail, zscale, np.array([scale1, span2]), vscale)
    x = (
        np.concatenate([_z_of(orb), [detail["time"]] if prob.extra_time else [], [lam1, lam2]])
        / prob.D
    )
    # polish the start on the defining equations with param2 fixed
    e = np.zeros(prob.N)
    e[-1] = 1.0
    try:
        x, _ = prob.on_frame(x, e, 0.0, x)
    except _NoConvergence as exc:
        raise NoOrbitError(
            f"the {kind} point does not solve its defining equations ({exc})"
        ) from exc
    h, h_min, h_max = _steps(lam2, to2, ds, ds_min, ds_max, span2)
    T = prob.tangent(x, e)
    T = T if T[-1] * (to2 - lam2) > 0 else -T
    lo, hi = min(lam2, to2), max(lam2, to2)
    rows = [x]
    status, message = BranchStatus.MAX_STEPS, f"stopped after max_steps = {max_steps} steps"
    steps = 0
    while steps < max_steps:
        pred = x + h * T
        try:
            xb, iters = prob.on_frame(x, T, h, pred)
            Tb = prob.tangent(xb, T)
            ok = (Tb @ T >= _MIN_COS and np.linalg.norm(xb - pred) <= 0.5 * h) or h <= h_min
            if ok:
                z, _, vals = prob.split(xb)
                fam.orbit(z, vals, margin=False)
        except (_NoConvergence, NoOrbitError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            if h <= h_min:
                status, message = BranchStatus.NO_CONVERGENCE, "no converged step down to ds_min"
                break
            h = max(h / 2, h_min)
            continue
        steps += 1
        pb = prob.param(xb)
        if pb > hi or pb < lo:
            target = hi if pb > hi else lo
            hh = h

            def g(sig, xa=x, Ta=T, xb=xb, hh=hh, target=target):
                guess = xa + (sig / hh) * (xb - xa)
                return prob.param(prob.on_frame(xa, Ta, sig, guess)[0]) - target

            try:
                sig = brentq(g, 0.0, hh, xtol=1e-14 * hh)
                xe = prob.on_frame(x, T, sig, x + (sig / hh) * (xb - x))[0]
                xe[-1] = target / prob.D[-1]
                rows.append(xe)
            except (_NoConvergence, ValueError):
                rows.append(xb)
            if math.isclose(target, to2):
                status, message = BranchStatus.TO_REACHED, f"reached {param2} = {to2:.12g}"
            else:
                status, message = BranchStatus.LEFT_RANGE, f"the curve turned back past {lam2!r}"
            break
        rows.append(xb)
        x, T = xb, Tb
        h = min(h * 1.6, h_max) if iters <= 3 else (h * 0.7 if iters >= 7 else h)
    orbits, v1, v2, taus = [], [], [], []
    for r in rows:
        z, tau, vals = prob.split(r)
        orbits.append(fam.orbit(z, vals))
        v1.append(vals[0])
        v2.append(vals[1])
        taus.append(tau)
    mus = [_multipliers(_monodromy(o, _FastFlow(o.system))) for o in orbits]
    return SpecialCurve(
        model=model,
        kind=kind,
        param1=param1,
        param2=param2,
        k=fam.k,
        stops=fam.seq,
        values1=_frozen(v1),
        values2=_frozen(v2),
        t=_frozen([o.t for o in orbits]),
        y_minus=_frozen([o.y_minus for o in orbits]),
        v_minus=_frozen([o.v_minus for o in orbits]),
        impact_phase=_frozen([o.impact_phase for o in orbits]),
        grazing_time=_frozen(taus),
        margin=_frozen([o.margin for o in orbits]),
        multipliers=_frozen(np.array(mus, dtype=complex)),
        status=status,
        message=message,
        info={"detail": _plain(detail)},
    )
