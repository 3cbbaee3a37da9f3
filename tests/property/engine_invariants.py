"""The invariants every engine run must have, shared by the property tests of tests/property.

:func:`check_run` asserts them on one run; :class:`Tally` counts the runs of a hypothesis test
that ended early (or were handed back by the compiled engine) and bounds them, so a regression
that makes most runs stall, or most compiled runs fall back, fails instead of passing on short
or skipped spans. The tolerances are those of ``tests/tolerances.py``.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import event

import tolerances as tol
import vibroimpact as vi

EARLY = (vi.Status.MAX_STEPS, vi.Status.STEP_UNDERFLOW, vi.Status.STALLED)


def amplitude(system, dof: int) -> float:
    """Linear response amplitude of ``dof`` without the stop (and without the loop).

    Parameters
    ----------
    system : LinearSystem
        The system.
    dof : int
        The degree of freedom.

    Returns
    -------
    float
        |X[dof]| of the harmonic steady state X of the linear system.
    """
    w = system.omega
    H = system.K - w**2 * system.M + 1j * w * system.C
    return float(abs(np.linalg.solve(H, system.f_cos - 1j * system.f_sin)[dof]))


def assert_pressed(tr: vi.Trajectory, a: float, b: float) -> None:
    """Assert that a resting 1-DOF mass is pressed onto its stop on [a, b].

    The net force (the loop's delayed terms included) must press it there at 39 interior
    samples, so no release was missed; tolerance ``tol.PRESSED_FORCE`` of the force scale.

    Parameters
    ----------
    tr : Trajectory
        A 1-DOF run with one stop.
    a, b : float
        A 'contact' interval of ``tr.regimes()``.
    """
    sysm = tr.system
    stop = sysm.stops[0]
    ti = np.linspace(a, b, 41)[1:-1]
    s = stop.position
    force = sysm.f_cos[0] * np.cos(sysm.omega * ti) + sysm.f_sin[0] * np.sin(sysm.omega * ti)
    force = force - sysm.K[0, 0] * s
    on = tr.loop_on(ti)
    if np.any(on):
        yd = tr.state(ti - tr.T)
        loop = sysm.G_x[0, 0] * (s - yd[:, 0]) + sysm.G_v[0, 0] * (0.0 - yd[:, 1])
        force = force + np.where(on, loop, 0.0)
    scale = float(np.hypot(sysm.f_cos[0], sysm.f_sin[0]) + abs(sysm.K[0, 0] * s))
    assert np.all(stop.side * force >= -tol.PRESSED_FORCE * scale), (
        a,
        b,
        float(np.min(stop.side * force)),
    )


def _check_end(tr: vi.Trajectory, t_end: float, max_steps: int) -> None:
    """A documented end, in bounded time; an early end must have covered most of the span."""
    if tr.status is vi.Status.SUCCESS:
        assert tr.t_end == t_end
    else:
        assert tr.status in EARLY and tr.message
        assert tr.t_end <= t_end
        covered = (tr.t_end - tr.t_start) / (t_end - tr.t_start)
        assert covered >= tol.MIN_COVERED, (tr.status, tr.message, covered)
    assert tr.n_steps <= max_steps


def _check_impacts(tr: vi.Trajectory) -> None:
    """Impacts approach the stop, never add energy, and are in time order inside the run."""
    sysm = tr.system
    imp = tr.impacts
    if not len(imp):
        return
    R = np.array([sysm.stops[j].R for j in imp.stop])
    assert np.all(imp.v_minus > 0.0)
    assert np.all(np.abs(imp.v_plus) <= R * imp.v_minus * (1 + tol.RESTITUTION))
    assert np.all(np.diff(imp.t) >= 0.0)
    assert imp.t[0] >= tr.t_start and imp.t[-1] <= tr.t_end
    v_left = tr.v(imp.t, side="left")[np.arange(len(imp)), imp.dof]
    v_right = tr.v(imp.t, side="right")[np.arange(len(imp)), imp.dof]
    m = sysm.M[imp.dof, imp.dof]
    gain = 1 + tol.ENERGY_GAIN
    assert np.all(0.5 * m * v_right**2 <= 0.5 * m * v_left**2 * gain + 1e-24)


def _check_regimes(tr: vi.Trajectory) -> None:
    """``regimes()`` covers the run; resting and sticking hold exactly where labelled."""
    sysm = tr.system
    n = sysm.n_dof
    reg = tr.regimes()
    assert reg[0][0] == tr.t_start and reg[-1][1] == tr.t_end
    for (_, b0, l0), (a1, _, l1) in zip(reg, reg[1:], strict=False):
        assert b0 == a1 and l0 != l1
    for a, b, label in reg:
        assert label in ("free", "contact", "stick")
        if b - a < 1e-9 or label == "free":
            continue
        ti = np.linspace(a, b, 7)[1:-1]
        y = tr.state(ti)
        if label == "contact":
            on = [
                j
                for j, stop in enumerate(sysm.stops)
                if np.all(y[:, stop.dof] == stop.position) and np.all(y[:, n + stop.dof] == 0.0)
            ]
            assert on, (a, b)
            if n == 1 and len(sysm.stops) == 1:
                assert_pressed(tr, a, b)
        else:
            for el in sysm.friction:
                w = el.direction(n)
                assert np.all(np.abs(y[:, n:] @ w) <= tol.STICK_VELOCITY)


def check_run(tr: vi.Trajectory, t_end: float, max_steps: int, n_samples: int = 4001) -> None:
    """Assert the invariants of one run.

    Parameters
    ----------
    tr : Trajectory
        The run.
    t_end : float
        The end time that was asked for.
    max_steps : int
        The step cap the run was given.
    n_samples : int
        Dense samples for the no-missed-impact check.

    Notes
    -----
    Checked: a documented end (``SUCCESS`` at t_end, or an early status with a message after
    covering ``tol.MIN_COVERED`` of the span) within max_steps; no missed impact (no mass past
    its stop by more than ``tol.PENETRATION`` at the dense samples); impacts approach the stop,
    obey |v_plus| <= R v_minus and do not add kinetic energy; events and impacts in time order
    inside the run; ``regimes()`` covers the run, a resting DOF sits exactly on its stop with
    zero velocity (pressed there, for one mass on one stop) and a sticking friction element has
    zero relative velocity.
    """
    sysm = tr.system
    event(f"status {tr.status.value}, engine {tr.info.get('engine')}")
    event("regimes: " + ", ".join(sorted({r[2] for r in tr.regimes()})))
    _check_end(tr, t_end, max_steps)
    t = np.linspace(tr.t_start, tr.t_end, n_samples)
    x = tr.x(t)
    for stop in sysm.stops:
        assert np.all(stop.side * (stop.position - x[:, stop.dof]) >= -tol.PENETRATION)
    _check_impacts(tr)
    te = np.array([float(e.t) for e in tr.events])
    assert np.all(np.diff(te) >= 0.0)
    assert np.all((te >= tr.t_start) & (te <= tr.t_end))
    _check_regimes(tr)


class Tally:
    """Counts of the examples of one hypothesis test, with bounds checked at the end.

    Parameters
    ----------
    name : str
        What is counted, for the assertion messages.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        self.runs = 0
        self.early: list[str] = []
        self.handed_back: list[str] = []

    def run(self, tr: vi.Trajectory) -> None:
        """Count one finished run; remember it if it ended before t_end.

        Parameters
        ----------
        tr : Trajectory
            The run (already checked by :func:`check_run`).
        """
        self.runs += 1
        if tr.status is not vi.Status.SUCCESS:
            self.early.append(tr.message)

    def hand_back(self, reason: str) -> None:
        """Count one run that the compiled engine handed back to the Python engine.

        Parameters
        ----------
        reason : str
            The compiled engine's reason.
        """
        self.handed_back.append(reason)

    def check(self, min_runs: int) -> None:
        """Assert the bounds: enough runs, few early ends, few hand-backs.

        Parameters
        ----------
        min_runs : int
            Runs that must have been made (the profile's max_examples: hypothesis runs exactly
            that many when every example passes and none is rejected).
        """
        assert self.runs >= min_runs, (self.name, self.runs, min_runs)
        allowed = math.floor(tol.MAX_EARLY_FRACTION * self.runs)
        assert len(self.early) <= allowed, (self.name, self.runs, self.early)
        allowed = math.floor(tol.MAX_HANDBACK_FRACTION * self.runs)
        assert len(self.handed_back) <= allowed, (self.name, self.runs, self.handed_back)
