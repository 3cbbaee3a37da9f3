"""The forcing's cos and sin by angle addition (``dynamics.forcing_phase``, ``stage_forcing``).

A step with |omega h| <= ``tableau.PHASE_RANGE`` takes its stages' cos(omega t_s), sin(omega t_s)
from one libm sincos at the step's midpoint and the Taylor polynomials of the small angles
b = omega (c - 1/2) h, |b| <= 0.8; a longer step calls libm at each stage. Checked here against
exact values (mpmath at 200 bits, on the exact binary inputs), against libm on the stage's own
rounded argument (what the angle addition replaces), and the twins (the kernel's compiled copy,
the Python engine's stages) to the bit, with the fallback beyond the range.

u = 2^-53 is the unit roundoff throughout; the bounds are derived in ``stage_forcing``'s
docstring and restated at each test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine import integrator as ig
from vibroimpact.engine import tableau as tb
from vibroimpact.engine.arith import lincomb
from vibroimpact.engine.dynamics import (
    Mode,
    contact_tables,
    forcing_phase,
    pack_model,
    stage_forcing,
)

mpmath = pytest.importorskip("mpmath")

U = 2.0**-53


def _exact(fn, *parts):
    """fn of the exact real omega (t + c h) from the binary inputs, as an mpf (200 bits)."""
    with mpmath.workprec(200):
        omega, t, c, h = (mpmath.mpf(float(p)) for p in parts)
        return fn(omega * (t + c * h))


def _err(value, exact) -> float:
    with mpmath.workprec(200):
        return float(abs(mpmath.mpf(float(value)) - exact))


def _small_angles(rng):
    """Angles over [-0.8, 0.8], dense near the edge where the polynomials' error is largest."""
    return np.concatenate(
        [
            rng.uniform(-0.8, 0.8, 3000),
            rng.uniform(0.76, 0.8, 3000) * rng.choice([-1.0, 1.0], 3000),
            [0.8, -0.8, np.nextafter(0.8, 0.0), 0.0, 1e-300, 2.0**-30, 0.5],
        ]
    )


def test_the_small_angle_polynomials_are_within_their_rounding_bounds():
    """cb, sb against cos b, sin b (exact) for |b| <= 0.8: |cb - cos b| <= 1.34 u and
    |sb - sin b| <= 0.89 u.

    stage_forcing with the phase (1, 0, 0), omega 1, h = 2 b and c - 1/2 = 1/2 returns (cb, sb)
    themselves (b = 1 (1/2 (2 b) + 0) exactly; 1 cb - 0 sb = cb). The bounds: Horner's
    rounding, u per operation with the coefficients' own rounding, 1.31 u for cos (2.56 u
    relative on |z P| <= 0.31, and u / 2 for 1 + z P) and 0.88 u for sin (4.6 u relative on
    |b z P| <= 0.083, and u / 2), plus the Taylor remainders b^18 / 18! < 0.03 u and
    b^19 / 19! < 0.001 u. A term left out or of the wrong sign exceeds them (the last sine
    term, b^17 / 17!, is 0.57 u at the edge: left out, sb errs by up to 1.1 u there).
    """
    rng = np.random.default_rng(20261217)
    worst_c = worst_s = 0.0
    for b in _small_angles(rng):
        cb, sb = stage_forcing(1.0, 0.0, 0.0, 1.0, 2.0 * float(b), 0.5)
        with mpmath.workprec(200):
            eb = mpmath.mpf(float(b))
            worst_c = max(worst_c, _err(cb, mpmath.cos(eb)))
            worst_s = max(worst_s, _err(sb, mpmath.sin(eb)))
    assert worst_c <= 1.34 * U, worst_c / U
    assert worst_s <= 0.89 * U, worst_s / U


def _cases(rng, m):
    """(omega, t, h): t up to 1e5 s (and near 0), omega 0.05 .. 20 rad/s, |omega h| up to
    PHASE_RANGE (the range's edge included)."""
    omega = np.exp(rng.uniform(math.log(0.05), math.log(20.0), m))
    t = np.where(rng.random(m) < 0.8, rng.uniform(0.0, 1e5, m), rng.uniform(0.0, 3.0, m))
    t[:4] = (0.0, 1e-3, 1e5, 12345.678)
    wh = rng.uniform(0.0, tb.PHASE_RANGE, m)
    wh[: m // 10] = tb.PHASE_RANGE  # the edge: |b| = 0.8 at the ends of the step
    h = wh / omega
    return omega, t, h


def _old(omega, t, h, c):
    """libm on the stage's rounded argument, as the stages called it before."""
    wt = omega * (t + c * h)
    return math.cos(wt), math.sin(wt)


def test_the_stage_forcing_is_within_its_bound_of_the_exact_phase():
    """Every stage of random steps (t up to 1e5 s) against cos and sin of the exact
    omega (t + c h): error <= ulp(omega t_m) / 2 + 10 u.

    The leading term is the rounding of the midpoint's phase omega t_m (t_m's own rounding is
    carried exactly in r where |t| >= h / 2); the rest, derived in stage_forcing: libm's ca, sa
    (below 1 ulp <= u each, weighted by |cb| + |sb| <= sqrt 2), the polynomials (1.34 u,
    0.89 u, weighted by |ca|, |sa|: 1.6 u), the angle addition's three roundings (2 u), the
    rounding of b (3 u |b| <= 2.4 u, and 0.4 u from c - 1/2), 7.8 u; r inexact (|t| < h / 2,
    the first steps) adds up to 1.6 u: 10 u in all.
    """
    rng = np.random.default_rng(7)
    omega, t, h = _cases(rng, 400)
    worst = 0.0
    for om, tt, hh in zip(omega, t, h, strict=True):
        ca, sa, r = forcing_phase(om, tt, hh)
        lead = 0.5 * float(np.spacing(abs(om * (tt + 0.5 * hh))))
        for s in range(1, tb.N_STAGES_EXTENDED):
            cw, sw = stage_forcing(ca, sa, r, om, hh, tb.C[s] - 0.5)
            bound = lead + 10 * U
            e_c = _err(cw, _exact(mpmath.cos, om, tt, tb.C[s], hh))
            e_s = _err(sw, _exact(mpmath.sin, om, tt, tb.C[s], hh))
            assert max(e_c, e_s) <= bound, (om, tt, hh, s, e_c / U, e_s / U, lead / U)
            worst = max(worst, (max(e_c, e_s) - lead) / U)
    assert worst > 0.0  # the check saw errors beyond the leading term (it can fail)


def test_the_angle_addition_is_no_less_accurate_than_libm_on_the_rounded_argument():
    """Where |omega t| >= 10 rad, the stages' errors against the exact phase are no larger
    than libm's on fl(omega fl(t + c h)) (what it replaces): in the mean, and the largest.

    libm on the rounded argument errs by the rounding of omega t_s and |omega| times that of
    t_s, two terms of size u |omega t|; the angle addition by the one of omega t_m and a few u
    (test above), so beyond ~10 rad its mean error is smaller (about half) and its largest no
    larger. Fails if the rounding of t_m is not carried (r dropped: two roundings again).
    """
    rng = np.random.default_rng(8)
    omega, t, h = _cases(rng, 300)
    new, old = [], []
    for om, tt, hh in zip(omega, t, h, strict=True):
        if abs(om * tt) < 10.0:
            continue
        ca, sa, r = forcing_phase(om, tt, hh)
        for s in (1, 4, 7, 10, 12, 14):
            ec = _exact(mpmath.cos, om, tt, tb.C[s], hh)
            es = _exact(mpmath.sin, om, tt, tb.C[s], hh)
            cw, sw = stage_forcing(ca, sa, r, om, hh, tb.C[s] - 0.5)
            oc, os_ = _old(om, tt, hh, tb.C[s])
            scale = float(np.spacing(abs(om * tt)))  # errors in units of ulp(omega t)
            new += [_err(cw, ec) / scale, _err(sw, es) / scale]
            old += [_err(oc, ec) / scale, _err(os_, es) / scale]
    new, old = np.array(new), np.array(old)
    assert new.size > 1000
    assert new.mean() < 0.8 * old.mean(), (new.mean(), old.mean())
    assert new.max() <= old.max(), (new.max(), old.max())


def test_the_kernel_compiles_the_same_operations():
    """The kernels' copies (numba, no fast-math: no fused multiply-add) give the Python
    functions' bits on random phases and angles over the range and beyond."""
    k = pytest.importorskip("vibroimpact.engine._kernels")
    rng = np.random.default_rng(9)
    omega, t, h = _cases(rng, 300)
    h[-20:] *= 3.0  # beyond the range too: the same arithmetic
    for om, tt, hh in zip(omega, t, h, strict=True):
        ph = forcing_phase(om, tt, hh)
        assert k._forcing_phase(om, tt, hh) == ph
        for s in range(1, tb.N_STAGES_EXTENDED):
            cm = tb.C[s] - 0.5
            assert k._stage_forcing(ph[0], ph[1], ph[2], om, hh, cm) == stage_forcing(
                ph[0], ph[1], ph[2], om, hh, cm
            )


def test_stages_at_the_same_time_are_only_dop853s_last_two():
    """The kernel computes the forcing once for consecutive stages with equal nodes (the
    same time to the bit): in DOP853 only C[11] = C[12] = 1, the step's last two stages (the
    dense stages 13 .. 15 are at 0.1, 0.2, 7/9, distinct from each other and from 1)."""
    same = [s for s in range(1, tb.N_STAGES_EXTENDED) if tb.C[s] == tb.C[s - 1]]
    assert same == [tb.N_STAGES]
    assert tb.C[tb.N_STAGES - 1] == tb.C[tb.N_STAGES] == 1.0


def _libm_stages(sim, y, f0, t, h):
    """The Python engine's stages with libm at each stage's own time (no forcing passed)."""
    K = np.empty((tb.N_STAGES_EXTENDED, y.size))
    K[0] = f0
    for s in range(1, tb.N_STAGES_EXTENDED):
        if s == tb.N_STAGES:  # the step's last stage: y_new, at t + h from the left
            K[s] = sim.f(t + h, y + h * lincomb(tb.B, K[: tb.N_STAGES]), -1)
        else:
            K[s] = sim.f(t + tb.C[s] * h, y + h * lincomb(tb.A[s, :s], K[:s]), tb.STAGE_SIDE[s])
    return K


def _one_step_both_twins(model, t, h):
    """One step (rk_step, then dense) of the Python engine and the kernel's rk_step_dense
    (part 2) from a random state of ``model``, free flight, delayed terms off."""
    k = pytest.importorskip("vibroimpact.engine._kernels")
    system = model.system()
    opts = vi.SolverOptions(rtol=0.1, atol=1.0)  # loose: every step accepted, dense run too
    sim = ig._Integrator(system, opts, "off", None, (), 0.0)
    sim.mode = Mode(frozenset(), frozenset(), ())
    n = system.n_dof
    dim = 2 * n
    rng = np.random.default_rng(10)
    y = np.concatenate([rng.uniform(-0.02, 0.0, n), rng.uniform(-0.1, 0.1, n)])
    f0 = sim.f(t, y)
    y_new, K_py, err_py = sim.rk_step(t, y, f0, h)
    F_py = sim.dense(t, y, y_new, K_py, h)
    _, CT, CI = contact_tables(system, sim.dyn)
    mode = np.array([0, 0, 0, len(system.stops)], np.int64)  # free, delayed terms off
    mdl = (pack_model(sim.dyn), float(system.omega), float(system.delay), False, CT, CI,
           np.zeros(2 * CT.shape[1]), mode)  # fmt: skip
    hist = (np.zeros(1), np.ones(1), np.zeros((1, dim)), np.zeros((1, tb.DENSE_POWER, dim)),
            np.zeros(2, np.int64), np.zeros(dim))  # fmt: skip
    tab = (tb.A, tb.B, tb.C, tb.E3, tb.E5, tb.D, np.asarray(tb.STAGE_SIDE, dtype=np.int64),
           np.zeros((tb.DENSE_POWER, tb.DENSE_POWER)))  # fmt: skip
    K_nb = np.zeros((tb.N_STAGES_EXTENDED, dim))
    ys, y_nb, F_nb = np.empty(dim), np.empty(dim), np.empty((tb.DENSE_POWER, dim))
    tol = (sim.opt.rtol, sim.opt.atol)
    err_nb = k.rk_step_dense(t, y, f0, h, K_nb, ys, y_nb, F_nb, tab, *tol, mdl, hist,
                             np.empty(dim), np.zeros(2, np.int64), np.int64(2))  # fmt: skip
    return sim, y, f0, (y_new, K_py, err_py, F_py), (y_nb, K_nb, err_nb, F_nb)


@pytest.mark.parametrize("name", ["paper-1dof", "paper-2dof"])
@pytest.mark.parametrize("wh", [0.3, tb.PHASE_RANGE, 2.5])
def test_one_step_is_the_same_in_both_twins_on_either_side_of_the_range(name, wh):
    """rk_step and dense of the Python engine and the kernel's rk_step_dense agree to the bit
    for |omega h| inside the polynomial's range, at its edge and beyond it.

    Beyond it both call libm at each stage: the stages are those of the Python engine with no
    forcing passed, to the bit. Within it they differ from those by the forcing's last bits:
    stage 1 (the same input in both) by at most amp (e_new + e_old), amp = max |fc| + |fs|,
    e_new = ulp(omega t) / 2 + 10 u (the test above) and e_old = ulp(omega t) / 2 +
    |omega| ulp(t) / 2 + u (libm on the rounded argument), with 4 u amp for the sums of the
    acceleration; every stage by less than 1e-9 amp (the last bits carried through DOP853's
    stages), which a stage given another stage's node (an error of order amp omega h / 10)
    exceeds.
    """
    model = vi.preset(name)
    omega = model.system().omega
    t, h = 9876.54321, wh / omega
    sim, y, f0, (y_new, K_py, err_py, F_py), (y_nb, K_nb, err_nb, F_nb) = _one_step_both_twins(
        model, t, h
    )
    np.testing.assert_array_equal(y_nb, y_new)
    np.testing.assert_array_equal(K_nb, K_py)
    np.testing.assert_array_equal(F_nb, F_py)
    assert err_nb == err_py and err_py <= 1.0
    assert (sim.phase(t, h) is None) == (wh > tb.PHASE_RANGE)
    K_libm = _libm_stages(sim, y, f0, t, h)
    if wh > tb.PHASE_RANGE:
        np.testing.assert_array_equal(K_py, K_libm)
    else:
        amp = float(np.max(np.abs(sim.dyn.fc) + np.abs(sim.dyn.fs)))
        ulp_wt = float(np.spacing(omega * (t + h)))
        e1 = amp * (ulp_wt + 0.5 * omega * float(np.spacing(t + h)) + 15 * U)
        n = sim.n
        np.testing.assert_allclose(K_py[1, n:], K_libm[1, n:], rtol=0.0, atol=e1)
        np.testing.assert_allclose(K_py, K_libm, rtol=0.0, atol=1e-9 * amp)
        assert not np.array_equal(K_py, K_libm)  # the phase path was taken
