"""A vibro-impact DDE solved with plain scipy, written the way a competent user would.

This file is deliberately independent of vibroimpact: it takes the equations as plain numpy
arrays (mass-normalised, first-order form) and knows nothing of the package's engine or of its
reference module. The method:

* ``solve_ivp`` (any method, DOP853 and LSODA are benchmarked) with a *terminal event* at each
  stop (gap crossing zero downwards); at the event the velocity is reversed with Newton's law
  v+ = -R v- and the integration is *restarted* from the impact;
* the delayed state y(t - T) is read from the dense outputs (``dense_output=True``) of the calls
  already made (method of steps: a call never runs longer than T, so t - T always lies in a
  finished call);
* every impact at t_i adds the breakpoint t_i + T (where the delayed velocity jumps); calls end
  there, so no step straddles the jump of the delayed term;
* within a call the history is looked up only in the stored pieces that overlap the call's
  delayed window, so at a call that starts at t_i + T the delayed time t - T, even if it rounds
  to just below t_i, reads the velocity *after* the impact (and a call ending at t_i + T reads
  the one before it);
* ``max_step`` is capped (default: a tenth of the excitation period) so that no step carries
  the mass into a stop and out again between two event checks.

Usage::

    res = simulate_scipy(prob, t_end=150.0, method="DOP853", rtol=1e-10, atol=1e-13)
    res["impact_times"], res["y_end"]

where ``prob`` is a dict with the keys documented in :func:`simulate_scipy`.
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_right

import numpy as np
from scipy.integrate import solve_ivp


def simulate_scipy(
    prob, t_end, *, method="DOP853", rtol=1e-10, atol=1e-13, max_step=None, max_impacts=100_000
):
    """Integrate  x'' = -MC x' - MK x + fc cos(w t) + fs sin(w t)
                        + MGx (x - x(t-T)) + MGv (x' - x'(t-T)),
    with rigid stops, from rest (history = rest) on [0, t_end].

    prob : dict with
        MC, MK, MGx, MGv : (n, n) arrays (already multiplied by M^-1)
        fc, fs : (n,) arrays, omega : float, T : float (the delay)
        stops : list of (dof, position, side, R); side = +1 means x[dof] <= position
        y0 : (2n,) start state (default zeros)

    Returns a dict: impact_times, impact_dof, y_end, n_calls, n_fev, n_steps.
    """
    MC, MK = np.asarray(prob["MC"], float), np.asarray(prob["MK"], float)
    MGx, MGv = np.asarray(prob["MGx"], float), np.asarray(prob["MGv"], float)
    fc, fs = np.asarray(prob["fc"], float), np.asarray(prob["fs"], float)
    omega, T = float(prob["omega"]), float(prob["T"])
    stops = list(prob["stops"])
    n = MC.shape[0]
    y = np.zeros(2 * n) if prob.get("y0") is None else np.array(prob["y0"], float)
    if max_step is None:
        max_step = 0.1 * 2.0 * math.pi / omega

    # first-order form: y' = A y + D y(t - T) + b_c cos(w t) + b_s sin(w t)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = MGx - MK
    A[n:, n:] = MGv - MC
    D = np.zeros((2 * n, 2 * n))
    D[n:, :n] = -MGx
    D[n:, n:] = -MGv
    bc = np.concatenate([np.zeros(n), fc])
    bs = np.concatenate([np.zeros(n), fs])

    # stored solution: pieces (t0, t1, callable) contiguous in time; the first is the history
    y_hist = y.copy()
    piece_t0 = [-math.inf]
    piece_fun = [lambda s: y_hist]

    def make_rhs(a, b):
        # pieces that overlap the interior of the delayed window [a - T, b - T]
        tol = 1e-12 * max(1.0, abs(b))
        lo = bisect_right(piece_t0, a - T + tol) - 1
        hi = max(bisect_right(piece_t0, b - T - tol) - 1, lo)

        def rhs(t, yy):
            s = t - T
            i = min(max(bisect_right(piece_t0, s) - 1, lo), hi)
            yd = piece_fun[i](s)
            return A @ yy + D @ yd + bc * math.cos(omega * t) + bs * math.sin(omega * t)

        return rhs

    events = []
    for dof, pos, side, _R in stops:

        def ev(t, yy, dof=dof, pos=pos, side=side):
            return side * (pos - yy[dof])

        ev.terminal = True
        ev.direction = -1
        events.append(ev)

    breakpoints = []  # t_impact + T
    impact_t, impact_dof = [], []
    t, n_calls, n_fev, n_steps = 0.0, 0, 0, 0
    while t < t_end:
        while breakpoints and breakpoints[0] <= t + 1e-12 * max(1.0, t):
            heapq.heappop(breakpoints)
        b = min(t_end, t + T, breakpoints[0] if breakpoints else math.inf)
        sol = solve_ivp(
            make_rhs(t, b),
            (t, b),
            y,
            method=method,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
            dense_output=True,
            events=events,
        )
        n_calls += 1
        n_fev += sol.nfev
        n_steps += len(sol.t) - 1  # accepted steps (t_eval unset: every step is in sol.t)
        if sol.status == -1:
            raise RuntimeError(f"solve_ivp failed at t = {t}: {sol.message}")
        hit = [(te[0], j) for j, te in enumerate(sol.t_events) if len(te)]
        if sol.status == 1 and hit:
            t_new, j = min(hit)
            y_new = sol.y_events[j][0].copy()
            dof, pos, side, R = stops[j]
            y_new[dof] = pos
            y_new[n + dof] = -R * y_new[n + dof]
            impact_t.append(t_new)
            impact_dof.append(dof)
            heapq.heappush(breakpoints, t_new + T)
            if len(impact_t) > max_impacts:
                raise RuntimeError("too many impacts (chatter?)")
        else:
            t_new, y_new = b, sol.y[:, -1].copy()
        if t_new > t:
            piece_t0.append(t)
            piece_fun.append(sol.sol)
        t, y = t_new, y_new
    return {
        "impact_times": np.array(impact_t),
        "impact_dof": np.array(impact_dof, dtype=int),
        "y_end": y,
        "n_calls": n_calls,
        "n_fev": n_fev,
        "n_steps": n_steps,
    }
