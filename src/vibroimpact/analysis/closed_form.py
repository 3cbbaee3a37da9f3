"""Closed-form k-periodic, one-impact orbits of the uncontrolled 1-DOF system, eqs. (3)-(6).

Between impacts the motion obeys x'' + c x' + alpha^2 x = P0 cos(omega t) (eq. 2), so with the
local clock t measured from an impact

    x(t) = exp(-c t / 2) (C cos(lambda1 t) + D sin(lambda1 t)) + F1 cos(omega t + theta),   (3)

lambda1 = sqrt(alpha^2 - c^2 / 4). The orbit hits the stop x = s at t = 0 and t = 2 beta =
2 pi k / omega, arriving with velocity v_minus > 0 and leaving with v_plus = -R v_minus (eq. 4).

The paper's eqs. (3), (5) contain typos (see ``docs/corrections.md``):

* F1 = P0 / sqrt((alpha^2 - omega^2)^2 + c^2 omega^2): the square on (alpha^2 - omega^2) is missing;
* D = C (exp(beta c) - cos 2 beta lambda1) / sin 2 beta lambda1: printed with exp(beta x).

L, M of eq. (6) and the quadratic for v_minus in eq. (5) are correct as printed. Here D is
evaluated in the equivalent form D = (1 + R)(exp(beta c) - cos 2 beta lambda1) v_minus /
(lambda1 Delta) that stays finite when sin 2 beta lambda1 = 0.

The closed form is written on plain coefficients (:class:`OscillatorCoefficients`), so the orbit (9)
of the equivalent linear system of eq. (8) reuses it with c -> 2 h_e, alpha -> alpha_e.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar

from ..errors import NoOrbitError, ParameterError, check_int, check_real
from ..models.onedof import OneDOF

__all__ = [
    "OscillatorCoefficients",
    "ClosedFormOrbit",
    "periodic_orbit_closed_form",
    "periodic_orbit_from_coefficients",
]

# Relative size below which a denominator of eqs. (5)-(6) is treated as zero (rounding level).
_SINGULAR_RTOL = 1e-13


@dataclass(frozen=True)
class OscillatorCoefficients:
    """Plain coefficients of x'' + c x' + alpha^2 x = P0 cos(omega t), x < s; v+ = -R v-.

    ``c`` may be negative (the equivalent linear system of eq. (8) with a destabilising loop).

    Examples
    --------
    >>> co = OscillatorCoefficients.from_model(OneDOF(omega_ratio=0.99))
    >>> round(co.alpha, 6), co.R
    (2.828427, 0.65)
    """

    c: float
    alpha: float
    P0: float
    omega: float
    R: float
    s: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "c", check_real("c", self.c))
        object.__setattr__(self, "alpha", check_real("alpha", self.alpha, gt=0.0))
        object.__setattr__(self, "P0", check_real("P0", self.P0))
        object.__setattr__(self, "omega", check_real("omega", self.omega, gt=0.0))
        object.__setattr__(self, "R", check_real("R", self.R, ge=0.0, le=1.0))
        object.__setattr__(self, "s", check_real("s", self.s))

    @classmethod
    def from_model(cls, model: OneDOF) -> OscillatorCoefficients:
        """The uncontrolled coefficients of a :class:`~vibroimpact.models.OneDOF` (S, Q ignored)."""
        return cls(
            c=model.c, alpha=model.alpha, P0=model.P0, omega=model.omega, R=model.R, s=model.s
        )

    @property
    def forced_response(self) -> complex:
        """Complex amplitude P0 / (alpha^2 - omega^2 + i c omega) of the steady forced response.

        The particular solution is x_p(t) = Re[forced_response * exp(i omega t)] in absolute time.
        """
        z = complex(self.alpha**2 - self.omega**2, self.c * self.omega)
        if abs(z) <= _SINGULAR_RTOL * self.alpha**2:
            raise NoOrbitError(
                "exact resonance without damping (c = 0, omega = alpha): the forced amplitude "
                "F1 = P0 / sqrt((alpha^2 - omega^2)^2 + c^2 omega^2) is infinite"
            )
        return self.P0 / z


def _wrap(t: ArrayLike, period: float, left: bool) -> NDArray[np.float64]:
    """Reduce times to the local flight clock: [0, period) (right limits) or (0, period] (left)."""
    t = np.asarray(t, dtype=float)
    if left:
        return t - period * np.ceil(t / period) + period
    return t - period * np.floor(t / period)


def _as_output(a: NDArray[np.float64]) -> float | NDArray[np.float64]:
    return float(a) if a.ndim == 0 else a


@dataclass(frozen=True)
class ClosedFormOrbit:
    """One branch of the k-periodic one-impact orbit, eqs. (3)-(6) of the paper (corrected).

    Clocks. The local clock t starts at an impact; the flight is 0 <= t <= period and
    x(t) = exp(-c t/2)(C cos lambda1 t + D sin lambda1 t) + F1 cos(omega t + theta). In absolute
    time, with the excitation P0 cos(omega t_abs), the impacts happen at
    t_abs = t_impact + n period, t_impact = impact_phase / omega, and the orbit is
    x_abs(t_abs) = x(t_abs - t_impact). So ``impact_phase`` = omega t_impact mod 2 pi is the phase
    of the excitation at the impact, and theta = impact_phase + arg(P0 / (alpha^2 - omega^2 +
    i c omega)) (mod 2 pi): theta is the phase of the forced response at the impact.

    Attributes
    ----------
    branch : int
        1 for the "+" root of the quadratic for v_minus in eq. (5), 2 for the "-" root.
    v_minus, v_plus : float
        Velocities just before and just after the impact, v_plus = -R v_minus.
    theta : float
        Phase of the forced response at the impact, in (-pi, pi].
    C, D : float
        Coefficients of the free part in eq. (3).
    F1 : float
        Forced amplitude |P0| / sqrt((alpha^2 - omega^2)^2 + c^2 omega^2) (corrected eq. 3).
    lambda1 : float
        Damped natural frequency sqrt(alpha^2 - c^2/4).
    impact_phase : float
        omega t_impact mod 2 pi, in [0, 2 pi).
    period : float
        2 beta = 2 pi k / omega.
    admissible : bool
        v_minus > 0 and s - x(t) > 0 on the whole open flight interval.
    gap_margin : float
        The smallest local minimum of s - x(t) inside the open flight (0, period): negative if
        the flight passes the stop, ``inf`` if s - x has no interior local minimum (the flight
        is a single excursion away from the stop, the usual case for k = 1).
    coefficients : OscillatorCoefficients
        The coefficients the orbit was computed for.
    k : int
        Excitation periods per impact.
    """

    branch: int
    v_minus: float
    v_plus: float
    theta: float
    C: float
    D: float
    F1: float
    lambda1: float
    impact_phase: float
    period: float
    admissible: bool
    gap_margin: float
    coefficients: OscillatorCoefficients
    k: int

    @property
    def t_impact(self) -> float:
        """Absolute time of an impact, impact_phase / omega (impacts at t_impact + n period)."""
        return self.impact_phase / self.coefficients.omega

    def x(self, t: ArrayLike, *, left: bool = False) -> float | NDArray[np.float64]:
        """Displacement at local time(s) ``t`` (periodically extended), shape of ``t``.

        ``left`` only matters at impact instants: it selects the flight that ends there
        (which has the same x = s).
        """
        tau = _wrap(t, self.period, left)
        co = self.coefficients
        lam = self.lambda1
        e = np.exp(-0.5 * co.c * tau)
        out = e * (self.C * np.cos(lam * tau) + self.D * np.sin(lam * tau))
        out = out + self.F1 * np.cos(co.omega * tau + self.theta)
        return _as_output(out)

    def v(self, t: ArrayLike, *, left: bool = False) -> float | NDArray[np.float64]:
        """Velocity at local time(s) ``t``; at an impact instant ``left=True`` gives v_minus."""
        tau = _wrap(t, self.period, left)
        co = self.coefficients
        lam, h = self.lambda1, 0.5 * co.c
        e = np.exp(-h * tau)
        cl, sl = np.cos(lam * tau), np.sin(lam * tau)
        out = e * ((lam * self.D - h * self.C) * cl - (lam * self.C + h * self.D) * sl)
        out = out - self.F1 * co.omega * np.sin(co.omega * tau + self.theta)
        return _as_output(out)

    def a(self, t: ArrayLike, *, left: bool = False) -> float | NDArray[np.float64]:
        """Acceleration at local time(s) ``t`` (from the equation of motion)."""
        tau = _wrap(t, self.period, left)
        co = self.coefficients
        force = co.P0 * np.cos(co.omega * tau + self.impact_phase)
        out = (
            force
            - co.c * np.asarray(self.v(tau, left=left))
            - co.alpha**2 * np.asarray(self.x(tau, left=left))
        )
        return _as_output(np.asarray(out, dtype=float))


def _gap_margin(orbit: ClosedFormOrbit) -> float:
    """Smallest interior local minimum of s - x(t) on (0, period); inf if there is none.

    Dense sampling (at least 64 points per period of the fastest of lambda1, omega) finds the
    candidate minima; each is refined by a bounded scalar minimisation on its two neighbouring
    intervals. The endpoints, where s - x = 0 by construction, are neighbours but never candidates
    (a sample next to an endpoint is a candidate only if s - x <= 0 there, i.e. the flight
    starts or ends on the wrong side of the stop).
    """
    co = orbit.coefficients
    fastest = max(orbit.lambda1, co.omega)
    n = max(4096, int(64 * math.ceil(fastest * orbit.period / (2.0 * math.pi))) + 1)
    t = np.linspace(0.0, orbit.period, n + 1)
    g = co.s - np.asarray(orbit.x(t[1:-1]))
    g = np.concatenate(([0.0], g, [0.0]))  # the exact endpoint values

    def gap(tt: float) -> float:
        return co.s - float(orbit.x(tt))

    best = math.inf
    idx = np.nonzero((g[1:-1] <= g[:-2]) & (g[1:-1] <= g[2:]))[0] + 1
    for j in idx:
        lo, hi = t[j - 1], t[j + 1]
        res = minimize_scalar(
            gap, bounds=(lo, hi), method="bounded", options={"xatol": 1e-14 * orbit.period}
        )
        best = min(best, float(res.fun), float(g[j]))
    return best


def periodic_orbit_from_coefficients(
    coefficients: OscillatorCoefficients, k: int = 1
) -> tuple[ClosedFormOrbit, ...]:
    """Both branches of the k-periodic one-impact orbit for plain coefficients, eqs. (3)-(6).

    Eq. (5) of the paper, corrected: see docs/corrections.md. With beta = pi k / omega,
    phi = 2 beta lambda1, Delta = 2 cos phi - exp(beta c) - exp(-beta c)::

        L = [-c (1+R) sin phi / 2 + lambda1 ((R-1) cos phi + exp(beta c) - R exp(-beta c))]
            / (lambda1 F1 omega Delta),
        M = (1+R) sin phi / (lambda1 F1 Delta),
        sin theta = L v_minus,  cos theta = s/F1 - M v_minus,
        v_minus = [s M / F1 +- sqrt(L^2 (1 - s^2/F1^2) + M^2)] / (L^2 + M^2),
        C = F1 M v_minus,  D = (1+R)(exp(beta c) - cos phi) v_minus / (lambda1 Delta).

    Parameters
    ----------
    coefficients : OscillatorCoefficients
        c, alpha, P0, omega, R, s.
    k : int
        Excitation periods per impact (>= 1).

    Returns
    -------
    tuple of ClosedFormOrbit
        The real branches, branch 1 ("+" root) first. Inadmissible branches are returned with
        ``admissible=False``.

    Raises
    ------
    NoOrbitError
        No real branch (negative discriminant), P0 = 0, overdamped or critically damped
        (alpha^2 <= c^2/4), exact undamped resonance, or Delta = 0 (c = 0 and 2 beta lambda1 a
        multiple of 2 pi: the free motion is itself 2 beta-periodic).

    Examples
    --------
    >>> co = OscillatorCoefficients(c=0.02, alpha=2.0, P0=0.01, omega=1.98, R=0.65, s=0.0)
    >>> o1, o2 = periodic_orbit_from_coefficients(co)
    >>> o1.branch, o2.branch
    (1, 2)
    >>> abs(o1.x(0.0) - co.s) < 1e-15 and abs(o1.v(o1.period, left=True) - o1.v_minus) < 1e-12
    True
    """
    co = coefficients
    k = check_int("k", k, ge=1)
    c, alpha, omega, R, s = co.c, co.alpha, co.omega, co.R, co.s
    if co.P0 == 0.0:
        raise NoOrbitError("P0 = 0: without excitation there is no forced impact orbit")
    lam2 = alpha**2 - 0.25 * c**2
    if lam2 <= 0.0:
        raise NoOrbitError(
            f"alpha^2 - c^2/4 = {lam2:g} <= 0 (overdamped or critically damped): lambda1 is not "
            "real and the closed form (3) does not apply"
        )
    lam = math.sqrt(lam2)
    amp = co.forced_response
    F1 = abs(amp)
    beta = math.pi * k / omega
    phi = 2.0 * beta * lam
    ep, em = math.exp(beta * c), math.exp(-beta * c)
    cphi, sphi = math.cos(phi), math.sin(phi)
    delta = 2.0 * cphi - ep - em
    if abs(delta) <= _SINGULAR_RTOL * (ep + em + 2.0):
        raise NoOrbitError(
            "Delta = 2 cos(2 beta lambda1) - exp(beta c) - exp(-beta c) = 0 (c = 0 and 2 beta "
            "lambda1 a multiple of 2 pi): the free motion is 2 beta-periodic, no isolated orbit"
        )
    L = (-0.5 * c * (R + 1.0) * sphi + lam * ((R - 1.0) * cphi + ep - R * em)) / (
        lam * F1 * omega * delta
    )
    M = (R + 1.0) * sphi / (lam * F1 * delta)
    sf = s / F1
    disc = L**2 * (1.0 - sf**2) + M**2
    if disc < 0.0:
        raise NoOrbitError(
            f"no real k = {k} orbit: the discriminant L^2 (1 - s^2/F1^2) + M^2 = {disc:.3g} of "
            f"eq. (5) is negative (s = {s:g} is too far outside the forced amplitude F1 = {F1:g})"
        )
    A = L**2 + M**2
    q, r = sf * M, math.sqrt(disc)
    c0 = sf**2 - 1.0
    # Stable roots of A v^2 - 2 q v + c0 = 0 (product c0 / A): no cancellation in either branch.
    if q >= 0.0:
        big = q + r
        vp = big / A
        vm = c0 / big if big != 0.0 else q / A
    else:
        big = q - r
        vm = big / A
        vp = c0 / big if big != 0.0 else q / A

    orbits = []
    for branch, v in ((1, vp), (2, vm)):
        sin_t, cos_t = L * v, sf - M * v
        theta = math.atan2(sin_t, cos_t)
        C = F1 * M * v
        D = (1.0 + R) * (ep - cphi) * v / (lam * delta)
        impact_phase = (theta - cmath.phase(amp)) % (2.0 * math.pi)
        orbit = ClosedFormOrbit(
            branch=branch,
            v_minus=v,
            v_plus=-R * v,
            theta=theta,
            C=C,
            D=D,
            F1=F1,
            lambda1=lam,
            impact_phase=impact_phase,
            period=2.0 * beta,
            admissible=False,
            gap_margin=math.nan,
            coefficients=co,
            k=k,
        )
        margin = _gap_margin(orbit)
        admissible = bool(v > 0.0 and margin > 0.0)
        orbits.append(
            ClosedFormOrbit(**{**orbit.__dict__, "admissible": admissible, "gap_margin": margin})
        )
    return tuple(orbits)


def periodic_orbit_closed_form(model: OneDOF, k: int | None = None) -> tuple[ClosedFormOrbit, ...]:
    """Both branches of the k-periodic one-impact orbit of the uncontrolled system, eqs. (3)-(6).

    Eq. (5) of the paper, corrected: see docs/corrections.md (and
    :func:`periodic_orbit_from_coefficients` for the formulas). The loop gains S, Q do not enter:
    on an orbit of period T = 2 pi k / omega the delayed terms x - x(t-T), x' - x'(t-T) vanish,
    so it is also an orbit of the controlled system, provided ``k`` equals ``model.k``.

    Parameters
    ----------
    model : OneDOF
        The physical model.
    k : int, optional
        Excitation periods per impact; default ``model.k``.

    Returns
    -------
    tuple of ClosedFormOrbit
        The real branches (1: "+" root, 2: "-" root).

    Raises
    ------
    NoOrbitError
        See :func:`periodic_orbit_from_coefficients`.
    ParameterError
        ``k`` differs from ``model.k`` while the loop gains are nonzero (the loop would act on
        the orbit, which is then not an orbit of the controlled system).

    Examples
    --------
    >>> o1, o2 = periodic_orbit_closed_form(OneDOF(omega_ratio=0.99))
    >>> round(o1.period, 6)
    2.24388
    """
    if not isinstance(model, OneDOF):
        raise ParameterError(
            "model", type(model).__name__, "must be a OneDOF: eqs. (3)-(6) are for the 1-DOF system"
        )
    kk = model.k if k is None else check_int("k", k, ge=1)
    if kk != model.k and (model.S != 0.0 or model.Q != 0.0):
        raise ParameterError(
            "k",
            kk,
            f"must equal model.k = {model.k} when the loop gains p, q are nonzero "
            "(set p = q = 0 for the uncontrolled orbit)",
        )
    return periodic_orbit_from_coefficients(OscillatorCoefficients.from_model(model), kk)
