"""Where a step of the compiled kernel goes: stages, history lookups, event search, the rest.

``budget(case)`` runs the kernel once on the paper case (``bench_kernel.CASES``) and then times,
each in one compiled loop over the run's own accepted steps (their start states, lengths and
interpolants, with the run's full history for the delayed lookups):

* **stages**: ``rk_step_dense`` (rk_step, then dense if the step is accepted, as ``run``) of
  every step, timed per right-hand side it evaluated (counted) and scaled to the run's
  evaluations per step (the event steps' Newton iterations on the step length and the rejected
  steps are evaluations too),
* **lookups**: the delayed-state lookups, part of the stages: the stages less the same stages
  with the loop off in the model tuple (no lookup, no delayed terms: a variant of the kernel's
  own code, as the lookups are written out in its stages; the mode array's "delayed terms act"
  entry off, which is what the stages read), each per right-hand side it evaluated. The
  variant's error estimates are not the run's (the states are the loop's): it rejects two
  thirds of the replayed 2-DOF steps and skips their dense stages (13.0 right-hand sides a step
  instead of 15; 1-DOF 14.3), so a difference per step would count those as lookups,
* **event search**: ``first_impact`` on every step's interpolant (its core ``_first_impact_w``
  on a scratch array, as ``run`` calls it),
* **storing the step** (the stores of ``_store``, written out in the step loop as ``run``
  does) and the **finiteness check** (``_finite``) of every step, parts of the bookkeeping,
* **kernel**: the whole ``run`` (least disturbed of several rounds); **bookkeeping** is the
  kernel's time per step less the stages and the event search (the step loop, next_stop and
  the breakpoint heap, storing the step, the events and their records),
* **wrapper**: ``vi.simulate`` end to end less the kernel (arguments, the Trajectory).

Usage: ``PYTHONPATH=src python benchmarks/step_budget.py [1dof|2dof]`` prints the budget; run_all
prints it for both cases and writes it into docs/performance.md. Compiles its three loops on the
first run (cached by numba next to this file).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernel import CASES, captured_arguments  # noqa: E402

import vibroimpact as vi  # noqa: E402
from vibroimpact.engine import _kernels as K  # noqa: E402


@njit(cache=True, error_model="numpy")
def _stages_loop(t0, hs, Y0, F0, K_, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt):
    for i in range(t0.shape[0]):
        K.rk_step_dense(
            t0[i], Y0[i], F0[i], hs[i], K_, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, 2
        )
    return cnt[0]


@njit(cache=True, error_model="numpy")
def _events_loop(Y0, FF, stop_dof, stop_pos, stop_side, P, shortcut, grounded, w):
    found = 0
    for i in range(Y0.shape[0]):
        th, j, flag = K._first_impact_w(
            Y0[i], FF[i], stop_dof, stop_pos, stop_side, P, shortcut, 0, grounded, w
        )
        if j >= 0:
            found += 1
    return found


@njit(cache=True, error_model="numpy")
def _store_loop(t0, hs, Y0, FF, hist):
    """The run's steps stored again into the history, written out as the step loop does."""
    s_t0, s_hs, s_Y0, s_FF, nhist = hist[0], hist[1], hist[2], hist[3], hist[4]
    nhist[0] = 0
    dim = Y0.shape[1]
    for i in range(t0.shape[0]):
        i_h = nhist[0]
        s_t0[i_h] = t0[i]
        s_hs[i_h] = hs[i]
        for c in range(dim):
            s_Y0[i_h, c] = Y0[i, c]
            for r in range(K._NP):
                s_FF[i_h, r, c] = FF[i, r, c]
        nhist[0] = i_h + 1
    return nhist[0]


@njit(cache=True, error_model="numpy")
def _finite_loop(Y0, FF):
    n = 0
    for i in range(Y0.shape[0]):
        if K._finite(Y0[i], FF[i]):
            n += 1
    return n


def _best(fn, rounds):
    best = np.inf
    for _ in range(rounds):
        t = time.process_time()
        fn()
        best = min(best, time.process_time() - t)
    return best


def budget(case: str, rounds: int = 7) -> dict:
    """The per-step budget of ``case`` in microseconds (see the module docstring)."""
    args = captured_arguments(case)
    out = K.run(*args)
    n_steps = int(out[4])
    t0, hs, Y0, FF = out[5], out[6], out[7], out[8]
    n_fev = int(out[12])
    mdl0, tab = args[4], args[13]
    MD, omega, T, delayed = mdl0
    CT, CI = args[17], args[18]
    # the mode array of a run without friction elements or supervisor (_kernels._fs_state):
    # free flight, the delayed terms on (off: the stages without their lookups)
    mode_on = np.array([0, 0, int(delayed), args[5].shape[0]], np.int64)
    mode_off = np.array([0, 0, 0, args[5].shape[0]], np.int64)
    mdl = (MD, omega, T, delayed, CT, CI, np.zeros(2 * CT.shape[1]), mode_on)
    dim = Y0.shape[1]
    nhist = np.array([n_steps, 0], np.int64)
    hist = (t0.copy(), hs.copy(), Y0.copy(), FF.copy(), nhist, args[3])
    yd = np.empty(dim)
    cnt = np.zeros(2, np.int64)
    F0 = np.empty_like(Y0)
    for i in range(n_steps):  # the first stage of each step, from the right
        K.rhs(F0[i], t0[i], Y0[i], np.int64(1), mdl, hist, yd, cnt)
    K_ = np.empty((K._NX, dim))
    bufs = (np.empty(dim), np.empty(dim), np.empty((K._NP, dim)))
    ctrl = args[14]
    rtol, atol = ctrl[0], ctrl[1]
    stop_dof, stop_pos, stop_side = args[5], args[6], args[7]
    grounded = np.zeros(stop_dof.shape[0], np.bool_)
    P = tab[7]

    def stages():
        _stages_loop(t0, hs, Y0, F0, K_, bufs[0], bufs[1], bufs[2], tab, rtol, atol, mdl, hist, yd,
                     cnt)  # fmt: skip

    mdl_free = (MD, omega, T, False, CT, CI, mdl[6], mode_off)

    def lookups():  # the stages without them
        _stages_loop(t0, hs, Y0, F0, K_, bufs[0], bufs[1], bufs[2], tab, rtol, atol, mdl_free,
                     hist, yd, cnt)  # fmt: skip

    fiw = np.empty(K._FI_WORK)

    def events():
        _events_loop(Y0, FF, stop_dof, stop_pos, stop_side, P, True, grounded, fiw)

    store_hist = (np.empty(n_steps), np.empty(n_steps), np.empty_like(Y0), np.empty_like(FF),
                  np.zeros(2, np.int64), args[3])  # fmt: skip

    def store():
        _store_loop(t0, hs, Y0, FF, store_hist)

    def finite():
        _finite_loop(Y0, FF)

    def kernel():
        K.run(*args)

    name, q, t_end = CASES[case]
    model = vi.preset(name, q=q)

    def whole():
        vi.simulate(model, t_end)

    for f in (stages, lookups, events, store, finite, kernel, whole):  # compile or load, warm
        f()
    n_rhs = []  # the right-hand sides each stage loop evaluates
    for f in (stages, lookups):
        cnt[0] = 0
        f()
        n_rhs.append(int(cnt[0]))
    per = 1e6 / n_steps
    fev_per_step = n_fev / n_steps
    st = _best(stages, rounds) * 1e6 / n_rhs[0] * fev_per_step
    lk = st - _best(lookups, rounds) * 1e6 / n_rhs[1] * fev_per_step
    ev = _best(events, rounds) * per
    sto = _best(store, rounds) * per
    fin = _best(finite, rounds) * per
    kern = _best(kernel, rounds) * per
    sim = _best(whole, rounds) * per
    return dict(
        case=case,
        n_steps=n_steps,
        n_fev=n_fev,
        fev_per_step=fev_per_step,
        kernel_us=kern,
        stages_us=st,
        lookups_us=lk,
        rhs_us=(st - lk) / fev_per_step,
        event_search_us=ev,
        bookkeeping_us=kern - st - ev,
        store_us=sto,
        finite_us=fin,
        wrapper_us=sim - kern,
        simulate_us=sim,
        per_fev_all_told_us=sim / fev_per_step,
    )


def lines(b: dict) -> list[str]:
    """The budget as printable lines (per step, microseconds)."""
    k = b["kernel_us"]
    return [
        f"[{b['case']}] per step ({b['n_steps']} steps, {b['fev_per_step']:.1f} rhs a step): "
        f"simulate {b['simulate_us']:.2f} us = kernel {k:.2f} + wrapper {b['wrapper_us']:.2f}",
        f"[{b['case']}]   kernel: stages {b['stages_us']:.2f} ({100 * b['stages_us'] / k:.0f} %, "
        f"of which history lookups {b['lookups_us']:.2f}; {b['rhs_us'] * 1e3:.0f} ns a rhs "
        f"without its lookup), event search {b['event_search_us']:.2f} "
        f"({100 * b['event_search_us'] / k:.0f} %), bookkeeping {b['bookkeeping_us']:.2f} "
        f"({100 * b['bookkeeping_us'] / k:.0f} %)",
        f"[{b['case']}]   bookkeeping: of which storing the step {b['store_us']:.2f}, the "
        f"finiteness check {b['finite_us']:.2f}, the rest (step loop, next_stop, events) "
        f"{b['bookkeeping_us'] - b['store_us'] - b['finite_us']:.2f}",
    ]


if __name__ == "__main__":
    for c in sys.argv[1:] or ["1dof", "2dof"]:
        print("\n".join(lines(budget(c))))
