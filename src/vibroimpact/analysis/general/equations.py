"""A general model's equations and their derivatives, derived symbolically with sympy.

For each mode the right-hand side f(t, y, yd; p) (``yd``: one slot per distinct delayed state
``y_i(t - tau)``), its Jacobians df/dy and df/dyd, each event's surface g(t, y; p) with its
gradient and dg/dt, and each jump map h(t, y; p) with its Jacobian and dh/dt are built once
from the model's parsed expressions and turned into numerical functions by
:func:`sympy.lambdify`. Parameter values are an argument (a vector in the model's order), so
continuation changes them without parsing the model again.

Also here: the orbit's period read from the model (an expression of the parameters, or the
forcing's period found in the equations) and the check that every delay is an integer
multiple of it, which is what makes the delayed slots equal the current state on the orbit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ...errors import ParameterError
from ...models.expressions import ModelDefinitionError, Names, parse_expression
from ...models.general import GeneralModel

__all__ = ["ModelEquations", "Slot", "is_autonomous", "model_period", "delay_multiples"]

_T = sp.Symbol("t", real=True)


@dataclass(frozen=True)
class Slot:
    """A delayed slot: the state ``state`` at t - ``delay`` (an expression of the parameters)."""

    state: int
    delay: sp.Expr
    symbol: sp.Symbol


def _lambdify(args, expr):
    return sp.lambdify(args, expr, modules="math")


def _matrix_function(args, rows):
    """Return a function of ``args`` giving ``rows`` (lists of expressions) as an array."""
    flat = [e for row in rows for e in row]
    shape = (len(rows), len(rows[0]) if rows else 0)
    fn = _lambdify(args, flat)
    if not flat:
        return lambda *a: np.zeros(shape)
    return lambda *a: np.array(fn(*a), dtype=float).reshape(shape)


class ModelEquations:
    """The model's functions and their derivatives as numerical functions.

    Parameters
    ----------
    model : GeneralModel
        The model.

    Notes
    -----
    Every function takes ``(t, y, yd, p)`` or ``(t, y, p)`` with ``y`` of shape (n,), ``yd``
    of shape (n_slots,) and ``p`` the parameter vector (:meth:`parameter_vector`) of the
    mode in force.
    """

    def __init__(self, model: GeneralModel):
        self.model = model
        self.n = model.n_states
        self.names = tuple(model.parameters())
        ys = [sp.Symbol(s, real=True) for s in model.states]
        ps = [sp.Symbol(s, real=True) for s in self.names]
        self.y_symbols, self.p_symbols = ys, ps
        self.slots: list[Slot] = []

        def slot_of(d) -> sp.Symbol:
            i = model.states.index(d.state)
            for s in self.slots:
                if s.state == i and sp.simplify(s.delay - d.delay) == 0:
                    return s.symbol
            s = Slot(i, d.delay, sp.Symbol(f"_yd{len(self.slots)}", real=True))
            self.slots.append(s)
            return s.symbol

        rhs = []
        for md in model.modes:
            over = dict(md.rhs)
            exprs = []
            for i, e in enumerate(model.rhs):
                e = over.get(i, e)
                exprs.append(e.expr.xreplace({d.symbol: slot_of(d) for d in e.delayed}))
            rhs.append(exprs)
        yd = [s.symbol for s in self.slots]
        self.rhs_exprs = rhs
        a4, a3 = (_T, ys, yd, ps), (_T, ys, ps)
        self._f = [_matrix_function(a4, [[e] for e in r]) for r in rhs]
        self._A = [_matrix_function(a4, [[sp.diff(e, y) for y in ys] for e in r]) for r in rhs]
        self._B = [_matrix_function(a4, [[sp.diff(e, s) for s in yd] for e in r]) for r in rhs]
        # on an orbit whose delays are multiples of its period each slot is the current state
        on_orbit = {s.symbol: ys[s.state] for s in self.slots}
        sub = [[e.xreplace(on_orbit) for e in r] for r in rhs]
        self._f0 = [_matrix_function(a3, [[e] for e in r]) for r in sub]
        jac0 = [[[sp.diff(e, y) for y in ys] for e in r] for r in sub]
        self._A0 = [_matrix_function(a3, J) for J in jac0]
        # the flow and the flow with its variational equations as one flat function each
        # (one call per solver stage: the integration's cost is these calls)
        n = len(ys)
        phi = [sp.Symbol(f"_phi{i}", real=True) for i in range(n * n)]
        self._flat = [_lambdify((_T, ys, ps), list(r)) for r in sub]
        self._var = []
        for r, J in zip(sub, jac0, strict=True):
            prod = [
                sum((J[i][q] * phi[q * n + j] for q in range(n)), sp.Integer(0))
                for i in range(n)
                for j in range(n)
            ]
            self._var.append(_lambdify((_T, [*ys, *phi], ps), [*r, *prod]))
        self._g, self._dg, self._gt, self._h, self._Jh, self._ht = [], [], [], [], [], []
        for ev in model.events:
            g = ev.surface.expr
            self._g.append(_lambdify(a3, g))
            self._dg.append(_matrix_function(a3, [[sp.diff(g, y) for y in ys]]))
            self._gt.append(_lambdify(a3, sp.diff(g, _T)))
            new = list(ys)
            for i, e in ev.jump:
                new[i] = e.expr
            self._h.append(_matrix_function(a3, [[e] for e in new]))
            self._Jh.append(_matrix_function(a3, [[sp.diff(e, y) for y in ys] for e in new]))
            self._ht.append(_matrix_function(a3, [[sp.diff(e, _T)] for e in new]))
        self.autonomous = not any(_T in e.free_symbols for r in rhs for e in r) and not any(
            _T in ev.surface.expr.free_symbols for ev in model.events
        )

    # --- values ---------------------------------------------------------------------------
    def parameter_vector(self, mode: int, values: Mapping[str, float] | None = None) -> list:
        """Return the parameter vector in force in ``mode`` (mode settings override ``values``)."""
        base = dict(self.model.parameters() if values is None else values)
        base.update(dict(self.model.modes[mode].parameters))
        return [float(base[k]) for k in self.names]

    def slot_delays(self, values: Mapping[str, float]) -> list[float]:
        """Return each delayed slot's delay for the parameter ``values``."""
        subs = {sp.Symbol(k, real=True): float(v) for k, v in values.items()}
        return [float(s.delay.xreplace(subs)) for s in self.slots]

    def f(self, mode, t, y, yd, p) -> np.ndarray:
        """Return f(t, y, yd), shape (n,)."""
        return self._f[mode](t, y, yd, p)[:, 0]

    def A(self, mode, t, y, yd, p) -> np.ndarray:
        """Return df/dy, shape (n, n)."""
        return self._A[mode](t, y, yd, p)

    def B(self, mode, t, y, yd, p) -> np.ndarray:
        """Return df/dyd, shape (n, n_slots)."""
        return self._B[mode](t, y, yd, p)

    def f_orbit(self, mode, t, y, p) -> np.ndarray:
        """Return f with every delayed slot replaced by the current state, shape (n,)."""
        return self._f0[mode](t, y, p)[:, 0]

    def flow_rhs(self, mode: int, variational: bool):
        """Return u -> u' for the flow (u = y) or with its variational equations (y, Phi)."""
        fn = (self._var if variational else self._flat)[mode]
        return lambda t, u, p: np.array(fn(t, u, p), dtype=float)

    def A_orbit(self, mode, t, y, p) -> np.ndarray:
        """Return the Jacobian of :meth:`f_orbit`, shape (n, n)."""
        return self._A0[mode](t, y, p)

    def g(self, k, t, y, p) -> float:
        """Return event k's surface g_k(t, y)."""
        return float(self._g[k](t, y, p))

    def grad_g(self, k, t, y, p) -> np.ndarray:
        """Return dg_k/dy, shape (n,)."""
        return self._dg[k](t, y, p)[0]

    def g_t(self, k, t, y, p) -> float:
        """Return dg_k/dt."""
        return float(self._gt[k](t, y, p))

    def h(self, k, t, y, p) -> np.ndarray:
        """Return event k's jump map h_k(t, y), shape (n,) (the identity where it has none)."""
        return self._h[k](t, y, p)[:, 0]

    def Jh(self, k, t, y, p) -> np.ndarray:
        """Return dh_k/dy, shape (n, n)."""
        return self._Jh[k](t, y, p)

    def h_t(self, k, t, y, p) -> np.ndarray:
        """Return dh_k/dt, shape (n,)."""
        return self._ht[k](t, y, p)[:, 0]

    def delayed_slots_on_orbit(self, y) -> list[float]:
        """Return the slots' values when each equals the current state ``y``."""
        return [float(y[s.state]) for s in self.slots]


def is_autonomous(model: GeneralModel) -> bool:
    """Return whether ``t`` appears nowhere in the model's right-hand sides, surfaces and jumps."""
    exprs = [e.expr for e in model.rhs] + [e.expr for md in model.modes for _, e in md.rhs]
    exprs += [ev.surface.expr for ev in model.events]
    exprs += [e.expr for ev in model.events for _, e in ev.jump]
    return not any(_T in e.free_symbols for e in exprs)


def model_period(
    model: GeneralModel, period: float | str | None, autonomous_ok: bool = False
) -> sp.Expr | None:
    """Return the forcing period as an expression of the parameters.

    Parameters
    ----------
    model : GeneralModel
        The model.
    period : float, str or None
        A number, an expression of the parameters and delays (e.g. ``"2*pi/w"`` or ``"T"``),
        or None: the period of the harmonic terms sin(a t + b), cos(a t + b) of the
        right-hand sides (the largest of the a's must divide the others' periods).

    autonomous_ok : bool
        For an autonomous model (no ``t`` in it) return ``period`` as the estimate of the
        unknown period (None when not given) instead of raising.

    Returns
    -------
    sympy.Expr or None

    Raises
    ------
    ParameterError
        When the model is autonomous (and not ``autonomous_ok``) or no period can be read.
    """
    exprs = [e.expr for e in model.rhs] + [e.expr for md in model.modes for _, e in md.rhs]
    exprs += [ev.surface.expr for ev in model.events]
    autonomous = is_autonomous(model)
    if autonomous and not autonomous_ok:
        raise ParameterError(
            "model",
            model.source or "(general model)",
            "the model is autonomous (no t in its equations): this analysis needs a forcing "
            "period (find_general_orbit handles autonomous orbits with events)",
        )
    if autonomous and period is None:
        return None
    pnames = tuple(model.parameters())
    if period is not None:
        if isinstance(period, (int, float)) and not isinstance(period, bool):
            if not (math.isfinite(period) and period > 0):
                raise ParameterError("period", period, "a finite number > 0")
            return sp.Float(period)
        names = Names(
            parameters=pnames, delays={k: e.expr for k, e in model.delays}, time=False,
            delayed=False,
        )  # fmt: skip
        try:
            return parse_expression(period, names, field="period", source=model.source).expr
        except ModelDefinitionError as exc:
            raise ParameterError("period", period, exc.problem) from None
    freqs = set()
    for e in exprs:
        for fn in e.atoms(sp.sin, sp.cos):
            arg = sp.expand(fn.args[0])
            if _T not in arg.free_symbols:
                continue
            a = sp.diff(arg, _T)
            if _T in a.free_symbols or sp.diff(arg, _T, 2) != 0:
                continue
            freqs.add(sp.simplify(sp.Abs(a)))
    if not freqs:
        raise ParameterError(
            "period",
            None,
            "no harmonic forcing sin(a*t), cos(a*t) found in the equations: give period= "
            "(a number or an expression of the parameters)",
        )
    values = {sp.Symbol(k, real=True): v for k, v in model.parameters().items()}
    num = {f: float(f.xreplace(values)) for f in freqs}
    base = min(num, key=lambda f: num[f])
    for f, v in num.items():
        ratio = v / num[base]
        if abs(ratio - round(ratio)) > 1e-9:
            raise ParameterError(
                "period",
                None,
                f"the forcing frequencies {base} and {f} are not integer multiples of one "
                "another: give period=",
            )
    return 2 * sp.pi / base


def delay_multiples(eqs: ModelEquations, values: Mapping[str, float], period: float) -> list[int]:
    """Return k_i = tau_i / P for every delayed slot; raise if a delay is not a multiple of P.

    On a P-periodic orbit y(t - k P) = y(t), so each delayed slot equals the current state and
    the orbit is that of the ODE with the slots replaced (exactly). Other delays need a
    delay-differential orbit, which is not implemented.
    """
    out = []
    for s, d in zip(eqs.slots, eqs.slot_delays(values), strict=True):
        k = d / period
        if round(k) < 1 or abs(k - round(k)) > 1e-9:
            name = f"{eqs.model.states[s.state]}(t - {s.delay})"
            raise ParameterError(
                "delay",
                d,
                f"the delay of {name} is {d:.12g}, not an integer multiple of the orbit's "
                f"period {period:.12g} (ratio {k:.9g}): only then is the delayed state the "
                "current one on the orbit; for other delays use find_dde_orbit (the "
                "collocated orbit of the delay equation)",
            )
        out.append(int(round(k)))
    return out
