"""Equivalent linearisation of the delayed loop near the main resonance, eqs. (7)-(9).

For x'' + c x' + alpha^2 x = S[x - x(t-T)] + Q[x' - x'(t-T)] (+ P0 cos omega t), first-order
averaging with x = a cos(alpha t + phi) (so x(t-T) = a cos(alpha t + phi - alpha T)) replaces the
delayed terms by

    x - x(t-T)   -> (1 - cos alpha T) x + (sin alpha T / alpha) x',
    x' - x'(t-T) -> (1 - cos alpha T) x' - alpha sin alpha T x,

which gives eq. (8), x'' + 2 h_e x' + alpha_e^2 x = P0 cos omega t, with

    h_e     = -(1/2) [S/alpha sin(alpha T) - c + Q (1 - cos alpha T)],
    alpha_e = alpha + (1/2) [S/alpha (cos(alpha T) - 1) + Q sin(alpha T)].

Both agree with the paper's eq. (8) (sign included) and with the first-order expansion of the
root lambda ~ i alpha of the exact characteristic equation of the linear DDE,
lambda = -h_e + i alpha_e + O(eps^2) (see :func:`dde_root_near_resonance` and
docs/corrections.md). The paper's F in eq. (9) misses the square on (alpha_e^2 - omega^2), as in
eq. (3).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

from ..errors import NoOrbitError, ParameterError, VibroimpactError, check_int
from ..models.onedof import OneDOF
from .closed_form import ClosedFormOrbit, OscillatorCoefficients, periodic_orbit_from_coefficients

__all__ = [
    "EquivalentLinear",
    "equivalent_linearisation",
    "dde_root_near_resonance",
    "periodic_orbit_linearised",
]


@dataclass(frozen=True)
class EquivalentLinear:
    """The equivalent linear system of eq. (8) and the constants of its orbit (9).

    Attributes
    ----------
    h_e : float
        Equivalent damping (half the equivalent c): x'' + 2 h_e x' + alpha_e^2 x = P0 cos omega t.
    alpha_e : float
        Equivalent natural frequency.
    F : float
        Forced amplitude P0 / sqrt((alpha_e^2 - omega^2)^2 + 4 h_e^2 omega^2) (eq. 9, corrected).
    lam : float
        Damped frequency sqrt(alpha_e^2 - h_e^2) of eq. (9).
    """

    h_e: float
    alpha_e: float
    F: float
    lam: float


def equivalent_linearisation(model: OneDOF, *, method: str = "paper") -> EquivalentLinear:
    """Equivalent linear coefficients of eq. (8), with the formal epsilon = 1.

    The physical c, S = k2 p / m, Q = k2 q / m and T = 2 pi k / omega of the model are used as
    they are. Eq. (8) of the paper: correct as printed to first order (checked by averaging and
    against the exact DDE root); F of eq. (9) corrected (missing square), see docs/corrections.md.

    Near the main resonance alpha T is close to 2 pi k, so the first-order loop terms
    (1 - cos alpha T, sin alpha T) are themselves small and the neglected second-order terms
    (c T times the gains) can dominate: in the paper's case q = -0.01 eq. (8) gives
    h_e = 0.010010 > c/2 while the exact root gives 0.009897 < c/2 (the sign of the loop's
    effect on the damping is wrong). ``method="dde"`` uses the exact root instead.

    Parameters
    ----------
    model : OneDOF
        The physical model (with the loop gains p, q).
    method : {"paper", "dde"}
        "paper": eq. (8). "dde": h_e = -Re(lambda), alpha_e = |lambda| from the exact root
        lambda of the linear DDE near i alpha (:func:`dde_root_near_resonance`), so that the
        ODE x'' + 2 h_e x' + alpha_e^2 x = 0 has exactly that root.

    Returns
    -------
    EquivalentLinear

    Raises
    ------
    NoOrbitError
        alpha_e^2 <= h_e^2 (lambda not real) or alpha_e = omega with h_e = 0 (F infinite).

    Examples
    --------
    >>> lin = equivalent_linearisation(OneDOF(omega_ratio=0.99))
    >>> round(lin.h_e, 6), round(lin.alpha_e, 6)
    (0.01, 2.828427)
    """
    alpha, c, S, Q = model.alpha, model.c, model.S, model.Q
    if method == "paper":
        aT = alpha * model.T
        h_e = -0.5 * (S / alpha * math.sin(aT) - c + Q * (1.0 - math.cos(aT)))
        alpha_e = alpha + 0.5 * (S / alpha * (math.cos(aT) - 1.0) + Q * math.sin(aT))
    elif method == "dde":
        root = dde_root_near_resonance(model)
        h_e, alpha_e = -root.real, abs(root)
    else:
        raise ParameterError("method", method, 'must be "paper" or "dde"')
    lam2 = alpha_e**2 - h_e**2
    if lam2 <= 0.0:
        raise NoOrbitError(
            f"alpha_e^2 - h_e^2 = {lam2:g} <= 0: the equivalent linear system (8) is overdamped"
        )
    den = math.hypot(alpha_e**2 - model.omega**2, 2.0 * h_e * model.omega)
    if den == 0.0:
        raise NoOrbitError("alpha_e = omega and h_e = 0: the forced amplitude F of (9) is infinite")
    return EquivalentLinear(h_e=h_e, alpha_e=alpha_e, F=abs(model.P0) / den, lam=math.sqrt(lam2))


def dde_root_near_resonance(
    model: OneDOF, guess: complex | None = None, *, tol: float = 1e-14, max_iter: int = 100
) -> complex:
    """Root of lambda^2 + c lambda + alpha^2 = (S + Q lambda)(1 - exp(-lambda T)) near i alpha.

    The exact characteristic equation of the linear delay equation
    x'' + c x' + alpha^2 x = S[x - x(t-T)] + Q[x' - x'(t-T)], solved by Newton's method from
    ``guess`` (default i alpha). For small c, S, Q the root is -h_e + i alpha_e + O(eps^2), with
    h_e, alpha_e of eq. (8).

    Parameters
    ----------
    model : OneDOF
        Supplies c, alpha, S, Q, T.
    guess : complex, optional
        Starting point; default ``1j * model.alpha``.
    tol : float
        Stop when the Newton step is below ``tol * |lambda|``.
    max_iter : int
        Iteration limit.

    Returns
    -------
    complex

    Raises
    ------
    VibroimpactError
        Newton's method did not converge.

    Examples
    --------
    >>> lam = dde_root_near_resonance(OneDOF(omega_ratio=0.99))
    >>> round(lam.real, 6), round(lam.imag, 6)
    (-0.01, 2.828409)
    """
    max_iter = check_int("max_iter", max_iter, ge=1)
    c, a2, S, Q, T = model.c, model.alpha**2, model.S, model.Q, model.T
    z = complex(1j * model.alpha if guess is None else guess)
    for _ in range(max_iter):
        e = cmath.exp(-z * T)
        f = z * z + c * z + a2 - (S + Q * z) * (1.0 - e)
        df = 2.0 * z + c - Q * (1.0 - e) - (S + Q * z) * T * e
        if df == 0:
            break
        step = f / df
        z -= step
        if abs(step) <= tol * max(abs(z), 1.0):
            return z
    raise VibroimpactError(
        f"Newton's method for the DDE characteristic root did not converge from {guess!r}"
    )


def periodic_orbit_linearised(
    model: OneDOF, *, method: str = "paper"
) -> tuple[ClosedFormOrbit, ...]:
    """Both branches of the orbit (9) of the equivalent linear system (8), k = model.k.

    The closed form of eqs. (3)-(6) (corrected, see docs/corrections.md) with c -> 2 h_e and
    alpha -> alpha_e; so ``orbit.C``, ``orbit.D``, ``orbit.theta``, ``orbit.F1`` are the C, D,
    theta, F of eq. (9), ``orbit.lambda1`` its lambda and ``orbit.coefficients.c / 2`` its h_e.
    For S = Q = 0 it is the orbit of :func:`~vibroimpact.analysis.periodic_orbit_closed_form`.
    ``method`` is passed to :func:`equivalent_linearisation`.

    Raises
    ------
    NoOrbitError
        As :func:`~vibroimpact.analysis.closed_form.periodic_orbit_from_coefficients`.

    Examples
    --------
    >>> o1, _ = periodic_orbit_linearised(OneDOF(omega_ratio=0.99, q=-0.01))
    >>> o1.admissible
    True
    """
    lin = equivalent_linearisation(model, method=method)
    co = OscillatorCoefficients(
        c=2.0 * lin.h_e, alpha=lin.alpha_e, P0=model.P0, omega=model.omega, R=model.R, s=model.s
    )
    return periodic_orbit_from_coefficients(co, model.k)
