"""Stability of the one-impact orbit.

The paper's characteristic equation (15)-(16) and the exact impact map of the uncontrolled
oscillator.

Paper. Perturbing C, D and the phase theta of the orbit (9) after the l-th impact and imposing the
impact conditions at the (l+1)-th gives the linear recurrence (13); the ansatz (14) leads to

    b2 gamma^2 + b1 gamma + b0 = 0                                                    (15)

(printed "b1 gamma^2 + b1 gamma + b0", a typo) with b2, b1, b0 of eq. (16). Re-deriving (11)-(16)
gives the printed (16) term by term (see docs/corrections.md), and the identities
b2 = -lambda v_minus / omega, b0 = R lambda exp(-4 beta h_e) v_plus / omega, so that

    gamma_1 gamma_2 = b0 / b2 = R^2 exp(-4 beta h_e).

Exact map. For the uncontrolled oscillator the flight between impacts is known in closed form, so
the impact map P: (phase of the impact, post-impact velocity) -> (next phase, next post-impact
velocity) on the section x = s is exact; its Jacobian at the fixed point follows by implicit
differentiation of x(tau*; phase, v) = s. For S = Q = 0 its eigenvalues coincide with the roots of
(15) to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from ..errors import NoOrbitError, ParameterError, SimulationError, check_int, check_real
from ..models.onedof import OneDOF
from .closed_form import (
    ClosedFormOrbit,
    OscillatorCoefficients,
    periodic_orbit_closed_form,
)
from .linearisation import periodic_orbit_linearised

__all__ = [
    "PaperStability",
    "ImpactMapStability",
    "paper_characteristic",
    "paper_characteristic_from_orbit",
    "impact_map_multipliers_closed_form",
    "exact_impact_map",
    "impact_map_jacobian",
]


@dataclass(frozen=True)
class PaperStability:
    """Roots of the characteristic equation (15)-(16) of the paper.

    Attributes
    ----------
    branch : int
        Branch of the orbit (9) used.
    b2, b1, b0 : float
        Coefficients of b2 gamma^2 + b1 gamma + b0 = 0, eq. (16).
    gamma : tuple of complex
        The two roots.
    abs_gamma : float
        max |gamma|.
    stable : bool
        abs_gamma < 1 (eq. 17).
    orbit : ClosedFormOrbit
        The orbit the coefficients were evaluated on.
    """

    branch: int
    b2: float
    b1: float
    b0: float
    gamma: tuple[complex, complex]
    abs_gamma: float
    stable: bool
    orbit: ClosedFormOrbit


@dataclass(frozen=True)
class ImpactMapStability:
    """Eigenvalues of the linearised impact map at a closed-form orbit.

    Attributes
    ----------
    branch : int
        Branch of the orbit.
    jacobian : numpy.ndarray
        (2, 2), read-only: d(phase', v_plus') / d(phase, v_plus).
    multipliers : tuple of complex
        Its eigenvalues.
    abs_gamma : float
        max |multiplier|.
    stable : bool
        abs_gamma < 1.
    orbit : ClosedFormOrbit
        The fixed point.
    """

    branch: int
    jacobian: NDArray[np.float64]
    multipliers: tuple[complex, complex]
    abs_gamma: float
    stable: bool
    orbit: ClosedFormOrbit


def _pick(orbits: tuple[ClosedFormOrbit, ...], branch: int) -> ClosedFormOrbit:
    for o in orbits:
        if o.branch == branch:
            return o
    raise NoOrbitError(
        f"branch {branch} does not exist (real branches: {[o.branch for o in orbits]})"
    )


def _check_branch(branch: int) -> int:
    branch = check_int("branch", branch, ge=1)
    if branch not in (1, 2):
        raise ParameterError("branch", branch, "must be 1 or 2")
    return branch


def quadratic_roots(a: float, b: float, c: float) -> tuple[complex, complex]:
    r = np.roots([a, b, c]).astype(complex)
    if r.size != 2:
        raise NoOrbitError(f"degenerate characteristic equation ({a!r}) gamma^2 + ...")
    return complex(r[0]), complex(r[1])


def _paper_b(orbit: ClosedFormOrbit) -> tuple[float, float, float]:
    """b2, b1, b0 of eq. (16), on an orbit of x'' + 2 h x' + alpha^2 x = P0 cos omega t."""
    co = orbit.coefficients
    h, lam, w, R = 0.5 * co.c, orbit.lambda1, co.omega, co.R
    F, C, D = orbit.F1, orbit.C, orbit.D
    st, ct = math.sin(orbit.theta), math.cos(orbit.theta)
    beta = 0.5 * orbit.period
    E = math.exp(-2.0 * beta * h)
    cp, sp = math.cos(2.0 * beta * lam), math.sin(2.0 * beta * lam)
    b2 = lam * (F * st - E / w * ((lam * D - h * C) * cp - (lam * C + h * D) * sp))
    b1 = E * (
        F * st * ((R - 1.0) * lam * cp - (R + 1.0) * h * sp)
        - (R + 1.0) * F * w * ct * sp
        + lam / w * ((h * C - lam * D) * (R * E - cp) - (lam * C + h * D) * sp)
    )
    b0 = R * lam * E**2 * ((lam * D - h * C) / w - F * st)
    return b2, b1, b0


def paper_characteristic_from_orbit(orbit: ClosedFormOrbit) -> PaperStability:
    """Eqs. (15)-(16) of the paper (b1 gamma^2 corrected to b2 gamma^2) on a given orbit.

    h_e = ``orbit.coefficients.c / 2``, lambda = ``orbit.lambda1``, F = ``orbit.F1``.
    See docs/corrections.md.
    """
    b2, b1, b0 = _paper_b(orbit)
    g = quadratic_roots(b2, b1, b0)
    ag = max(abs(g[0]), abs(g[1]))
    return PaperStability(orbit.branch, b2, b1, b0, g, ag, bool(ag < 1.0), orbit)


def paper_characteristic(
    model: OneDOF, branch: int = 1, *, linearised: bool = True, method: str = "paper"
) -> PaperStability:
    """The paper's stability test, eqs. (15)-(17), evaluated on the orbit (9).

    Eq. (15) of the paper, corrected (b1 gamma^2 -> b2 gamma^2): see docs/corrections.md. The
    coefficients (16) are correct as printed; they are evaluated with h_e, lambda, F, theta, C, D
    of the orbit (9) of the equivalent linear system (8).

    Parameters
    ----------
    model : OneDOF
        The model; p, q enter through h_e, alpha_e of eq. (8).
    branch : {1, 2}
        Branch of the orbit (1: "+" root of eq. (5); the admissible one in the paper's case).
    linearised : bool
        True (the paper): use the orbit (9) of the equivalent linear system. False: the
        uncontrolled orbit (3) (the loop gains are then ignored).
    method : {"paper", "dde"}
        Linearisation used for the orbit (9), see
        :func:`~vibroimpact.analysis.equivalent_linearisation`.

    Returns
    -------
    PaperStability

    Raises
    ------
    NoOrbitError
        The orbit or the requested branch does not exist.

    Examples
    --------
    >>> st = paper_characteristic(OneDOF(omega_ratio=0.99))
    >>> round(st.abs_gamma, 4), st.stable
    (0.6356, True)
    """
    branch = _check_branch(branch)
    if linearised:
        orbits = periodic_orbit_linearised(model, method=method)
    else:
        orbits = periodic_orbit_closed_form(model)
    return paper_characteristic_from_orbit(_pick(orbits, branch))


# --- the exact impact map of the uncontrolled oscillator ---------------------------------------
def _lam(co: OscillatorCoefficients) -> float:
    lam2 = co.alpha**2 - 0.25 * co.c**2
    if lam2 <= 0.0:
        raise NoOrbitError(f"alpha^2 - c^2/4 = {lam2:g} <= 0: the flight is not oscillatory")
    return math.sqrt(lam2)


def _fundamental(co: OscillatorCoefficients, tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Phi(tau), shape (2, 2) + tau.shape: (x, x') of the free motion from unit initial data."""
    h, lam = 0.5 * co.c, _lam(co)
    e = np.exp(-h * tau)
    cl, sl = np.cos(lam * tau), np.sin(lam * tau)
    return np.array(
        [
            [e * (cl + h / lam * sl), e * sl / lam],
            [-e * co.alpha**2 / lam * sl, e * (cl - h / lam * sl)],
        ]
    )


def _forced(co: OscillatorCoefficients, t: NDArray[np.float64], order: int) -> NDArray[np.float64]:
    """order-th time derivative of the forced response x_p(t) = Re[amp exp(i omega t)]."""
    return np.real(co.forced_response * (1j * co.omega) ** order * np.exp(1j * co.omega * t))


def _flight(
    co: OscillatorCoefficients, t0: float, v0: float, tau: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(x, x') at t0 + tau of the free flight leaving x = s with x' = v0 at absolute time t0."""
    tau = np.asarray(tau, dtype=float)
    y0 = co.s - float(_forced(co, np.asarray(t0), 0))
    y1 = v0 - float(_forced(co, np.asarray(t0), 1))
    phi = _fundamental(co, tau)
    x = _forced(co, t0 + tau, 0) + phi[0, 0] * y0 + phi[0, 1] * y1
    v = _forced(co, t0 + tau, 1) + phi[1, 0] * y0 + phi[1, 1] * y1
    return x, v


def _next_impact(co: OscillatorCoefficients, t0: float, v0: float, max_time: float) -> float:
    """Flight time to the first return to x = s (dense sampling, then Brent's method)."""
    lam = _lam(co)
    dt = 2.0 * math.pi / max(co.omega, lam) / 64.0

    def g(tau: float) -> float:
        return float(_flight(co, t0, v0, np.asarray(tau))[0]) - co.s

    def vel(tau: float) -> float:
        return float(_flight(co, t0, v0, np.asarray(tau))[1])

    start, g_start, v_start = 0.0, 0.0, v0
    first = True
    while start < max_time:
        taus = start + dt * np.arange(1, 513)
        x, v = _flight(co, t0, v0, taus)  # type: ignore[arg-type]
        gs = x - co.s
        if first and gs[0] >= 0.0:
            raise SimulationError(
                "the flight does not leave the stop (or returns within one sampling step): "
                "sticking or chattering, not a regular impact"
            )
        first = False
        ga = np.concatenate(([g_start], gs))
        va = np.concatenate(([v_start], v))
        ta = np.concatenate(([start], taus))
        for j in range(1, ta.size):
            if ga[j] >= 0.0 and ga[j - 1] < 0.0:
                return brentq(g, ta[j - 1], ta[j], xtol=1e-15 * ta[j], rtol=1e-15)
            if va[j - 1] > 0.0 >= va[j] and (j > 1 or start > 0.0):
                # a local maximum of x between samples: does it touch the stop?
                tm = brentq(vel, ta[j - 1], ta[j], xtol=1e-15 * ta[j], rtol=1e-15)
                if g(tm) >= 0.0:
                    return brentq(g, ta[j - 1], tm, xtol=1e-15 * ta[j], rtol=1e-15)
        start, g_start, v_start = taus[-1], gs[-1], v[-1]
    raise SimulationError(f"no impact within {max_time:g} time units of free flight")


def exact_impact_map(
    coefficients: OscillatorCoefficients,
    phase: float,
    v_plus: float,
    *,
    max_time: float | None = None,
) -> tuple[float, float]:
    """One step of the impact map of the uncontrolled oscillator (exact flow between impacts).

    Parameters
    ----------
    coefficients : OscillatorCoefficients
        The oscillator (loop gains play no role).
    phase : float
        omega t_n, the excitation phase at the impact (not reduced mod 2 pi).
    v_plus : float
        Velocity just after the impact (<= 0).
    max_time : float, optional
        Longest free flight searched; default 64 excitation periods.

    Returns
    -------
    (phase_next, v_plus_next) : tuple of float
        omega t_{n+1} (unwrapped, so phase_next - phase = omega x flight time) and -R x'_-.

    Raises
    ------
    SimulationError
        No regular impact (sticking, chattering, or no return within ``max_time``).

    Examples
    --------
    >>> from vibroimpact.analysis.closed_form import periodic_orbit_closed_form
    >>> o = periodic_orbit_closed_form(OneDOF(omega_ratio=0.99))[0]
    >>> ph, v = exact_impact_map(o.coefficients, o.impact_phase, o.v_plus)
    >>> abs(ph - o.impact_phase - 2 * math.pi) < 1e-12, abs(v - o.v_plus) < 1e-14
    (True, True)
    """
    co = coefficients
    phase = check_real("phase", phase)
    v_plus = check_real("v_plus", v_plus)
    horizon = 64 * 2.0 * math.pi / co.omega if max_time is None else max_time
    t0 = phase / co.omega
    tau = _next_impact(co, t0, v_plus, horizon)
    _, v = _flight(co, t0, v_plus, np.asarray(tau))
    return phase + co.omega * tau, -co.R * float(v)


def impact_map_jacobian(
    coefficients: OscillatorCoefficients,
    phase: float,
    v_plus: float,
    tau: float | None = None,
) -> NDArray[np.float64]:
    """Jacobian of :func:`exact_impact_map` by implicit differentiation of x(tau*) = s.

    With t0 = phase / omega and the flight x(tau; t0, v) = x_p(t0 + tau) + Phi(tau) [s - x_p(t0),
    v - x_p'(t0)], the next impact tau* satisfies x(tau*) = s, so
    d tau*/dp = -(dx/dp) / x'(tau*) and d x'(tau*)/dp = dx'/dp + x''(tau*) d tau*/dp, for
    p = t0, v. Then phase' = phase + omega tau*, v' = -R x'(tau*).

    Parameters
    ----------
    coefficients : OscillatorCoefficients
    phase, v_plus : float
        The point (phase of the impact, post-impact velocity).
    tau : float, optional
        The flight time to the next impact if known (e.g. the period at a fixed point);
        otherwise found as in :func:`exact_impact_map`.

    Returns
    -------
    numpy.ndarray
        (2, 2): [[d phase'/d phase, d phase'/d v], [d v'/d phase, d v'/d v]].
    """
    co = coefficients
    w = co.omega
    t0 = phase / w
    if tau is None:
        tau = _next_impact(co, t0, v_plus, 64 * 2.0 * math.pi / w)
    tau_a = np.asarray(tau, dtype=float)
    phi = _fundamental(co, tau_a)
    x1, v1 = _flight(co, t0, v_plus, tau_a)
    x1, v1 = float(x1), float(v1)  # type: ignore[assignment]
    if v1 == 0.0:
        # (v1 < 0, an inadmissible orbit reaching x = s from above, still gives the formal map)
        raise NoOrbitError("x'(tau*) = 0: grazing impact, the impact map is not differentiable")
    acc = co.P0 * math.cos(w * (t0 + tau)) - co.c * v1 - co.alpha**2 * x1
    xp1 = float(_forced(co, np.asarray(t0), 1))
    xp2 = float(_forced(co, np.asarray(t0), 2))
    dx_dt = float(_forced(co, t0 + tau_a, 1)) - (phi[0, 0] * xp1 + phi[0, 1] * xp2)
    dv_dt = float(_forced(co, t0 + tau_a, 2)) - (phi[1, 0] * xp1 + phi[1, 1] * xp2)
    dx_dv, dv_dv = float(phi[0, 1]), float(phi[1, 1])
    dtau_dt, dtau_dv = -dx_dt / v1, -dx_dv / v1
    dV_dt = dv_dt + acc * dtau_dt
    dV_dv = dv_dv + acc * dtau_dv
    return np.array(
        [
            [1.0 + dtau_dt, w * dtau_dv],
            [-co.R * dV_dt / w, -co.R * dV_dv],
        ]
    )


def impact_map_multipliers_closed_form(
    model: OneDOF, branch: int = 1, *, linearised: bool = False
) -> ImpactMapStability:
    """Exact multipliers of the impact map at the closed-form orbit of the uncontrolled system.

    The Jacobian of (phase, v_plus) -> (phase', v_plus') at the fixed point, from the exact
    flow (:func:`impact_map_jacobian` with tau* = the period), and its eigenvalues. This is the
    exact counterpart of the paper's eq. (15); for S = Q = 0 both agree (docs/corrections.md).

    Parameters
    ----------
    model : OneDOF
        The model. The loop gains are ignored unless ``linearised`` (the delayed loop makes the
        perturbation dynamics infinite-dimensional; this map is that of the oscillator alone).
    branch : {1, 2}
        Branch of the orbit.
    linearised : bool
        Use the equivalent linear oscillator (8) (c -> 2 h_e, alpha -> alpha_e) and its orbit
        (9): the exact map of the system the paper's eq. (15) describes.

    Returns
    -------
    ImpactMapStability

    Examples
    --------
    >>> st = impact_map_multipliers_closed_form(OneDOF(omega_ratio=0.99))
    >>> round(st.abs_gamma, 4)
    0.6356
    """
    branch = _check_branch(branch)
    orbits = periodic_orbit_linearised(model) if linearised else periodic_orbit_closed_form(model)
    orbit = _pick(orbits, branch)
    jac = impact_map_jacobian(
        orbit.coefficients, orbit.impact_phase, orbit.v_plus, tau=orbit.period
    )
    jac.setflags(write=False)
    ev = np.linalg.eigvals(jac).astype(complex)
    mult = (complex(ev[0]), complex(ev[1]))
    ag = max(abs(mult[0]), abs(mult[1]))
    return ImpactMapStability(branch, jac, mult, ag, bool(ag < 1.0), orbit)
