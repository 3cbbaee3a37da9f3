"""Pseudo-arclength continuation of a general model's periodic orbit in any parameter.

Along a branch the unknowns are x = (z, mu): the shooting unknowns of
:class:`~vibroimpact.analysis.general.orbits.GeneralShooting` (event times and states before
the events, or the state at t = 0 for an orbit without events) and the parameter. A step
solves F(z; mu) = 0 and tau . (x - x_a) = ds from the tangent predictor, by the corrector of
:mod:`vibroimpact.analysis.continuation.corrector` (Newton, the bordered tangent), with
F_z from the variational equations and F_mu by central differences (step 1e-6 of the
parameter's scale). Times are scaled by the period, states by their amplitude on the orbit
and the parameter by the distance to ``to``, so ``step`` is a fraction of that distance.

At every accepted point the test functions are evaluated: fold det(M - I), period doubling
det(M + I), Neimark-Sacker prod_{i<j} (mu_i mu_j - 1)
(:func:`vibroimpact.analysis.continuation.detection.ns_test`), and the two grazing tests: the
smallest event speed (an event becomes tangential: dg/dt = 0 at the event) and the margin (a
surface is touched inside a flight: min of -direction * g = 0). A sign change between two
points is located by Brent's method on the arclength within the step (each trial point
corrected onto the branch), to 1e-14 of the step: the parameter of a grazing is located to
the accuracy of its test function (~1e-12 here), far inside 1e-8. The branch stops at a
grazing (the event sequence changes there), at ``to``, or after ``max_steps``. With
``delayed=True`` the delayed rate is computed at every point and its crossings of 1 are
located ('delayed_stability').
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from ...errors import NoOrbitError, ParameterError, check_int, check_real
from ..continuation.corrector import ArclengthProblem, NoConvergence, bordered_tangent, next_step
from ..continuation.detection import ns_test
from .equations import ModelEquations
from .orbits import GeneralOrbit, GeneralShooting

__all__ = ["GeneralBranch", "GeneralSpecialPoint", "continue_general_orbit"]

#: Multipliers farther than this from +-1 (or |mu| = 1) at a located fold / period doubling /
#: Neimark-Sacker root mean the test function crossed a pole, not a bifurcation.
VERIFY_TOL = 1e-6


@dataclass(frozen=True)
class GeneralSpecialPoint:
    """A special point of a branch.

    Attributes
    ----------
    kind : str
        'fold', 'period_doubling', 'neimark_sacker', 'grazing' or 'delayed_stability'.
    value : float
        The parameter there.
    orbit : GeneralOrbit
        The orbit there (for a tangential grazing event its monodromy is NaN: the saltation
        matrix does not exist).
    info : dict
        For a grazing: 'type' ('event': an event becomes tangential; 'interior': a surface is
        touched inside a flight), the event's name and the time.
    """

    kind: str
    value: float
    orbit: GeneralOrbit
    info: dict = field(default_factory=dict)


@dataclass(frozen=True)
class GeneralBranch:
    """A branch of periodic orbits of a general model.

    Attributes
    ----------
    parameter : str
        The parameter continued.
    values : ndarray, shape (n_points,)
        Its value at each point.
    orbits : tuple of GeneralOrbit
    special : tuple of GeneralSpecialPoint
        In arclength order.
    status : str
        Why the branch ended: 'reached', 'grazing', 'max_steps' or 'failed'.
    message : str
    rates : ndarray, shape (n_points,)
        The delayed rate at each point (NaN unless asked for with ``delayed=True``).
    """

    parameter: str
    values: np.ndarray
    orbits: tuple[GeneralOrbit, ...]
    special: tuple[GeneralSpecialPoint, ...]
    status: str
    message: str = ""
    rates: np.ndarray | None = None

    def __len__(self) -> int:
        return int(np.size(self.values))

    def to_dataset(self) -> Any:
        """Return the branch as an :class:`xarray.Dataset` (layout: :mod:`~.general.files`)."""
        from .files import general_branch_dataset

        return general_branch_dataset(self)

    def save(self, path: str | os.PathLike) -> Path:
        """Write the branch to ``.nc`` (complete; ``vi.load`` reads it) or ``.csv`` (a table)."""
        from .files import save_general_branch

        return save_general_branch(self, path)

    @property
    def stable(self) -> np.ndarray:
        """Whether each point's orbit is stable, shape (n_points,).

        The delayed rate < 1 where computed, else every frozen-delay multiplier inside the
        unit circle.
        """
        frozen = np.array([o.stable for o in self.orbits])
        if self.rates is None:
            return frozen
        rates = np.asarray(self.rates)
        return np.where(np.isfinite(rates), rates < 1.0, frozen)


class _Problem(ArclengthProblem):
    def __init__(self, orbit: GeneralOrbit, parameter: str, mu0: float, mu_scale: float):
        self.model = orbit.model
        self.eqs = ModelEquations(orbit.model)
        self.parameter, self.mu0, self.mu_scale = parameter, mu0, mu_scale
        self.period_spec = orbit.info.get("period")
        self.k = orbit.k
        names, modes = [ev.name for ev in self.model.events], self.model.mode_names
        self.seq = tuple(
            (names.index(e), modes.index(m)) for e, m in zip(orbit.events, orbit.modes, strict=True)
        )
        self.start_mode = int(orbit.start[2])
        m = len(self.seq)
        if m:
            z = np.concatenate([orbit.t, orbit.y_minus.ravel()])
        else:
            z = np.asarray(orbit.start[1], dtype=float)
        ysc = max(1e-300, float(np.max(np.abs(z[m:]))))
        self.scale = np.concatenate([np.full(m, orbit.period), np.full(z.size - m, ysc)])
        self.x0 = np.append(z / self.scale, 0.0)
        self.N = self.x0.size
        self.rtol, self.atol = orbit.info.get("rtol"), orbit.info.get("atol")

    def mu(self, x) -> float:
        return self.mu0 + x[-1] * self.mu_scale

    def shooting(self, mu: float) -> GeneralShooting:
        values = {**self.model.parameters(), self.parameter: mu}
        return GeneralShooting(
            self.model, self.period_spec, self.k, values, self.eqs, self.rtol, self.atol
        )

    def rj(self, x):
        z, mu = x[:-1] * self.scale, self.mu(x)
        try:
            F, Jz = self.shooting(mu).residual(z, self.seq, self.start_mode)
            d = 1e-6 * self.mu_scale
            Fp, _ = self.shooting(mu + d).residual(z, self.seq, self.start_mode, False)
            Fm, _ = self.shooting(mu - d).residual(z, self.seq, self.start_mode, False)
        except ParameterError as exc:
            raise NoOrbitError(str(exc)) from exc
        Fmu = (Fp - Fm) / (2 * d) * self.mu_scale
        return F, np.column_stack([Jz * self.scale, Fmu])

    def orbit(self, x, strict=True) -> GeneralOrbit:
        sh = self.shooting(self.mu(x))
        return sh.orbit(x[:-1] * self.scale, self.seq, self.start_mode, strict=strict,
                        info={"period": self.period_spec})  # fmt: skip


def _tests(orbit: GeneralOrbit, T: np.ndarray) -> dict:
    M, mu = orbit.monodromy, orbit.multipliers
    eye = np.eye(M.shape[0])
    finite = bool(np.all(np.isfinite(M)))
    return {
        "fold": float(np.linalg.det(M - eye)) if finite else math.nan,
        "period_doubling": float(np.linalg.det(M + eye)) if finite else math.nan,
        "neimark_sacker": ns_test(mu) if finite else math.nan,
        "speed": float(np.min(orbit.speeds)) if orbit.n_events else math.inf,
        "margin": float(orbit.margin),
        "turning": float(T[-1]),
    }


def _verified(kind: str, mu: np.ndarray) -> bool:
    if kind == "fold":
        return bool(np.min(np.abs(mu - 1.0)) < VERIFY_TOL)
    if kind == "period_doubling":
        return bool(np.min(np.abs(mu + 1.0)) < VERIFY_TOL)
    if kind == "neimark_sacker":
        return bool(np.any((np.abs(mu.imag) > 1e-9) & (np.abs(np.abs(mu) - 1.0) < VERIFY_TOL)))
    return True


def _changes(a: float, b: float) -> bool:
    return bool(np.isfinite(a) and np.isfinite(b) and a != 0.0 and a * b <= 0.0)


def _locate(prob: _Problem, xa, Ta, xb, h, test: str):
    """(sigma, x, orbit) of the root of ``test`` within the step xa -> xb, or None."""

    def point(sig):
        if sig <= 0.0:
            return xa
        if sig >= h:
            return xb
        return prob.on_frame(xa, Ta, sig, xa + (sig / h) * (xb - xa))[0]

    def g(sig):
        orbit = prob.orbit(point(sig), strict=False)
        return _tests(orbit, Ta)[test]

    try:
        sig = brentq(g, 0.0, h, xtol=1e-14 * h, rtol=4 * np.finfo(float).eps, maxiter=200)
        x = point(sig)
        return sig, x, prob.orbit(x, strict=False)
    except (NoConvergence, NoOrbitError, ValueError, np.linalg.LinAlgError):
        return None


def _special(prob, xa, Ta, ta, xb, tb, h) -> list[tuple[float, GeneralSpecialPoint]]:
    found = []
    for kind, test in (("fold", "fold"), ("period_doubling", "period_doubling"),
                       ("neimark_sacker", "neimark_sacker"), ("grazing", "speed"),
                       ("grazing", "margin")):  # fmt: skip
        if not _changes(ta[test], tb[test]):
            continue
        if kind == "grazing" and not ta[test] > 0:
            continue
        res = _locate(prob, xa, Ta, xb, h, test)
        if res is None:
            continue
        sig, x, orbit = res
        if kind != "grazing" and not _verified(kind, orbit.multipliers):
            continue
        info = {}
        if kind == "grazing":
            if test == "speed":
                j = int(np.argmin(orbit.speeds))
                info = {"type": "event", "event": orbit.events[j], "time": float(orbit.t[j])}
            else:
                name, tm = orbit.info["closest"]
                info = {"type": "interior", "event": name, "time": tm}
        found.append((sig, GeneralSpecialPoint(kind, prob.mu(x), orbit, info)))
    found.sort(key=lambda item: item[0])
    return found


def continue_general_orbit(
    orbit: GeneralOrbit,
    parameter: str,
    to: float,
    *,
    step: float = 0.02,
    max_step: float = 0.1,
    min_step: float = 1e-6,
    max_steps: int = 500,
    delayed: bool = False,
    N: int = 16,
) -> GeneralBranch:
    """Follow ``orbit`` as ``parameter`` goes towards ``to``, detecting special points.

    Parameters
    ----------
    orbit : GeneralOrbit
        The start, from :func:`~vibroimpact.analysis.general.find_general_orbit`.
    parameter : str
        A parameter of the model.
    to : float
        The branch ends when the parameter reaches it.
    step, max_step, min_step : float
        Arclength steps, as fractions of |to - start| (scaled unknowns).
    max_steps : int
        Most accepted steps.
    delayed : bool
        Also compute the delayed rate (:func:`general_delayed_spectrum`) at every point, and
        report where it crosses 1 ('delayed_stability' points, located by Brent's method on
        the rate, itself an iterated estimate accurate to ~1e-4).
    N : int
        Chebyshev degree of the delayed spectrum.

    Returns
    -------
    GeneralBranch
        Its special points: folds, period doublings, Neimark-Sacker points and the grazing
        that ends it (see the module doc).
    """
    if orbit.autonomous:
        raise ParameterError(
            "orbit", "(autonomous)",
            "continuation of an autonomous model's orbit (unknown period) is not implemented",
        )  # fmt: skip
    params = orbit.model.parameters()
    if parameter not in params:
        raise ParameterError(
            "parameter", parameter, "a parameter of the model: " + ", ".join(params)
        )
    mu0 = params[parameter]
    to = check_real("to", to)
    if to == mu0:
        raise ParameterError("to", to, f"must differ from the start value {mu0}")
    max_steps = check_int("max_steps", max_steps, ge=1)
    prob = _Problem(orbit, parameter, mu0, to - mu0)  # x[-1] runs from 0 to 1
    x = prob.x0
    _, J = prob.rj(x)
    T = bordered_tangent(J, np.append(np.zeros(prob.N - 1), 1.0))
    cur = prob.orbit(x)
    tests = _tests(cur, T)
    values, orbits, special, frames = [mu0], [cur], [], []
    h = step
    status, message = "max_steps", ""
    for _ in range(max_steps):
        h = min(h, max_step)
        try:
            xn, its = prob.on_frame(x, T, h, x + h * T)
            Tn = prob.tangent(xn, T)
            if T @ Tn < 0.97:
                raise NoConvergence("the tangent turned too much")
            on = prob.orbit(xn, strict=False)
        except (NoConvergence, NoOrbitError) as exc:
            h *= 0.5
            if h < min_step:
                status, message = "failed", f"the step fell below {min_step}: {exc}"
                break
            continue
        tn = _tests(on, Tn)
        found = _special(prob, x, T, tests, xn, tn, h)
        end = None
        if xn[-1] >= 1.0:

            def beyond(s, x=x, T=T):
                return prob.on_frame(x, T, s, x + s * T)[0][-1] - 1.0

            end = brentq(beyond, 0.0, h, xtol=1e-14 * h)
            found = [(sig, sp) for sig, sp in found if sig <= end]
        graze = next((sp for _, sp in found if sp.kind == "grazing"), None)
        for _, sp in found:
            special.append(sp)
            if sp is graze:
                break
        if graze is not None:
            values.append(graze.value)
            orbits.append(graze.orbit)
            status = "grazing"
            message = f"grazing at {parameter} = {graze.value:.15g} ({graze.info['type']})"
            break
        if end is not None:
            xe = prob.on_frame(x, T, end, x + end * T)[0]
            values.append(prob.mu(xe))
            orbits.append(prob.orbit(xe))
            frames.append((x, T, end))
            status = "reached"
            break
        frames.append((x, T, h))
        x, T, tests = xn, Tn, tn
        values.append(prob.mu(x))
        orbits.append(on)
        h = next_step(h, its, max_step)
    rates = np.full(len(orbits), np.nan)
    if delayed:
        rates, more = _delayed_along(prob, orbits, frames, N)
        special = sorted(special + more, key=lambda sp: abs(sp.value - mu0))
    return GeneralBranch(parameter, np.array(values), tuple(orbits), tuple(special), status,
                         message, rates)  # fmt: skip


def _delayed_along(prob, orbits, frames, N):
    """The delayed rate at every point, and where it crosses 1 (Brent on the arclength)."""
    from .delayed import general_delayed_spectrum

    def rate(orbit):
        try:
            return general_delayed_spectrum(orbit, N=N, estimate_error=False).rate
        except NoOrbitError:  # a grazing end: a tangential event has no saltation matrix
            return math.nan

    rates = np.array([rate(o) for o in orbits])
    found = []
    for i in range(min(len(frames), len(orbits) - 1)):
        ra, rb = rates[i] - 1.0, rates[i + 1] - 1.0
        if not (np.isfinite(ra) and np.isfinite(rb) and ra * rb < 0):
            continue
        xa, Ta, h = frames[i]

        def point(sig, xa=xa, Ta=Ta):
            return prob.on_frame(xa, Ta, sig, xa + sig * Ta)[0]

        def excess(sig, ra=ra, rb=rb, h=h):
            if sig <= 0.0 or sig >= h:
                return ra if sig <= 0.0 else rb
            spec = general_delayed_spectrum(prob.orbit(point(sig)), N=N, estimate_error=False)
            return spec.rate - 1.0

        try:
            # the rate is an iterated estimate (~1e-4): no use locating it finer than 1e-6 h
            sig = brentq(excess, 0.0, h, xtol=1e-6 * h)
            x = point(sig)
            orbit = prob.orbit(x, strict=False)
        except (NoConvergence, NoOrbitError, ValueError):
            continue
        found.append(GeneralSpecialPoint("delayed_stability", prob.mu(x), orbit))
    return rates, found
