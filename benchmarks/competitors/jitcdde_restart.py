"""A vibro-impact DDE solved with JiTCDDE, restarted at each impact (a competent user's script).

JiTCDDE (https://jitcdde.readthedocs.io) integrates smooth DDEs with the Bogacki-Shampine 3(2)
pair; the past is a cubic Hermite spline of anchors (state and derivative). It has no events and
no state jumps, so an impact is handled by hand:

1. integrate in steps of ``dt`` (``integrate(t + dt)``, ``max_step = dt``) and watch the gap
   to each stop at the sample times;
2. when a gap turns negative in (t, t + dt), locate the crossing on JiTCDDE's own interpolant
   (``get_state().solve(...)``: the roots of the cubic Hermite pieces);
3. restart from the impact: the past is truncated at t_impact (left limit: x = s, v-) and a
   new anchor is put at t_impact + ``width`` with the post-impact state (x = s + v+ w +
   a+ w^2 / 2, v+ + a+ w), which is what ``jitcdde.jump`` does (truncate, append anchor, accept
   step). The new past is the recorded solution up to the impact plus the jumped anchor.
   ``restart='past'`` does the same explicitly: the anchors of ``get_state()`` up to the
   impact plus the post-impact anchor, handed over by ``purge_past`` + ``add_past_points``
   (the C integrator is then re-initialised at every impact, which is slower).

A pitfall: ``integrate`` forgets anchors older than t - max_delay, and step 3 goes back to an
impact inside the last sampling interval, so the past must reach t_impact - T. With
max_delay = T the history there was silently extrapolated (state errors of order 1e-7 after
the second impact); :func:`build` sets max_delay = T + period.

Limitations (inherent, documented in docs/performance.md):

* the velocity jump in the past is a *smooth ramp of width* ``width`` (a cubic Hermite piece),
  not a jump: x'(t - T) read in [t_i + T, t_i + T + width] is smeared, and the integrator must
  take steps of about ``width`` to get past it (JiTCDDE cannot store two one-sided values at
  one time: anchors must have strictly increasing times);
* the impact time is the root of a cubic Hermite interpolant of a 3rd-order method, so it is
  only as accurate as that interpolant;
* the method is 3rd order, so tight tolerances cost many steps, and the step loop of
  ``integrate`` runs in Python (only the right-hand side and the stage arithmetic are C).
"""

from __future__ import annotations

import math
import time

import numpy as np
from chspy._chspy import interpolate_diff_vec


def build(prob, *, verbose=False):
    """Create and compile the JiTCDDE integrator for ``prob`` (same dict as scipy_restart).

    Returns (dde, compile_seconds).
    """
    import symengine
    from jitcdde import jitcdde, t, y

    MC, MK = np.asarray(prob["MC"], float), np.asarray(prob["MK"], float)
    MGx, MGv = np.asarray(prob["MGx"], float), np.asarray(prob["MGv"], float)
    fc, fs = np.asarray(prob["fc"], float), np.asarray(prob["fs"], float)
    omega, T = float(prob["omega"]), float(prob["T"])
    n = MC.shape[0]

    def rhs():
        for i in range(n):
            yield y(n + i)
        for i in range(n):
            acc = fc[i] * symengine.cos(omega * t) + fs[i] * symengine.sin(omega * t)
            for j in range(n):
                if MK[i, j]:
                    acc -= MK[i, j] * y(j)
                if MC[i, j]:
                    acc -= MC[i, j] * y(n + j)
                if MGx[i, j]:
                    acc += MGx[i, j] * (y(j) - y(j, t - T))
                if MGv[i, j]:
                    acc += MGv[i, j] * (y(n + j) - y(n + j, t - T))
            yield acc

    t0 = time.perf_counter()
    # max_delay > T: integrate() forgets anchors older than t - max_delay, and at an impact we
    # go back to t_impact < t, so the past must reach t_impact - T (overshoot <= 2 dt)
    period = 2.0 * math.pi / omega
    dde = jitcdde(rhs, n=2 * n, max_delay=T + period, delays=[T], verbose=verbose)
    dde.compile_C(simplify=False, do_cse=False, verbose=verbose)
    return dde, time.perf_counter() - t0


def simulate_jitcdde(
    dde, prob, t_end, *, rtol=1e-8, atol=1e-11, dt=None, width=None, restart="jump", record=None
):
    """Run the compiled ``dde`` on [0, t_end] from rest with impacts.

    dt : sampling step of the impact detection (default period / 20; also JiTCDDE's max_step;
        must be <= period / 2 so that the past kept by ``build`` reaches back far enough)
    width : width of the smeared velocity jump (default 1e-10 s)
    restart : 'jump' (default): ``dde.jump`` truncates the past at the impact and appends the
        post-impact anchor, keeping the integrator; 'past': build the new past explicitly
        (``get_state()`` truncated at the impact plus the post-impact anchor) and hand it over
        with ``purge_past`` + ``add_past_points`` (the integrator is re-initialised).

    Returns a dict: impact_times, y_end, n_samples.
    """
    MC, MGv = np.asarray(prob["MC"], float), np.asarray(prob["MGv"], float)
    omega = float(prob["omega"])
    stops = list(prob["stops"])
    n = MC.shape[0]
    period = 2.0 * math.pi / omega
    dt = period / 20.0 if dt is None else dt
    width = 1e-10 if width is None else width
    if restart not in ("jump", "past"):
        raise ValueError("restart must be 'jump' or 'past'")
    MK = np.asarray(prob["MK"], float)
    MGx = np.asarray(prob["MGx"], float)
    fc, fs = np.asarray(prob["fc"], float), np.asarray(prob["fs"], float)
    T = float(prob["T"])

    def deriv(tt, yy, yd):
        x, v = yy[:n], yy[n:]
        a = (
            -MC @ v
            - MK @ x
            + fc * math.cos(omega * tt)
            + fs * math.sin(omega * tt)
            + MGx @ (x - yd[:n])
            + MGv @ (v - yd[n:])
        )
        return np.concatenate([v, a])

    y0 = np.zeros(2 * n) if prob.get("y0") is None else np.array(prob["y0"], float)

    dde.purge_past()
    dde.constant_past(y0, time=0.0)
    dde.set_integration_parameters(
        rtol=rtol, atol=atol, first_step=min(1e-3, dt), min_step=1e-15, max_step=dt
    )
    # the constant past has a zero derivative at t = 0, the DDE does not: smooth that kink
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        dde.adjust_diff()

    impact_t = []
    tc, n_samples = 0.0, 0
    state = y0.copy()
    while tc < t_end:
        t_next = min(tc + dt, t_end)
        state = dde.integrate(t_next)
        n_samples += 1
        if record is not None:
            record.append((t_next, state.copy()))
        gaps = [side * (pos - state[dof]) for dof, pos, side, _R in stops]
        if min(gaps) >= 0.0:
            tc = t_next
            continue
        # locate the first crossing into a stop on JiTCDDE's interpolant
        past = dde.get_state()
        best = None
        for j, (dof, pos, side, _R) in enumerate(stops):
            if gaps[j] >= 0.0:
                continue
            roots = [r for r, d in past.solve(dof, pos, tc, t_next) if side * d > 0]
            tr = roots[0] if roots else tc  # no root found: the crossing is at the sample start
            if best is None or tr < best[0]:
                best = (tr, j)
        t_imp, j = best
        dof, pos, side, R = stops[j]
        y_left = past.get_state(t_imp)
        a_left = interpolate_diff_vec(t_imp, past.get_anchors(t_imp))[n:]
        v_minus = y_left[n:].copy()
        v_plus = v_minus.copy()
        v_plus[dof] = -R * v_minus[dof]
        # acceleration right after the impact: the velocity terms of the DDE jump with v
        a_plus = a_left + (MGv - MC) @ (v_plus - v_minus)
        x_target = y_left[:n] + v_plus * width + 0.5 * a_plus * width**2
        x_target[dof] = pos + v_plus[dof] * width + 0.5 * a_plus[dof] * width**2
        target = np.concatenate([x_target, v_plus + a_plus * width])
        if restart == "jump":
            here = past.get_state(t_imp + width)
            dde.jump(target - here, t_imp, width=width)
        else:
            new_past = [
                (a.time, np.array(a.state), np.array(a.diff)) for a in past if a.time < t_imp
            ]
            new_past.append((t_imp, y_left, interpolate_diff_vec(t_imp, past.get_anchors(t_imp))))
            t_new = t_imp + width
            new_past.append((t_new, target, deriv(t_new, target, past.get_state(t_new - T))))
            dde.purge_past()
            dde.add_past_points(new_past)
            dde.initial_discontinuities_handled = True  # the anchors carry the right slopes
        impact_t.append(t_imp)
        tc = t_imp + width
        state = target
    return {"impact_times": np.array(impact_t), "y_end": np.array(state), "n_samples": n_samples}
