"""The accumulation point of a chatter sequence, and when a run may jump to it.

With R < 1 a mass pressed onto a stop by a force bounces ever lower and ever faster: infinitely
many impacts in a finite time. Both engines detect the geometric tail of such a sequence with
:func:`accumulation_limit` (one pure function of scalars: the Python engine calls it, the numba
kernels compile the same source), rest the mass on the stop instead of resolving the remaining
bounces, and date the end of the sequence at its accumulation point.

The model: a constant pressing acceleration g near the stop
-----------------------------------------------------------
Impact k at t_k with incoming speed v_k sends the mass off at R v_k; the parabola brings it back
after tau_{k+1} = 2 R v_k / g with v_{k+1} = R v_k. So, exactly,

    tau_{k+1} / tau_k = v_{k+1} / v_k = R,        g = 2 v_k / tau_k,

the flights after impact n sum to tau_n (R + R^2 + ...) = tau_n R / (1 - R), and the sequence
accumulates at

    t_inf = t_n + tau_n R / (1 - R).

The highest excursion after impact n is the next one, (R v_n)^2 / (2 g) = R v_n tau_{n+1} / 4,

    H = R^2 v_n tau_n / 4,

and each later one is R^2 times the one before.

The criterion
-------------
At an impact n at a stop with 0 < R < 1, given the two impacts before it at the same stop with
nothing in between (no other impact, kick or mode event: the caller checks that), the run jumps
when

1. the sequence is geometric: tau_n / tau_{n-1} and v_n / v_{n-1} both lie within the relative
   band ``BAND`` of R (capped at (1 - R) / 2, so the measured ratio is below (1 + R) / 2 < 1:
   the flights really shrink). Under a constant force both ratios are R to rounding. What moves
   them is (a) the change of the pressing force over a flight, relative O(tau |dg/dt| / g), and
   (b) rounding: the impact times carry ~ulp(t) (a relative 1e-16 t / tau of tau), the impact
   velocities the local error atol + rtol v (a relative (atol + rtol v) / v). Where the jump is
   allowed (item 2) tau is ~sqrt(8 tol / g) / R: 1e-7 .. 1e-5 s for g in 1e-2 .. 1e2 m/s^2 and
   tol = 1e-12, ~1e-4 s at tol = 1e-8. Then (a) is far below 1e-3 unless the pressing force is
   about to vanish (where the sequence need not accumulate and must not be cut), and (b) is
   ~1e-4 at most (t = 1e5 s with tau = 1e-7 s; atol = 1e-8 with v ~ 1e-4 m/s). 1e-3 therefore
   accepts the geometric tails the engines produce and rejects the early, non-geometric part of
   a sequence (and impacts that merely happen to shrink).
2. the skipped motion is below the engine's tolerance: H = R^2 v_n tau_n / 4 <= tol, with
   tol = atol + rtol |s| (the tolerance the step-size control holds the stop's coordinate to near
   the stop). Within the band, H is the true next excursion to a relative 1e-3.

Position side: resting the mass at x = s, x' = 0 from t_n on instead of the remaining bounces
moves x by at most H <= tol. Velocity side: the skipped velocities reach R v_n (about
sqrt(2 g tol) ~ 1e-6 m/s, more than atol) but alternate in sign at every bounce, and over any
interval their integral is a difference of positions, at most H. The velocity enters the linear
dynamics only through C x' and G_v x'(t - T), so the later state changes by at most
(|M^-1 C| + |M^-1 G_v|) H in velocity (times the short remaining time in position), and at t_inf
both the real and the held motion are at (s, 0): the jump costs no more than the tolerance in
what follows. (Requiring the velocities themselves to be small would be the old threshold
``chatter_velocity`` = 1e-9 m/s: ln(1e3) / ln(1 / R) more impacts per sequence, for nothing.)

The function returns t_inf if the run may jump, else NaN.

The numba kernels compile this function into their ``run`` kernel, whose on-disk cache numba
keys on ``_kernels.py`` alone: after editing this file, clear the ``__pycache__`` numba files
(or touch ``_kernels.py``), or the compiled twin keeps the old criterion on that machine (a
fresh clone, as in CI, compiles afresh).
"""

from __future__ import annotations

import math

__all__ = ["BAND", "accumulation_limit"]

#: relative band around R for the flight-time and the impact-velocity ratios (see the module
#: docstring); capped at (1 - R) / 2
BAND = 1e-3


def accumulation_limit(t0, t1, t2, v1, v2, R, tol):
    """The accumulation point of a chatter sequence, or NaN if the run must not jump to it.

    Parameters
    ----------
    t0, t1, t2 : float
        Times of the last three impacts at one stop (t2 the current one), consecutive: no other
        impact, kick or mode event between them (the caller checks).
    v1, v2 : float
        Incoming speeds (v_minus > 0) at t1 and t2.
    R : float
        The stop's coefficient of restitution.
    tol : float
        The skipped motion allowed: atol + rtol |s|.

    Returns
    -------
    float
        t_inf = t2 + tau R / (1 - R) with tau = t2 - t1 if the flights tau = t2 - t1 and
        t1 - t0 and the speeds v2, v1 shrink by R to the relative band ``BAND`` and the next
        bounce height R^2 v2 tau / 4 is at most ``tol``; NaN otherwise.
    """
    if not (R > 0.0 and R < 1.0):
        return math.nan
    tau1 = t1 - t0
    tau2 = t2 - t1
    if not (tau1 > 0.0 and tau2 > 0.0 and v1 > 0.0 and v2 > 0.0):
        return math.nan
    band = min(BAND, 0.5 * (1.0 - R)) * R
    if not abs(tau2 / tau1 - R) <= band:
        return math.nan
    if not abs(v2 / v1 - R) <= band:
        return math.nan
    if not 0.25 * R * R * v2 * tau2 <= tol:
        return math.nan
    return t2 + tau2 * R / (1.0 - R)
