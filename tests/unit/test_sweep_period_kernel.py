"""The sweep's period detection in numba (sweep._kernels.period_of) is classify_impacts.

A point's ``period_n`` (and so its class) comes from ``_kernels.period_of``, which claims the
same comparisons of the same float64 values as :func:`vibroimpact.sweep.classify_impacts`:
so the same n for every impact sequence. Checked on sequences built to sit on the
tolerances' edges (phase and v_minus errors at 0.5, 0.999, 1.001 and 2 tolerances, a changed
stop, NaN velocities, ties between the two candidate impacts, sequences too short to hold two
copies) and on the impact sequences of runs of the benchmark's sweeps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS
from vibroimpact.sweep import _kernels as k
from vibroimpact.sweep.point import classify_impacts


def _both(t, v, stop, period, n_max, tol):
    want = classify_impacts(t, v, stop, period, n_max, tol)
    got = k.period_of(
        np.asarray(t, dtype=float), np.asarray(v, dtype=float),
        np.asarray(stop, dtype=np.int64), float(period), int(n_max), float(tol),
    )  # fmt: skip
    return int(got), want


def _edge_sequences(rng):
    """Impact sequences of period n (1..6, m impacts a cycle) perturbed at the tolerances."""
    tol = 1e-6
    for n in range(1, 7):
        for m in (1, 2, 3):
            for copies in (1, 2, 3, 5):
                for scale in (0.0, 0.5, 0.999, 1.001, 2.0):
                    period = rng.uniform(0.5, 10.0)
                    omega = 2 * math.pi / period
                    cycle_t = np.sort(rng.uniform(0.0, n * period, size=m))
                    cycle_v = rng.uniform(0.1, 2.0, size=m)
                    t = np.concatenate([cycle_t + i * n * period for i in range(copies)])
                    v = np.tile(cycle_v, copies)
                    stop = np.zeros(t.size, dtype=np.int64)
                    which = rng.integers(0, 3)
                    if which == 0:  # a phase error of `scale` tolerances at one impact
                        t[rng.integers(0, t.size)] += scale * tol / omega * rng.choice([-1, 1])
                    elif which == 1:  # a v_minus error of `scale` tolerances
                        v[rng.integers(0, t.size)] += scale * tol * np.max(np.abs(v))
                    elif scale > 1.0:  # another stop
                        stop[rng.integers(0, t.size)] = 1
                    yield t, v, stop, period, 16, tol


def test_period_of_is_classify_impacts_on_sequences_at_the_tolerances():
    """Every built sequence: the same n (or -1), with every n_max from 1 to 16; the sequences
    reach both outcomes (repeating and not) and several periods."""
    rng = np.random.default_rng(15)
    seen = set()
    count = 0
    for t, v, stop, period, _, tol in _edge_sequences(rng):
        for n_max in (1, 2, 3, 6, 16):
            got, want = _both(t, v, stop, period, n_max, tol)
            assert got == want
            seen.add(want)
            count += 1
    assert count > 1000 and {-1, 1, 2, 3, 6} <= seen


def test_period_of_is_classify_impacts_on_odd_inputs():
    """Short sequences, NaN velocities, zero velocities (the tiny floor of the v tolerance),
    an impact exactly between the two candidates of the n-period step back, unsorted stops."""
    cases = [
        (np.array([0.0]), np.array([1.0]), np.array([0])),
        (np.array([0.0, 1.0]), np.array([1.0, 1.0]), np.array([0, 0])),
        (np.arange(6.0), np.array([1.0, np.nan, 1.0, 1.0, 1.0, 1.0]), np.zeros(6, int)),
        (np.arange(6.0), np.zeros(6), np.zeros(6, int)),
        (np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]), np.ones(7), np.zeros(7, int)),
        (np.arange(8.0) * 0.5, np.tile([1.0, 2.0], 4), np.tile([0, 1], 4)),
        (np.arange(8.0), np.full(8, np.nan), np.zeros(8, int)),
    ]
    for t, v, stop in cases:
        for period in (0.5, 1.0, 2.0):
            for tol in (1e-9, 1e-6, 0.5):
                got, want = _both(t, v, stop, period, 4, tol)
                assert got == want, (t, v, stop, period, tol)


@pytest.mark.parametrize(
    "preset,params,x0",
    [
        ("paper-1dof", dict(omega_ratio=0.7), None),
        ("paper-1dof", dict(omega_ratio=1.3), None),
        ("paper-1dof", dict(s=-0.001), [-0.002]),
        ("paper-1dof", dict(s=0.0002), [-0.002]),
        ("paper-2dof", dict(omega=0.8), None),
    ],
)
def test_period_of_is_classify_impacts_on_runs(preset, params, x0):
    """The impacts of a run's last 32 periods (and of windows of 8 and 16): the same n with
    the sweep's tolerance and tighter and looser ones."""
    model = vi.preset(preset, **params)
    period = model.system().period
    traj = vi.simulate(model, 120 * period, x0=x0, options=DEFAULT_OPTIONS)
    imp = traj.impacts
    for kept in (8, 16, 32):
        sel = imp.t >= (120 - kept) * period
        for tol in (1e-9, 1e-6, 1e-3):
            got, want = _both(imp.t[sel], imp.v_minus[sel], imp.stop[sel], period, kept // 2, tol)
            assert got == want


def test_period_of_is_classify_impacts_at_exact_equalities():
    """The comparisons' edges met exactly: the tolerance set to the largest phase error of a
    jittered period-n sequence itself (so ``<= tol`` holds with equality), the same for the
    v_minus error (tol = max|dv| / max|v|, rounded both ways), and the n-period step back
    landing exactly midway between two impacts (a tie between the candidates, with a
    tolerance wide enough for both)."""
    rng = np.random.default_rng(3)
    outcomes = set()
    for _ in range(300):
        n, m, period = int(rng.integers(1, 4)), int(rng.integers(1, 4)), 1.0
        omega = 2 * math.pi / period
        base = np.sort(rng.uniform(0.0, n * period, size=m))
        t = np.concatenate([base + i * n * period for i in range(3)])
        t = t + rng.normal(size=t.size) * 1e-9
        v = np.tile(rng.uniform(0.5, 1.0, size=m), 3) + rng.normal(size=t.size) * 1e-9
        stop = np.zeros(t.size, dtype=np.int64)
        phase = np.abs(omega * (t[m:] - t[:-m]) - 2.0 * math.pi * n)
        dv = np.abs(v[m:] - v[:-m])
        vmax = float(np.max(np.abs(v)))
        for tol in (float(phase.max()), float(dv.max()) / vmax, np.nextafter(phase.max(), 0)):
            for n_max in (n, 3):
                got, want = _both(t, v, stop, period, n_max, float(tol))
                assert got == want
                outcomes.add(want)
    # ties: impacts at the integers, period 1.5: t[-1] - 1.5 is midway between two of them
    # (the nearer candidate decides m, the impacts per cycle: alternating stops tell them apart)
    t = np.arange(10.0)
    for tol in (2.0, 3.2, 4.0):
        for stop in (np.zeros(10, dtype=np.int64), np.tile([0, 1], 5)):
            got, want = _both(t, np.ones(10), stop, 1.5, 4, tol)
            assert got == want
            outcomes.add(want)
    assert len(outcomes) >= 3
