"""The settling scan's skip of steps by a bound (sweep._kernels._below) changes no answer.

:func:`vibroimpact.sweep._kernels.settling_scan` looks for the last sample of
``|x(t) - x(t - T)|`` at or above mu; on a step whose samples' delayed times fall on one step
``d`` it first bounds, in exact arithmetic with every rounding accounted for, what it would
compute there (:func:`~vibroimpact.sweep._kernels._below`), and evaluates the samples only when
that bound does not prove them all below mu. These tests hold the scan to a brute-force
evaluation of every sample by the reference's own numpy operations (``analysis.settling``),
at thresholds placed on the computed values themselves (the hardest for a bound: a sample
exactly at mu counts), and hold the bound to the samples it claims to bound on adversarial
step pairs.
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis.settling import _step_samples
from vibroimpact.sweep import DEFAULT_OPTIONS
from vibroimpact.sweep import _kernels as k
from vibroimpact.sweep.summary import _THETA


def _run(name, periods, x0=None, **params):
    model = vi.preset(name, **params)
    return vi.simulate(model, periods * model.system().period, x0=x0, options=DEFAULT_OPTIONS)


RUNS = {
    "1dof omega 0.5": lambda: _run("paper-1dof", 300, omega_ratio=0.5),
    "1dof omega 0.83": lambda: _run("paper-1dof", 300, omega_ratio=0.83),
    "1dof omega 1.1": lambda: _run("paper-1dof", 300, omega_ratio=1.1),
    "1dof omega 1.46": lambda: _run("paper-1dof", 300, omega_ratio=1.46),
    "1dof chatter": lambda: _run("paper-1dof", 80, x0=[-0.002], s=-0.0015),
    "1dof rest on the stop": lambda: _run("paper-1dof", 60, x0=[-0.002], s=-0.002),
    "1dof with the loop": lambda: _run("paper-1dof", 120, q=-0.01),
    "2dof": lambda: _run("paper-2dof", 100),
}


def _brute_force(traj, col):
    """Every sample's ``|x(t) - x(t - T)|``, as analysis.settling computes them (the last at
    t_end), in settling_scan's numbering (step k, sample j: ``8 k + j``)."""
    t = (traj.t0[:, None] + traj.h[:, None] * _THETA[None, :]).ravel()
    t = np.append(t, traj.t_end)
    x_now = np.concatenate([_step_samples(traj, _THETA, [col])[:, 0], traj.state(t[-1:])[:, col]])
    return np.abs(x_now - traj.state(t - traj.T)[:, col])


@pytest.mark.parametrize("name", sorted(RUNS))
def test_the_scan_finds_the_last_sample_at_or_above_mu_at_every_threshold(name):
    """settling_scan's last sample at or above mu is the brute force's, for thresholds at every
    decade and at computed values themselves and their float neighbours (every sample larger
    than all later ones, and random samples): exact equality, as the scan claims."""
    traj = RUNS[name]()
    rng = np.random.default_rng(7)
    for col in range(traj.n_dof):
        e = _brute_force(traj, col)
        ok, end = k.dense_value(traj.t0, traj.h, traj.y0, traj.F, col, traj.t_end)
        assert ok
        # the records from the end (a sample above every later one): each is the answer at
        # its own value, whichever sample of its step it is (on the delayed step or before it)
        later = np.maximum.accumulate(e[::-1])[::-1]
        records = np.nonzero(e[:-1] > later[1:])[0]
        levels = list(10.0 ** np.arange(-17.0, -1.0, 0.5))
        levels += list(e[records]) + list(e[rng.choice(e.size, 40)])
        mus = [m for v in levels if v > 0 for m in (v, np.nextafter(v, 0), np.nextafter(v, 1))]
        for mu in mus:
            above = np.nonzero(e >= mu)[0]
            want = int(above[-1]) if above.size else -1
            last, left = k.settling_scan(
                traj.t0, traj.h, traj.y0, traj.F, col, _THETA, float(traj.T), float(mu),
                end, float(traj.t_end), float(traj.y_hist[col]), True,
            )  # fmt: skip
            assert left.size == 0
            assert last == want, (col, mu)


def _delayed_samples(y0, F, tk, hk, T, td0, hd):
    """The kernel's x(t) at the samples of step 0 and its x(t - T) on step 1, in numpy (the
    same float64 operations: the nested form at theta, the delayed time clipped)."""
    th = _THETA

    def nested(c, y, w):
        u = 1.0 - w
        out = (0.0 + c[6]) * w
        for i, mult in zip(range(5, -1, -1), (u, w, u, w, u, w), strict=True):
            out = (out + c[i]) * mult
        return out + y

    x = nested(F[0], y0[0], th)
    td = np.clip(((tk + hk * th) - T - td0) / hd, 0.0, 1.0)
    return np.abs(x - nested(F[1], y0[1], td))


def test_the_bound_never_claims_a_computed_value_below_it():
    """_below(limit) is True only if every sample evaluated on the delayed step is below
    2 limit (the scan asks for mu / 2): checked at limit = (largest computed value) / 2, where
    it must say False, on 4000 random step pairs made hard for it: the delayed step a copy of
    the step perturbed by 1e-16 .. 1e-4 relative in its coefficients, its start and its length
    (so that coefficient, shift and rounding terms each dominate somewhere), times up to 1e4
    and states up to 1e3 (rounding at the scale of the values); and it says True for most
    pairs at a limit 1e3 above that value (the bound is exercised, not always False)."""
    rng = np.random.default_rng(11)
    u = 2.0**-53
    tight = 0
    n_cases = 4000
    for _ in range(n_cases):
        scale = 10.0 ** rng.uniform(-6, 3)
        coef = rng.normal(size=7) * scale * 10.0 ** rng.uniform(-3, 0, size=7)
        y = rng.normal() * scale
        rel = 10.0 ** rng.uniform(-16, -4, size=3) * rng.choice([-1.0, 0.0, 1.0], size=3)
        T = 10.0 ** rng.uniform(-1, 2)
        tk = 10.0 ** rng.uniform(0, 4)
        hk = 10.0 ** rng.uniform(-4, 0)
        F = np.stack([coef, coef * (1.0 + rel[0] * rng.normal(size=7))])[:, :, None]
        y0 = np.array([[y], [y * (1.0 + rel[0] * rng.normal())]])
        td0 = (tk - T) + rel[1] * hk
        hd = hk * (1.0 + rel[2])
        t0 = np.array([tk, td0])
        h = np.array([hk, hd])
        e = _delayed_samples(y0[:, 0], F[:, :, 0], tk, hk, T, td0, hd)
        top = float(np.max(e))
        if top == 0.0:
            continue
        assert not k._below(y0, F, t0, h, 0, 0, 1, T, 0.5 * top), (scale, rel, T, tk, hk)
        tight += bool(k._below(y0, F, t0, h, 0, 0, 1, T, 1e3 * (top + 64 * u * scale)))
    assert tight > n_cases // 2


def test_a_step_decided_by_its_first_sample_alone():
    """A step whose first sample's delayed time falls on the step before the one holding the
    others is decided by that sample when the others are bounded below mu: made the last
    sample above mu by raising the earlier delayed step's start (10 mu; that step is read
    only by earlier samples and by this one), the scan finds it, as the brute force does."""
    import dataclasses

    traj = RUNS["1dof omega 0.83"]()
    mu = 1e-6
    t0, h, T = traj.t0, traj.h, traj.T
    first = (t0 + h * _THETA[0]) - T
    lo = np.searchsorted(t0, first + 4e-15 * np.maximum(1.0, np.abs(first)), side="right") - 1
    second = (t0 + h * _THETA[1]) - T
    hi = lo + 1
    ok = (lo >= 0) & (hi < t0.size) & (second >= t0[np.minimum(hi, t0.size - 1)])
    last = (t0 + h * _THETA[-1]) - T
    ok &= np.searchsorted(t0, last + 4e-15 * np.maximum(1.0, np.abs(last)), side="right") - 1 == hi
    step = int(np.nonzero(ok)[0][-3])
    y0 = traj.y0.copy()
    y0[lo[step], 0] += 10 * mu
    bumped = dataclasses.replace(traj, y0=y0)
    e = _brute_force(bumped, 0)
    above = np.nonzero(e >= mu)[0]
    assert above[-1] == 8 * step  # the construction: the first sample of that step is the last
    _, end = k.dense_value(t0, h, y0, traj.F, 0, traj.t_end)
    got, _ = k.settling_scan(
        t0, h, y0, traj.F, 0, _THETA, float(T), mu, end, float(traj.t_end), 0.0, True
    )
    assert got == 8 * step
