"""The engine's kernels for general models, one source for both twins.

The functions below run a :class:`~vibroimpact.models.general.GeneralModel` with the built-in
engine's algorithm (:mod:`.integrator`, :mod:`._kernels`): DOP853 steps with the 7th-order dense
output, the dense history with both one-sided limits at every jump, breakpoints t_jump + j tau_i
for every delay, events located on the step's interpolant by Brent's method, and for the events
declared as rigid-stop impacts the engine's stop treatment (Newton on the real step's length,
chatter accumulation, resting on the stop, release, touchdown of a mass lying on it).

The model enters as three functions (:mod:`.usercode`): ``rhs``, ``surfaces``, ``jump``.
Compiled, they are numba ``cfunc`` objects, passed to the kernels as first-class function
arguments of one fixed signature, so the kernels compile once for all models (and are cached);
a new model pays only the compile of its own small functions.

One source, two twins (docs/design-notes.md, "The general engine's twins"): this file is
imported as a module whose decorators are ``numba.njit(cache=True)`` (the compiled twin), and
loaded a second time by :mod:`.general` with ``PYTHON_TWIN = True`` set before it executes, where
the decorators are the identity, the primitives of :mod:`._kernels` are their ``py_func`` and
the model's functions are the plain-Python ones (``UserCode.py_rhs`` ...). The two twins then
run the same operations in the same order and agree to the bit, by construction; the
independent check is the solve_ivp oracle (:mod:`.reference_general`).

Model-independent primitives are imported from :mod:`._kernels` (the history lookup and store,
the heap of breakpoints, the dense interpolant, scipy's Brent iteration, the impact search on
the displacement polynomial, the chatter criterion). numba keys a kernel's on-disk cache on its
own file only, so :data:`DEPENDENCY_HASH` (checked by a test) covers the files compiled in.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from . import _kernels as _k
from .codes import (
    EV_CHATTER,
    EV_CONTACT,
    EV_RELEASE,
    R_BRACKET,
    R_NOCONV,
    R_NONE,
    R_NONFINITE,
    ST_DIVERGED,
    ST_MAX_REJECTED,
    ST_MAX_STEPS,
    ST_NEEDS_PYTHON,
    ST_REJECTED,
    ST_STALLED,
    ST_SUCCESS,
    ST_UNDERFLOW,
)

#: The other sources compiled into these kernels (numba's cache keys on this file alone):
#: the primitives of _kernels.py, the chatter criterion and the integer codes. DEPENDENCY_HASH
#: is their SHA-256 (:func:`dependency_hash`), checked by tests/unit/test_general_structure.py;
#: updating it edits this file, so numba recompiles these kernels.
DEPENDENCIES = ("_kernels.py", "chatter.py", "codes.py")
DEPENDENCY_HASH = "6844deb95bd639b0e9c6789342326564a0bb99de5efae0d672e35339740d801c"

#: set to True in the module's namespace before it executes: the Python twin
PYTHON_TWIN = bool(globals().get("PYTHON_TWIN", False))


def dependency_hash() -> str:
    """The SHA-256 (hex) of the :data:`DEPENDENCIES`, in order, as bytes on disk."""
    digest = hashlib.sha256()
    for name in DEPENDENCIES:
        digest.update((Path(__file__).parent / name).read_bytes())
    return digest.hexdigest()


if PYTHON_TWIN:

    def _jit(f):
        return f

    _inline = _jit
    _entry = _jit

    def _prim(d):
        return d.py_func

    def _call_rhs(f, t, y, yd, p, mode, out):
        f(t, y, yd, p, mode, out)

    def _call_rhs_row(f, t, y, yd, p, mode, K, s):
        f(t, y, yd, p, mode, K[s])

    def _call_surfaces(f, t, y, p, mode, out):
        f(t, y, p, mode, out)

    def _call_jump(f, k, t, y, p, out):
        f(k, t, y, p, out)

else:
    from numba import njit

    # the helpers are called from compiled code only: no CPython or cfunc wrapper for them (each
    # would be compiled and emitted into its library for nothing); ``run`` has its own
    _jit = njit(cache=True, error_model="numpy", no_cpython_wrapper=True, no_cfunc_wrapper=True)
    _inline = njit(cache=True, error_model="numpy", inline="always")
    _entry = njit(cache=True, error_model="numpy")

    from numba import types
    from numba.extending import intrinsic

    def _prim(d):
        return d

    @intrinsic
    def _ptr(typingctx, arr):
        """The data pointer of a float64 array (for the model's cfuncs).

        ``arr.ctypes`` would do, but it holds a reference to the array: an NRT incref/decref
        pair per use that LLVM does not prune here, four per rhs call (measured). The caller's
        variables keep the arrays alive during the call.
        """
        if not (isinstance(arr, types.Array) and arr.dtype == types.float64):
            return None

        def codegen(context, builder, signature, args):
            return context.make_array(signature.args[0])(context, builder, args[0]).data

        return types.CPointer(types.float64)(arr), codegen

    @intrinsic
    def _row_ptr(typingctx, arr, i):
        """The data pointer of row i of a C-contiguous 2-d float64 array, without a view."""
        if not (isinstance(arr, types.Array) and arr.ndim == 2 and arr.layout == "C"):
            return None

        def codegen(context, builder, signature, args):
            ary = context.make_array(signature.args[0])(context, builder, args[0])
            ncol = builder.extract_value(ary.shape, 1)
            i = context.cast(builder, args[1], signature.args[1], types.intp)
            return builder.gep(ary.data, [builder.mul(i, ncol)])

        return types.CPointer(types.float64)(arr, i), codegen

    @_inline
    def _call_rhs(f, t, y, yd, p, mode, out):
        f(t, _ptr(y), _ptr(yd), _ptr(p), mode, _ptr(out))

    @_inline
    def _call_rhs_row(f, t, y, yd, p, mode, K, s):
        f(t, _ptr(y), _ptr(yd), _ptr(p), mode, _row_ptr(K, s))

    @_inline
    def _call_surfaces(f, t, y, p, mode, out):
        f(t, _ptr(y), _ptr(p), mode, _ptr(out))

    @_inline
    def _call_jump(f, k, t, y, p, out):
        f(k, t, _ptr(y), _ptr(p), _ptr(out))


_hist_eval = _prim(_k._hist_eval)
_segment = _prim(_k._segment)
_append = _prim(_k._append)
_start_history = _prim(_k._start_history)
_heap_push = _prim(_k._heap_push)
_next_stop = _prim(_k.next_stop_points)
_lincomb = _prim(_k._lincomb)
_dense_eval = _prim(_k.dense_eval)
_brent_iteration = _prim(_k._brent_iteration)
_signbit = _prim(_k._signbit)
_first_impact = _prim(_k.first_impact)
_accum = _prim(_k._accum)
_finite = _prim(_k._finite)
_sumsq = _prim(_k._sumsq)
_step_factor = _prim(_k._step_factor)
_next_step = _prim(_k.next_step)
_row_add = _prim(_k._row_add)
_flush = _prim(_k._flush)
_event = _prim(_k._event)
_grow2 = _prim(_k._grow2)

_NS = 12  # stages of the step
_NX = 16  # with the dense-output stages
_NP = 7  # dense-output coefficient vectors

# indices into the integer state ``st`` of a run
_MODE = 0  # the current mode
_NREST = 1  # how many declared stops a state rests on
# the work arrays ``um``: (rhs, p, st, tau, slot_state, slot_delay, dbuf, yd, imp_pos, imp_vel,
# resting); the history ``hist``: (t0, hs, Y0, FF, nhist, y_hist) as in _kernels


# --- the right-hand side and one RK step ---------------------------------------------------------
@_jit
def _delayed(t, side, tau, s_state, s_delay, dbuf, yd, t0, hs, Y0, FF, nhist, y_hist):
    """The delayed slots ``yd`` at t for several delays (one history lookup per delay)."""
    for d in range(tau.shape[0]):
        _hist_eval(dbuf, t - tau[d], side, t0, hs, Y0, FF, nhist, y_hist)
        for s in range(s_state.shape[0]):
            if s_delay[s] == d:
                yd[s] = dbuf[s_state[s]]


@_jit
def rhs(out, t, y, side, um, hist, cnt):
    """_Integrator.f outside a step: delayed slots from the history, the model's rhs, holds.

    The same operations as one stage of :func:`rk_step_dense` (see there), into ``out``.
    """
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, imp_pos, imp_vel, resting = um
    t0, hs, Y0, FF, nhist, y_hist = hist
    cnt[0] += 1
    nd = tau.shape[0]
    if nd == 1:
        _hist_eval(dbuf, t - tau[0], side, t0, hs, Y0, FF, nhist, y_hist)
        for q in range(s_state.shape[0]):
            yd[q] = dbuf[s_state[q]]
    elif nd > 1:
        _delayed(t, side, tau, s_state, s_delay, dbuf, yd, t0, hs, Y0, FF, nhist, y_hist)
    _call_rhs(rhs_f, t, y, yd, p, st[_MODE], out)
    if st[_NREST] > 0:
        for j in range(imp_pos.shape[0]):
            if resting[j]:
                out[imp_pos[j]] = 0.0
                out[imp_vel[j]] = 0.0


@_jit
def free_accel(t, y, j, abuf, um, hist):
    """The free acceleration of declared stop j's velocity at (t, y), right-side lookups.

    _Integrator.lam for a rigid stop of a general model: the state rests on the stop while
    side times this is >= 0 (the free motion presses it there) and is released where it falls below.
    """
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, imp_pos, imp_vel, resting = um
    t0, hs, Y0, FF, nhist, y_hist = hist
    _delayed(t, np.int64(1), tau, s_state, s_delay, dbuf, yd, t0, hs, Y0, FF, nhist, y_hist)
    _call_rhs(rhs_f, t, y, yd, p, st[_MODE], abuf)
    return abuf[imp_vel[j]]


@_jit
def rk_step_dense(t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, um, hist, cnt, part):
    """_Integrator.rk_step (``part`` 0), _Integrator.dense (1), or both (2); the error norm.

    Part 2 runs the dense stages only if the step is accepted (err <= 1), as the twin's run
    does. rk_step fills K[:13] and y_new, dense K[13:] and the interpolant F (7, dim).

    The stages are _Integrator.stages with _Integrator.f written out (:func:`rhs`: the delayed
    slots ``yd`` from the history, one lookup per distinct delay into ``dbuf``, the whole state
    at t - tau_d, written out for one delay and out of line in :func:`_delayed` for several;
    the model's rhs; the states resting on a declared stop held), the same operations in the
    same order, in one loop of this one function on the arrays unpacked once per call: each
    array an inlined helper takes is a reference-count round trip per call (an atomic
    increment and decrement that LLVM's pruning does not remove across the stage loop's
    branches), so a helper per stage (the history lookup: 9 arrays) or per group of stages
    costs more than the arithmetic (benchmarks/kernel_structure.md, docs/
    general-engine-performance.md). The step's last stage, f(t + h, y_new) from the left, is
    its stage 12 (DOP853's A[12, :12] = B, C[12] = 1, SIDE[12] = -1: its input is y_new).
    """
    A = tab[0]
    C = tab[2]
    E3 = tab[3]
    E5 = tab[4]
    D = tab[5]
    SIDE = tab[6]
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, imp_pos, imp_vel, resting = um
    t0, hs, Y0, FF, nhist, y_hist = hist
    dim = y.shape[0]
    nd = tau.shape[0]
    n_slots = s_state.shape[0]
    err = 0.0
    if part == 1:
        lo = _NS + 1
        hi = _NX
    else:
        for c in range(dim):
            K[0, c] = f0[c]
        lo = 1
        hi = _NS + 1
    while True:
        for s in range(lo, hi):
            for c in range(dim):  # _lincomb(ys, A, s, K, s, dim), then y + h ys
                acc = A[s, 0] * K[0, c]
                for i in range(1, s):
                    acc = acc + A[s, i] * K[i, c]
                ys[c] = y[c] + h * acc
            ts = t + C[s] * h
            cnt[0] += 1
            if nd == 1:  # _hist_eval(dbuf, ts - tau[0], SIDE[s], ...), then the slots
                x = ts - tau[0]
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
                        dbuf[c] = y_hist[c]
                else:
                    nhist[1] = k
                    th = (x - t0[k]) / hs[k]
                    if th > 1.0:
                        th = 1.0
                    for c in range(dim):
                        acc = 0.0
                        for i in range(_NP - 1, -1, -1):
                            acc = acc + FF[k, i, c]
                            if (_NP - 1 - i) % 2 == 0:
                                acc = acc * th
                            else:
                                acc = acc * (1.0 - th)
                        dbuf[c] = acc + Y0[k, c]
                for q in range(n_slots):
                    yd[q] = dbuf[s_state[q]]
            elif nd > 1:
                _delayed(ts, SIDE[s], tau, s_state, s_delay, dbuf, yd, t0, hs, Y0, FF, nhist,
                         y_hist)  # fmt: skip
            _call_rhs_row(rhs_f, ts, ys, yd, p, st[_MODE], K, s)
            if st[_NREST] > 0:
                for j in range(imp_pos.shape[0]):  # the states resting on a stop held
                    if resting[j]:
                        K[s, imp_pos[j]] = 0.0
                        K[s, imp_vel[j]] = 0.0
        if hi == _NX:
            break
        # the step's stages are done: ys holds the input of stage 12, y_new
        for c in range(dim):
            y_new[c] = ys[c]
        e5 = 0.0
        e3 = 0.0
        for c in range(dim):
            a5 = E5[0] * K[0, c]
            a3 = E3[0] * K[0, c]
            for i in range(1, _NS + 1):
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
    for r in range(4):
        _lincomb(ys, D, r, K, _NX, dim)
        for c in range(dim):
            F[3 + r, c] = h * ys[c]
    return err


@_inline
def rk_step(t, y, f0, h, K, ys, y_new, tab, rtol, atol, um, hist, cnt):
    """_Integrator.rk_step: fills K[:13] and y_new, returns the error norm.

    :func:`rk_step_dense` part 0 (K stands in for the interpolant it does not touch). Inlined
    (as ``_kernels.rk_step``): a function of its own would hold another copy of rk_step_dense's
    code, optimised and emitted again in the first compile.
    """
    return rk_step_dense(t, y, f0, h, K, ys, y_new, K, tab, rtol, atol, um, hist, cnt,
                         np.int64(0))  # fmt: skip


@_inline
def dense(t, y, y_new, K, h, F, ys, tab, um, hist, cnt):
    """_Integrator.dense: the extra stages into K[13:], the interpolant into F (7, dim).

    :func:`rk_step_dense` part 1 (y stands in for f0, which it does not read). Inlined, as
    :func:`rk_step`.
    """
    rk_step_dense(t, y, y, h, K, ys, y_new, F, tab, 0.0, 0.0, um, hist, cnt, np.int64(1))


@_jit
def initial_step(t, y, f0, h_max, first_step, rtol, atol, order, um, hist, cnt):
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
    rhs(f1, t + h0, y1, np.int64(1), um, hist, cnt)
    u2 = np.empty(dim)
    for c in range(dim):
        u2[c] = (f1[c] - f0[c]) / sc[c]
    d2 = math.sqrt(_sumsq(u2)) / math.sqrt(dim) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100 * h0, h1, h_max)


# --- events on a step's interpolant --------------------------------------------------------------
@_jit
def _surface_at(theta, t, h, y0, F, k, surf_f, p, mode, ybuf, gbuf):
    """g_k at theta of the step (the state from the interpolant)."""
    _dense_eval(ybuf, theta, y0, F)
    _call_surfaces(surf_f, t + theta * h, ybuf, p, mode, gbuf)
    return gbuf[k]


@_jit
def _release_at(theta, t, h, y0, F, j, sd, ybuf, abuf, um, hist):
    """The release function of declared stop j at theta: side * free acceleration."""
    _dense_eval(ybuf, theta, y0, F)
    return sd * free_accel(t + theta * h, ybuf, j, abuf, um, hist)


@_jit
def brentq_surface(xa, xb, fa, fb, t, h, y0, F, k, surf_f, p, mode, ybuf, gbuf):
    """Scipy's brentq (as _kernels.brentq_poly) on g_k of the interpolant; (root, flag)."""
    xtol = 1e-15
    rtol = 1e-15
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = fa
    fcur = fb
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
        fcur = _surface_at(xcur, t, h, y0, F, k, surf_f, p, mode, ybuf, gbuf)
    return xcur, R_NOCONV


@_jit
def brentq_release(xa, xb, fa, fb, t, h, y0, F, j, sd, ybuf, abuf, um, hist):
    """Scipy's brentq on the release function of declared stop j; (root, flag)."""
    xtol = 1e-15
    rtol = 1e-15
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    fpre = fa
    fcur = fb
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
        fcur = _release_at(xcur, t, h, y0, F, j, sd, ybuf, abuf, um, hist)
    return xcur, R_NOCONV


@_jit
def _crosses(a, b, d):
    """Whether g goes from a to b across zero in direction d (+1 up, -1 down, 0 either)."""
    up = a < 0.0 and b >= 0.0
    down = a > 0.0 and b <= 0.0
    return (d > 0 and up) or (d < 0 and down) or (d == 0 and (up or down))


@_jit
def find_event(t, h, y0, F, evt, imp, th, G, gbuf, ybuf, abuf, surf_f, um, hist, grounded,
               armed, arm_tol, rearm):  # fmt: skip
    """_Integrator.find_event for a general model: (kind, theta, index, flag).

    kind 1: declared impact at stop index (a touchdown if a mass lies free on it, kind 2),
    3: release of declared stop index, 4: user event index. The declared stops' crossings come
    from the displacement polynomial (_kernels.first_impact: every crossing, however short);
    the other surfaces and the release functions are sampled at ``th`` and the first crossing
    in the event's direction is located by Brent's method on the interpolant. An event that has
    just fired (``armed[k]`` False) is seen again only after its surface has left zero by more
    than ``arm_tol[k]`` (``rearm[k]``: the theta where it did, inf: not in this step).
    """
    ev_dir, ev_active, ev_impact = evt[0], evt[1], evt[2]
    imp_pos, imp_s, imp_side, imp_mask = imp[0], imp[1], imp[2], imp[3]
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, ip, iv, resting = um
    mode = st[_MODE]
    P = imp[4]
    kind = np.int64(0)
    e_th = 0.0
    e_idx = np.int64(-1)
    n_ev = ev_dir.shape[0]
    mask = np.int64(0)
    for j in range(imp_pos.shape[0]):
        if resting[j] or not ev_active[mode, imp_mask[j]]:
            mask |= np.int64(1) << j
    if imp_pos.shape[0] > 0:
        theta, j, flag = _first_impact(y0, F, imp_pos, imp_s[mode], imp_side, P, True, mask,
                                       grounded)  # fmt: skip
        if flag != R_NONE:
            return kind, e_th, e_idx, flag
        if j >= 0:
            kind = np.int64(2) if grounded[j] else np.int64(1)
            e_th = theta
            e_idx = j
    m = th.shape[0]
    user = False
    for k in range(n_ev):
        rearm[k] = np.inf
        if ev_active[mode, k] and ev_impact[k] < 0:
            user = True
    if user:
        for i in range(m):
            _dense_eval(ybuf, th[i], y0, F)
            _call_surfaces(surf_f, t + th[i] * h, ybuf, p, mode, gbuf)
            for k in range(n_ev):
                G[i, k] = gbuf[k]
        for k in range(n_ev):
            if not ev_active[mode, k] or ev_impact[k] >= 0:
                continue
            i0 = 1
            if not armed[k]:
                i0 = m
                for i in range(m):
                    if abs(G[i, k]) > arm_tol[k]:
                        rearm[k] = th[i]
                        i0 = i + 1
                        break
            for i in range(i0, m):
                if kind != 0 and th[i - 1] > e_th:
                    break
                if _crosses(G[i - 1, k], G[i, k], ev_dir[k]):
                    root, flag = brentq_surface(th[i - 1], th[i], G[i - 1, k], G[i, k], t, h, y0,
                                                F, k, surf_f, p, mode, ybuf, gbuf)  # fmt: skip
                    if flag != R_NONE:
                        return kind, e_th, e_idx, flag
                    if kind == 0 or root < e_th:
                        kind = np.int64(4)
                        e_th = root
                        e_idx = k
                    break
    if st[_NREST] > 0:
        gs = np.empty(m)
        for j in range(imp_pos.shape[0]):
            if not resting[j]:
                continue
            for i in range(m):
                gs[i] = _release_at(th[i], t, h, y0, F, j, imp_side[j], ybuf, abuf, um, hist)
                if not math.isfinite(gs[i]):
                    return kind, e_th, e_idx, R_NONFINITE
            root = -1.0
            for i in range(1, m):
                if kind != 0 and th[i - 1] > e_th:
                    break
                if gs[i] <= 0.0 and gs[i - 1] > 0.0:
                    root, flag = brentq_release(th[i - 1], th[i], gs[i - 1], gs[i], t, h, y0, F,
                                                j, imp_side[j], ybuf, abuf, um, hist)  # fmt: skip
                    if flag != R_NONE:
                        return kind, e_th, e_idx, flag
                    break
                if gs[i] <= 0.0 and gs[i - 1] <= 0.0 and i == 1:
                    root = 0.0
                    break
            if root >= 0.0 and (kind == 0 or root < e_th):
                kind = np.int64(3)
                e_th = root
                e_idx = j
    return kind, e_th, e_idx, R_NONE


# --- the step that ends at an event --------------------------------------------------------------
@_jit
def brentq_gap(xa, xb, t, y, f0, d, sd, pos, K, ys, y_new, tab, rtol, atol, um, hist, cnt):
    """_kernels.brentq_gap: scipy's brentq on the gap at the end of a real step of length q."""
    xtol = 1e-16 * max(1.0, t)
    r_tol = 1e-15
    xpre = xa
    xcur = xb
    xblk = 0.0
    fblk = 0.0
    spre = 0.0
    scur = 0.0
    rk_step(t, y, f0, xpre, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
    fpre = sd * (pos - y_new[d])
    rk_step(t, y, f0, xcur, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
    fcur = sd * (pos - y_new[d])
    if fpre == 0.0:
        return xpre, R_NONE
    if fcur == 0.0:
        return xcur, R_NONE
    if _signbit(fpre) == _signbit(fcur):
        return 0.0, R_BRACKET
    for _ in range(100):
        done, xpre, xcur, xblk, fpre, fcur, fblk, spre, scur = _brent_iteration(
            xpre, xcur, xblk, fpre, fcur, fblk, spre, scur, xtol, r_tol
        )
        if done:
            return xcur, R_NONE
        rk_step(t, y, f0, xcur, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
        fcur = sd * (pos - y_new[d])
    return xcur, R_NOCONV


@_jit
def refine_impact(t, y, f0, h_guess, d, sd, pos, h_full, K, ys, y_new, tab, rtol, atol, um,
                  hist, cnt, nt):  # fmt: skip
    """_Integrator.refine_impact: (h, flag); K and y_new hold the step of length h on return.

    ``d`` is the position state, ``d + dv`` would be wrong for a general model: the velocity
    of the stop's position is read from the rhs (K[_NS][d], its derivative at the step's end).
    """
    hh = h_guess
    tol = 4e-16 * max(1.0, abs(pos))
    for _ in range(8):
        rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
        g = sd * (pos - y_new[d])
        u = sd * K[_NS, d]
        if abs(g) <= tol:
            return hh, R_NONE
        if u <= 0.0:
            break
        step = g / u
        hh = min(max(hh + step, 0.0), h_full)
        if abs(step) <= 1e-16 * max(1.0, t):
            rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
            return hh, R_NONE
    rk_step(t, y, f0, h_full, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
    if sd * (pos - y_new[d]) > 0.0:  # the real step does not reach the stop: the interpolant's
        rk_step(t, y, f0, h_guess, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
        return h_guess, R_NONE
    lo = 0.0
    if not sd * (pos - y[d]) > 0.0:  # _Integrator.bracket_start
        q = h_guess
        for _ in range(nt):
            q *= 0.5
            rk_step(t, y, f0, q, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
            if sd * (pos - y_new[d]) > 0:
                lo = q
                break
    hh, flag = brentq_gap(lo, h_full, t, y, f0, d, sd, pos, K, ys, y_new, tab, rtol, atol, um,
                          hist, cnt)  # fmt: skip
    if flag != R_NONE:
        return hh, flag
    rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
    return hh, R_NONE


@_jit
def refine_surface(t, y, f0, theta, h, k, K, ys, y_new, F, tab, rtol, atol, surf_f, um, hist,
                   cnt, ybuf, gbuf):  # fmt: skip
    """The length of the real step from (t, y) that ends on surface k; (hh, residual g_k).

    Newton's method on the step's length, started at the interpolant's root theta h, with the
    slope of g_k along the interpolant at that root (a central difference): the surface is then
    zero to rounding at the event, not only to the interpolant's error, so the event does not
    fire again at the restart. Eight iterations at most; the best length found is kept.
    """
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, ip, iv, resting = um
    mode = st[_MODE]
    dth = 1e-6
    a = max(theta - dth, 0.0)
    b = min(theta + dth, 1.0)
    slope = 0.0
    if b > a:
        ga = _surface_at(a, t, h, y, F, k, surf_f, p, mode, ybuf, gbuf)
        gb = _surface_at(b, t, h, y, F, k, surf_f, p, mode, ybuf, gbuf)
        slope = (gb - ga) / ((b - a) * h)
    hh = theta * h
    best_h = hh
    best_g = np.inf
    for _ in range(8):
        if not hh > 0.0:
            break
        rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
        _call_surfaces(surf_f, t + hh, y_new, p, mode, gbuf)
        g = gbuf[k]
        if not math.isfinite(g):
            break
        if abs(g) < best_g:
            best_g = abs(g)
            best_h = hh
        if g == 0.0 or not (slope != 0.0 and math.isfinite(slope)):
            break
        step = -g / slope
        new = min(max(hh + step, 0.0), h)
        if abs(new - hh) <= 1e-16 * max(1.0, abs(t)):
            break
        hh = new
    if best_h > 0.0:
        rk_step(t, y, f0, best_h, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
    return best_h, best_g


# --- event actions -------------------------------------------------------------------------------
@_jit
def _push(a, na, row):
    """Append ``row`` to a[:na[0]] (growing it); returns the array."""
    i = na[0]
    if i == a.shape[0]:
        a = _grow2(a)
    for c in range(row.shape[0]):
        a[i, c] = row[c]
    na[0] = i + 1
    return a


@_jit
def _add_jumps(heap, nbh, t, tau, depth):
    """_Integrator.add_jump for every delay: the breakpoints t + j tau_i, j = 1 .. depth."""
    for d in range(tau.shape[0]):
        for jj in range(1, depth + 1):
            heap = _heap_push(heap, nbh[0], t + jj * tau[d])
            nbh[0] += 1
    return heap


@_jit
def _lift(y, grounded, imp_pos, imp_s, imp_side):
    """_Integrator.lift: a state that has left a stop it lay on by the tolerance is free."""
    for j in range(grounded.shape[0]):
        if grounded[j]:
            pos = imp_s[j]
            if imp_side[j] * (pos - y[imp_pos[j]]) > 1e-14 * max(1.0, abs(pos)):
                grounded[j] = False


@_jit
def _accumulation_point(t, j, rimp, nimp, last_block, pc, pos, R, rtol, atol):
    """_Integrator.accumulation_point: t_inf of the chatter sequence at stop j, else NaN.

    ``last_block``: the time of the last event that breaks a sequence (a mode event or a
    user event other than a declared impact).
    """
    n = nimp[0]
    if n < 3:
        return math.nan
    t0 = rimp[n - 3, 0]
    t1 = rimp[n - 2, 0]
    if rimp[n - 3, 2] != j or rimp[n - 2, 2] != j:
        return math.nan
    if rimp[n - 3, 4] == 0.0 or rimp[n - 2, 4] == 0.0:
        return math.nan
    if last_block >= t0:
        return math.nan
    if pc[0] != 0.0 and pc[3] >= t0:
        return math.nan
    v1 = rimp[n - 2, 3]
    vm = rimp[n - 1, 3]
    tol = atol + rtol * abs(pos)
    return _accum(t0, t1, t, v1, vm, R, tol)


@_jit
def impact(t, y, j, touchdown, imp, um, hist, rec, ctrl, abuf, rbuf):
    """_Integrator.impact at declared stop j (y changed in place); returns (rec, recorded).

    Newton's law v -> -R v with the position put on the stop; the end of a chatter sequence
    (accumulation, or the first impact slower than chatter_velocity), a plastic impact or a
    touchdown rests the state on the stop if the free acceleration presses it there.
    ``recorded``: whether a row went into the impact table (a real approach).
    """
    imp_pos, imp_vel, imp_side, imp_s, imp_R = imp[0], imp[5], imp[2], imp[1], imp[6]
    rimp, nimp, ev, evn, pc, grounded, last_block = rec
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, ip, iv, resting = um
    rtol, atol, chatter_v, accumulation = ctrl[0], ctrl[1], ctrl[6], ctrl[12]
    mode = st[_MODE]
    sd = imp_side[j]
    pos = imp_s[mode, j]
    R = imp_R[mode, j]
    d = imp_pos[j]
    dv = imp_vel[j]
    vm = sd * y[dv]
    y[d] = pos
    slow = vm <= chatter_v
    recorded = False
    if touchdown or (slow and vm <= 0.0):
        vp = 0.0
        if vm > 0.0:
            rbuf[0], rbuf[1], rbuf[2], rbuf[3], rbuf[4] = t, d, j, vm, -0.0
            rimp = _push(rimp, nimp, rbuf)
            recorded = True
    else:
        vp = -R * vm
        rbuf[0], rbuf[1], rbuf[2], rbuf[3], rbuf[4] = t, d, j, vm, vp
        rimp = _push(rimp, nimp, rbuf)
        recorded = True
    y[dv] = sd * vp
    t_inf = math.nan
    if accumulation != 0.0 and not (slow or touchdown) and R > 0.0:
        t_inf = _accumulation_point(t, j, rimp, nimp, last_block[0], pc, pos, R, rtol, atol)
    accumulates = not math.isnan(t_inf)
    if slow or touchdown or R == 0.0 or accumulates:
        y[dv] = 0.0
        pressed = sd * free_accel(t, y, j, abuf, um, hist) >= 0.0
        if pressed:
            resting[j] = True
            st[_NREST] += 1
            grounded[j] = False
            if accumulates:
                pc[0], pc[1], pc[2], pc[3] = 1.0, t_inf, float(j), t
            else:
                chatter = slow and vm > 0.0 and R > 0 and not touchdown
                ev = _event(ev, evn, pc, t, EV_CHATTER if chatter else EV_CONTACT, j)
                last_block[0] = t
        elif accumulates:
            y[dv] = sd * vp
            grounded[j] = False
        else:
            grounded[j] = True
    else:
        grounded[j] = False
    return (rimp, nimp, ev, evn, pc, grounded, last_block), recorded


@_jit
def settle(t, y, n_iter, imp, um, hist, rec, abuf):
    """_Integrator.settle for declared stops: release the ones the motion no longer presses."""
    imp_side = imp[2]
    rimp, nimp, ev, evn, pc, grounded, last_block = rec
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, ip, iv, resting = um
    for _ in range(n_iter):
        changed = False
        if st[_NREST] > 0:
            for j in range(resting.shape[0]):
                if resting[j] and imp_side[j] * free_accel(t, y, j, abuf, um, hist) < 0.0:
                    resting[j] = False
                    st[_NREST] -= 1
                    ev = _event(ev, evn, pc, t, EV_RELEASE, j)
                    last_block[0] = t
                    grounded[j] = True
                    changed = True
                    break
        if not changed:
            break
    return (rimp, nimp, ev, evn, pc, grounded, last_block)


@_jit
def user_event(t, y, k, evt, imp, P, um, uev, nuev, ubuf, ybuf, jump_f):
    """Event k's jump map and mode switch at t (y changed in place); returns uev.

    The record (t, k, mode before, mode after, y before, y after) goes into ``uev``. A state
    resting on a declared stop whose position or velocity the jump moves is released (by the
    caller, which sees ``resting`` and the state).
    """
    ev_mode_after, ev_has_jump = evt[3], evt[4]
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, ip, iv, resting = um
    n = y.shape[0]
    m0 = st[_MODE]
    for c in range(n):
        ybuf[c] = y[c]
    if ev_has_jump[k]:
        _call_jump(jump_f, k, t, ybuf, p, y)
    m1 = m0 if ev_mode_after[k] < 0 else ev_mode_after[k]
    if m1 != m0:
        st[_MODE] = m1
        for c in range(p.shape[0]):
            p[c] = P[m1, c]
    ubuf[0] = t
    ubuf[1] = k
    ubuf[2] = m0
    ubuf[3] = m1
    for c in range(n):
        ubuf[4 + c] = ybuf[c]
        ubuf[4 + n + c] = y[c]
    return _push(uev, nuev, ubuf)


@_jit
def _unhold(t, y, imp, um, rec):
    """Declared stops whose resting state a jump map has moved are released (a kick's unhold)."""
    imp_pos, imp_s, imp_vel = imp[0], imp[1], imp[5]
    rimp, nimp, ev, evn, pc, grounded, last_block = rec
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, ip, iv, resting = um
    for j in range(resting.shape[0]):
        if resting[j] and (y[imp_pos[j]] != imp_s[st[_MODE], j] or y[imp_vel[j]] != 0.0):
            resting[j] = False
            st[_NREST] -= 1
            ev = _event(ev, evn, pc, t, EV_RELEASE, j)
            last_block[0] = t
    return (rimp, nimp, ev, evn, pc, grounded, last_block)


@_jit
def at_event(t, y, kind, idx, evt, imp, P, um, hist, rec, uev, nuev, heap, nbh, ctrl, bufs,
             jump_f, armed, arm_tol, surf_f):  # fmt: skip
    """The event a step ended at, as in _Integrator.run; returns (rec, uev, heap, terminal).

    The pending 'chatter' event if due, lift, the event's action (a release; a declared impact,
    with its user record, mode switch and breakpoints; a user event), settle. ``terminal``: the
    index of the terminal event that ends the run here, -1 for none.
    """
    ev_terminal = evt[5]
    imp_pos, imp_s, imp_side, imp_event = imp[0], imp[1], imp[2], imp[3]
    abuf, rbuf, ubuf, ybuf, gbuf = bufs
    rimp, nimp, ev, evn, pc, grounded, last_block = rec
    rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, ip, iv, resting = um
    depth = np.int64(ctrl[5])
    terminal = np.int64(-1)
    if pc[0] != 0.0 and t >= pc[1]:
        ev = _flush(ev, evn, pc, t)
    _lift(y, grounded, imp_pos, imp_s[st[_MODE]], imp_side)
    rec = (rimp, nimp, ev, evn, pc, grounded, last_block)
    if kind == 3:
        resting[idx] = False
        st[_NREST] -= 1
        ev = _event(ev, evn, pc, t, EV_RELEASE, idx)
        last_block[0] = t
        grounded[idx] = True
        rec = (rimp, nimp, ev, evn, pc, grounded, last_block)
    elif kind == 1 or kind == 2:
        k = imp_event[idx]
        for c in range(y.shape[0]):
            ybuf[c] = y[c]
        m0 = st[_MODE]
        rec, recorded = impact(t, y, idx, kind == 2, imp, um, hist, rec, ctrl, abuf, rbuf)
        if recorded:
            if ev_terminal[k]:
                for c in range(y.shape[0]):
                    y[c] = ybuf[c]
                terminal = k
            evt_mode = evt[3][k]
            m1 = m0 if evt_mode < 0 else evt_mode
            ubuf[0], ubuf[1], ubuf[2], ubuf[3] = t, k, m0, m1
            for c in range(y.shape[0]):
                ubuf[4 + c] = ybuf[c]
                ubuf[4 + y.shape[0] + c] = y[c]
            uev = _push(uev, nuev, ubuf)
            if m1 != m0:
                st[_MODE] = m1
                for c in range(p.shape[0]):
                    p[c] = P[m1, c]
        heap = _add_jumps(heap, nbh, t, tau, depth)
    else:
        k = idx
        if ev_terminal[k]:
            ubuf[0], ubuf[1], ubuf[2], ubuf[3] = t, k, st[_MODE], st[_MODE]
            for c in range(y.shape[0]):
                ubuf[4 + c] = y[c]
                ubuf[4 + y.shape[0] + c] = y[c]
            uev = _push(uev, nuev, ubuf)
            return rec, uev, heap, k
        uev = user_event(t, y, k, evt, imp, P, um, uev, nuev, ubuf, ybuf, jump_f)
        rec = (rec[0], rec[1], _flush(rec[2], rec[3], pc, t), rec[3], pc, grounded, last_block)
        last_block[0] = t
        rec = _unhold(t, y, imp, um, rec)
        heap = _add_jumps(heap, nbh, t, tau, depth)
        armed[k] = False
        _call_surfaces(surf_f, t, y, p, st[_MODE], gbuf)
        scale = 1.0
        for c in range(y.shape[0]):
            scale = max(scale, abs(y[c]))
        arm_tol[k] = max(1e3 * abs(gbuf[k]), 1e-13 * scale)
    if terminal >= 0:
        return rec, uev, heap, terminal
    n_settle = 4 + 2 * imp_pos.shape[0]
    rec = settle(t, y, n_settle, imp, um, hist, rec, abuf)
    return rec, uev, heap, terminal


# --- the run -------------------------------------------------------------------------------------
@_entry
def run(t_start, t_end, y_start, y_hist, mode0, callbacks, P, delays, evt, imp, tab, ctrl, th,
        pre_t0, pre_h, pre_Y0, pre_FF, pre_breaks):  # fmt: skip
    """_Integrator.run for a general model: free flight, user events, declared stops.

    ``callbacks = (rhs, surfaces, jump)``; ``P`` (n_modes, n_params) the parameters of each
    mode; ``delays = (tau, slot_state, slot_delay)``; ``evt = (direction, active (n_modes,
    n_events), impact index or -1, mode after or -1, has jump, terminal)``; ``imp = (position
    state, stop position (n_modes, n_imp), side, event index, power matrix, velocity state,
    restitution (n_modes, n_imp))``; ``ctrl`` as in _kernels.run with ctrl[15] the step cap and
    ctrl[16] the cap while resting; ``th`` the event samples; ``pre_*`` the tabulated history
    before t_start and the breakpoints its jumps cause.

    Returns (status, reason, t, y, mode, steps (t0, hs, Y0, FF), impacts (t, dof, stop,
    v_minus, v_plus), mode events (t, kind, stop), user events (t, k, mode before, mode after,
    y before, y after), terminal event or -1, n_fev, n_rejected).
    """
    rhs_f, surf_f, jump_f = callbacks
    tau, s_state, s_delay = delays
    rtol, atol, first_step = ctrl[0], ctrl[1], ctrl[3]
    max_steps, depth = np.int64(ctrl[4]), np.int64(ctrl[5])
    safety, min_factor, max_factor, err_exp = ctrl[7], ctrl[8], ctrl[9], ctrl[10]
    order, max_rejected_row, h_max, h_rest = ctrl[11], ctrl[13], ctrl[15], ctrl[16]
    n_ev = evt[0].shape[0]
    n_imp = imp[0].shape[0]
    dim = y_start.shape[0]
    hist = _start_history(pre_t0, pre_h, pre_Y0, pre_FF, y_hist, dim, 0)
    st = np.zeros(2, np.int64)
    st[_MODE] = mode0
    p = P[mode0].copy()
    dbuf = np.empty(dim)
    yd = np.zeros(max(s_state.shape[0], 1))
    resting = np.zeros(n_imp, np.bool_)
    um = (rhs_f, p, st, tau, s_state, s_delay, dbuf, yd, imp[0], imp[5], resting)
    rimp = np.empty((64, 5))
    nimp = np.zeros(1, np.int64)
    ev = np.empty((16, 3))
    evn = np.zeros(1, np.int64)
    pc = np.zeros(4)
    grounded = np.zeros(n_imp, np.bool_)
    last_block = np.full(1, -np.inf)
    rec = (rimp, nimp, ev, evn, pc, grounded, last_block)
    uev = np.empty((16, 4 + 2 * dim))
    nuev = np.zeros(1, np.int64)
    armed = np.ones(n_ev, np.bool_)
    arm_tol = np.zeros(n_ev)
    rearm = np.full(n_ev, np.inf)
    K = np.empty((_NX, dim))
    F = np.empty((_NP, dim))
    y_new = np.empty(dim)
    ys = np.empty(dim)
    G = np.empty((th.shape[0], max(n_ev, 1)))
    gbuf = np.empty(max(n_ev, 1))
    ybuf = np.empty(dim)
    abuf = np.empty(dim)
    bufs = (abuf, np.empty(5), np.empty(4 + 2 * dim), np.empty(dim), gbuf)
    heap = np.empty(max(16, 4 * depth * max(tau.shape[0], 1)))
    nbh = np.zeros(1, np.int64)
    no_kicks = np.empty(0)
    cnt = np.zeros(2, np.int64)  # n_fev, n_rejected
    y = y_start.copy()
    f0 = np.empty(dim)
    max_stalled = 64 + 8 * (n_imp + n_ev)
    nt = np.int64(ctrl[14])
    t = t_start
    for i in range(pre_breaks.shape[0]):
        heap = _heap_push(heap, nbh[0], pre_breaks[i])
        nbh[0] += 1
    heap = _add_jumps(heap, nbh, t, tau, depth)
    rec = settle(t, y, 4 + 2 * n_imp, imp, um, hist, rec, abuf)
    rhs(f0, t, y, np.int64(1), um, hist, cnt)
    h = initial_step(t, y, f0, h_max, first_step, rtol, atol, order, um, hist, cnt)
    status = ST_SUCCESS
    reason = R_NONE
    terminal = np.int64(-1)
    t_min = 1e-14 * max(1.0, abs(t))
    if first_step <= 0.0 and h < t_min:
        h = min(100.0 * t_min, h_max)
    n_steps = np.int64(0)
    n_stalled = np.int64(0)
    n_rejected_row = np.int64(0)
    h_rejected = np.inf
    while t < t_end:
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
        t_stop = _next_stop(t, t_end, heap, nbh, no_kicks, np.int64(0), tau)
        h = min(h, h_rest if st[_NREST] > 0 else h_max)
        h_proposed = h
        hit_stop = False
        if t + h >= t_stop - 4e-15 * max(1.0, abs(t_stop)) and t_stop - t < h_rejected:
            h = t_stop - t
            hit_stop = True
        tiny = hit_stop and h < t_min
        if h < t_min and not hit_stop:
            status = ST_UNDERFLOW
            break
        if hit_stop and h <= 0.0:
            h = h_proposed
            rhs(f0, t, y, np.int64(1), um, hist, cnt)
            continue
        # rk_step, then dense if the step is accepted (one call: each call binds ~25 arrays)
        err = rk_step_dense(t, y, f0, h, K, ys, y_new, F, tab, rtol, atol, um, hist, cnt,
                            np.int64(2))  # fmt: skip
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
        kind, e_th, e_idx, flag = find_event(t, h, y, F, evt, imp, th, G, gbuf, ybuf, abuf, surf_f,
                                             um, hist, grounded, armed, arm_tol, rearm)  # fmt: skip
        if flag != R_NONE:
            status = ST_NEEDS_PYTHON
            reason = flag
            break
        taken = 1.0 if kind == 0 else e_th
        for k in range(n_ev):
            if not armed[k] and rearm[k] <= taken:
                armed[k] = True
        if kind != 0:
            # the real step that ends at the event (_Integrator.step_to_event)
            if kind == 1:
                hh, flag = refine_impact(t, y, f0, e_th * h, imp[0][e_idx], imp[2][e_idx],
                                         imp[1][st[_MODE], e_idx], h, K, ys, y_new, tab, rtol,
                                         atol, um, hist, cnt, nt)  # fmt: skip
                if flag != R_NONE:
                    status = ST_NEEDS_PYTHON
                    reason = flag
                    break
            elif kind == 4:
                hh, _res = refine_surface(t, y, f0, e_th, h, e_idx, K, ys, y_new, F, tab, rtol,
                                          atol, surf_f, um, hist, cnt, ybuf, gbuf)  # fmt: skip
            else:
                hh = e_th * h
                if hh > 0:
                    rk_step(t, y, f0, hh, K, ys, y_new, tab, rtol, atol, um, hist, cnt)
            t_prev = t
            if t + hh > t:
                dense(t, y, y_new, K, hh, F, ys, tab, um, hist, cnt)
                if not _finite(y_new, F):
                    status = ST_DIVERGED
                    break
                hist = _append(hist, t, hh, y, F)
                for c in range(dim):
                    y[c] = y_new[c]
                n_steps += 1
                t = t + hh
            rec, uev, heap, terminal = at_event(t, y, kind, e_idx, evt, imp, P, um, hist, rec,
                                                uev, nuev, heap, nbh, ctrl, bufs, jump_f, armed,
                                                arm_tol, surf_f)  # fmt: skip
            if terminal >= 0:
                break
            rhs(f0, t, y, np.int64(1), um, hist, cnt)
            n_stalled = n_stalled + 1 if t == t_prev else 0
            if n_stalled > max_stalled:
                status = ST_STALLED
                break
            f = _step_factor(err, safety, max_factor, err_exp)
            h = _next_step(h, f, hit_stop, tiny, h_proposed, max_factor)
            continue
        hist = _append(hist, t, h, y, F)
        n_steps += 1
        t = t_stop if hit_stop else t + h
        for c in range(dim):
            y[c] = y_new[c]
            f0[c] = K[_NS, c]
        n_stalled = 0
        pc = rec[4]
        if pc[0] != 0.0 and t >= pc[1]:
            rec = (rec[0], rec[1], _flush(rec[2], rec[3], pc, t), rec[3], pc, rec[5], rec[6])
        _lift(y, grounded, imp[0], imp[1][st[_MODE]], imp[2])
        f = _step_factor(err, safety, max_factor, err_exp)
        h_next = _next_step(h, f, hit_stop, tiny, h_proposed, max_factor)  # integrator.next_step
        if hit_stop:
            rhs(f0, t, y, np.int64(1), um, hist, cnt)  # the first stage from the right
        h = h_next
    rimp, nimp, ev, evn, pc, grounded, last_block = rec
    if status != ST_NEEDS_PYTHON:
        ev = _flush(ev, evn, pc, t)
    t0, hs, Y0, FF, nhist, _yh = hist
    npre = pre_t0.shape[0]
    nh = nhist[0]
    return (status, reason, t, y, st[_MODE], t0[npre:nh].copy(), hs[npre:nh].copy(),
            Y0[npre:nh].copy(), FF[npre:nh].copy(), rimp[: nimp[0]].copy(), ev[: evn[0]].copy(),
            uev[: nuev[0]].copy(), terminal, cnt[0], cnt[1])  # fmt: skip


if not PYTHON_TWIN:
    # the general kernels share the built-in ones' cache directory (the user's cache)
    _k.use_user_cache(globals())
