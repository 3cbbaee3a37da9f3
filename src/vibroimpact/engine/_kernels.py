"""Numba kernels of the compiled engine (the wrapper is :mod:`vibroimpact.engine.compiled`).

Each function here transcribes a method of :class:`vibroimpact.engine.integrator._Integrator`
(named in its docstring; :func:`run`'s helpers carry the method names), with the state held in
preallocated arrays. The tableau, the power-basis matrix, the dynamics tables
(:mod:`.dynamics`) and the step-size constants are arguments, never module globals; what is
compiled in from other files is guarded by :data:`DEPENDENCY_HASH`. Every sum of products is a
loop in the order of :mod:`vibroimpact.engine.arith`, so the arithmetic is the Python engine's
to the last bit (why: docs/design-notes.md, "A fixed summation order instead of BLAS"). The
modes are the Python engine's: free flight, masses resting on stops, friction elements stuck
(the section "friction elements and the supervised loop" holds their functions and the
supervisor's).

Argument groups (tuples, unpacked inside the kernels):

* ``mdl = (MD, omega, T, delayed, CT, CI, cw, mode)``: the mass-normalised system, MD = [MC |
  MK | MGx | MGv | fc | fs], the contact modes' matrices (CT, CI), a scratch for the constraint
  forces (cw) and the current mode (``mode = [slot, mask, live, fbit, slips ..]``: see the
  friction section; ``delayed`` is whether the run has a loop at all, ``mode[2]`` whether its
  delayed terms act now); ``run`` builds it from the wrapper's ``(MD, omega, T, delayed)``,
* ``tab = (A, B, C, E3, E5, D, SIDE, P)``: DOP853 tableau, stage sides, power-basis matrix,
* ``hist = (t0, hs, Y0, FF, nh, y_hist)``: the dense history, ``nh[0]`` steps stored,
* ``stops``, ``kicks``: their arrays; ``rec = (imp, impn, ev, evn, pc, grounded)``: the event
  records (imp and ev grow, so the helpers that record return rec); pc also holds the
  supervisor's state and grounded the friction elements slipping from zero (friction section).

Counters, sides, flags and event codes passed to other kernels are never integer or bool
literals (numba would compile one specialisation per literal value: ``np.int64(EV_RELEASE)``,
not ``EV_RELEASE``).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
from numba import njit as _njit

from .chatter import accumulation_limit
from .codes import (
    EV_CHATTER,
    EV_CONTACT,
    EV_KICK,
    EV_LOOP_OFF,
    EV_LOOP_ON,
    EV_RELEASE,
    EV_REVERSE,
    EV_SLIP,
    EV_STICK,
    EVN_IMPACT,
    EVN_LOOP_ON,
    EVN_NONE,
    EVN_RELEASE,
    EVN_SLIP,
    EVN_STICK,
    EVN_TOUCHDOWN,
    R_BRACKET,
    R_CONTACTS,
    R_DIVERGED,
    R_EIG,
    R_NOCONV,
    R_NONE,
    R_NONFINITE,
    ST_DIVERGED,
    ST_KICK_VIOLATION,
    ST_MAX_REJECTED,
    ST_MAX_STEPS,
    ST_NEEDS_PYTHON,
    ST_REJECTED,
    ST_STALLED,
    ST_SUCCESS,
    ST_UNDERFLOW,
)
from .dynamics import forcing_phase, stage_forcing
from .numba_cache import kernels_cached, use_user_cache  # noqa: F401 - kernels_cached: API
from .tableau import PHASE_RANGE

#: The dispatchers called from Python: ``run``, the helpers the benchmarks and tests call,
#: and those the general engine's Python twin calls (it runs the ``py_func`` of the primitives
#: it takes from here, whose bodies call these; tests/unit/test_kernel_wrappers.py checks the
#: list). Each keeps numba's CPython wrapper; inlined helpers keep theirs too (they are compiled
#: on their own only when called from Python).
CALLED_FROM_PYTHON = frozenset(
    "run rk_step_dense rhs _first_impact_w _store _finite _flush _row_add _row_put _grow1 _grow2 "
    "_grow_hist first_impact _critical_points _eig_companion _search_route".split()
)


def njit(**options):
    """``numba.njit``, without the wrappers that call a function from Python where none does.

    A helper called only from compiled code gets no CPython wrapper (unboxing every argument,
    tuples of arrays included) and no cfunc wrapper: each would be compiled, optimised and
    emitted into its library for nothing (~8 % of the first compile's CPU time, measured).
    The functions in :data:`CALLED_FROM_PYTHON` keep the CPython wrapper, and the inlined ones
    numba's defaults; no function here is passed as a first-class function (what the cfunc
    wrapper is for), so none but the inlined ones gets that wrapper (``run``'s was 600 of the
    30,000 LLVM instructions of its optimised module).
    """

    def decorate(func):
        opts = dict(options)
        if "inline" not in opts:
            opts.setdefault("no_cfunc_wrapper", True)
            if func.__name__ not in CALLED_FROM_PYTHON:
                opts.setdefault("no_cpython_wrapper", True)
        return _njit(**opts)(func)

    return decorate


#: The other sources compiled into these kernels: chatter.accumulation_limit and the forcing's
#: phase of dynamics.py (from their sources), the integer codes of codes.py and the constants of
#: tableau.py (numba freezes globals at compile time). numba keys its on-disk
#: cache on this file alone, so a change there would leave stale machine code in the cache.
#: DEPENDENCY_HASH is the SHA-256 of those files (:func:`dependency_hash`), checked by
#: tests/unit/test_engine_structure.py; updating it after such a change edits this file, and
#: numba recompiles every kernel.
DEPENDENCIES = ("chatter.py", "codes.py", "dynamics.py", "tableau.py")
DEPENDENCY_HASH = "f009f3768fc88862f8b4aad95d5b41c10a2a801ced915615b4dcd1d3db7f98d6"


def dependency_hash() -> str:
    """The SHA-256 (hex) of the :data:`DEPENDENCIES`, in order, as bytes on disk."""
    digest = hashlib.sha256()
    for name in DEPENDENCIES:
        digest.update((Path(__file__).parent / name).read_bytes())
    return digest.hexdigest()


# the chatter criterion, compiled from the Python engine's own source
_accum = njit(cache=True, error_model="numpy")(accumulation_limit)
# the forcing's phase of a step and its stages, from the Python twin's source (scalars only:
# inlined, they bind no array)
_forcing_phase = njit(cache=True, error_model="numpy", inline="always")(forcing_phase)
_stage_forcing = njit(cache=True, error_model="numpy", inline="always")(stage_forcing)

try:  # numba's own LAPACK binding (private API): dgeev, which numpy's eigvals also calls
    from numba.core import types as _nbtypes
    from numba.np.linalg import _LAPACK, ensure_lapack

    ensure_lapack()
    _rgeev = _LAPACK().numba_ez_rgeev(_nbtypes.float64)
    HAVE_RGEEV = True
except Exception:  # pragma: no cover - other numba versions: complex np.roots below
    _rgeev = None
    HAVE_RGEEV = False

_NS = 12  # stages of the step
_NX = 16  # with the dense-output stages
_NP = 7  # dense-output coefficient vectors
_R_FULL = 9  # step_to_event found the history full (never in run: it calls it with a free row)


# --- history ----------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def _bisect_right(a, n, x):
    lo = 0
    hi = n
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@njit(cache=True, error_model="numpy", inline="always")
def _bisect_left(a, n, x):
    lo = 0
    hi = n
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit(cache=True, error_model="numpy", inline="always")
def dense_eval(out, th, y0, F):
    """history.dense_eval for a scalar theta, written into ``out``."""
    dim = out.shape[0]
    for c in range(dim):
        acc = 0.0
        for i in range(_NP - 1, -1, -1):
            acc = acc + F[i, c]
            if (_NP - 1 - i) % 2 == 0:
                acc = acc * th
            else:
                acc = acc * (1.0 - th)
        out[c] = acc + y0[c]


@njit(cache=True, error_model="numpy", inline="always")
def _segment(t0, nh, x, side, hint):
    """History.segment's index for the point x (already shifted by the boundary tolerance).

    the last k with t0[k] <= x (side > 0) or t0[k] < x (side < 0), -1 if none.

    The same k as the bisection of History.segment, found by walking from ``hint`` (the
    previous lookup's segment: successive delayed lookups move forward by about one step), with
    the bisection as the fallback after a few steps.
    """
    k = min(max(hint, 0), nh - 1)
    for _ in range(4):
        if side > 0:
            below = t0[k] <= x
            above_next = k + 1 >= nh or t0[k + 1] > x
        else:
            below = t0[k] < x
            above_next = k + 1 >= nh or t0[k + 1] >= x
        if below and above_next:
            return k
        if below:
            k += 1
        elif k == 0:
            return -1
        else:
            k -= 1
    if side > 0:
        return _bisect_right(t0, nh, x) - 1
    return _bisect_left(t0, nh, x) - 1


@njit(cache=True, error_model="numpy", inline="always")
def _hist_eval(out, t, side, t0, hs, Y0, FF, nhist, y_hist):
    """History.segment + History.evaluate, with the same boundary tolerance.

    4e-15 max(1, |t|), none for ``side`` 0 (a step's interior stages).

    The history's arrays come one by one, not as the ``hist`` tuple: taking an array out of a
    tuple costs a reference-count round trip, which at ~16 calls per step was a third of the
    kernels' time.
    """
    nh = nhist[0]
    eps = 4e-15 * max(1.0, abs(t))
    if side == 0:
        eps = 0.0
    if nh == 0:
        k = -1
    elif side >= 0:
        k = _segment(t0, nh, t + eps, side + 1, nhist[1])
    else:
        k = _segment(t0, nh, t - eps, side, nhist[1])
    if k < 0:
        for c in range(out.shape[0]):
            out[c] = y_hist[c]
        return
    nhist[1] = k
    th = (t - t0[k]) / hs[k]
    if th > 1.0:
        th = 1.0
    for c in range(out.shape[0]):  # dense_eval(out, th, Y0[k], FF[k]) without the views
        acc = 0.0
        for i in range(_NP - 1, -1, -1):
            acc = acc + FF[k, i, c]
            if (_NP - 1 - i) % 2 == 0:
                acc = acc * th
            else:
                acc = acc * (1.0 - th)
        out[c] = acc + Y0[k, c]


@njit(cache=True, error_model="numpy")
def _grow_hist(t0, hs, Y0, FF):
    cap = 2 * t0.shape[0]
    dim = Y0.shape[1]
    t0n = np.empty(cap)
    hsn = np.empty(cap)
    Y0n = np.empty((cap, dim))
    FFn = np.empty((cap, _NP, dim))
    m = t0.shape[0]
    # loops, not slice assignment: much less to compile; FF's as one run of contiguous words
    for i in range(m):
        t0n[i] = t0[i]
        hsn[i] = hs[i]
        for c in range(dim):
            Y0n[i, c] = Y0[i, c]
    src = FF.reshape(m * _NP * dim)
    dst = FFn.reshape(cap * _NP * dim)
    for q in range(m * _NP * dim):
        dst[q] = src[q]
    return t0n, hsn, Y0n, FFn


@njit(cache=True, error_model="numpy")
def _append(hist, t, h, y, F):
    """History.append: the tuple again, with new arrays if they had to grow."""
    t0, hs, Y0, FF, nhist, y_hist = hist
    i = nhist[0]
    if i == t0.shape[0]:
        t0, hs, Y0, FF = _grow_hist(t0, hs, Y0, FF)
    t0[i] = t
    hs[i] = h
    for c in range(y.shape[0]):
        Y0[i, c] = y[c]
        for r in range(_NP):
            FF[i, r, c] = F[r, c]
    nhist[0] = i + 1
    return (t0, hs, Y0, FF, nhist, y_hist)


@njit(cache=True, error_model="numpy", _nrt=False)
def _store(hist, t, h, y, F):
    """History.append into the arrays as they are: False (nothing stored) if they are full.

    :func:`_append` without its tuple: compiled without reference counting (``_nrt=False``:
    it allocates nothing), as the step loop calls it once a step and each array it receives
    otherwise costs an atomic increment and decrement; ``run`` calls :func:`_append` only
    when this returns False.
    """
    t0, hs, Y0, FF, nhist, y_hist = hist
    i = nhist[0]
    if i == t0.shape[0]:
        return False
    t0[i] = t
    hs[i] = h
    for c in range(y.shape[0]):
        Y0[i, c] = y[c]
        for r in range(_NP):
            FF[i, r, c] = F[r, c]
    nhist[0] = i + 1
    return True


@njit(cache=True, error_model="numpy")
def _grow1(a):
    b = np.empty(2 * a.shape[0], a.dtype)
    for i in range(a.shape[0]):
        b[i] = a[i]
    return b


# --- breakpoints: a binary min-heap (only its minimum is ever read, as with heapq) ---------------
@njit(cache=True, error_model="numpy")
def _heap_push(heap, n, x):
    if n == heap.shape[0]:
        heap = _grow1(heap)
    i = n
    heap[i] = x
    while i > 0:
        p = (i - 1) // 2
        if heap[p] <= heap[i]:
            break
        tmp = heap[p]
        heap[p] = heap[i]
        heap[i] = tmp
        i = p
    return heap


@njit(cache=True, error_model="numpy", inline="always")
def _heap_pop(heap, n):
    """Remove the minimum of heap[:n] (the caller decrements n)."""
    last = n - 1
    heap[0] = heap[last]
    i = 0
    while True:
        lft = 2 * i + 1
        if lft >= last:
            break
        m = lft
        r = lft + 1
        if r < last and heap[r] < heap[lft]:
            m = r
        if heap[i] <= heap[m]:
            break
        tmp = heap[m]
        heap[m] = heap[i]
        heap[i] = tmp
        i = m


@njit(cache=True, error_model="numpy", inline="always")
def _window_less(wh, i, k):
    """Row i of the window heap before row k: (end, start) in lexicographic order, as heapq."""
    return wh[i, 0] < wh[k, 0] or (wh[i, 0] == wh[k, 0] and wh[i, 1] < wh[k, 1])


@njit(cache=True, error_model="numpy")
def _window_push(wh, n, end, start):
    """Push the window (end, start) of a breakpoint onto the heap wh[:n] (rows; grows it)."""
    if n == wh.shape[0]:
        wh = _grow2(wh)
    _window_put(wh, n, end, start)
    return wh


@njit(cache=True, error_model="numpy", _nrt=False)
def _window_put(wh, n, end, start):
    """:func:`_window_push` into a heap with a free row: allocates nothing, no reference counts.

    (The inlined ``_window_less`` binds the heap at every comparison of the sift: with
    reference counting an incref and a decref each.)
    """
    i = n
    wh[i, 0] = end
    wh[i, 1] = start
    while i > 0:
        p = (i - 1) // 2
        if not _window_less(wh, i, p):
            break
        for c in range(2):
            tmp = wh[p, c]
            wh[p, c] = wh[i, c]
            wh[i, c] = tmp
        i = p


@njit(cache=True, error_model="numpy", inline="always")
def _window_pop(wh, n):
    """Remove the first window of wh[:n] (the caller decrements n).

    The sift's comparisons are :func:`_window_less`'s, written out: inlined, it binds the heap
    at every comparison, an incref and a decref each in ``run``'s step loop (some 1,700 of the
    ~2,100 pairs of a 2-DOF paper run).
    """
    last = n - 1
    wh[0, 0] = wh[last, 0]
    wh[0, 1] = wh[last, 1]
    i = 0
    while True:
        lft = 2 * i + 1
        if lft >= last:
            break
        m = lft
        r = lft + 1
        if r < last and (
            wh[r, 0] < wh[lft, 0] or (wh[r, 0] == wh[lft, 0] and wh[r, 1] < wh[lft, 1])
        ):
            m = r
        if not (wh[m, 0] < wh[i, 0] or (wh[m, 0] == wh[i, 0] and wh[m, 1] < wh[i, 1])):
            break
        for c in range(2):
            tmp = wh[m, c]
            wh[m, c] = wh[i, c]
            wh[i, c] = tmp
        i = m


# --- right-hand side and one RK step -----------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def _rowdot(M, i, v, off, m):
    """arith.matvec row i: sum_k M[i, k] v[off + k], left to right."""
    acc = M[i, 0] * v[off]
    for k in range(1, m):
        acc = acc + M[i, k] * v[off + k]
    return acc


@njit(cache=True, error_model="numpy", inline="always")
def _lincomb(out, a, row, K, m, dim):
    """arith.lincomb(a[row, :m], K[:m]) into out (a 2-D coefficient array)."""
    for c in range(dim):
        acc = a[row, 0] * K[0, c]
        for i in range(1, m):
            acc = acc + a[row, i] * K[i, c]
        out[c] = acc


@njit(cache=True, error_model="numpy", _nrt=False)
def _constrain(a, off, n, slot, CT, CI, cw):
    """The constraint part of Dynamics.accel for the contact mode ``slot`` (nonempty).

        lam = matvec(-Sinv, matvec(G, a));  a = a + matvec(MGt, lam);  a[fixed] = 0,

    on a[off : off + n], with lam into cw[CM : CM + nc] (cw[:nc] holds G a). The mode's
    matrices are rows of ``CT[slot]``: [G row r | MGt column r | -Sinv row r] for its r-th
    contact (stops in ascending order, as ``sorted(mode.contact)``); ``CI[slot]`` = [nc,
    stops .., dofs ..] (see :func:`vibroimpact.engine.dynamics.contact_tables`). Not inlined:
    it runs only in contact modes, and inlining it into every right-hand side doubled the
    compile time.
    """
    cm = CT.shape[1]
    nc = CI[slot, CI.shape[1] - 1]  # constraint rows: the contacts, then the stuck elements
    for r in range(nc):
        acc = CT[slot, r, 0] * a[off]
        for k in range(1, n):
            acc = acc + CT[slot, r, k] * a[off + k]
        cw[r] = acc
    for r in range(nc):
        acc = CT[slot, r, 2 * n] * cw[0]
        for q in range(1, nc):
            acc = acc + CT[slot, r, 2 * n + q] * cw[q]
        cw[cm + r] = acc
    for i in range(n):
        acc = CT[slot, 0, n + i] * cw[cm]
        for r in range(1, nc):
            acc = acc + CT[slot, r, n + i] * cw[cm + r]
        a[off + i] = a[off + i] + acc
    for r in range(CI[slot, 0]):
        a[off + CI[slot, 1 + cm + r]] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def _rhs(out, t, y, side, MD, omega, T, delayed, t0, hs, Y0, FF, nhist, y_hist, yd, cnt):
    """_Integrator.f without friction, free flight.

    out = (x', x''). In a contact mode the caller applies :func:`_contact` after it.
    Compiled once as its own function (not inlined into :func:`rhs` and :func:`lam_at`: with
    the history lookup inside, each inlined copy cost ~1.5 s of the first compile) and without
    reference counting (``_nrt=False``: it allocates nothing, its callers hold the arrays).

    ``MD = [MC | MK | MGx | MGv | fc | fs]`` (n, 4 n + 2), the model in one array (see
    :func:`_hist_eval` for why the arrays are not passed as tuples). For the calls outside a
    step (:func:`rhs`, :func:`lam_at`); the step's stages write the same operations out
    (:func:`rk_step_dense`), and a change here is made there too (the twin identity tests compare
    both with the Python engine).
    """
    n = MD.shape[0]
    cnt[0] += 1
    if delayed:
        _hist_eval(yd, t - T, side, t0, hs, Y0, FF, nhist, y_hist)
        for i in range(n):  # the differences x - x(t - T), v - v(t - T), kept in yd
            yd[i] = y[i] - yd[i]
            yd[n + i] = y[n + i] - yd[n + i]
    wt = omega * t
    cw_ = math.cos(wt)
    sw_ = math.sin(wt)
    for i in range(n):
        a = MD[i, 4 * n] * cw_ + MD[i, 4 * n + 1] * sw_
        mcv = MD[i, 0] * y[n]  # arith.matvec(MC, v), then (MK, x), left to right
        mkx = MD[i, n] * y[0]
        for k in range(1, n):
            mcv = mcv + MD[i, k] * y[n + k]
            mkx = mkx + MD[i, n + k] * y[k]
        a = a - mcv - mkx
        if delayed:  # dynamics.delayed_matvec: the terms of the nonzero coefficients only
            gx = -0.0
            gv = -0.0
            for k in range(n):
                if MD[i, 2 * n + k] != 0.0:
                    gx = gx + MD[i, 2 * n + k] * yd[k]
                if MD[i, 3 * n + k] != 0.0:
                    gv = gv + MD[i, 3 * n + k] * yd[n + k]
            a = a + gx + gv
        out[n + i] = a
    for i in range(n):
        out[i] = y[n + i]


@njit(cache=True, error_model="numpy", _nrt=False)
def _contact(out, slot, CT, CI, cw):
    """The contact mode ``slot`` (nonempty) applied to a free right-hand side ``out``.

    the constrained acceleration (:func:`_constrain`), and x' of a resting DOF held at zero.
    """
    n = out.shape[0] // 2
    _constrain(out, n, n, slot, CT, CI, cw)
    cm = CT.shape[1]
    for r in range(CI[slot, 0]):
        out[CI[slot, 1 + cm + r]] = 0.0


@njit(cache=True, error_model="numpy", _nrt=False)
def rhs(out, t, y, side, mdl, hist, yd, cnt):
    """:func:`_rhs` with the model and the history as tuples (for the calls outside a step)."""
    MD, omega, T, delayed, CT, CI, cw, mode = mdl
    t0, hs, Y0, FF, nhist, y_hist = hist
    _rhs(
        out,
        t,
        y,
        side,
        MD,
        omega,
        T,
        mode[2] != 0,
        t0,
        hs,
        Y0,
        FF,
        nhist,
        y_hist,
        yd,
        cnt,
    )
    if mode.shape[0] > 4:
        _friction(out, MD.shape[0], MD, CI, mode[0], mode)
    if mode[0] > 0:
        _contact(out, mode[0], CT, CI, cw)


@njit(cache=True, error_model="numpy", _nrt=True)
def lam_at(a, t, y, slot, mdl, hist, yd):
    """_Integrator.lam(t, y, mode) (the right-side lookup).

    the constraint forces of the contact mode ``slot`` (nonempty) into cw[CM : CM + nc], in the
    order of its stops, the acceleration into a[n:] (a: (2 n,)). No function evaluation is
    counted (as in the Python engine: _rhs counts into a scratch counter).
    """
    MD, omega, T, delayed, CT, CI, cw, mode = mdl
    t0, hs, Y0, FF, nhist, y_hist = hist
    scratch = np.zeros(2, np.int64)
    _rhs(
        a,
        t,
        y,
        np.int64(1),
        MD,
        omega,
        T,
        mode[2] != 0,
        t0,
        hs,
        Y0,
        FF,
        nhist,
        y_hist,
        yd,
        scratch,
    )
    if mode.shape[0] > 4:
        _friction(a, MD.shape[0], MD, CI, slot, mode)
    if slot > 0:
        _contact(a, slot, CT, CI, cw)


@njit(cache=True, error_model="numpy", _nrt=False)
def rk_step_dense(t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, part):
    """_Integrator.rk_step (``part`` 0), _Integrator.dense (1), or both (2); the error norm.

    Part 2 runs the dense stages only if the step is accepted (err <= 1), as the twin's run
    does. rk_step fills K[:13] and y_new, dense K[13:] and the interpolant F (7, dim).

    The stages are _Integrator.stages with _Integrator.f written out (:func:`_rhs` and its
    history lookup :func:`_hist_eval`, the same operations in the same order) in one loop of
    this one function, on the arrays unpacked once per call: each array an inlined helper
    takes is a reference-count round trip per call (an atomic increment and decrement that
    LLVM's pruning does not remove across the stage loop's branches), so a helper per stage
    (``_rhs``: 11 arrays, ``_hist_eval``: 9, the row view ``K[s]``) or per group of stages (a
    ``_stages`` taking the three tuples: 24) costs more than the arithmetic
    (benchmarks/kernel_structure.md). The step's last stage, f(t + h, y_new) from the left,
    is its stage 12 (DOP853's A[12, :12] = B, C[12] = 1, SIDE[12] = -1: its input is y_new).
    Only a contact mode calls out (:func:`_contact`).

    The forcing's cos and sin: a step with |omega h| <= ``tableau.PHASE_RANGE`` (every step of
    ``run``: h <= a quarter period) takes them by angle addition from one sincos at its
    midpoint (:func:`.dynamics.forcing_phase`, :func:`.dynamics.stage_forcing`, compiled from
    the Python twin's source, as ``_Integrator.phase`` and ``stage_forcing``); a longer step
    calls libm at each stage, once for the two stages at t + h.

    Compiled without reference counting (``_nrt=False``): it allocates nothing and its caller
    holds every array, so the ~25 arrays of its arguments and tuples cost no atomic increment
    and decrement per call (a third of the kernel's time with them). Its callees say
    ``_nrt`` explicitly: a dispatcher without it inherits the flag of the caller it is first
    compiled for.

    The stages' code is :func:`_rk_stages`, inlined here twice, for one DOF and for two (the
    built-in models OneDOF and TwoDOF) with the dimensions as constants, so LLVM unrolls the
    loops over the state's components and the coupling's rows (the kernel alone 0.64 times
    the loops' time on the 2-DOF paper run, 0.77 on the 1-DOF one: bench_kernel.py, A/B; the
    first compile some 15-20 s more CPU); other sizes call
    :func:`_rk_any`, the same code with the sizes as they are. The operations and their order
    are the same in all three.
    """
    n = mdl[0].shape[0]
    dim = y.shape[0]
    if n == 2 and dim == 4:
        return _rk_stages(
            t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, part, 2, 4, True
        )
    if n == 1 and dim == 2:
        return _rk_stages(
            t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, part, 1, 2, True
        )
    return _rk_any(t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, part)


@njit(cache=True, error_model="numpy", _nrt=False)
def _rk_any(t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, part):
    """:func:`rk_step_dense` for any number of DOFs (:func:`_rk_stages` with the sizes as they are).

    A function of its own: what calls a step's stages only at events (:func:`rk_step`,
    :func:`dense`: the impact's refinement, the step to an event) calls this, so each of those
    dispatchers' libraries holds one copy of the stages, not three (each copy is optimised
    again in every library it is linked into, a few seconds of the first compile).
    """
    return _rk_stages(
        t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, part,
        mdl[0].shape[0], y.shape[0], False,
    )  # fmt: skip


@njit(cache=True, error_model="numpy", inline="always")
def _rk_stages(
    t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt, part, n, dim, fixed
):
    """The body of :func:`rk_step_dense` for ``n`` DOFs, ``dim`` = 2 n state components.

    ``fixed``: the sizes are constants (True) or as they are (False: only the loops are
    compiled).

    Inlined into it with ``n`` and ``dim`` constants (1 and 2, 2 and 4) and into
    :func:`_rk_any` with the sizes as they are. For 2 and 4 components the combinations of the
    slopes (the stages' inputs, the interpolant's rows) keep one accumulator per component,
    side by side in one loop over the slopes (each the same sum in the same order as the loop
    of the general case): LLVM then overlaps the components' chains of additions, where the
    loop over the components ran them one after the other.
    """
    A = tab[0]
    C = tab[2]
    E3 = tab[3]
    E5 = tab[4]
    D = tab[5]
    SIDE = tab[6]
    MD = mdl[0]
    omega = mdl[1]
    T = mdl[2]
    delayed = mdl[7][2] != 0  # the delayed terms act now (the supervisor may switch them)
    slot = mdl[7][0]
    t0, hs, Y0, FF, nhist, y_hist = hist
    # bit c: component c of the delayed state has a nonzero coefficient (MGx, MGv); the lookups
    # evaluate only those (dynamics.delayed_matvec reads no other)
    need = 0
    if delayed:
        for k in range(n):
            for i in range(n):
                if MD[i, 2 * n + k] != 0.0:
                    need |= 1 << k
                if MD[i, 3 * n + k] != 0.0:
                    need |= 1 << (n + k)
    err = 0.0
    if part == 1:
        lo = _NS + 1
        hi = _NX
    else:
        for c in range(dim):
            K[0, c] = f0[c]
        lo = 1
        hi = _NS + 1
    cw_ = 1.0
    sw_ = 0.0
    # the forcing by angle addition from one sincos at the step's midpoint (_Integrator.phase)
    phased = abs(omega * h) <= PHASE_RANGE
    ca = 1.0
    sa = 0.0
    r = 0.0
    if phased:
        ca, sa, r = _forcing_phase(omega, t, h)
    while True:
        for s in range(lo, hi):
            # the forcing first: its chain does not wait on the stage's sums and lookup, and
            # the CPU overlaps them (measured faster than all stages' forcing in a loop before)
            if phased:
                cw_, sw_ = _stage_forcing(ca, sa, r, omega, h, C[s] - 0.5)
            elif s == lo or C[s] != C[s - 1]:  # DOP853's C[11] = C[12] = 1: one sincos for both
                wt = omega * (t + C[s] * h)
                cw_ = math.cos(wt)
                sw_ = math.sin(wt)
            i1 = 1  # tableau.terms(A[s, :s]): the leading zeros after A[s, 0] are skipped
            while i1 < s and A[s, i1] == 0.0:
                i1 += 1
            # _lincomb(ys, A, s, K, s, dim) on those terms, then y + h ys
            if fixed and dim == 4:  # the components' sums side by side, in the loop's order
                a_ = A[s, 0]
                q0 = a_ * K[0, 0]
                q1 = a_ * K[0, 1]
                q2 = a_ * K[0, 2]
                q3 = a_ * K[0, 3]
                for i in range(i1, s):
                    a_ = A[s, i]
                    q0 = q0 + a_ * K[i, 0]
                    q1 = q1 + a_ * K[i, 1]
                    q2 = q2 + a_ * K[i, 2]
                    q3 = q3 + a_ * K[i, 3]
                ys[0] = y[0] + h * q0
                ys[1] = y[1] + h * q1
                ys[2] = y[2] + h * q2
                ys[3] = y[3] + h * q3
            elif fixed and dim == 2:
                a_ = A[s, 0]
                q0 = a_ * K[0, 0]
                q1 = a_ * K[0, 1]
                for i in range(i1, s):
                    a_ = A[s, i]
                    q0 = q0 + a_ * K[i, 0]
                    q1 = q1 + a_ * K[i, 1]
                ys[0] = y[0] + h * q0
                ys[1] = y[1] + h * q1
            else:
                for c in range(dim):
                    acc = A[s, 0] * K[0, c]
                    for i in range(i1, s):
                        acc = acc + A[s, i] * K[i, c]
                    ys[c] = y[c] + h * acc
            ts = t + C[s] * h
            cnt[0] += 1
            if delayed:  # _hist_eval(yd, ts - T, SIDE[s], ...), then the differences y - yd
                if s > lo and C[s] == C[s - 1] and SIDE[s] == SIDE[s - 1]:
                    # the same time and side as the stage before (DOP853's stages 11 and 12:
                    # t + h from the left): its lookup, kept in this stage's row of K
                    for c in range(dim):
                        if (need >> c) & 1:
                            yd[c] = K[s, c]
                else:
                    x = ts - T
                    side = SIDE[s]
                    nh = nhist[0]
                    eps = 4e-15 * max(1.0, abs(x))
                    if side == 0:
                        eps = 0.0
                    if nh == 0:
                        k = -1
                    elif side >= 0:
                        k = _segment(t0, nh, x + eps, side + 1, nhist[1])
                    else:
                        k = _segment(t0, nh, x - eps, side, nhist[1])
                    if k < 0:
                        for c in range(dim):
                            yd[c] = y_hist[c]
                    else:
                        nhist[1] = k
                        th = (x - t0[k]) / hs[k]
                        if th > 1.0:
                            th = 1.0
                        for c in range(dim):
                            if not (need >> c) & 1:
                                continue
                            acc = 0.0
                            for i in range(_NP - 1, -1, -1):
                                acc = acc + FF[k, i, c]
                                if (_NP - 1 - i) % 2 == 0:
                                    acc = acc * th
                                else:
                                    acc = acc * (1.0 - th)
                            yd[c] = acc + Y0[k, c]
                if s + 1 < hi and C[s + 1] == C[s] and SIDE[s + 1] == SIDE[s]:
                    for c in range(dim):  # row s + 1 is written only at its stage's end
                        if (need >> c) & 1:
                            K[s + 1, c] = yd[c]
                for c in range(dim):
                    if (need >> c) & 1:
                        yd[c] = ys[c] - yd[c]
            for i in range(n):
                a = MD[i, 4 * n] * cw_ + MD[i, 4 * n + 1] * sw_
                mcv = MD[i, 0] * ys[n]
                mkx = MD[i, n] * ys[0]
                for k2 in range(1, n):
                    mcv = mcv + MD[i, k2] * ys[n + k2]
                    mkx = mkx + MD[i, n + k2] * ys[k2]
                a = a - mcv - mkx
                if delayed:  # dynamics.delayed_matvec: the nonzero coefficients' terms
                    gx = -0.0
                    gv = -0.0
                    for k2 in range(n):
                        if MD[i, 2 * n + k2] != 0.0:
                            gx = gx + MD[i, 2 * n + k2] * yd[k2]
                        if MD[i, 3 * n + k2] != 0.0:
                            gv = gv + MD[i, 3 * n + k2] * yd[n + k2]
                    a = a + gx + gv
                K[s, n + i] = a
            for i in range(n):
                K[s, i] = ys[n + i]
            if mdl[7].shape[0] > 4:
                _friction(K[s], np.int64(n), MD, mdl[5], slot, mdl[7])  # one signature
            if slot > 0:
                _contact(K[s], slot, mdl[4], mdl[5], mdl[6])
        if hi == _NX:
            break
        # the step's stages are done: ys holds the input of stage 12, y_new
        for c in range(dim):
            y_new[c] = ys[c]
        e5 = 0.0
        e3 = 0.0
        i1 = 1  # tableau.error_terms: E5's and E3's zeros after the first and at the end skipped
        while i1 < _NS + 1 and E5[i1] == 0.0 and E3[i1] == 0.0:
            i1 += 1
        i2 = _NS + 1
        while i2 > i1 and E5[i2 - 1] == 0.0 and E3[i2 - 1] == 0.0:
            i2 -= 1
        for c in range(dim):
            a5 = E5[0] * K[0, c]
            a3 = E3[0] * K[0, c]
            for i in range(i1, i2):
                a5 = a5 + E5[i] * K[i, c]
                a3 = a3 + E3[i] * K[i, c]
            sc = atol + rtol * max(abs(y[c]), abs(y_new[c]))
            a5 = a5 / sc
            a3 = a3 / sc
            if c == 0:  # arith.sumsq: the first square, then the others added in order
                e5 = a5 * a5
                e3 = a3 * a3
            else:
                e5 = e5 + a5 * a5
                e3 = e3 + a3 * a3
        if e5 == 0.0 and e3 == 0.0:
            err = 0.0
        else:
            err = abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * dim)
        if part == 0 or not err <= 1.0:
            return err
        lo = _NS + 1
        hi = _NX
    for c in range(dim):
        dy = y_new[c] - y[c]
        F[0, c] = dy
        F[1, c] = h * K[0, c] - dy
        F[2, c] = 2.0 * dy - h * (K[_NS, c] + K[0, c])
    i1 = 1  # tableau.dense_terms: the columns of D zero in every row after the first skipped
    while i1 < _NX and D[0, i1] == 0.0 and D[1, i1] == 0.0 and D[2, i1] == 0.0 and D[3, i1] == 0.0:
        i1 += 1
    for r in range(4):  # _lincomb(ys, D, r, K, _NX, dim) on those terms, as the stages'
        d_ = D[r, 0]
        if fixed and dim == 4:
            q0 = d_ * K[0, 0]
            q1 = d_ * K[0, 1]
            q2 = d_ * K[0, 2]
            q3 = d_ * K[0, 3]
            for i in range(i1, _NX):
                d_ = D[r, i]
                q0 = q0 + d_ * K[i, 0]
                q1 = q1 + d_ * K[i, 1]
                q2 = q2 + d_ * K[i, 2]
                q3 = q3 + d_ * K[i, 3]
            F[3 + r, 0] = h * q0
            F[3 + r, 1] = h * q1
            F[3 + r, 2] = h * q2
            F[3 + r, 3] = h * q3
        elif fixed and dim == 2:
            q0 = d_ * K[0, 0]
            q1 = d_ * K[0, 1]
            for i in range(i1, _NX):
                d_ = D[r, i]
                q0 = q0 + d_ * K[i, 0]
                q1 = q1 + d_ * K[i, 1]
            F[3 + r, 0] = h * q0
            F[3 + r, 1] = h * q1
        else:
            for c in range(dim):
                acc = d_ * K[0, c]
                for i in range(i1, _NX):
                    acc = acc + D[r, i] * K[i, c]
                F[3 + r, c] = h * acc
    return err


@njit(cache=True, error_model="numpy", inline="always")
def rk_step(t, y, f0, h, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt):
    """_Integrator.rk_step: fills K[:13] and y_new, returns the error norm.

    :func:`rk_step_dense` part 0 (K stands in for the interpolant it does not touch), through
    :func:`_rk_any` (the event helpers' steps: one copy of the stages in their libraries, not
    three). Inlined into its callers, which then call :func:`_rk_any` itself: a function of its
    own would hold one more copy of the stages' code in its library, optimised and emitted
    again in the first compile (~1 s each for this and :func:`dense`).
    """
    return _rk_any(t, y, f0, h, K, ys, y_new, K, tab, rtol, atol, mdl, hist, yd, cnt, np.int64(0))


@njit(cache=True, error_model="numpy", inline="always")
def dense(t, y, y_new, K, h, F, ys, tab, mdl, hist, yd, cnt):
    """_Integrator.dense: the extra stages into K[13:], the interpolant into F (7, dim).

    :func:`rk_step_dense` part 1 (y stands in for f0, which it does not read). Inlined, as
    :func:`rk_step`.
    """
    _rk_any(t, y, y, h, K, ys, y_new, F, tab, 0.0, 0.0, mdl, hist, yd, cnt, np.int64(1))


# --- root finding -------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", inline="always")
def _signbit(x):
    return math.copysign(1.0, x) < 0.0


@njit(cache=True, error_model="numpy", inline="always")
def polyval(x, c):
    """numpy.polynomial.polynomial.polyval (Horner, ascending coefficients)."""
    m = c.shape[0]
    v = c[m - 1]
    for i in range(m - 2, -1, -1):
        v = c[i] + v * x
    return v


@njit(cache=True, error_model="numpy", inline="always")
def _brent_iteration(xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol):
    """One iteration of scipy's brentq (transcribed from its C source, ``brentq.c``).

    Before the function evaluation: ``done`` (xcur is the root), else the state with the next point
    ``xcur`` to evaluate (the caller puts its value into ``fcur``). Shared by the three root
    finders below, which differ only in the function they evaluate.
    """
    if fpre != 0.0 and fcur != 0.0 and _signbit(fpre) != _signbit(fcur):
        xblk = xpre
        fblk = fpre
        spre = xcur - xpre
        scur = spre
    if abs(fblk) < abs(fcur):
        xpre = xcur
        xcur = xblk
        xblk = xpre
        fpre = fcur
        fcur = fblk
        fblk = fpre
    delta = (xtol + rtol * abs(xcur)) / 2.0
    sbis = (xblk - xcur) / 2.0
    if fcur == 0.0 or abs(sbis) < delta:
        return True, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur
    if abs(spre) > delta and abs(fcur) < abs(fpre):
        if xpre == xblk:
            stry = -fcur * (xcur - xpre) / (fcur - fpre)
        else:
            dpre = (fpre - fcur) / (xpre - xcur)
            dblk = (fblk - fcur) / (xblk - xcur)
            stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
        if 2.0 * abs(stry) < min(abs(spre), 3.0 * abs(sbis) - delta):
            spre = scur
            scur = stry
        else:
            spre = sbis
            scur = sbis
    else:
        spre = sbis
        scur = sbis
    xpre = xcur
    fpre = fcur
    if abs(scur) > delta:
        xcur += scur
    else:
        xcur += delta if sbis > 0 else -delta
    return False, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur


#: The public name of one brentq iteration (the sweep's settling root runs it too).
brent_iteration = _brent_iteration


@njit(cache=True, error_model="numpy", _nrt=False)
def brentq_poly(c, xa, xb, xtol, rtol, off):
    """Scipy.optimize.brentq (its C source, zeros/brentq.c) on polyval(., c) - off.

    off = 0.0 for a crossing of zero: x - 0.0 is x to the bit, the sign of a zero included.

    Returns (root, converged).
    """
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = polyval(xpre, c) - off
    fcur = polyval(xcur, c) - off
    if fpre == 0.0:
        return xpre, True
    if fcur == 0.0:
        return xcur, True
    if _signbit(fpre) == _signbit(fcur):
        return 0.0, False
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur = _brent_iteration(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol
        )
        if done:
            return xcur, True
        fcur = polyval(xcur, c) - off
    return xcur, False


@njit(cache=True, error_model="numpy", inline="always")
def _gap(q, t, y, f0, d, sd, pos, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt):
    """refine_impact.gap: the signed gap at the end of a real RK step of length q."""
    rk_step(t, y, f0, q, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt)
    return sd * (pos - y_new[d])


@njit(cache=True, error_model="numpy", _nrt=False)
def brentq_gap(
    xa, xb, xtol, rtol, t, y, f0, d, sd, pos, K, ys, y_new, tab, atol_rtol, mdl, hist, yd, cnt
):
    """brentq_poly's algorithm on the gap of a real step; returns (root, flag 0 ok / R_*)."""
    s_rtol, s_atol = atol_rtol
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = _gap(xpre, t, y, f0, d, sd, pos, K, ys, y_new, tab, s_rtol, s_atol, mdl, hist, yd, cnt)
    fcur = _gap(xcur, t, y, f0, d, sd, pos, K, ys, y_new, tab, s_rtol, s_atol, mdl, hist, yd, cnt)
    if fpre == 0.0:
        return xpre, R_NONE
    if fcur == 0.0:
        return xcur, R_NONE
    if _signbit(fpre) == _signbit(fcur):
        return 0.0, R_BRACKET
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur = _brent_iteration(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol
        )
        if done:
            return xcur, R_NONE
        fcur = _gap(
            xcur, t, y, f0, d, sd, pos, K, ys, y_new, tab, s_rtol, s_atol, mdl, hist, yd, cnt
        )
    return xcur, R_NOCONV


@njit(cache=True, error_model="numpy", _nrt=False)
def _release_g(theta, t, h, y0, F, sd, pos, ybuf, abuf, mdl, hist, yd):
    """The release event function of event_functions.

    -side lam_j on the step's interpolant (the current contact mode, the right-side lookup).
    """
    dense_eval(ybuf, theta, y0, F)
    cw = mdl[6]
    cm = mdl[4].shape[1]
    lam_at(abuf, t + theta * h, ybuf, mdl[7][0], mdl, hist, yd)
    return -sd * cw[cm + pos]


@njit(cache=True, error_model="numpy", _nrt=False)
def brentq_release(xa, xb, xtol, rtol, t, h, y0, F, sd, pos, ybuf, abuf, mdl, hist, yd):
    """brentq_poly's algorithm on :func:`_release_g`; returns (root, flag 0 ok / R_*).

    scipy's brentq raises ValueError on a NaN function value (``_wrap_nan_raise``): R_NONFINITE.
    """
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = _release_g(xpre, t, h, y0, F, sd, pos, ybuf, abuf, mdl, hist, yd)
    if math.isnan(fpre):
        return xpre, R_NONFINITE
    fcur = _release_g(xcur, t, h, y0, F, sd, pos, ybuf, abuf, mdl, hist, yd)
    if math.isnan(fcur):
        return xcur, R_NONFINITE
    if fpre == 0.0:
        return xpre, R_NONE
    if fcur == 0.0:
        return xcur, R_NONE
    if _signbit(fpre) == _signbit(fcur):
        return 0.0, R_BRACKET
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur = _brent_iteration(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol
        )
        if done:
            return xcur, R_NONE
        fcur = _release_g(xcur, t, h, y0, F, sd, pos, ybuf, abuf, mdl, hist, yd)
        if math.isnan(fcur):
            return xcur, R_NONFINITE
    return xcur, R_NOCONV


# --- impacts ------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _eig_companion(p):
    """np.roots(p) for real p.

    eigenvalues (real parts, imaginary parts) of numpy's companion matrix, and a flag (R_NONE,
    R_NONFINITE or R_EIG).
    """
    nz0 = -1
    nz1 = -1
    for k in range(p.shape[0]):
        if p[k] != 0.0:
            if nz0 < 0:
                nz0 = k
            nz1 = k
    if nz0 < 0:
        return np.zeros(0), np.zeros(0), R_NONE
    tz = p.shape[0] - nz1 - 1
    q = p[nz0 : nz1 + 1]
    N = q.shape[0]
    m = N - 1 if N > 1 else 0
    wr = np.zeros(m + tz)
    wi = np.zeros(m + tz)
    if m == 0:
        return wr, wi, R_NONE
    Af = np.zeros((m, m)).T  # Fortran order, as numpy hands it to LAPACK
    for k in range(m - 1):
        Af[k + 1, k] = 1.0
    for k in range(m):
        Af[0, k] = -q[k + 1] / q[0]
        if not math.isfinite(Af[0, k]):
            return wr, wi, R_NONFINITE
    if HAVE_RGEEV:
        er = np.empty(m)
        ei = np.empty(m)
        vl = np.empty(1)
        vr = np.empty(1)
        info = _rgeev(
            100, 78, 78, m, Af.ctypes, m, er.ctypes, ei.ctypes, vl.ctypes, 1, vr.ctypes, 1
        )  # kind 'd', jobvl = jobvr = 'N'
        if Af[0, 0] != Af[0, 0] or vl.size + vr.size < 2:  # keep the arrays alive past the call
            info = -1
        if info != 0:
            return wr, wi, R_EIG
        for k in range(m):
            wr[k] = er[k]
            wi[k] = ei[k]
    else:  # pragma: no cover - complex eigenvalues of the same matrix
        w = np.linalg.eigvals(Af.astype(np.complex128))
        for k in range(m):
            wr[k] = w[k].real
            wi[k] = w[k].imag
    return wr, wi, R_NONE


@njit(cache=True, error_model="numpy")
def first_impact(y0, F, stop_dof, stop_pos, stop_side, P, shortcut, mask, grounded):
    """_Integrator.first_impact: (theta, stop index, flag) of the earliest crossing, j = -1: none.

    :func:`_first_impact_w` with its scratch array allocated here (the calls outside ``run``).
    """
    return _first_impact_w(
        y0, F, stop_dof, stop_pos, stop_side, P, shortcut, mask, grounded, np.empty(_FI_WORK)
    )


_FI_WORK = 71  # first_impact's scratch: c (8), dc (7), pts (8), gv (8), _search_route's (40)

_ROUTE_EIG = 0  # the critical points must come from the eigenvalues
_ROUTE_CLEAR = 1  # g > 0 on [0, 1]: no crossing, whatever the eigenvalues
_ROUTE_MONOTONE = 2  # |g'| > 0 on [0, 1] with a wide margin: no critical point inside


def _bernstein_weights(n):
    """W[i, k] = C(i, k) / C(n, k) (k <= i), correctly rounded: Bernstein b = W @ power c."""
    w = np.zeros((n + 1, n + 1))
    for i in range(n + 1):
        for k in range(i + 1):
            w[i, k] = math.comb(i, k) / math.comb(n, k)
    return w


_BERN7 = _bernstein_weights(7)
_BERN6 = _bernstein_weights(6)


@njit(cache=True, error_model="numpy", inline="always")
def _eig_nonfinite(p):
    """Whether :func:`_eig_companion` (p) returns R_NONFINITE: its test, the same divisions.

    The divisions are skipped where sum |p_k| <= 1.7e308 and <= 1e300 |p_nz0| (a NaN or an
    infinity fails this): every ratio is then at most 1e300 (1 + 8u), finite (where the product
    overflows, |p_nz0| > 1.7e8 and the ratios are below 1e300 too).
    """
    nz0 = -1
    nz1 = -1
    tot = 0.0
    for k in range(p.shape[0]):
        tot += abs(p[k])
        if p[k] != 0.0:
            if nz0 < 0:
                nz0 = k
            nz1 = k
    if nz0 < 0 or (tot <= 1.7e308 and tot <= abs(p[nz0]) * 1e300):
        return False
    for k in range(nz0 + 1, nz1 + 1):
        if not math.isfinite(-p[k] / p[nz0]):
            return True
    return False


@njit(cache=True, error_model="numpy", inline="always")
def _above(b, m):
    """Whether every b[k] > m (False on a NaN)."""
    for k in range(b.shape[0]):
        if not b[k] > m:
            return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _halves(b, left, right):
    """Split by de Casteljau at 1/2: both halves' Bernstein coefficients (b is left unchanged)."""
    n = b.shape[0] - 1
    for k in range(n + 1):
        right[k] = b[k]
    left[0] = b[0]
    for r in range(1, n + 1):
        for k in range(n - r + 1):
            right[k] = 0.5 * (right[k] + right[k + 1])
        left[r] = right[0]


@njit(cache=True, error_model="numpy", _nrt=False)
def _positive_half(b, s, m):
    """:func:`_positive` one level down (b: one half's coefficients; s: 16 floats)."""
    if _above(b, m):
        return True
    if not (b[0] > m and b[b.shape[0] - 1] > m):
        return False
    _halves(b, s[0:8], s[8:16])
    return _above(s[0:8], m) and _above(s[8:16], m)


@njit(cache=True, error_model="numpy", _nrt=False)
def _positive(b, s, m):
    """Whether the Bernstein coefficients b (degree 7) show g > m on [0, 1].

    On [0, 1], then on its halves, then on the quarters of the halves that need it (s: 32 floats
    of scratch).
    """
    if _above(b, m):
        return True
    if not (b[0] > m and b[7] > m):  # g(0), g(1): no subdivision makes them larger
        return False
    _halves(b, s[0:8], s[8:16])
    return _positive_half(s[0:8], s[16:32], m) and _positive_half(s[8:16], s[16:32], m)


@njit(cache=True, error_model="numpy", _nrt=False)
def _search_route(c, dc, s):
    """Which way :func:`_first_impact_w` finds the crossing of g (``c``): a ``_ROUTE_*`` code.

    ``c``: g's ascending power coefficients; ``dc``: g' descending, as :func:`_critical_points`
    takes it; ``s``: 40 floats of scratch. _ROUTE_CLEAR and _ROUTE_MONOTONE decide the outcome
    the eigenvalue route (_ROUTE_EIG: np.roots of ``dc``, the Python twin's) gives, to the bit:

    * _ROUTE_CLEAR: c0 - sum_{k>0} |c_k| exceeds m = 1e-13 S + 1e-300, S = sum |c_k| (the
      triangle inequality, most steps), or else every Bernstein coefficient of g on [0, 1] (or
      on each of its halves or quarters, by de Casteljau) exceeds m. g on an interval is a
      convex combination of its Bernstein coefficients there (each >= c0 - sum_{k>0} |c_k|), so
      the exact g of the float coefficients c exceeds m minus their rounding (the weights
      C(i,k)/C(7,k) <= 1 rounded once, sums of 8 terms: gamma_9 S; each of the 14 de Casteljau
      levels a halving, u max|b| <= u S: in all < 3e-15 S) on all of [0, 1]. polyval's Horner
      value at any theta in [0, 1] is within gamma_14 sum |c_k| theta^k < 2e-15 S of the exact
      g (Higham, Accuracy and Stability, Thm 5.3), so it is > 0 >= thr at every point the
      eigenvalue route could take, whatever the eigenvalues: no crossing (the margin m is 20
      times the two errors; the 1e-300 covers underflow).
    * _ROUTE_MONOTONE: |g'(0)| - the sum of the other |dc_k| exceeds 1e-6 D + 1e-300, D = sum |dc_k|
      (the triangle inequality), or else every Bernstein coefficient of g' on [0, 1] exceeds 1e-6 D
      + 1e-300 (or all are below its negative); so |g'| >= (1e-6 - gamma_8) D on [0, 1] (each
      Bernstein coefficient >= the triangle bound). The eigenvalue route keeps a root r = x + iy of
      g' with 0 < x < 1 and |y| < 1e-10; an exact root there would give |g'(x)| = |g'(x) - g'(r)| <=
      1e-10 max|g''| < 6.1e-10 D, 1600 times less than the bound; every root lies at least ~1.7e-7
      from [0, 1] (more for a cluster: m roots at distance d make |g'| ~ D d^m there, so d >=
      1e-6^(1/m)). The computed eigenvalues are those of the balanced companion matrix plus a
      perturbation of order the unit roundoff (backward-stable QR), which moves such roots by far
      less than that distance: the eigenvalue route finds no critical point in (0, 1) and its points
      are [0, 1], the ones taken here. This is the one step that rests on the eigenvalue solver's
      accuracy rather than on rounding bounds alone; its margin 1e-6 D is ten orders of magnitude
      above the unit roundoff.

    Where the eigenvalue route would fail with R_NONFINITE (an overflowing ratio of
    coefficients of g') this returns _ROUTE_EIG, so the failure is the same; the QR iteration
    not converging (R_EIG) cannot be foreseen without running it, and on a degree-6 companion
    matrix of finite entries it is not known to occur.
    """
    s1 = 0.0
    for k in range(1, 8):
        s1 += abs(c[k])
    # sum |dc_k| < 8 s1: with dc[0] != 0 leading, no ratio of dc overflows (the usual case)
    if not (8.0 * s1 <= 1.7e308 and 8.0 * s1 <= abs(dc[0]) * 1e300) and _eig_nonfinite(dc):
        return _ROUTE_EIG
    m = 1e-13 * (abs(c[0]) + s1) + 1e-300
    if c[0] - s1 > m:  # g >= c0 - sum |c_k| > m: the Bernstein test would pass (the usual case)
        return _ROUTE_CLEAR
    tot = 0.0
    for k in range(6):
        tot += abs(dc[k])
    mm = 1e-6 * (abs(dc[6]) + tot) + 1e-300
    if abs(dc[6]) - tot > mm:  # |g'| >= |g'(0)| - sum |dc_k|, as cheap (an impact step)
        return _ROUTE_MONOTONE
    b = s[0:8]
    for i in range(8):
        acc = 0.0
        for k in range(i + 1):
            acc += _BERN7[i, k] * c[k]
        b[i] = acc
    if _positive(b, s[8:40], m):
        return _ROUTE_CLEAR
    up = True
    down = True
    for i in range(7):
        acc = 0.0
        for k in range(i + 1):
            acc += _BERN6[i, k] * dc[6 - k]
        up = up and acc > mm
        down = down and acc < -mm
    if up or down:
        return _ROUTE_MONOTONE
    return _ROUTE_EIG


@njit(cache=True, error_model="numpy", _nrt=True)
def _critical_points(dc, pts, npts):
    """The real roots of g' in (0, 1) (np.roots of ``dc``) sorted into pts[:npts] (npts = 1).

    Returns (npts, flag). Apart from :func:`_first_impact_w`, which needs no reference counts
    without it: it allocates the eigenvalue arrays.
    """
    wr, wi, flag = _eig_companion(dc)
    if flag != R_NONE:
        return npts, flag
    ncrit = 0
    tmp = np.empty(wr.shape[0])
    for k in range(wr.shape[0]):
        if abs(wi[k]) < 1e-10 and wr[k] > 0.0 and wr[k] < 1.0:
            tmp[ncrit] = wr[k]
            ncrit += 1
    for k in range(ncrit):  # np.sort by insertion (at most 6 values)
        x = tmp[k]
        m = npts
        while m > 1 and pts[m - 1] > x:
            pts[m] = pts[m - 1]
            m -= 1
        pts[m] = x
        npts += 1
    return npts, R_NONE


@njit(cache=True, error_model="numpy", _nrt=False)
def _first_impact_w(y0, F, stop_dof, stop_pos, stop_side, P, shortcut, mask, grounded, w):
    """:func:`first_impact` on the scratch array ``w`` (``_FI_WORK`` floats).

    The gap g(theta) = side (s - x(theta)) is a degree-7 polynomial; between consecutive real
    roots of g' (np.roots: eigenvalues of the companion matrix) it is monotone, so g at those
    points and the ends finds every crossing. Stops in the contact mode (bit j of ``mask``) are
    skipped; for a stop in ``grounded`` (a mass lying free on it) the crossing is that of the
    depth ground_tol = 1e-14 max(1, |s|).

    ``shortcut`` skips the eigenvalues where their outcome is known without them (same result,
    less work, :func:`_search_route`): g > 0 on all of [0, 1] with a margin far above rounding
    (no crossing), or |g'| > 0 on all of [0, 1] with a wide margin (g monotone: no critical
    point inside), both shown by Bernstein coefficients.

    The power coefficients (history.power_coefficients: P times the rows y0, F) are formed for
    the stop's DOF only, the same operations as the twin's for that column. Compiled without
    reference counting (``_nrt=False``: it allocates nothing, the caller holds the arrays): the
    step loop calls it once a step, and each array argument otherwise costs an atomic
    increment and decrement.
    """
    best_th = -1.0
    best_j = -1
    c = w[0:8]
    dc = w[8:15]
    pts = w[15:23]
    gv = w[23:31]
    for j in range(stop_dof.shape[0]):
        if j < 62 and (mask >> j) & 1:
            continue
        thr = 0.0
        if grounded[j]:
            thr = -(1e-14 * max(1.0, abs(stop_pos[j])))
        d = stop_dof[j]
        sd = stop_side[j]
        for r in range(1, 8):  # _lincomb(coef[r], P, r, Z, 8, dim), Z = [y0; F], column d
            acc = P[r, 0] * y0[d]
            for i in range(1, _NP + 1):
                acc = acc + P[r, i] * F[i - 1, d]
            c[r] = -sd * acc
        c[0] = sd * (stop_pos[j] - y0[d])
        for r in range(8):
            if not math.isfinite(c[r]):
                return -1.0, -1, R_NONFINITE
        npts = 0
        pts[npts] = 0.0
        npts += 1
        for k in range(7):  # polyder(c)[::-1]: descending coefficients of g'
            dc[6 - k] = (k + 1) * c[k + 1]
        route = _search_route(c, dc, w[31:71]) if shortcut else _ROUTE_EIG
        if route == _ROUTE_CLEAR:
            continue
        if route == _ROUTE_EIG:
            npts, flag = _critical_points(dc, pts, npts)
            if flag != R_NONE:
                return -1.0, -1, flag
        pts[npts] = 1.0
        npts += 1
        for k in range(npts):
            gv[k] = polyval(pts[k], c)
        i = -1
        for k in range(1, npts):
            if gv[k] < thr:
                i = k
                break
        if i < 0:
            continue
        if gv[i - 1] <= thr:
            root = pts[i - 1]
        else:
            root, ok = brentq_poly(c, pts[i - 1], pts[i], 1e-15, 1e-15, thr)
            if not ok:
                return -1.0, -1, R_NOCONV
        if best_j < 0 or root < best_th:
            best_th = root
            best_j = j
    return best_th, best_j, R_NONE


@njit(cache=True, error_model="numpy", _nrt=False)
def refine_impact(
    t, y, f0, h_guess, d, sd, pos, h_full, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt, nt
):
    """_Integrator.refine_impact: (h, flag); K and y_new hold the step of length h on return."""
    n = y.shape[0] // 2
    hh = h_guess
    tol = 4e-16 * max(1.0, abs(pos))
    for _ in range(8):
        rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt)
        g = sd * (pos - y_new[d])
        u = sd * y_new[n + d]
        if abs(g) <= tol:
            return hh, R_NONE
        if u <= 0.0:
            break
        step = g / u
        hh = min(max(hh + step, 0.0), h_full)
        if abs(step) <= 1e-16 * max(1.0, t):
            rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt)
            return hh, R_NONE
    g_hi = _gap(h_full, t, y, f0, d, sd, pos, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt)
    if g_hi > 0.0:
        rk_step(t, y, f0, h_guess, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt)
        return h_guess, R_NONE
    # _Integrator.bracket_start: a step that starts on the stop brackets from clear of it
    lo = 0.0
    if not sd * (pos - y[d]) > 0.0:
        q = h_guess
        for _ in range(nt):
            q *= 0.5
            if _gap(q, t, y, f0, d, sd, pos, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt) > 0:
                lo = q
                break
    hh, flag = brentq_gap(
        lo,
        h_full,
        1e-16 * max(1.0, t),
        1e-15,
        t,
        y,
        f0,
        d,
        sd,
        pos,
        K,
        ys,
        y_new,
        tab,
        (rtol, atol),
        mdl,
        hist,
        yd,
        cnt,
    )
    if flag != R_NONE:
        return hh, flag
    rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt)
    return hh, R_NONE


# --- modes and events ---------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _grow2(a):
    b = np.empty((2 * a.shape[0], a.shape[1]), a.dtype)
    for i in range(a.shape[0]):
        for c in range(a.shape[1]):
            b[i, c] = a[i, c]
    return b


@njit(cache=True, error_model="numpy")
def _row_add(a, na, x0, x1, x2, x3):
    """Append the row (x0, x1, x2[, x3]) to a[:na[0]] (growing it); returns the array."""
    if na[0] == a.shape[0]:
        a = _grow2(a)
    _row_put(a, na, x0, x1, x2, x3)
    return a


@njit(cache=True, error_model="numpy", _nrt=False)
def _row_put(a, na, x0, x1, x2, x3):
    """:func:`_row_add` into an array with a free row: nothing allocated, nothing returned."""
    i = na[0]
    a[i, 0] = x0
    a[i, 1] = x1
    a[i, 2] = x2
    if a.shape[1] > 3:
        a[i, 3] = x3
    na[0] = i + 1


@njit(cache=True, error_model="numpy")
def _flush(ev, evn, pc, t):
    """_Integrator.flush_chatter.

    the pending 'chatter' event (pc = [pending, t_inf, stop, t_n]) at min(t, t_inf).
    """
    if pc[0] == 0.0:
        return ev
    pc[0] = 0.0
    return _row_add(ev, evn, min(t, pc[1]), float(EV_CHATTER), pc[2], 0.0)


@njit(cache=True, error_model="numpy")
def _event(ev, evn, pc, t, kind, idx):
    """_Integrator.event: the pending 'chatter' event first, then (t, kind, index)."""
    ev = _flush(ev, evn, pc, t)
    return _row_add(ev, evn, t, float(kind), float(idx), 0.0)


@njit(cache=True, error_model="numpy", _nrt=False)
def _event_put(ev, evn, pc, t, kind, idx, flush_only):
    """:func:`_event` (:func:`_flush` with ``flush_only``) into an ev with two free rows.

    Nothing allocated, nothing returned: callable from the functions compiled without
    reference counting (a returned array would be a reference they never release).
    """
    if pc[0] != 0.0:
        pc[0] = 0.0
        _row_put(ev, evn, min(t, pc[1]), float(EV_CHATTER), pc[2], 0.0)
    if not flush_only:
        _row_put(ev, evn, t, float(kind), float(idx), 0.0)


@njit(cache=True, error_model="numpy", _nrt=False)
def _slot_of(masks, mask):
    """Index of the contact mode ``mask`` (a bit per stop) in the sorted ``masks``, -1: none."""
    lo = 0
    hi = masks.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if masks[mid] < mask:
            lo = mid + 1
        else:
            hi = mid
    if lo < masks.shape[0] and masks[lo] == mask:
        return lo
    return -1


@njit(cache=True, error_model="numpy", _nrt=False)
def _leave(mode, masks, j):
    """mode.contact - {j} (a subset of a tabulated mode is tabulated)."""
    mask = mode[1] & ~(np.int64(1) << j)
    mode[0] = _slot_of(masks, mask)
    mode[1] = mask


@njit(cache=True, error_model="numpy")
def _settle(
    t, y, n_iter, mdl, hist, yd, abuf, stop_side, masks, CI, grounded, ev, evn, pc, heap, nbh, depth
):
    """_Integrator.settle.

    the supervisor's switch on, then release the contacts whose force no longer presses the
    mass on the stop (one at a time, in the order of the stops), else unstick the first element
    whose force exceeds f, then the slip directions (:func:`_settle_friction`).

    Returns (ev, heap, flag).
    """
    cw = mdl[6]
    mode = mdl[7]
    cm = mdl[4].shape[1]
    for _ in range(n_iter):
        changed = False
        if pc[_PC_SUP] != 0.0 and pc[_PC_LOOP] == 0.0:
            if _sup_error(t, y, hist, mdl[2], np.int64(0), pc, abuf) > pc[_PC_ON]:
                ev, heap = _set_loop(
                    t, np.int64(1), pc, mode, ev, evn, heap, nbh, mdl[2], depth, mdl[3]
                )
                changed = True
        slot = mode[0]
        if slot > 0:
            lam_at(abuf, t, y, slot, mdl, hist, yd)
            released = False
            for i in range(CI[slot, 0]):
                j = CI[slot, 1 + i]
                if -stop_side[j] * cw[cm + i] < 0.0:
                    _leave(mode, masks, j)
                    ev = _event(ev, evn, pc, t, np.int64(EV_RELEASE), j)
                    grounded[j] = True
                    changed = True
                    released = True
                    break
            e = -1 if released else _first_slipping(mdl)
            if e >= 0:
                ev, flag = _stick_slip(
                    t, y, e, np.int64(1), abuf, mdl, hist, yd, masks, grounded, ev, evn, pc
                )
                if flag != R_NONE:
                    return ev, heap, flag
                changed = True
        if mode.shape[0] > _M_SLIP:
            slipped, flag = _settle_friction(y, mdl, grounded)
            if flag != R_NONE:
                return ev, heap, flag
            changed = changed or slipped
        if not changed:
            return ev, heap, R_NONE
    return ev, heap, R_NONE


@njit(cache=True, error_model="numpy", _nrt=False)
def _accumulation_point(t, j, imp, nimp, ev, nev, pc, pos, R, rtol, atol):
    """_Integrator.accumulation_point on the impact rows (t, stop, v_minus, v_plus)."""
    if nimp < 3:
        return math.nan
    t0 = imp[nimp - 3, 0]
    t1 = imp[nimp - 2, 0]
    if imp[nimp - 3, 1] != j or imp[nimp - 2, 1] != j:
        return math.nan
    if imp[nimp - 3, 3] == 0.0 or imp[nimp - 2, 3] == 0.0:
        return math.nan
    if nev > 0 and ev[nev - 1, 0] >= t0:
        return math.nan
    if pc[0] != 0.0 and pc[3] >= t0:
        return math.nan
    tol = atol + rtol * abs(pos)
    return _accum(t0, t1, t, imp[nimp - 2, 2], imp[nimp - 1, 2], R, tol)


@njit(cache=True, error_model="numpy")
def _impact(
    t,
    y,
    j,
    touchdown,
    yr,
    abuf,
    mdl,
    hist,
    yd,
    stop_dof,
    stop_pos,
    stop_side,
    stop_R,
    masks,
    CI,
    grounded,
    imp,
    impn,
    ev,
    evn,
    pc,
    chatter_v,
    accumulation,
    rtol,
    atol,
):
    """_Integrator.impact (y changed in place, the breakpoints left to the caller).

    :func:`_impact_law`, the stuck friction elements that now slip (:func:`_slip_jumped`), then
    :func:`_impact_rest`, on the records grown first as they need.

    Returns (imp, ev, flag): flag R_CONTACTS if the trial mode is not tabulated.
    """
    if impn[0] == imp.shape[0]:
        imp = _grow2(imp)
    stops = (stop_dof, stop_pos, stop_side, stop_R)
    vm = _impact_law(t, y, j, touchdown, stops, imp, impn, chatter_v)
    if CI[mdl[7][0], CI.shape[1] - 2] != 0:
        ev = _slip_jumped(t, y, mdl, masks, ev, evn, pc)
    if evn[0] + 2 > ev.shape[0]:
        ev = _grow2(ev)
    flag = _impact_rest(
        t, y, j, touchdown, vm, yr, abuf, mdl, hist, yd, stops, masks, CI, grounded, imp, impn,
        ev, evn, pc, chatter_v, accumulation, rtol, atol,
    )  # fmt: skip
    return imp, ev, flag


@njit(cache=True, error_model="numpy", _nrt=False)
def _impact_law(t, y, j, touchdown, stops, imp, impn, chatter_v):
    """_Integrator.impact's first part: Newton's law, or held at the stop; the impact's record.

    ``imp`` must have a free row. Returns the approach velocity v_minus.
    """
    stop_dof, stop_pos, stop_side, stop_R = stops
    n = y.shape[0] // 2
    d = stop_dof[j]
    sd = stop_side[j]
    Rj = stop_R[j]
    vm = sd * y[n + d]
    y[d] = stop_pos[j]
    slow = vm <= chatter_v
    if touchdown or (slow and vm <= 0.0):
        # not an impact: held at the stop; only a real approach is recorded
        vp = 0.0
        if vm > 0.0:
            _row_put(imp, impn, t, float(j), vm, -0.0)
    else:
        vp = -Rj * vm
        _row_put(imp, impn, t, float(j), vm, vp)
    y[n + d] = sd * vp
    return vm


@njit(cache=True, error_model="numpy", _nrt=False)
def _impact_rest(
    t, y, j, touchdown, vm, yr, abuf, mdl, hist, yd, stops, masks, CI, grounded, imp, impn, ev,
    evn, pc, chatter_v, accumulation, rtol, atol,
):  # fmt: skip
    """_Integrator.impact's second part: the rest on the stop, if the trial force presses there.

    At the end of a chatter sequence, at a plastic impact or at a touchdown. ``ev`` must have
    two free rows. Returns R_NONE, or R_CONTACTS if the trial mode is not tabulated.
    """
    stop_dof, stop_pos, stop_side, stop_R = stops
    n = y.shape[0] // 2
    d = stop_dof[j]
    sd = stop_side[j]
    Rj = stop_R[j]
    slow = vm <= chatter_v
    t_inf = math.nan
    if accumulation and not (slow or touchdown) and Rj > 0.0:
        t_inf = _accumulation_point(t, j, imp, impn[0], ev, evn[0], pc, stop_pos[j], Rj, rtol, atol)
    accumulates = not math.isnan(t_inf)
    if slow or touchdown or Rj == 0.0 or accumulates:
        mode = mdl[7]
        cw = mdl[6]
        cm = mdl[4].shape[1]
        tslot = -1
        if j < 62:
            tslot = _slot_of(masks, mode[1] | (np.int64(1) << j))
        if tslot < 0:
            return R_CONTACTS
        for c in range(2 * n):
            yr[c] = y[c]
        yr[n + d] = 0.0
        lam_at(abuf, t, yr, tslot, mdl, hist, yd)
        pos_j = 0
        for r in range(CI[tslot, 0]):
            if CI[tslot, 1 + r] == j:
                pos_j = r
        if -sd * cw[cm + pos_j] >= 0.0:
            for c in range(2 * n):
                y[c] = yr[c]
            mode[0] = tslot
            mode[1] = mode[1] | (np.int64(1) << j)
            grounded[j] = False
            if accumulates:
                # held from t; the 'chatter' event is dated at t_inf (flushed later)
                pc[0] = 1.0
                pc[1] = t_inf
                pc[2] = float(j)
                pc[3] = t
            else:
                chatter = slow and vm > 0.0 and Rj > 0.0 and not touchdown
                kind = np.int64(EV_CHATTER if chatter else EV_CONTACT)
                _event_put(ev, evn, pc, t, kind, np.int64(j), False)
        elif accumulates:
            grounded[j] = False  # not pressed there: the impact stands
        else:
            for c in range(2 * n):
                y[c] = yr[c]
            grounded[j] = True
    else:
        grounded[j] = False
    return R_NONE


@njit(cache=True, error_model="numpy", _nrt=False)
def _lift(y, grounded, stop_dof, stop_pos, stop_side):
    """_Integrator.lift.

    a mass lying on a stop that has moved clear of it by more than ground_tol no longer lies
    there.
    """
    for j in range(stop_dof.shape[0]):
        if grounded[j]:
            if stop_side[j] * (stop_pos[j] - y[stop_dof[j]]) > 1e-14 * max(1.0, abs(stop_pos[j])):
                grounded[j] = False


@njit(cache=True, error_model="numpy", _nrt=False)
def _first_release(t, h, y0, F, e_kind, e_th, e_idx, th, gs, stop_side, ybuf, abuf, mdl, hist, yd):
    """The release part of _Integrator.find_event.

    each contact's function -side lam_j sampled at ``th``, Brent's method on its first sign
    change (0 if it starts at or below zero), taken if earlier than the event (e_kind, e_th,
    e_idx) found so far (an impact wins a tie).

    Returns the earliest (kind, theta, index) and a flag (R_NONE or the failure).
    """
    CI = mdl[5]
    slot = mdl[7][0]
    m = th.shape[0] - 1
    for r in range(CI[slot, 0]):
        jr = CI[slot, 1 + r]
        sdr = stop_side[jr]
        for k in range(m + 1):
            gs[k] = _release_g(th[k], t, h, y0, F, sdr, r, ybuf, abuf, mdl, hist, yd)
        found = False
        root = 0.0
        for k in range(1, m + 1):
            if e_kind != EVN_NONE and th[k - 1] > e_th:
                break
            if gs[k] <= 0.0 and gs[k - 1] > 0.0:
                root, flag = brentq_release(
                    th[k - 1], th[k], 1e-15, 1e-15, t, h, y0, F, sdr, r, ybuf, abuf, mdl, hist, yd
                )
                if flag != R_NONE:
                    return e_kind, e_th, e_idx, flag
                found = True
                break
            if gs[k] <= 0.0 and gs[k - 1] <= 0.0 and k == 1:
                root = 0.0
                found = True
                break
        if found and (e_kind == EVN_NONE or root < e_th):
            e_kind = EVN_RELEASE
            e_th = root
            e_idx = jr
    return e_kind, e_th, e_idx, R_NONE


# --- the main loop ------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy", _nrt=False)
def _finite(y, F):
    """integrator._finite: y (dim,) and F (7, dim) all finite (no reference counts: once a step)."""
    for c in range(y.shape[0]):
        if not math.isfinite(y[c]):
            return False
        for r in range(F.shape[0]):
            if not math.isfinite(F[r, c]):
                return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def _sumsq(u):
    """arith.sumsq."""
    acc = u[0] * u[0]
    for c in range(1, u.shape[0]):
        acc = acc + u[c] * u[c]
    return acc


@njit(cache=True, error_model="numpy")
def initial_step(t, y, f0, h_max, first_step, rtol, atol, order, mdl, hist, yd, cnt):
    """_Integrator.initial_step (first_step <= 0: estimate it)."""
    if first_step > 0.0:
        return first_step
    dim = y.shape[0]
    sc = np.empty(dim)
    for c in range(dim):
        sc[c] = atol + rtol * abs(y[c])
    u0 = np.empty(dim)
    u1 = np.empty(dim)
    for c in range(dim):
        u0[c] = y[c] / sc[c]
        u1[c] = f0[c] / sc[c]
    d0 = math.sqrt(_sumsq(u0)) / math.sqrt(dim)
    d1 = math.sqrt(_sumsq(u1)) / math.sqrt(dim)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, h_max)
    y1 = np.empty(dim)
    for c in range(dim):
        y1[c] = y[c] + h0 * f0[c]
    f1 = np.empty(dim)
    rhs(f1, t + h0, y1, np.int64(1), mdl, hist, yd, cnt)
    u2 = np.empty(dim)
    for c in range(dim):
        u2[c] = (f1[c] - f0[c]) / sc[c]
    d2 = math.sqrt(_sumsq(u2)) / math.sqrt(dim) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100 * h0, h1, h_max)


@njit(cache=True, error_model="numpy", inline="always")
def _add_jump(heap, nbh, t, T, depth, delayed):
    """_Integrator.add_jump without widths: the windows (b, b), b = t + j T, j = 1 .. depth."""
    if delayed:
        for jj in range(1, depth + 1):
            b = t + jj * T
            heap = _window_push(heap, nbh[0], b, b)
            nbh[0] += 1
    return heap


@njit(cache=True, error_model="numpy")
def _add_impact_jump(heap, nbh, t, T, depth, delayed, dy, tables, h_max):
    """_Integrator.add_jump for an impact's jump dy: the windows of integrator.window_width."""
    while nbh[0] + depth > heap.shape[0]:
        heap = _grow2(heap)
    _impact_windows(heap, nbh, t, T, depth, delayed, dy, tables, h_max)
    return heap


@njit(cache=True, error_model="numpy", _nrt=False)
def _impact_windows(heap, nbh, t, T, depth, delayed, dy, tables, h_max):
    """:func:`_add_impact_jump` into a heap with ``depth`` free rows (no reference counts)."""
    if delayed:
        for jj in range(1, depth + 1):
            b = t + jj * T
            w = 0.0
            p = tables[1, jj - 1]
            if jj > 1 and p != 0.0:
                x = p / dy
                w = x if jj == 2 else min(x, 1.0) ** (1.0 / (jj - 1))
                w = min(w, 0.5 * h_max)
                a = tables[2, jj - 1]
                w = w * math.exp(-a * w) / (1.0 + a * w)
            _window_put(heap, nbh[0], b + w, b - w)
            nbh[0] += 1


@njit(cache=True, error_model="numpy", inline="always")
def next_stop(t, t_end, heap, nbh, kick_t, kick_i, T):
    """_Integrator.next_stop: drop the windows reached, the next of t_end, window end, kick.

    ``run`` has these lines written out in its step loop (the same operations): inlined, the
    call bound three arrays a step.

    ``heap``: the breakpoints' windows (:func:`_window_push`); reached: within
    integrator.reached_tolerance(t, T) ahead of t.
    """
    eps = 2e-15 * max(1.0, min(abs(t), abs(t - T)))
    while nbh[0] > 0 and heap[0, 1] <= t + eps:
        _window_pop(heap, nbh[0])
        nbh[0] -= 1
    t_stop = t_end
    if nbh[0] > 0:
        t_stop = min(t_stop, heap[0, 0])
    if kick_i < kick_t.shape[0]:
        t_stop = min(t_stop, kick_t[kick_i])
    return t_stop


@njit(cache=True, error_model="numpy", inline="always")
def next_stop_points(t, t_end, heap, nbh, kick_t, kick_i, tau):
    """next_stop on a heap of breakpoints (no windows: :func:`_heap_push`), the general kernel's.

    ``tau``: the delays. A breakpoint is reached within integrator.reached_tolerance taken over
    the smallest |t - tau_d|: the heap does not say which delay a breakpoint came from, and
    each delay's first-stage lookup at t - tau_d must find the jump's boundary from the right.
    """
    r = abs(t)
    for d in range(tau.shape[0]):
        r = min(r, abs(t - tau[d]))
    eps = 2e-15 * max(1.0, r)
    while nbh[0] > 0 and heap[0] <= t + eps:
        _heap_pop(heap, nbh[0])
        nbh[0] -= 1
    t_stop = t_end
    if nbh[0] > 0:
        t_stop = min(t_stop, heap[0])
    if kick_i < kick_t.shape[0]:
        t_stop = min(t_stop, kick_t[kick_i])
    return t_stop


@njit(cache=True, error_model="numpy", _nrt=False)
def _fsal_serves(t, T, delayed, t0, nhist, npre, grounded):
    """_Integrator.fsal_serves after a step to the stop t (free flight, no friction, no supervisor).

    True where no mass lies on a stop and, with the delay loop, the left and the right lookup
    at t - T (``_hist_eval``'s tolerance) find the same step of the history (the run's own or
    the ``npre`` steps of a tabulated initial history ahead of them), or both the constant
    history before the start (``npre`` 0).
    """
    for j in range(grounded.shape[0]):
        if grounded[j]:
            return False
    if not delayed:
        return True
    nh = nhist[0]
    if nh == 0:
        return False
    u = t - T
    eps = 4e-15 * max(1.0, abs(u))
    k = _segment(t0, nh, u - eps, -1, nhist[1])
    return (k >= 0 or npre == 0) and _segment(t0, nh, u + eps, 1, nhist[1]) == k


@njit(cache=True, error_model="numpy", inline="always")
def _step_factor(err, safety, max_factor, err_exp):
    """The growth factor of the next step after an accepted one (_Integrator.run)."""
    if err == 0:
        return max_factor
    return min(max_factor, safety * err**err_exp)


@njit(cache=True, error_model="numpy", inline="always")
def next_step(h, factor, hit_stop, tiny, h_proposed, max_factor):
    """The length of the step after an accepted one of length h (integrator.next_step)."""
    if not hit_stop:
        return h * factor
    if tiny:
        return h_proposed
    if factor == max_factor:
        return max(h * factor, h_proposed)
    return max(h * factor, h)


#: a step clipped to a scheduled stop at most this fraction of the proposed length is first
#: tried with the sliver step (integrator.SLIVER_FRACTION, the same value)
_SLIVER_FRACTION = 1e-3
#: the sliver step is kept if its error estimate is at most this (integrator.SLIVER_ERROR)
_SLIVER_ERROR = 1e-2


@njit(cache=True, error_model="numpy", _nrt=False)
def sliver_step(t, y, f0, h, K, ys, y_new, F, rtol, atol, mdl, hist, yd, cnt):
    """_Integrator.sliver_step: a Bogacki-Shampine 3(2) step with its cubic Hermite interpolant.

    Stages into K[0] (f0), K[1], K[2] and K[_NS] (the end, from the left), the end state into
    y_new, the interpolant into F (rows 3 .. 6 zero); returns the error estimate of the
    embedded second-order solution (the RMS norm of DOP853's scale).
    """
    dim = y.shape[0]
    for c in range(dim):
        K[0, c] = f0[c]
        ys[c] = y[c] + h * (0.5 * K[0, c])
    rhs(K[1], t + 0.5 * h, ys, np.int64(0), mdl, hist, yd, cnt)
    for c in range(dim):
        ys[c] = y[c] + h * (0.75 * K[1, c])
    rhs(K[2], t + 0.75 * h, ys, np.int64(0), mdl, hist, yd, cnt)
    for c in range(dim):
        y_new[c] = y[c] + h * (
            (2.0 / 9.0) * K[0, c] + (1.0 / 3.0) * K[1, c] + (4.0 / 9.0) * K[2, c]
        )
    rhs(K[_NS], t + h, y_new, np.int64(-1), mdl, hist, yd, cnt)
    e = 0.0
    for c in range(dim):
        d = h * (
            (-5.0 / 72.0) * K[0, c]
            + (1.0 / 12.0) * K[1, c]
            + (1.0 / 9.0) * K[2, c]
            + (-1.0 / 8.0) * K[_NS, c]
        )
        d = d / (atol + rtol * max(abs(y[c]), abs(y_new[c])))
        e = d * d if c == 0 else e + d * d
    for c in range(dim):
        dy = y_new[c] - y[c]
        F[0, c] = dy
        F[1, c] = h * K[0, c] - dy
        F[2, c] = 2.0 * dy - h * (K[_NS, c] + K[0, c])
        for r in range(3, _NP):
            F[r, c] = 0.0
    return math.sqrt(e / dim)


@njit(cache=True, error_model="numpy", _nrt=False)
def sliver_to_impact(t, y, f0, h, e_th, e_idx, at_break, stops, bufs, rtol, atol, mdl, hist, cnt):
    """_Integrator.sliver_to_impact: step_to_event's impact on sliver steps, if they serve.

    Newton on the length of a :func:`sliver_step` (refine_impact's iteration); returns (hh,
    stepped, flag, done) as step_to_event with ``done`` False (nothing stored, y unchanged)
    where a sliver's estimate exceeds _SLIVER_ERROR or the iteration does not converge:
    step_to_event's DOP853 steps then do it.
    """
    stop_dof, stop_pos, stop_side, _ = stops
    K, ys, yd, y_new, F, yr, ybuf, abuf, gs, snap = bufs
    d = stop_dof[e_idx]
    sd = stop_side[e_idx]
    pos = stop_pos[e_idx]
    n = y.shape[0] // 2
    hh = e_th * h
    tol = 4e-16 * max(1.0, abs(pos))
    ok = False
    for _ in range(8):
        if not sliver_step(t, y, f0, hh, K, ys, y_new, F, rtol, atol, mdl, hist, yd, cnt) <= (
            _SLIVER_ERROR
        ):
            break
        g = sd * (pos - y_new[d])
        u = sd * y_new[n + d]
        if abs(g) <= tol:
            ok = True
            break
        if u <= 0.0:
            break
        step = g / u
        hh = min(max(hh + step, 0.0), h)
        if abs(step) <= 1e-16 * max(1.0, t):
            err = sliver_step(t, y, f0, hh, K, ys, y_new, F, rtol, atol, mdl, hist, yd, cnt)
            ok = err <= _SLIVER_ERROR
            break
    if not ok:
        return 0.0, False, R_NONE, False
    if at_break and hh < 1e-14 * max(1.0, abs(t)):  # integrator._t_min
        return 0.0, False, R_NONE, True
    if t + hh > t:
        if not _finite(y_new, F):
            return hh, False, R_DIVERGED, True
        if not _store(hist, t, hh, y, F):
            return hh, False, _R_FULL, True
        for c in range(y.shape[0]):
            y[c] = y_new[c]
        return hh, True, R_NONE, True
    return hh, False, R_NONE, True


@njit(cache=True, error_model="numpy", inline="always")
def _impact_event(theta, j, flag, grounded):
    """The event of first_impact's crossing (theta, j): (EVN_TOUCHDOWN or EVN_IMPACT, theta, j).

    (EVN_NONE, 0.0, -1) if there is none or first_impact failed (``flag`` not R_NONE).
    """
    if flag != R_NONE or j < 0:
        return EVN_NONE, 0.0, np.int64(-1)
    return (EVN_TOUCHDOWN if grounded[j] else EVN_IMPACT), theta, np.int64(j)


@njit(cache=True, error_model="numpy", _nrt=False)
def step_to_event(
    t, y, f0, h, e_kind, e_th, e_idx, at_break, stops, bufs, tab, ctrl, mdl, hist, cnt
):
    """_Integrator.step_to_event.

    the real step from (t, y) that ends at the event (Newton on its length for an impact),
    stored in the history; y becomes its end state. An impact less than t_min after the
    scheduled time the run stopped at (``at_break``) is at that time: no step.

    Returns (hh, stepped, flag): the step's length (0: the event is at t), whether a step
    was stored, and R_NONE, R_DIVERGED (a non-finite step, not stored), _R_FULL (the history
    had no free row: nothing stored, y unchanged) or why the Python engine is needed.

    The history must have a free row (``run``'s step loop calls it only then): the step is
    stored by :func:`_store` into the arrays as they are, so this function allocates nothing
    and returns no array (the history tuple in and out cost a reference-count round trip per
    array and event).
    """
    stop_dof, stop_pos, stop_side, _ = stops
    K, ys, yd, y_new, F, yr, ybuf, abuf, gs, snap = bufs
    rtol = ctrl[0]
    atol = ctrl[1]
    if e_kind == EVN_IMPACT:
        hh, flag = refine_impact(
            t,
            y,
            f0,
            e_th * h,
            stop_dof[e_idx],
            stop_side[e_idx],
            stop_pos[e_idx],
            h,
            K,
            ys,
            y_new,
            tab,
            rtol,
            atol,
            mdl,
            hist,
            yd,
            cnt,
            ctrl[14],
        )
        if flag != R_NONE:
            return hh, False, flag
        if at_break and hh < 1e-14 * max(1.0, abs(t)):  # integrator._t_min
            return 0.0, False, R_NONE
    else:
        hh = e_th * h
        if hh > 0:
            rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, mdl, hist, yd, cnt)
    if t + hh > t:  # as the Python engine: a step lost in the rounding of t is none
        dense(t, y, y_new, K, hh, F, ys, tab, mdl, hist, yd, cnt)
        if not _finite(y_new, F):
            return hh, False, R_DIVERGED
        if not _store(hist, t, hh, y, F):
            return hh, False, _R_FULL
        for c in range(y.shape[0]):
            y[c] = y_new[c]
        return hh, True, R_NONE
    return hh, False, R_NONE


@njit(cache=True, error_model="numpy")
def at_event(
    t, y, f0, e_kind, e_idx, stops, rec, heap, nbh, bufs, ctrl, h_max, masks, mdl, hist, cnt
):
    """The event a step ended at, as in _Integrator.run.

    the pending 'chatter' event if due, lift, apply_event (a release, or _impact and its
    breakpoints), settle, and f0 = f(t, y).

    Returns (rec, heap, flag): the event records (reallocated as they grow), the breakpoints,
    and R_NONE or why the Python engine is needed.
    """
    stop_dof, stop_pos, stop_side, stop_R = stops
    imp, impn, ev, evn, pc, grounded = rec
    K, ys, yd, y_new, F, yr, ybuf, abuf, gs, snap = bufs
    rtol, atol = ctrl[0], ctrl[1]
    chatter_v, accumulation, depth = ctrl[6], ctrl[12], ctrl[5]
    T, delayed, CI, mode = mdl[2], mdl[3], mdl[5], mdl[7]
    flag = R_NONE
    if pc[0] != 0.0 and t >= pc[1]:
        ev = _flush(ev, evn, pc, t)
    _lift(y, grounded, stop_dof, stop_pos, stop_side)
    if mode.shape[0] > _M_SLIP:  # friction elements (as run calls it)
        _lift_unstuck(y, grounded, mdl)
    if e_kind == EVN_RELEASE:
        _leave(mode, masks, e_idx)
        ev = _event(ev, evn, pc, t, np.int64(EV_RELEASE), e_idx)
        grounded[e_idx] = True
    elif e_kind == EVN_LOOP_ON:
        ev, heap = _set_loop(t, np.int64(1), pc, mode, ev, evn, heap, nbh, T, depth, delayed)
    elif e_kind == EVN_STICK or e_kind == EVN_SLIP:
        unstick = np.int64(1) if e_kind == EVN_SLIP else np.int64(0)
        ev, flag = _stick_slip(
            t, y, e_idx, unstick, abuf, mdl, hist, yd, masks, grounded, ev, evn, pc
        )
        if flag != R_NONE:
            return (imp, impn, ev, evn, pc, grounded), heap, flag
        if unstick == 0:  # _Integrator.apply_event: a stick or a reversal makes y' jump
            heap = _add_jump(heap, nbh, t, T, max(depth - 1, 0), delayed)
    else:
        for c in range(y.shape[0]):  # the state before the impact, for its jump
            ybuf[c] = y[c]
        imp, ev, flag = _impact(
            t,
            y,
            e_idx,
            e_kind == EVN_TOUCHDOWN,
            yr,
            abuf,
            mdl,
            hist,
            yd,
            stop_dof,
            stop_pos,
            stop_side,
            stop_R,
            masks,
            CI,
            grounded,
            imp,
            impn,
            ev,
            evn,
            pc,
            chatter_v,
            accumulation,
            rtol,
            atol,
        )
        if flag != R_NONE:
            return (imp, impn, ev, evn, pc, grounded), heap, flag
        d, dy = _jump_depth(y, ybuf, ctrl[15])
        heap = _add_impact_jump(heap, nbh, t, T, d, delayed, dy, ctrl[15], h_max)
    # _settle's first pass looks at the supervisor with the loop off, a contact mode and the
    # friction elements: without them it returns at once, and the call binds ~20 arrays (an
    # atomic increment and decrement each), most events (a free-flight impact) for nothing
    if (pc[_PC_SUP] != 0.0 and pc[_PC_LOOP] == 0.0) or mode[0] > 0 or mode.shape[0] > _M_SLIP:
        n_settle = 4 + 2 * grounded.shape[0]  # settle's passes: 4 + 2 (stops + friction elements)
        ev, heap, flag = _settle(
            t, y, n_settle, mdl, hist, yd, abuf, stop_side, masks, CI, grounded, ev, evn, pc, heap,
            nbh, depth,
        )  # fmt: skip
    rhs(f0, t, y, np.int64(1), mdl, hist, yd, cnt)
    return (imp, impn, ev, evn, pc, grounded), heap, flag


@njit(cache=True, error_model="numpy", _nrt=False)
def _jump_depth(y, y_before, tables):
    """integrator.jump_size and jump_depth: (the breakpoints the jump can matter at, its size)."""
    dy = 0.0
    for c in range(y.shape[0]):
        v = abs(y[c] - y_before[c])
        if v > dy:
            dy = v
    d = np.int64(0)
    while d < tables.shape[1] and dy > tables[0, d]:
        d += 1
    return d, dy


@njit(cache=True, error_model="numpy", _nrt=False)
def at_impact(t, y, e_kind, e_idx, stops, imp, impn, ev, evn, pc, grounded, bufs, ctrl, masks,
              mdl, hist):  # fmt: skip
    """:func:`at_event` for an impact or touchdown without friction elements, up to the jump.

    The pending 'chatter' event if due, lift, :func:`_impact`. ``imp`` must have a free row and
    ``ev`` two (``run`` grows them first). The caller then schedules the jump's breakpoints,
    settles if a contact mode or the supervisor asks for it, and sets f0, as :func:`at_event`.
    Compiled without reference counting (it allocates nothing and returns no array): each
    array its arguments and tuples hold costs an atomic increment and decrement per event in a
    function that counts them (~100 per impact in :func:`at_event` and :func:`_impact`).

    Returns (flag, d, dy): R_NONE or R_CONTACTS (the trial mode is not tabulated), and
    :func:`_jump_depth`'s (d, dy).
    """
    stop_dof, stop_pos, stop_side, _ = stops
    K, ys, yd, y_new, F, yr, ybuf, abuf, gs, snap = bufs
    if pc[0] != 0.0 and t >= pc[1]:
        _event_put(ev, evn, pc, t, np.int64(0), np.int64(0), True)
    _lift(y, grounded, stop_dof, stop_pos, stop_side)
    for c in range(y.shape[0]):  # the state before the impact, for its jump
        ybuf[c] = y[c]
    touchdown = e_kind == EVN_TOUCHDOWN
    vm = _impact_law(t, y, e_idx, touchdown, stops, imp, impn, ctrl[6])
    flag = _impact_rest(
        t, y, e_idx, touchdown, vm, yr, abuf, mdl, hist, yd, stops, masks, mdl[5], grounded, imp,
        impn, ev, evn, pc, ctrl[6], ctrl[12], ctrl[0], ctrl[1],
    )  # fmt: skip
    if flag != R_NONE:
        return flag, np.int64(0), 0.0
    d, dy = _jump_depth(y, ybuf, ctrl[15])
    return R_NONE, d, dy


@njit(cache=True, error_model="numpy", inline="always")
def kicks_due(t, kick_t, kick_i):
    """Whether _Integrator.at_stop has a kick to apply at t (else it only recomputes f0)."""
    return kick_i < kick_t.shape[0] and kick_t[kick_i] <= t * (1 + 1e-15)


@njit(cache=True, error_model="numpy")
def at_stop(t, y, kick_i, kicks, stops, rec, heap, nbh, bufs, depth, masks, mdl, hist):
    """_Integrator.at_stop when kicks are due (:func:`kicks_due`) or the loop switches off.

    The kicks due at t (each releases a contact on the DOF it moves and sets the stuck elements
    it moves slipping), the supervisor's switch off (:func:`_off_due`), then settle. The caller
    then recomputes f0 from the right, as at every breakpoint.

    Returns (kick_i, rec, heap, status), status ST_KICK_VIOLATION, ST_NEEDS_PYTHON (settle
    met a NaN force) or ST_SUCCESS.
    """
    kick_t, kick_dof, kick_dx, kick_dv = kicks
    stop_dof, stop_pos, stop_side, _ = stops
    imp, impn, ev, evn, pc, grounded = rec
    K, ys, yd, y_new, F, yr, ybuf, abuf, gs, snap = bufs
    T, delayed, CI, mode = mdl[2], mdl[3], mdl[5], mdl[7]
    n = y.shape[0] // 2
    ns = stop_dof.shape[0]
    while kick_i < kick_t.shape[0] and kick_t[kick_i] <= t * (1 + 1e-15):
        kd = kick_dof[kick_i]
        y[kd] += kick_dx[kick_i]
        y[n + kd] += kick_dv[kick_i]
        ev = _event(ev, evn, pc, t, np.int64(EV_KICK), kd)
        heap = _add_jump(heap, nbh, t, T, depth, delayed)
        for jj in range(grounded.shape[0]):  # grounded, and the elements slipping from zero
            grounded[jj] = False
        if kick_dx[kick_i] != 0.0 or kick_dv[kick_i] != 0.0:  # unhold
            slot = mode[0]
            nc = CI[slot, 0]
            for r in range(nc):
                snap[r] = CI[slot, 1 + r]
            for r in range(nc):
                if stop_dof[snap[r]] == kd:
                    _leave(mode, masks, snap[r])
                    ev = _event(ev, evn, pc, t, np.int64(EV_RELEASE), snap[r])
            ev = _slip_jumped(t, y, mdl, masks, ev, evn, pc)
        kick_i += 1
    if _off_due(t, pc):
        ev, heap = _set_loop(t, np.int64(0), pc, mode, ev, evn, heap, nbh, T, depth, delayed)
    for jj in range(ns):
        if stop_side[jj] * (stop_pos[jj] - y[stop_dof[jj]]) < -1e-12:
            return kick_i, (imp, impn, ev, evn, pc, grounded), heap, ST_KICK_VIOLATION
    flag = R_NONE
    # _settle's first pass looks at the supervisor with the loop off, a contact mode and the
    # friction elements: without them it returns at once, and the call binds ~20 arrays (an
    # atomic increment and decrement each), most events (a free-flight impact) for nothing
    if (pc[_PC_SUP] != 0.0 and pc[_PC_LOOP] == 0.0) or mode[0] > 0 or mode.shape[0] > _M_SLIP:
        n_settle = 4 + 2 * grounded.shape[0]  # settle's passes: 4 + 2 (stops + friction elements)
        ev, heap, flag = _settle(
            t, y, n_settle, mdl, hist, yd, abuf, stop_side, masks, CI, grounded, ev, evn, pc, heap,
            nbh, depth,
        )  # fmt: skip
    st = ST_SUCCESS if flag == R_NONE else ST_NEEDS_PYTHON  # (a NaN force: R_NONFINITE)
    return kick_i, (imp, impn, ev, evn, pc, grounded), heap, st


@njit(cache=True, error_model="numpy")
def _start_history(pre_t0, pre_h, pre_Y0, pre_FF, y_hist, dim, cap_steps):
    """The history store (t0, hs, Y0, FF, nhist, y_hist).

    The tabulated initial history (an orbit, history.OrbitHistory) is stored ahead of the run's
    own steps. Room for ``cap_steps`` of the run's own steps (the caller's estimate; 0: none),
    at least 256: a store that is outgrown doubles (:func:`_grow_hist`), copying what it holds.
    """
    npre = pre_t0.shape[0]
    cap = max(256, 2 * npre + 2, npre + cap_steps)
    t0 = np.empty(cap)
    hs = np.empty(cap)
    Y0 = np.empty((cap, dim))
    FF = np.empty((cap, _NP, dim))
    for i in range(npre):
        t0[i] = pre_t0[i]
        hs[i] = pre_h[i]
        for c in range(dim):
            Y0[i, c] = pre_Y0[i, c]
            for r in range(_NP):
                FF[i, r, c] = pre_FF[i, r, c]
    nhist = np.zeros(2, np.int64)  # steps stored, segment of the last lookup
    nhist[0] = npre
    return (t0, hs, Y0, FF, nhist, y_hist)


@njit(cache=True, error_model="numpy")
def finish(status, reason, t, y, hist, npre, rec, cnt, n_stalled, last):
    """_Integrator.finish: the pending 'chatter' event, and the run's own records trimmed."""
    imp, impn, ev, evn, pc, grounded = rec
    if status != ST_NEEDS_PYTHON:
        ev = _flush(ev, evn, pc, t)
    t0, hs, Y0, FF, nhist, y_hist = hist
    nh = nhist[0]
    if npre == 0 and 4 * nh >= 3 * t0.shape[0]:
        # the store is at least three quarters full (sized from the caller's estimate): its
        # rows as they are, without a copy
        return (
            status, reason, t, y, nh, t0[:nh], hs[:nh], Y0[:nh], FF[:nh],
            imp[: impn[0]].copy(), ev[: evn[0]].copy(), cnt[1], cnt[0], n_stalled, last,
        )  # fmt: skip
    return (
        status,
        reason,
        t,
        y,
        nh - npre,
        t0[npre:nh].copy(),
        hs[npre:nh].copy(),
        Y0[npre:nh].copy(),
        FF[npre:nh].copy(),
        imp[: impn[0]].copy(),
        ev[: evn[0]].copy(),
        cnt[1],
        cnt[0],
        n_stalled,
        last,
    )


@njit(cache=True, error_model="numpy")
def run(
    t_start,
    t_end,
    y_start,
    y_hist,
    mdl0,
    stop_dof,
    stop_pos,
    stop_side,
    stop_R,
    kick_t,
    kick_dof,
    kick_dx,
    kick_dv,
    tab,
    ctrl,
    shortcut,
    masks,
    CT,
    CI,
    th,
    pre_t0,
    pre_h,
    pre_Y0,
    pre_FF,
    pre_breaks,
    sup,
    cap_steps,
):
    """_Integrator.run: free flight, contact modes, friction elements, the supervised loop.

    The step loop: ``next_stop``, one DOP853 step, then the twin's ``find_event`` on its
    interpolant (``first_impact``, ``_first_release`` in a contact mode) and, at an event,
    ``step_to_event`` and ``at_event``; ``at_stop`` at a breakpoint or kick; ``finish``. The
    helpers carry the names of the Python twin's methods. The arguments stay flat arrays and
    tuples (numba's cache keys on their types).

    Why it is still about 280 lines (the limit elsewhere is 150): some 80 are its signature,
    this docstring and the allocation of the work arrays, which stay locals of ``run``, and the
    start's sticking and settling are written here (a helper of their own compiled for ~5 s on
    its own, numba linking and optimising its callees again). What
    runs on every step calls its helpers with the few arrays they need: numba increfs and
    decrefs every array a function receives (an inlined one too), and a ``find_event`` helper
    taking the step's arrays and the model and history tuples cost about 6 % of the kernel
    (docs/performance.md, "Kernel structure"). The step loop itself is the Python twin's
    ``run``, line for line.

    ``pre_*``: steps of a tabulated initial history before t_start (an orbit: history.
    OrbitHistory), stored ahead of the run's own steps (empty arrays: the constant history
    ``y_hist``); ``pre_breaks = [dy0, end_1, start_1, end_2, start_2, ..]``: the start's jump
    (inf: its breakpoints j = 1 .. depth, exactly; a long run's restart at an impact: that
    impact's jump) and the windows still pending from the history (integrator.start_windows).
    The returned steps are the run's own. ``cap_steps``: how many steps the caller expects
    (the history store is allocated for them: 0 when it has no estimate).
    ``sup = (supervised, loop on at the start, on_threshold, off_threshold, hold)``; the
    friction elements are columns of MD (see the section "friction elements and the supervised
    loop").

    ``ctrl = (rtol, atol, max_step, first_step, max_steps, depth, chatter_velocity,
    safety, min_factor, max_factor, err_exp, order, accumulation, max_rejected_row,
    bracket_tries, bp_tables)`` (max_step = inf, first_step = -1: unset; bp_tables:
    integrator.breakpoint_tables). ``heap``: the breakpoints' windows (end, start), a heap
    on the end (:func:`_window_push`). ``masks``, ``CT``, ``CI``: the
    contact modes, a bit per stop (sorted, masks[0] = 0: free), and their constraint matrices
    (:func:`_constrain`); ``th``: the event sample points np.linspace(0, 1, event_samples + 1).
    """
    (
        rtol,
        atol,
        max_step,
        first_step,
        max_steps,
        depth,
        chatter_v,
        safety,
        min_factor,
        max_factor,
        err_exp,
        order,
        accumulation,
        max_rejected_row,
        _,
        _,
    ) = ctrl
    MD, omega, T, delayed = mdl0
    cm = CT.shape[1]
    # slot in the tables, mask of the stops rested on and elements stuck, ... (_fs_state); the
    # pending 'chatter' event (pending, t_inf, stop, t_n) and the supervisor's state
    mode, pc = _fs_state(MD, stop_dof.shape[0], delayed, sup, pre_t0.shape[0])
    nf = mode.shape[0] - 4
    mdl = (MD, omega, T, delayed, CT, CI, np.zeros(2 * cm), mode)
    dim = y_start.shape[0]
    P = tab[7]
    stops = (stop_dof, stop_pos, stop_side, stop_R)
    kicks = (kick_t, kick_dof, kick_dx, kick_dv)
    max_stalled = 64 + 8 * (stop_dof.shape[0] + nf)
    hist = _start_history(pre_t0, pre_h, pre_Y0, pre_FF, y_hist, dim, cap_steps)
    # event records: impacts (t, stop, v_minus, v_plus), events (t, kind EV_*, dof or stop),
    # the stops a mass lies free on and the elements slipping from zero (helpers that may grow
    # imp and ev get them as the tuple rec and return it)
    imp = np.empty((64, 4))
    impn = np.zeros(1, np.int64)
    ev = np.empty((16, 3))
    evn = np.zeros(1, np.int64)
    grounded = np.zeros(stop_dof.shape[0] + nf, np.bool_)
    K = np.empty((_NX, dim))
    F = np.empty((_NP, dim))
    y_new = np.empty(dim)
    ys = np.empty(dim)
    yd = np.empty(dim)
    ybuf = np.empty(dim)
    abuf = np.empty(dim)
    gs = np.empty(th.shape[0])
    fiw = np.empty(_FI_WORK)
    # the scratch arrays of the helpers that are not inlined
    bufs = (K, ys, yd, y_new, F, np.empty(dim), ybuf, abuf, gs, np.empty(cm, np.int64))
    heap = np.empty((max(16, 4 * depth), 2))
    nbh = np.zeros(1, np.int64)  # breakpoints scheduled
    cnt = np.zeros(2, np.int64)  # n_fev, n_rejected
    y = y_start.copy()
    f0 = np.empty(dim)

    t = t_start
    h_max = min(max_step, T if delayed else np.inf)  # not t_end: a run is a prefix of a longer one
    h_max = min(h_max, (2.0 * math.pi / omega) / 4.0)  # _Integrator.h_max
    h_rest = min(h_max, (2.0 * math.pi / omega) / 32.0)  # _Integrator.h_rest
    # integrator.start_windows: the start's jump dy0, then the pending windows (end, start)
    for i in range(1, pre_breaks.shape[0] - 1, 2):
        heap = _window_push(heap, nbh[0], pre_breaks[i], pre_breaks[i + 1])
        nbh[0] += 1
    dy0 = pre_breaks[0]
    if dy0 == np.inf:
        heap = _add_jump(heap, nbh, t, T, depth, delayed)
    else:  # a long run's restart at an impact: that impact's windows
        d0 = np.int64(0)
        while d0 < ctrl[15].shape[1] and dy0 > ctrl[15][0, d0]:
            d0 += 1
        heap = _add_impact_jump(heap, nbh, t, T, d0, delayed, dy0, ctrl[15], h_max)
    start_flag = R_NONE  # _Integrator.start: elements at zero relative velocity stick, settle
    for e in range(nf):
        if start_flag == R_NONE and _wdot(MD, e, y, dim // 2) == 0.0:
            ev, start_flag = _stick_slip(
                t, y, e, np.int64(0), abuf, mdl, hist, yd, masks, grounded, ev, evn, pc
            )
    if start_flag == R_NONE and (nf > 0 or sup[0] != 0.0):
        ev, heap, start_flag = _settle(
            t, y, 4 + 2 * grounded.shape[0], mdl, hist, yd, abuf, stop_side, masks, CI, grounded,
            ev, evn, pc, heap, nbh, depth,
        )  # fmt: skip
    rhs(f0, t, y, np.int64(1), mdl, hist, yd, cnt)
    h = initial_step(t, y, f0, h_max, first_step, rtol, atol, order, mdl, hist, yd, cnt)
    status = ST_SUCCESS
    reason = R_NONE
    t_min = 1e-14 * max(1.0, abs(t))  # integrator._t_min
    if first_step <= 0.0 and h < t_min:  # as the Python engine: never start below t_min
        h = min(100.0 * t_min, h_max)
    n_steps = np.int64(0)
    kick_i = np.int64(0)
    n_stalled = np.int64(0)
    last = EVN_NONE
    t_prev = t
    n_rejected_row = np.int64(0)
    h_rejected = np.inf
    # t is a scheduled time the run has stopped at (next_stop); bool(0), not False: numba
    # would type its first use as the literal False and compile step_to_event twice
    at_break = bool(0)
    if start_flag != R_NONE:
        status = ST_NEEDS_PYTHON
        reason = start_flag
    # The step loop in passes. Every reference to an array numba holds in a variable that the
    # loop may reassign costs an atomic increment and decrement wherever paths join (SSA's phi
    # copies: ~100 a step with hist, heap, imp and ev), so the inner loop never reassigns them
    # on a path that goes round it again: it stores a step only while the history has a free
    # row and flushes the pending 'chatter' event only while ev has one (its condition), and
    # an event or an action at a stop, whose helpers may return new arrays, ends the pass.
    # The arrays grow here, between passes, as _append and _row_add would grow them.
    nhist = hist[4]
    n_passes = 0
    while status == ST_SUCCESS and t < t_end:
        if nhist[0] == hist[0].shape[0]:
            g_t0, g_hs, g_Y0, g_FF = _grow_hist(hist[0], hist[1], hist[2], hist[3])
            hist = (g_t0, g_hs, g_Y0, g_FF, nhist, hist[5])
        if evn[0] == ev.shape[0]:
            ev = _grow2(ev)
        hist_cap = hist[0].shape[0]
        ev_cap = ev.shape[0]
        # the history's arrays for the pass, for the plain step's store written out (as _store)
        s_t0, s_hs, s_Y0, s_FF = hist[0], hist[1], hist[2], hist[3]
        while True:
            # the pass's end in a block of its own (not the loop's condition): numba copies the
            # arrays the outer loop reads into their versions after the loop where the exit
            # branches off, which for a loop condition is every iteration
            if not (status == ST_SUCCESS and t < t_end and nhist[0] < hist_cap and evn[0] < ev_cap):
                n_passes += 1
                break
            if n_steps >= max_steps:
                status = ST_MAX_STEPS
                break
            if cnt[1] >= max_steps:
                status = ST_MAX_REJECTED
                break
            if n_rejected_row >= max_rejected_row:
                status = ST_REJECTED
                break
            t_min = 1e-14 * max(1.0, abs(t))
            # next_stop written out on the loop's own arrays: an inlined call binds heap, nbh
            # and kick_t to variables of its own, an incref and a decref of each every step
            eps = 2e-15 * max(1.0, min(abs(t), abs(t - T)))  # integrator.reached_tolerance
            while nbh[0] > 0 and heap[0, 1] <= t + eps:
                _window_pop(heap, nbh[0])
                nbh[0] -= 1
            t_stop = t_end
            if nbh[0] > 0:
                t_stop = min(t_stop, heap[0, 0])
            if kick_i < kick_t.shape[0]:
                t_stop = min(t_stop, kick_t[kick_i])
            if pc[_PC_OFF] == pc[_PC_OFF]:  # the supervisor's switch off is due (None: NaN)
                t_stop = min(t_stop, pc[_PC_OFF])
            h = min(h, h_rest if mode[0] > 0 else h_max)
            h_proposed = h
            hit_stop = False
            if t + h >= t_stop - 4e-15 * max(1.0, abs(t_stop)) and t_stop - t < h_rejected:
                h = t_stop - t
                hit_stop = True
            at_a_stop = False
            fsal = False  # the last stage serves as the next first at the stop (_fsal_serves)
            tiny = hit_stop and h < t_min
            if h < t_min and not hit_stop:
                status = ST_UNDERFLOW
                break
            if hit_stop and h <= 0.0:
                at_a_stop = True
                h = h_proposed
                at_break = True
            else:
                err = 2.0
                if hit_stop and h <= _SLIVER_FRACTION * h_proposed:  # integrator: sliver_step
                    err = sliver_step(t, y, f0, h, K, ys, y_new, F, rtol, atol, mdl, hist, yd, cnt)
                if err <= _SLIVER_ERROR:
                    err = 0.0  # the next step: the proposal (next_step at the maximum factor)
                else:
                    # rk_step, then dense if accepted (one call: each call binds ~26 arrays)
                    err = rk_step_dense(
                        t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, mdl, hist, yd, cnt,
                        np.int64(2),
                    )  # fmt: skip
                if not err <= 1.0:
                    h_rejected = h
                    h *= max(min_factor, safety * err**err_exp) if math.isfinite(err) else 0.1
                    cnt[1] += 1
                    n_rejected_row += 1
                    continue
                n_rejected_row = 0
                h_rejected = np.inf
                if not _finite(y_new, F):
                    status = ST_DIVERGED
                    break
                # _Integrator.find_event: first_impact, then the releases in a contact mode (in
                # the loop's body: a helper taking the step's arrays costs ~6 %, Kernel structure)
                theta, j, flag = _first_impact_w(
                    y, F, stop_dof, stop_pos, stop_side, P, shortcut, mode[1], grounded, fiw
                )
                e_kind, e_th, e_idx = _impact_event(theta, j, flag, grounded)
                if flag == R_NONE and nf > 0:
                    e_kind, e_th, e_idx, flag = _scan(
                        np.int64(0), t, h, y, F, th, gs, ybuf, abuf, mdl, hist, yd, pc, grounded,
                        e_kind, e_th, e_idx,
                    )  # fmt: skip
                if flag == R_NONE and mode[0] > 0:
                    e_kind, e_th, e_idx, flag = _first_release(
                        t, h, y, F, e_kind, e_th, e_idx, th, gs, stop_side, ybuf, abuf, mdl,
                        hist, yd,
                    )  # fmt: skip
                if flag == R_NONE and sup[0] != 0.0 and pc[_PC_LOOP] == 0.0:
                    e_kind, e_th, e_idx, flag = _scan(
                        np.int64(1), t, h, y, F, th, gs, ybuf, abuf, mdl, hist, yd, pc, grounded,
                        e_kind, e_th, e_idx,
                    )  # fmt: skip
                if flag == R_NONE and e_kind != EVN_NONE:
                    done = False
                    if e_kind == EVN_IMPACT and e_th * h <= _SLIVER_FRACTION * h_proposed:
                        hh, stepped, flag, done = sliver_to_impact(
                            t, y, f0, h, e_th, e_idx, at_break, stops, bufs, rtol, atol, mdl,
                            hist, cnt,
                        )  # fmt: skip
                    if not done:
                        hh, stepped, flag = step_to_event(
                            t, y, f0, h, e_kind, e_th, e_idx, at_break, stops, bufs, tab, ctrl,
                            mdl, hist, cnt,
                        )  # fmt: skip
                    at_break = False
                    if flag == R_NONE and stepped:
                        flag = _update_supervisor(th, ybuf, abuf, mdl, hist, yd, pc, grounded)
                    if flag == R_NONE:
                        if stepped:
                            n_steps += 1
                        t_prev = t
                        t = t + hh
                        if nf == 0 and (e_kind == EVN_IMPACT or e_kind == EVN_TOUCHDOWN):
                            # at_event's impact without its reference counts (at_impact): the
                            # records grown first, the jump and settle here
                            if impn[0] == imp.shape[0]:
                                imp = _grow2(imp)
                            if evn[0] + 2 > ev.shape[0]:
                                ev = _grow2(ev)
                            flag, d_j, dy_j = at_impact(
                                t, y, e_kind, e_idx, stops, imp, impn, ev, evn, pc, grounded,
                                bufs, ctrl, masks, mdl, hist,
                            )  # fmt: skip
                            if flag == R_NONE:
                                # _add_impact_jump: the heap grown first, the windows pushed
                                # by a function without reference counts
                                while nbh[0] + d_j > heap.shape[0]:
                                    heap = _grow2(heap)
                                _impact_windows(
                                    heap, nbh, t, T, d_j, delayed, dy_j, ctrl[15], h_max
                                )
                                if (pc[_PC_SUP] != 0.0 and pc[_PC_LOOP] == 0.0) or mode[0] > 0:
                                    ev, heap, flag = _settle(
                                        t, y, 4 + 2 * grounded.shape[0], mdl, hist, yd, abuf,
                                        stop_side, masks, CI, grounded, ev, evn, pc, heap, nbh,
                                        depth,
                                    )  # fmt: skip
                                rhs(f0, t, y, np.int64(1), mdl, hist, yd, cnt)
                        else:
                            rec = (imp, impn, ev, evn, pc, grounded)
                            rec, heap, flag = at_event(
                                t, y, f0, e_kind, e_idx, stops, rec, heap, nbh, bufs, ctrl,
                                h_max, masks, mdl, hist, cnt,
                            )  # fmt: skip
                            imp, ev = rec[0], rec[2]
                    if flag == R_DIVERGED:
                        status = ST_DIVERGED
                        break
                    if flag != R_NONE:
                        status = ST_NEEDS_PYTHON
                        reason = flag
                        break
                    n_stalled = n_stalled + 1 if t == t_prev else 0
                    if n_stalled > max_stalled:
                        status = ST_STALLED
                        last = e_kind
                        break
                    f = _step_factor(err, safety, max_factor, err_exp)
                    h = next_step(h, f, hit_stop, tiny, h_proposed, max_factor)
                    break  # to the outer loop: hist, heap, imp and ev may be new arrays
                if flag == R_DIVERGED:
                    status = ST_DIVERGED
                    break
                if flag != R_NONE:
                    status = ST_NEEDS_PYTHON
                    reason = flag
                    break
                # _store written out (never full here: the inner loop's condition): a call
                # passes each array's ~8 words, some 60 for the history tuple, y and F
                i_h = nhist[0]
                s_t0[i_h] = t
                s_hs[i_h] = h
                for c in range(dim):
                    s_Y0[i_h, c] = y[c]
                    for r in range(_NP):
                        s_FF[i_h, r, c] = F[r, c]
                nhist[0] = i_h + 1
                if sup[0] != 0.0:
                    flag = _update_supervisor(th, ybuf, abuf, mdl, hist, yd, pc, grounded)
                    if flag != R_NONE:
                        status = ST_NEEDS_PYTHON
                        reason = flag
                        break
                n_steps += 1
                t = t_stop if hit_stop else t + h
                for c in range(dim):
                    y[c] = y_new[c]
                    f0[c] = K[_NS, c]
                n_stalled = 0
                at_break = hit_stop
                if pc[0] != 0.0 and t >= pc[1]:
                    _flush(ev, evn, pc, t)  # a row is free (the inner loop's condition)
                # _lift only if a mass lies on a stop (as passed)
                for jj in range(grounded.shape[0]):
                    if grounded[jj]:
                        _lift(y, grounded, stop_dof, stop_pos, stop_side)
                        break
                if nf > 0:
                    _lift_unstuck(y, grounded, mdl)
                f = _step_factor(err, safety, max_factor, err_exp)
                h = next_step(h, f, hit_stop, tiny, h_proposed, max_factor)
                at_a_stop = hit_stop
                if hit_stop and nf == 0 and mode[0] == 0 and sup[0] == 0.0:
                    fsal = _fsal_serves(t, T, delayed, s_t0, nhist, pre_t0.shape[0], grounded)
            if at_a_stop:
                if kicks_due(t, kick_t, kick_i) or _off_due(t, pc):
                    rec = (imp, impn, ev, evn, pc, grounded)
                    kick_i, rec, heap, st = at_stop(
                        t, y, kick_i, kicks, stops, rec, heap, nbh, bufs, depth, masks, mdl, hist
                    )
                    imp, ev = rec[0], rec[2]
                    if st != ST_SUCCESS:
                        status = st
                        reason = R_NONFINITE if st == ST_NEEDS_PYTHON else R_NONE
                        break
                    rhs(f0, t, y, np.int64(1), mdl, hist, yd, cnt)
                    break  # to the outer loop: heap, imp and ev may be new arrays
                if not fsal:
                    rhs(f0, t, y, np.int64(1), mdl, hist, yd, cnt)  # the first stage from the right
    rec = (imp, impn, ev, evn, pc, grounded)
    return finish(status, reason, t, y, hist, pre_t0.shape[0], rec, cnt, n_stalled, last)


# --- friction elements and the supervised loop ----------------------------------------------------
# The state these helpers share, in arrays the other kernels already carry:
#
# * ``mode = [slot, mask, live, fbit, slip_0 .. slip_nf-1]``: the contact/stick mode (a stop j is
#   bit j of mask, friction element e bit fbit + e, fbit = the number of stops), whether the
#   delayed terms act now (_Integrator.delayed and _Integrator.loop), the slip directions,
# * ``MD = [.. | MW^T | W^T | f]`` (n, 4 n + 2 + 3 nf): M^-1 w_e, w_e and f_e (row 0) per element,
# * ``CI[slot, -2]``: the elements stuck in the mode (bit e), ``CI[slot, -1]``: its constraint rows,
# * ``grounded[fbit + e]``: element e slips from zero relative velocity (_Integrator.unstuck),
# * ``pc[4:]``: the supervisor: (present, loop on, below_since, off_at, on and off thresholds,
#   hold, history steps before t_start); None is NaN.
#
# Every w_e has entries 0 and +-1 (Friction.direction), so the products with it are exact and
# numpy's dot products of w_e (BLAS) give the same bits as the sums here in any order.
_M_LIVE = 2
_M_FBIT = 3
_M_SLIP = 4
_PC_SUP = 4
_PC_LOOP = 5
_PC_BELOW = 6
_PC_OFF = 7
_PC_ON = 8
_PC_OFFTHR = 9
_PC_HOLD = 10
_PC_NPRE = 11
_SLIP_TOL = 1e-14  # _Integrator.slip_tol
_BRENTQ_RTOL = 8.881784197001252e-16  # scipy.optimize.brentq's default rtol (4 eps)


@njit(cache=True, error_model="numpy", _nrt=False)
def _friction(out, off, MD, CI, slot, mode):
    """Dynamics.accel's Coulomb forces: a - (f_e slip_e) M^-1 w_e for each element not stuck."""
    n = MD.shape[0]
    nf = mode.shape[0] - _M_SLIP
    base = 4 * n + 2
    stuck = CI[slot, CI.shape[1] - 2]
    for e in range(nf):
        if (stuck >> e) & 1:
            continue
        fe = MD[0, base + 2 * nf + e] * mode[_M_SLIP + e]
        for i in range(n):
            out[off + i] = out[off + i] - fe * MD[i, base + e]


@njit(cache=True, error_model="numpy", inline="always")
def _wdot(MD, e, v, off):
    """w_e . v[off : off + n] (numpy's ``W[e] @ v``), left to right."""
    n = MD.shape[0]
    col = 4 * n + 2 + (MD.shape[1] - 4 * n - 2) // 3 + e
    acc = MD[0, col] * v[off]
    for k in range(1, n):
        acc = acc + MD[k, col] * v[off + k]
    return acc


@njit(cache=True, error_model="numpy", inline="always")
def _stuck_lam(CI, slot, e, cw, cm):
    """The constraint force of the stuck element e: lam[nc + its rank among the stuck]."""
    below = CI[slot, CI.shape[1] - 2] & ((np.int64(1) << e) - 1)
    r = CI[slot, 0]
    while below:
        r += below & 1
        below >>= 1
    return cw[cm + r]


@njit(cache=True, error_model="numpy", _nrt=False)
def _first_slipping(mdl):
    """The first stuck element whose force (lam_at's, in cw) exceeds f, else -1 (settle)."""
    MD, CI, cw, mode = mdl[0], mdl[5], mdl[6], mdl[7]
    nf = mode.shape[0] - _M_SLIP
    slot = mode[0]
    for e in range(nf):
        if (CI[slot, CI.shape[1] - 2] >> e) & 1:
            if abs(_stuck_lam(CI, slot, e, cw, mdl[4].shape[1])) > MD[0, MD.shape[1] - nf + e]:
                return e
    return -1


@njit(cache=True, error_model="numpy")
def _slip_jumped(t, y, mdl, masks, ev, evn, pc):
    """_Integrator.slip_jumped: stuck elements with a nonzero relative velocity slip."""
    MD, CI, mode = mdl[0], mdl[5], mdl[7]
    n = y.shape[0] // 2
    nf = mode.shape[0] - _M_SLIP
    for e in range(nf):
        if (CI[mode[0], CI.shape[1] - 2] >> e) & 1:
            rel = _wdot(MD, e, y, n)
            if rel != 0.0:
                mode[_M_SLIP + e] = 1 if rel > 0.0 else -1
                _set_mask(mode, masks, mode[1] & ~(np.int64(1) << (mode[_M_FBIT] + e)))
                ev = _event(ev, evn, pc, t, np.int64(EV_SLIP), e)
    return ev


@njit(cache=True, error_model="numpy")
def _set_mask(mode, masks, mask):
    """Enter the mode ``mask``; False (mode unchanged) if it is not tabulated."""
    slot = _slot_of(masks, mask)
    if slot < 0:
        return False
    mode[0] = slot
    mode[1] = mask
    return True


@njit(cache=True, error_model="numpy")
def _stick_slip(t, y, e, unstick, abuf, mdl, hist, yd, masks, grounded, ev, evn, pc):
    """_Integrator.stick (``unstick`` 0, y changed in place) or _Integrator.unstick (1).

    stick: project the velocity onto the stuck mode (with other constraints: onto all of
    them, :func:`_constrain` on the velocities, as the twin's fixed-order matvecs) and stick if
    the friction can hold the force, else slip the other way. unstick: slip against the stuck
    element's force. Returns (ev, flag).
    """
    MD, CI, cw, mode = mdl[0], mdl[5], mdl[6], mdl[7]
    n = y.shape[0] // 2
    nf = mode.shape[0] - _M_SLIP
    base = 4 * n + 2
    bit = np.int64(1) << (mode[_M_FBIT] + e)
    slot = mode[0]
    if unstick == 0 and mode[0] != 0:
        slot = _slot_of(masks, mode[1] | bit)
        if slot < 0:
            return ev, R_CONTACTS
        _constrain(y, n, n, slot, mdl[4], CI, cw)
    elif unstick == 0:
        wv = _wdot(MD, e, y, n)
        wmw = MD[0, base + nf + e] * MD[0, base + e]  # w_e . M^-1 w_e
        for k in range(1, n):
            wmw = wmw + MD[k, base + nf + e] * MD[k, base + e]
        for i in range(n):
            y[n + i] = y[n + i] - MD[i, base + e] * wv / wmw
        slot = _slot_of(masks, mode[1] | bit)
        if slot < 0:
            return ev, R_CONTACTS
    lam_at(abuf, t, y, slot, mdl, hist, yd)
    le = _stuck_lam(CI, slot, e, cw, mdl[4].shape[1])
    if unstick == 0 and abs(le) <= MD[0, base + 2 * nf + e]:
        _set_mask(mode, masks, mode[1] | bit)
        grounded[mode[_M_FBIT] + e] = False
        return _event(ev, evn, pc, t, np.int64(EV_STICK), e), R_NONE
    if le != le:
        return ev, R_NONFINITE  # the Python engine raises on int(np.sign(nan))
    mode[_M_SLIP + e] = -1 if le > 0.0 else 1  # -sign(le), or 1 at le = 0 (unstick)
    grounded[mode[_M_FBIT] + e] = True
    if unstick == 0:
        return _event(ev, evn, pc, t, np.int64(EV_REVERSE), e), R_NONE
    _set_mask(mode, masks, mode[1] & ~bit)
    return _event(ev, evn, pc, t, np.int64(EV_SLIP), e), R_NONE


@njit(cache=True, error_model="numpy")
def _set_loop(t, on, pc, mode, ev, evn, heap, nbh, T, depth, delayed):
    """_Integrator.set_loop (``on`` 1 or 0: an int, not a literal bool); returns (ev, heap)."""
    if (pc[_PC_LOOP] != 0.0) == (on != 0):
        return ev, heap
    pc[_PC_LOOP] = 1.0 if on != 0 else 0.0
    mode[_M_LIVE] = 1 if delayed and on != 0 else 0
    ev = _event(ev, evn, pc, t, np.int64(EV_LOOP_ON if on != 0 else EV_LOOP_OFF), np.int64(0))
    pc[_PC_BELOW] = np.nan
    pc[_PC_OFF] = np.nan
    return ev, _add_jump(heap, nbh, t, T, max(depth - 1, 0), delayed)


@njit(cache=True, error_model="numpy", _nrt=False)
def _sup_error(tq, y, hist, T, many, pc, out):
    """_Integrator._sup_error at one time tq: max_i |x_i(tq) - x_i(tq - T)| (np.max: NaN wins).

    The delayed state as History.evaluate_many (``many``: theta clipped to [0, 1] in the run's
    own steps) or History.evaluate (clipped above only), from the right.
    """
    t0, hs, Y0, FF, nhist, y_hist = hist
    n = y.shape[0] // 2
    x = tq - T
    nh = nhist[0]
    k = -1
    if nh > 0:
        k = _segment(t0, nh, x + 4e-15 * max(1.0, abs(x)), np.int64(2), nhist[1])
    if k < 0:
        for c in range(n):
            out[c] = y_hist[c]
    else:
        nhist[1] = k
        th = (x - t0[k]) / hs[k]
        if th > 1.0:
            th = 1.0
        if many != 0 and k >= pc[_PC_NPRE] and th < 0.0:
            th = 0.0
        dense_eval(out, th, Y0[k], FF[k])
    m = abs(y[0] - out[0])
    for i in range(1, n):
        d = abs(y[i] - out[i])
        if m == m and (d != d or d > m):
            m = d
    return m


@njit(cache=True, error_model="numpy", _nrt=False)
def _event_g(kind, e, theta, t, h, y0, F, ybuf, abuf, mdl, hist, yd, pc, grounded):
    """The event functions of _Integrator.event_functions and update_supervisor at theta.

    EVN_SLIP (stuck e: f - |lam_e|), EVN_STICK (slipping e: slip_e w_e . v, + slip_tol if it
    slips from zero), EVN_LOOP_ON (on_threshold - error), else the error - off_threshold.
    """
    MD, CI, cw, mode = mdl[0], mdl[5], mdl[6], mdl[7]
    n = y0.shape[0] // 2
    dense_eval(ybuf, theta, y0, F)
    if kind == EVN_SLIP:
        lam_at(abuf, t + theta * h, ybuf, mode[0], mdl, hist, yd)
        nf = mode.shape[0] - _M_SLIP
        return MD[0, 4 * n + 2 + 2 * nf + e] - abs(_stuck_lam(CI, mode[0], e, cw, mdl[4].shape[1]))
    if kind == EVN_STICK:
        g = mode[_M_SLIP + e] * _wdot(MD, e, ybuf, n)
        if grounded[mode[_M_FBIT] + e]:
            g = g + _SLIP_TOL
        return g
    err = _sup_error(t + theta * h, ybuf, hist, mdl[2], np.int64(1), pc, abuf)
    if kind == EVN_LOOP_ON:
        return pc[_PC_ON] - err
    return err - pc[_PC_OFFTHR]


@njit(cache=True, error_model="numpy", _nrt=False)
def brentq_event(kind, e, xa, xb, xtol, rtol, t, h, y0, F, ybuf, abuf, mdl, hist, yd, pc, gr):
    """brentq_poly's algorithm on :func:`_event_g`; returns (root, flag 0 ok / R_*)."""
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = _event_g(kind, e, xpre, t, h, y0, F, ybuf, abuf, mdl, hist, yd, pc, gr)
    if math.isnan(fpre):
        return xpre, R_NONFINITE
    fcur = _event_g(kind, e, xcur, t, h, y0, F, ybuf, abuf, mdl, hist, yd, pc, gr)
    if math.isnan(fcur):
        return xcur, R_NONFINITE
    if fpre == 0.0:
        return xpre, R_NONE
    if fcur == 0.0:
        return xcur, R_NONE
    if _signbit(fpre) == _signbit(fcur):
        return 0.0, R_BRACKET
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur = _brent_iteration(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, rtol
        )
        if done:
            return xcur, R_NONE
        fcur = _event_g(kind, e, xcur, t, h, y0, F, ybuf, abuf, mdl, hist, yd, pc, gr)
        if math.isnan(fcur):
            return xcur, R_NONFINITE
    return xcur, R_NOCONV


@njit(cache=True, error_model="numpy", _nrt=False)
def _scan(loop_on, t, h, y0, F, th, gs, ybuf, abuf, mdl, hist, yd, pc, gr, e_kind, e_th, e_idx):
    """A part of _Integrator.find_event; returns (kind, theta, index, flag).

    The friction elements' slip or stick functions in order (``loop_on`` 0), or the
    supervisor's switch on (1). Each is sampled at ``th``, Brent's method on its first sign
    change (0 if it starts at or below zero), taken if earlier than the event found so far (an
    earlier one wins a tie).
    """
    CI, mode = mdl[5], mdl[7]
    m = th.shape[0] - 1
    for e in range(1 if loop_on != 0 else mode.shape[0] - _M_SLIP):
        kind = EVN_LOOP_ON
        if loop_on == 0:
            kind = EVN_SLIP if (CI[mode[0], CI.shape[1] - 2] >> e) & 1 else EVN_STICK
        for k in range(m + 1):
            gs[k] = _event_g(kind, e, th[k], t, h, y0, F, ybuf, abuf, mdl, hist, yd, pc, gr)
        found = False
        root = 0.0
        for k in range(1, m + 1):
            if e_kind != EVN_NONE and th[k - 1] > e_th:
                break
            if gs[k] <= 0.0 and gs[k - 1] > 0.0:
                root, flag = brentq_event(
                    kind, e, th[k - 1], th[k], 1e-15, 1e-15, t, h, y0, F, ybuf, abuf, mdl, hist,
                    yd, pc, gr,
                )  # fmt: skip
                if flag != R_NONE:
                    return e_kind, e_th, e_idx, flag
                found = True
                break
            if gs[k] <= 0.0 and gs[k - 1] <= 0.0 and k == 1:
                found = True
                break
        if found and (e_kind == EVN_NONE or root < e_th):
            e_kind = kind
            e_th = root
            e_idx = e
    return e_kind, e_th, e_idx, R_NONE


@njit(cache=True, error_model="numpy", _nrt=False)
def _update_supervisor(th, ybuf, abuf, mdl, hist, yd, pc, gr):
    """_Integrator.update_supervisor on the step just stored (the history's last); a flag."""
    if pc[_PC_SUP] == 0.0 or pc[_PC_LOOP] == 0.0:
        return R_NONE
    t0, hs, Y0, FF, nhist, _ = hist
    i = nhist[0] - 1
    t = t0[i]
    h = hs[i]
    m = th.shape[0] - 1
    above = -1
    for k in range(m + 1):
        dense_eval(ybuf, th[k], Y0[i], FF[i])
        if (
            _sup_error(t + th[k] * h, ybuf, hist, mdl[2], np.int64(1), pc, abuf) - pc[_PC_OFFTHR]
            >= 0.0
        ):
            above = k
    if above < 0:
        if math.isnan(pc[_PC_BELOW]):
            pc[_PC_BELOW] = t
    elif above == m:
        pc[_PC_BELOW] = np.nan
    else:
        root, flag = brentq_event(
            np.int64(EVN_NONE),
            np.int64(0),
            th[above],
            th[above + 1],
            1e-15,
            _BRENTQ_RTOL,
            t,
            h,
            Y0[i],
            FF[i],
            ybuf,
            abuf,
            mdl,
            hist,
            yd,
            pc,
            gr,
        )
        if flag != R_NONE:
            return flag
        pc[_PC_BELOW] = t + h * root
    pc[_PC_OFF] = pc[_PC_BELOW] + pc[_PC_HOLD] * mdl[2]  # NaN (None) stays NaN
    return R_NONE


@njit(cache=True, error_model="numpy", inline="always")
def _off_due(t, pc):
    """Whether _Integrator.at_stop switches the loop off at t."""
    return pc[_PC_OFF] == pc[_PC_OFF] and t >= pc[_PC_OFF] * (1 - 1e-15)


@njit(cache=True, error_model="numpy", _nrt=False)
def _lift_unstuck(y, grounded, mdl):
    """_Integrator.lift for the friction elements: slipping from zero no more once |w . v| > tol."""
    mode = mdl[7]
    n = y.shape[0] // 2
    nf = mode.shape[0] - _M_SLIP
    for e in range(nf):
        if grounded[mode[_M_FBIT] + e] and abs(_wdot(mdl[0], e, y, n)) > _SLIP_TOL:
            grounded[mode[_M_FBIT] + e] = False


@njit(cache=True, error_model="numpy", _nrt=False)
def _settle_friction(y, mdl, grounded):
    """The slip directions of _Integrator.settle; returns (changed, flag)."""
    MD, CI, mode = mdl[0], mdl[5], mdl[7]
    n = y.shape[0] // 2
    nf = mode.shape[0] - _M_SLIP
    changed = False
    for e in range(nf):
        if (CI[mode[0], CI.shape[1] - 2] >> e) & 1:
            continue
        rel = _wdot(MD, e, y, n)
        if grounded[mode[_M_FBIT] + e] and abs(rel) <= _SLIP_TOL:
            continue
        if rel != rel:
            return changed, R_NONFINITE  # int(np.sign(nan)) raises in the Python engine
        if rel != 0.0:
            sg = 1 if rel > 0.0 else -1
            if sg != mode[_M_SLIP + e]:
                mode[_M_SLIP + e] = sg
                changed = True
    return changed, R_NONE


@njit(cache=True, error_model="numpy")
def _fs_state(MD, ns, delayed, sup, npre):
    """The mode array and the pending/supervisor record ``pc`` of a run at its start."""
    n = MD.shape[0]
    nf = (MD.shape[1] - 4 * n - 2) // 3
    mode = np.zeros(_M_SLIP + nf, np.int64)
    mode[_M_LIVE] = 1 if delayed and sup[1] != 0.0 else 0
    mode[_M_FBIT] = ns
    for e in range(nf):
        mode[_M_SLIP + e] = 1
    pc = np.zeros(12)
    pc[_PC_SUP] = sup[0]
    pc[_PC_LOOP] = sup[1]
    pc[_PC_BELOW] = np.nan
    pc[_PC_OFF] = np.nan
    pc[_PC_ON] = sup[2]
    pc[_PC_OFFTHR] = sup[3]
    pc[_PC_HOLD] = sup[4]
    pc[_PC_NPRE] = npre
    return mode, pc


use_user_cache(globals())
