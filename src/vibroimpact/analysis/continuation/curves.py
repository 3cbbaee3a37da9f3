"""Two-parameter curves of special points: :func:`continue_special_point`."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import brentq

from ...errors import NoOrbitError, ParameterError, check_real
from ...serialize import to_json
from ..orbits import PeriodicOrbit, monodromy, orbit_from_shooting
from ..shooting import reset_matrix, sorted_multipliers, split_unknowns
from .corrector import MIN_COS, ArclengthProblem, NoConvergence, next_step
from .detection import ns_test
from .family import FastFlow, OrbitFamily, check_parameter, frozen, model_values, state_scale, z_of
from .one_parameter import continue_orbit
from .options import ContinuationOptions
from .results import BranchStatus, SpecialCurve, SpecialPoint

if TYPE_CHECKING:
    from ...models import Model

__all__ = ["continue_special_point", "SpecialProblem"]

_DEFAULT_STEPS = 200
_CURVE_KINDS = ("grazing", "fold", "period_doubling", "neimark_sacker")


class SpecialProblem(ArclengthProblem):
    """F(z; p1, p2) = 0 plus the defining condition(s) of the special point.

    Parameters
    ----------
    fam : OrbitFamily
        With the two parameter names.
    kind : str
        The special point's kind.
    detail : dict
        Its ``info`` (which impact or flight grazes).
    zscale : ndarray
        Scale of each shooting unknown.
    scales : ndarray, shape (2,)
        Scales of the two parameters.
    vscale : ndarray
        Scale of each velocity component.
    """

    def __init__(
        self, fam: OrbitFamily, kind: str, detail: dict, zscale: Any, scales: Any, vscale: Any
    ) -> None:
        self.fam, self.kind, self.detail = fam, kind, detail
        self.extra_time = kind == "grazing" and detail.get("type") == "interior"
        self.Dz = np.asarray(zscale, float)
        self.D = np.concatenate([self.Dz, [zscale[0]] if self.extra_time else [], scales])
        self.N = self.D.size
        self.nz = fam.nz
        self.vscale = vscale

    def split(self, x: np.ndarray) -> tuple[np.ndarray, float, tuple[float, float]]:
        """Return (z, grazing time or NaN, (p1, p2)) of the scaled unknowns ``x``."""
        X = x * self.D
        z = X[: self.nz]
        tau = float(X[self.nz]) if self.extra_time else math.nan
        return z, tau, (float(X[-2]), float(X[-1]))

    def param(self, x: np.ndarray) -> float:
        """Return the value of the varied parameter p2."""
        return float(x[-1] * self.D[-1])

    def conditions(self, x: np.ndarray) -> np.ndarray:
        """Return the defining condition(s) of the special point at ``x``."""
        z, tau, vals = self.split(x)
        fam = self.fam
        _, system, flow, period = fam.at(vals)
        if self.kind == "grazing":
            t, ym = split_unknowns(z, fam.m, fam.dim)
            if not self.extra_time:
                j = self.detail["impact"]
                st = system.stops[fam.seq[j]]
                return np.array([st.side * ym[j, fam.n + st.dof] / self.vscale[st.dof]])
            j, js = self.detail["flight"], self.detail["stop"]
            st = system.stops[js]
            y0 = reset_matrix(system, fam.seq[j]) @ ym[j]
            y = flow.propagate(t[j], y0, tau)
            return np.array(
                [
                    st.side * (st.position - y[st.dof]) / self.pscale(st.dof),
                    y[fam.n + st.dof] / self.vscale[st.dof],
                ]
            )
        orbit = orbit_from_shooting(
            system, flow, fam.k, fam.seq, z, period, margin=False, info={"from": "continuation"}
        )
        M = monodromy(orbit, flow)
        I2 = np.eye(M.shape[0])
        if self.kind == "fold":
            return np.array([np.linalg.det(M - I2)])
        if self.kind == "period_doubling":
            return np.array([np.linalg.det(M + I2)])
        return np.array([ns_test(sorted_multipliers(M))])

    def pscale(self, dof: int) -> float:
        """Return the scale of the position of degree of freedom ``dof``."""
        return float(self.Dz[self.fam.m + dof])

    def rj(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the shooting equations and conditions, and their Jacobian."""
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


def _start_point(model, kind, param1, param2, point, to1, orbit) -> SpecialPoint:
    if kind not in _CURVE_KINDS:
        raise ParameterError(
            "kind", kind, "must be 'grazing', 'fold', 'period_doubling' or 'neimark_sacker'"
        )
    for name in (param1, param2):
        check_parameter(model, name)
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
    return point


def _end_row(prob, x, T, xb, h, target):
    """The curve's point where p2 = target within the step x -> xb (xb if it cannot be found)."""

    def g(sig):
        guess = x + (sig / h) * (xb - x)
        return prob.param(prob.on_frame(x, T, sig, guess)[0]) - target

    try:
        sig = brentq(g, 0.0, h, xtol=1e-14 * h)
        xe = prob.on_frame(x, T, sig, x + (sig / h) * (xb - x))[0]
        xe[-1] = target / prob.D[-1]
        return xe
    except (NoConvergence, ValueError):
        return xb


def _march_curve(prob, x, T, lo, hi, steps, max_steps, names):
    """The step loop of a special-point curve: (rows of scaled unknowns, status, message)."""
    param2, lam2, to2 = names
    h, h_min, h_max = steps
    rows = [x]
    status, message = BranchStatus.MAX_STEPS, f"stopped after max_steps = {max_steps} steps"
    n_steps = 0
    while n_steps < max_steps:
        pred = x + h * T
        try:
            xb, iters = prob.on_frame(x, T, h, pred)
            Tb = prob.tangent(xb, T)
            ok = (Tb @ T >= MIN_COS and np.linalg.norm(xb - pred) <= 0.5 * h) or h <= h_min
            if ok:
                z, _, vals = prob.split(xb)
                prob.fam.orbit(z, vals, margin=False)
        except (NoConvergence, NoOrbitError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            if h <= h_min:
                status, message = BranchStatus.NO_CONVERGENCE, "no converged step down to ds_min"
                break
            h = max(h / 2, h_min)
            continue
        n_steps += 1
        pb = prob.param(xb)
        if pb > hi or pb < lo:
            target = hi if pb > hi else lo
            rows.append(_end_row(prob, x, T, xb, h, target))
            if math.isclose(target, to2):
                status, message = BranchStatus.TO_REACHED, f"reached {param2} = {to2:.12g}"
            else:
                status, message = BranchStatus.LEFT_RANGE, f"the curve turned back past {lam2!r}"
            break
        rows.append(xb)
        x, T = xb, Tb
        h = next_step(h, iters, h_max)
    return rows, status, message


def _build_curve(prob, model, kind, param1, param2, rows, status, message, detail):
    fam = prob.fam
    orbits, v1, v2, taus = [], [], [], []
    for r in rows:
        z, tau, vals = prob.split(r)
        orbits.append(fam.orbit(z, vals))
        v1.append(vals[0])
        v2.append(vals[1])
        taus.append(tau)
    mus = [sorted_multipliers(monodromy(o, FastFlow(o.system))) for o in orbits]
    return SpecialCurve(
        model=model,
        kind=kind,
        param1=param1,
        param2=param2,
        k=fam.k,
        stops=fam.seq,
        values1=frozen(v1),
        values2=frozen(v2),
        t=frozen([o.t for o in orbits]),
        y_minus=frozen([o.y_minus for o in orbits]),
        v_minus=frozen([o.v_minus for o in orbits]),
        impact_phase=frozen([o.impact_phase for o in orbits]),
        grazing_time=frozen(taus),
        margin=frozen([o.margin for o in orbits]),
        multipliers=frozen(np.array(mus, dtype=complex)),
        status=status,
        message=message,
        info={"detail": to_json(detail)},
    )


def continue_special_point(
    model: Model,
    kind: str,
    param1: str,
    param2: str,
    to2: float,
    *,
    point: SpecialPoint | None = None,
    to1: float | None = None,
    orbit: PeriodicOrbit | None = None,
    options: ContinuationOptions | None = None,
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
        The kind of special point followed.
    param1 : str
        The parameter in which the point was located (solved for along the curve).
    param2 : str
        The parameter that is varied, from its model value to ``to2``.
    to2 : float
        The end value of ``param2``.
    point : SpecialPoint, optional
        The start: a special point of a branch in ``param1`` of this model. Without it, the
        branch ``continue_orbit(model, param1, to1, orbit=orbit)`` is computed and its first
        point of ``kind`` taken.
    to1 : float, optional
        Where to search in ``param1`` when ``point`` is not given.
    orbit : PeriodicOrbit, optional
        The start orbit of that search.
    options : ContinuationOptions, optional
        Steps in units of ``param2`` and the step limit (default 200 steps).

    Returns
    -------
    SpecialCurve
        The curve, from the start point to ``to2`` or where it stopped.
    """
    options = ContinuationOptions() if options is None else options
    if not isinstance(options, ContinuationOptions):
        raise ParameterError(
            "options", options, "must be a ContinuationOptions (or None for the defaults)"
        )
    point = _start_point(model, kind, param1, param2, point, to1, orbit)
    lam2 = model_values(model, (param2,))[0]
    to2 = check_real("to2", to2)
    if to2 == lam2:
        raise ParameterError("to2", to2, f"must differ from {param2} = {lam2!r}")
    lam1 = float(point.parameter)
    model = model.replace(**{param1: lam1})
    orb = point.orbit
    fam = OrbitFamily(model, (param1, param2), orb.k, orb.stops)
    amp = state_scale(orb)
    zscale = np.concatenate([np.full(fam.m, orb.period), np.tile(amp, fam.m)])
    span2 = abs(to2 - lam2)
    scale1 = max(abs(lam1), 1e-300) * 0.1
    detail = dict(point.info)
    prob = SpecialProblem(fam, kind, detail, zscale, np.array([scale1, span2]), amp[fam.n :])
    x = (
        np.concatenate([z_of(orb), [detail["time"]] if prob.extra_time else [], [lam1, lam2]])
        / prob.D
    )
    # polish the start on the defining equations with param2 fixed
    e = np.zeros(prob.N)
    e[-1] = 1.0
    try:
        x, _ = prob.on_frame(x, e, 0.0, x)
    except NoConvergence as exc:
        raise NoOrbitError(
            f"the {kind} point does not solve its defining equations ({exc})"
        ) from exc
    steps = options.steps(lam2, to2, span2)
    T = prob.tangent(x, e)
    T = T if T[-1] * (to2 - lam2) > 0 else -T
    rows, status, message = _march_curve(
        prob,
        x,
        T,
        min(lam2, to2),
        max(lam2, to2),
        steps,
        options.steps_limit(_DEFAULT_STEPS),
        (param2, lam2, to2),
    )
    return _build_curve(prob, model, kind, param1, param2, rows, status, message, detail)
