"""A general model's equations as Python functions (issue 12).

:meth:`GeneralModel.from_functions <vibroimpact.models.general.GeneralModel.from_functions>`
takes the right-hand side as a Python function of the time, the state, the delayed states and
the parameters, in the order of scipy's ``fun(t, y)`` with MATLAB dde23's ``Z`` (the states
at the declared lags) and DelayDiffEq.jl's ``p``::

    def rhs(t, y, yd, p):
        return (y.v, -p.c*y.v - p.k*y.x + p.F*cos(p.w*t) + p.q*(y.v - yd.T.v))

* ``y`` is the state: ``y.x`` by name, ``y[0]`` by index, or unpacked (``x, v = y``).
* ``yd`` holds the delayed states, one per declared delay: ``yd.T`` is the state at
  ``t - T`` (so ``yd.T.v`` is ``v(t - T)``), also ``yd[0]`` in the order the delays are
  declared.
* ``p`` holds the parameters by name (``p.c``).
* It returns the derivatives: a tuple or list in the order of the states, or a dict by name.

Event surfaces are functions ``surface(t, y, p)`` returning g, jump maps ``jump(t, y, p)``
returning the new values (a dict of the states that change, or the whole state).

There are two ways to run such a function:

* ``method="trace"`` (the default): the function is called once with sympy symbols in place
  of the numbers, and the expression it builds is printed in the text form of
  :mod:`vibroimpact.models.expressions`. The model is then exactly the model written with
  those strings: compiled, Python twin, solve_ivp oracle, symbolic Jacobians for the orbit
  analysis, files that store and rebuild it. The math functions must accept symbols: use
  this module's (``from vibroimpact.models.functions import cos, where, ...``), or ``math``
  and ``numpy`` (their functions are swapped for sympy's while tracing), or sympy's. A Python
  ``if`` on a state cannot be traced (use :func:`where`); the error says so.
* ``method="numba"``: the function is compiled as it is by ``numba.njit`` and called by the
  engines (see :mod:`vibroimpact.engine.usercode`). ``if``, loops and any numba-compilable
  code work; the orbit analysis then differentiates it by finite differences, and a file
  cannot store the model (saving one raises). The model pickles (to a sweep's worker
  processes) by reference to its right-hand side functions and the traced text of the rest
  (:func:`reduce_numba_model`): the functions must be defined at module level.
"""

from __future__ import annotations

import builtins
import inspect
import math
import sys
import types
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sp
from sympy.printing.str import StrPrinter

from ..errors import ParameterError
from .expressions import ModelDefinitionError, Names, parse_expression

__all__ = [
    "FunctionModelError",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "atan2",
    "sinh",
    "cosh",
    "tanh",
    "exp",
    "log",
    "sqrt",
    "abs",
    "sign",
    "minimum",
    "maximum",
    "where",
    "pi",
]

pi = math.pi


class FunctionModelError(ModelDefinitionError, ParameterError):
    """A user function cannot define the model: names the function and the problem.

    Both a :class:`~vibroimpact.models.expressions.ModelDefinitionError` (as every error of a
    model's definition) and a :class:`~vibroimpact.errors.ParameterError` (the function is
    the parameter).
    """

    def __init__(self, source: str, field: str, problem: str):
        self.source, self.field, self.problem = source, field, problem
        self.name, self.value, self.valid = field, None, problem
        where = f"{source}: {field}" if source else field
        Exception.__init__(self, f"{where}: {problem}")


# --- the math functions: sympy while traced, math on numbers, numba when compiled -----------
def _is_symbolic(args: tuple) -> bool:
    return any(isinstance(a, sp.Basic) for a in args)


def _sign_number(x: float) -> float:
    return float(x > 0.0) - float(x < 0.0)


def _where_number(condition: Any, a: float, b: float) -> float:
    return a if condition else b


def _where_symbolic(condition: Any, a: Any, b: Any) -> sp.Expr:
    if not isinstance(condition, sp.core.relational.Relational) or isinstance(
        condition, (sp.Eq, sp.Ne)
    ):
        raise TypeError(
            "where(condition, a, b) needs one comparison <, <=, > or >= of traced values as "
            f"its condition, got {condition!r}"
        )
    return sp.Piecewise((sp.sympify(a), condition), (sp.sympify(b), True))


def _sym_min(*args: Any) -> sp.Expr:
    return sp.Min(*args)


def _sym_max(*args: Any) -> sp.Expr:
    return sp.Max(*args)


#: name: (sympy function, function on numbers, numpy's name)
_TABLE: dict[str, tuple[Callable, Callable, str | None]] = {
    "sin": (sp.sin, math.sin, "sin"),
    "cos": (sp.cos, math.cos, "cos"),
    "tan": (sp.tan, math.tan, "tan"),
    "asin": (sp.asin, math.asin, "arcsin"),
    "acos": (sp.acos, math.acos, "arccos"),
    "atan": (sp.atan, math.atan, "arctan"),
    "atan2": (sp.atan2, math.atan2, "arctan2"),
    "sinh": (sp.sinh, math.sinh, "sinh"),
    "cosh": (sp.cosh, math.cosh, "cosh"),
    "tanh": (sp.tanh, math.tanh, "tanh"),
    "exp": (sp.exp, math.exp, "exp"),
    "log": (sp.log, math.log, "log"),
    "sqrt": (sp.sqrt, math.sqrt, "sqrt"),
    "abs": (sp.Abs, builtins.abs, "abs"),
    "sign": (sp.sign, _sign_number, "sign"),
    "minimum": (_sym_min, builtins.min, "minimum"),
    "maximum": (_sym_max, builtins.max, "maximum"),
    "where": (_where_symbolic, _where_number, "where"),
}


def _dispatcher(name: str, symbolic: Callable, numeric: Callable) -> Callable:
    def function(*args: Any) -> Any:
        return symbolic(*args) if _is_symbolic(args) else numeric(*args)

    function.__name__ = function.__qualname__ = name
    function.__doc__ = (
        f"``{name}`` for a model's Python function: sympy's when traced, else on numbers "
        "(numba compiles it too)."
    )
    return function


sin = _dispatcher("sin", *_TABLE["sin"][:2])
cos = _dispatcher("cos", *_TABLE["cos"][:2])
tan = _dispatcher("tan", *_TABLE["tan"][:2])
asin = _dispatcher("asin", *_TABLE["asin"][:2])
acos = _dispatcher("acos", *_TABLE["acos"][:2])
atan = _dispatcher("atan", *_TABLE["atan"][:2])
atan2 = _dispatcher("atan2", *_TABLE["atan2"][:2])
sinh = _dispatcher("sinh", *_TABLE["sinh"][:2])
cosh = _dispatcher("cosh", *_TABLE["cosh"][:2])
tanh = _dispatcher("tanh", *_TABLE["tanh"][:2])
exp = _dispatcher("exp", *_TABLE["exp"][:2])
log = _dispatcher("log", *_TABLE["log"][:2])
sqrt = _dispatcher("sqrt", *_TABLE["sqrt"][:2])
abs = _dispatcher("abs", *_TABLE["abs"][:2])  # noqa: A001 (the name users write)
sign = _dispatcher("sign", *_TABLE["sign"][:2])
minimum = _dispatcher("minimum", *_TABLE["minimum"][:2])
maximum = _dispatcher("maximum", *_TABLE["maximum"][:2])
where = _dispatcher("where", *_TABLE["where"][:2])

#: this module's functions by name (what numba is taught to compile)
DISPATCHERS: dict[str, Callable] = {name: globals()[name] for name in _TABLE}


# --- tracing -----------------------------------------------------------------------------------
class _Namespace:
    """A module seen through the trace: its math functions replaced by sympy's."""

    def __init__(self, module: types.ModuleType, replaced: Mapping[str, Any]):
        self._module = module
        self._replaced = dict(replaced)

    def __getattr__(self, name: str) -> Any:
        if name in self._replaced:
            return self._replaced[name]
        return getattr(self._module, name)


def _symbolic_tables() -> tuple[dict[int, Any], _Namespace, _Namespace]:
    by_id: dict[int, Any] = {}
    for_math: dict[str, Any] = {}
    for_numpy: dict[str, Any] = {}
    for name, (symbolic, _, np_name) in _TABLE.items():
        by_id[id(DISPATCHERS[name])] = DISPATCHERS[name]
        if hasattr(math, name) and name not in ("abs",):
            for_math[name] = symbolic
            by_id[id(getattr(math, name))] = symbolic
        if np_name is not None and hasattr(np, np_name):
            for_numpy[np_name] = symbolic
            by_id[id(getattr(np, np_name))] = symbolic
    for ns in (for_math, for_numpy):  # printed as pi and exp(1), not as their digits
        ns["pi"], ns["e"] = sp.pi, sp.E
    for_numpy["absolute"] = sp.Abs
    by_id[id(np.absolute)] = sp.Abs
    for_math["fabs"] = sp.Abs
    by_id[id(math.fabs)] = sp.Abs
    return by_id, _Namespace(math, for_math), _Namespace(np, for_numpy)


def _builtin(name: str, symbolic: Callable) -> Callable:
    plain = getattr(builtins, name)

    def function(*args: Any, **kwargs: Any) -> Any:
        if not kwargs and _is_symbolic(args):
            return symbolic(*args)
        return plain(*args, **kwargs)

    return function


def _traceable(fn: Callable) -> Callable:
    """``fn`` with the math and numpy functions it reaches (globals, closure) made symbolic."""
    by_id, math_ns, numpy_ns = _symbolic_tables()

    def swap(value: Any) -> Any:
        if value is math:
            return math_ns
        if value is np:
            return numpy_ns
        return by_id.get(id(value), value)

    code = getattr(fn, "__code__", None)
    if code is None:  # a callable object: trace it as it is
        return fn
    g = {k: swap(v) for k, v in fn.__globals__.items()}
    g["__builtins__"] = {
        **builtins.__dict__,
        "min": _builtin("min", sp.Min),
        "max": _builtin("max", sp.Max),
    }
    closure = None
    if fn.__closure__:
        closure = tuple(types.CellType(swap(c.cell_contents)) for c in fn.__closure__)
    new = types.FunctionType(code, g, fn.__name__, fn.__defaults__, closure)
    new.__kwdefaults__ = fn.__kwdefaults__
    return new


class _Record:
    """Named values read by attribute, index or unpacking (a namedtuple that names its errors)."""

    __slots__ = ("_names", "_values", "_what", "_fail")

    def __init__(self, names: Sequence[str], values: Sequence[Any], what: str, fail: Callable):
        object.__setattr__(self, "_names", tuple(names))
        object.__setattr__(self, "_values", tuple(values))
        object.__setattr__(self, "_what", what)
        object.__setattr__(self, "_fail", fail)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        if name in self._names:
            return self._values[self._names.index(name)]
        listed = ", ".join(self._names) or "none"
        raise self._fail(f"uses {self._what}.{name}, which is not declared ({listed})")

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, str):
            return self.__getattr__(index)
        try:
            return self._values[index]
        except (IndexError, TypeError):
            raise self._fail(
                f"uses {self._what}[{index!r}]; it has {len(self._values)} entries"
            ) from None

    def __iter__(self):
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __setattr__(self, name: str, value: Any) -> None:
        raise self._fail(f"assigns {self._what}.{name}; the arguments are read-only")


def _sym(name: str) -> sp.Symbol:
    return sp.Symbol(name, real=True)


def _delayed_symbol(delay: str, state: str) -> sp.Symbol:
    return sp.Symbol(f"_yd_{delay}_{state}", real=True)


#: the arguments each kind of user function takes, in order
ARGUMENTS: dict[str, tuple[str, ...]] = {
    "rhs": ("t", "y", "yd", "p"),
    "surface": ("t", "y", "p"),
    "jump": ("t", "y", "p"),
    "delay": ("p",),
    "history": ("t", "p"),
}


def describe(fn: Any) -> str:
    """Return the name a message uses for ``fn`` (its qualified name)."""
    name = getattr(fn, "__qualname__", None) or getattr(fn, "__name__", None)
    return repr(name) if name else repr(fn)


def check_signature(fn: Any, kind: str, *, source: str, field: str) -> None:
    """Raise :class:`FunctionModelError` unless ``fn`` can be called with ``kind``'s arguments."""
    args = ARGUMENTS[kind]
    if not callable(fn):
        raise FunctionModelError(source, field, f"must be a function {kind}({', '.join(args)})")
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return  # a builtin or extension callable: calling it will tell
    try:
        sig.bind(*args)
    except TypeError:
        raise FunctionModelError(
            source,
            field,
            f"must take the {len(args)} arguments ({', '.join(args)}); its signature is {sig}",
        ) from None


class Tracer:
    """Calls user functions with sympy symbols and prints what they return as model text.

    Parameters
    ----------
    states, parameters, delays : sequence of str
        The declared names (delays: the declared delay names, in order).
    source : str
        Where the model comes from, for messages.
    """

    def __init__(
        self,
        states: Sequence[str],
        parameters: Sequence[str],
        delays: Sequence[str],
        *,
        source: str = "",
    ):
        self.states = tuple(states)
        self.parameters = tuple(parameters)
        self.delays = tuple(delays)
        self.source = source
        self.t = _sym("t")
        self.printer = _TextPrinter(self.states, self.parameters, self.delays)

    def fail(self, field: str, problem: str) -> FunctionModelError:
        return FunctionModelError(self.source, field, problem)

    def arguments(self, kind: str, field: str) -> tuple:
        def fail(problem: str) -> FunctionModelError:
            return self.fail(field, problem)

        y = _Record(self.states, [_sym(s) for s in self.states], "y", fail)
        p = _Record(self.parameters, [_sym(s) for s in self.parameters], "p", fail)
        yd = _Record(
            self.delays,
            [
                _Record(self.states, [_delayed_symbol(d, s) for s in self.states], f"yd.{d}", fail)
                for d in self.delays
            ],
            "yd",
            fail,
        )
        table = {"t": self.t, "y": y, "yd": yd, "p": p}
        return tuple(table[a] for a in ARGUMENTS[kind])

    def call(self, fn: Callable, kind: str, field: str) -> Any:
        """Call ``fn`` on symbols; raise a :class:`FunctionModelError` if it cannot be traced."""
        check_signature(fn, kind, source=self.source, field=field)
        try:
            with np.errstate(all="ignore"):
                return _traceable(fn)(*self.arguments(kind, field))
        except FunctionModelError:
            raise
        except Exception as exc:  # noqa: BLE001 (any failure on symbols: untraceable)
            hint = ""
            if kind == "rhs":
                hint = (
                    "; or build the model with method='numba' to compile the function as it "
                    "is (no symbolic Jacobians; files cannot store it)"
                )
            reason = untraceable_reason(exc)
            raise self.fail(field, f"cannot be traced: {reason}{hint}") from exc

    def value(self, value: Any, field: str, *, allow_delayed: bool) -> str:
        """Print one returned value as model text (after checking it is an expression)."""
        if isinstance(value, (bool, np.bool_)) or value is None:
            raise self.fail(field, f"returns {value!r}, not a number or an expression")
        try:
            expr = sp.sympify(value, strict=True)
        except (sp.SympifyError, TypeError):
            raise self.fail(
                field, f"returns {value!r} ({type(value).__name__}), not a number or an expression"
            ) from None
        if isinstance(expr, sp.core.relational.Relational) or not isinstance(expr, sp.Expr):
            raise self.fail(field, f"returns {expr}, not a number or an expression")
        if not allow_delayed and any(str(s).startswith("_yd_") for s in expr.free_symbols):
            raise self.fail(field, "uses a delayed state, which is not allowed here")
        try:
            text = self.printer.doprint(expr)
        except _Unprintable as exc:
            raise self.fail(field, str(exc)) from None
        self.check_reads_back(expr, text, field)
        return text

    def check_reads_back(self, expr: sp.Expr, text: str, field: str) -> None:
        """Parse the printed ``text`` as the model will, and insist it is ``expr`` again.

        The delays stand for themselves here (a symbol per name), so a delayed state
        ``x(t - T)`` reads back as the traced symbol of ``yd.T.x``.
        """
        names = Names(
            states=self.states,
            parameters=self.parameters,
            delays={d: sp.Symbol(f"_delay_{d}", real=True) for d in self.delays},
        )
        try:
            parsed = parse_expression(text, names, field=field, source=self.source)
        except ModelDefinitionError as exc:
            raise self.fail(
                field, f"prints as {text!r}, which a model cannot read: {exc.problem}"
            ) from None
        back = parsed.expr.xreplace(
            {
                d.symbol: _delayed_symbol(str(d.delay)[len("_delay_") :], d.state)
                for d in parsed.delayed
            }
        )
        if back != expr:
            raise self.fail(
                field,
                f"returns {expr}, which prints as {text!r} and reads back as {back}: not the "
                "same expression (a bug of vibroimpact's printer: please report it)",
            )

    def values(
        self,
        result: Any,
        field: str,
        *,
        partial: bool,
        allow_delayed: bool,
        skip_identity: bool = False,
    ) -> dict[str, str]:
        """Print a returned state (a sequence in the states' order or a dict by name)."""
        states = self.states
        if isinstance(result, Mapping):
            unknown = [k for k in result if k not in states]
            if unknown:
                raise self.fail(
                    field,
                    f"returns the key {unknown[0]!r}, which is not a state "
                    f"(states: {', '.join(states)})",
                )
            missing = [s for s in states if s not in result]
            if missing and not partial:
                raise self.fail(
                    field,
                    f"returns no value for {', '.join(missing)} (it must return one per "
                    f"state: {', '.join(states)})",
                )
            items = [(s, result[s]) for s in states if s in result]
        elif isinstance(result, (Sequence, np.ndarray)) and not isinstance(result, str):
            if len(result) != len(states):
                raise self.fail(
                    field,
                    f"returns {len(result)} values; it must return {len(states)}, one per "
                    f"state ({', '.join(states)}), or a dict by state name",
                )
            items = list(zip(states, result, strict=True))
        else:
            raise self.fail(
                field,
                f"returns {result!r}; it must return one value per state "
                f"({', '.join(states)}): a tuple, a list or a dict by state name",
            )
        out = {}
        for name, v in items:
            if skip_identity and isinstance(v, sp.Symbol) and v == _sym(name):
                continue
            out[name] = self.value(v, f"{field} (value of {name})", allow_delayed=allow_delayed)
        return out


def untraceable_reason(exc: BaseException) -> str:
    """Say in words why calling a function on symbols failed."""
    text = str(exc)
    if "truth value of Relational" in text:
        return (
            "it compares a state, a parameter or t in a Python `if`, `while`, `and`/`or` or "
            "min/max of a comparison (write where(condition, a, b) instead)"
        )
    if "convert expression to float" in text or "Cannot convert" in text:
        return (
            "it converts a traced value to a number (float(), a C math function, or a "
            "library that needs numbers)"
        )
    return f"calling it on symbols raised {type(exc).__name__}: {text}"


class _Unprintable(Exception):
    pass


class _TextPrinter(StrPrinter):
    """Prints a traced sympy expression in the text form the expression parser reads."""

    _FUNCTIONS = {
        "sin",
        "cos",
        "tan",
        "asin",
        "acos",
        "atan",
        "atan2",
        "sinh",
        "cosh",
        "tanh",
        "exp",
        "log",
    }

    def __init__(self, states, parameters, delays):
        super().__init__({"full_prec": True})
        self.names = {*states, *parameters, "t"}
        self.parameters = set(parameters)
        self.delayed = {str(_delayed_symbol(d, s)): f"{s}(t - {d})" for d in delays for s in states}

    def _print_Symbol(self, e: sp.Symbol) -> str:
        if e.name in self.delayed:
            return self.delayed[e.name]
        if e.name in self.names:
            return e.name
        raise _Unprintable(f"uses the symbol {e.name!r}, which is not a state or a parameter")

    def _print_Float(self, e: sp.Float) -> str:
        v = float(e)
        if not math.isfinite(v):
            raise _Unprintable(f"holds the non-finite number {v!r}")
        if sp.Float(v, precision=53) != e:
            raise _Unprintable(f"holds a number finer than a float ({e})")
        return repr(v)

    def _print_Exp1(self, e: Any) -> str:
        return "exp(1)"

    def _print_Pi(self, e: Any) -> str:
        return "acos(-1)" if "pi" in self.parameters else "pi"

    def _print_Abs(self, e: sp.Expr) -> str:
        return f"abs({self._print(e.args[0])})"

    def _print_sign(self, e: sp.Expr) -> str:
        return f"sign({self._print(e.args[0])})"

    def _print_Min(self, e: sp.Expr) -> str:
        return "min(" + ", ".join(self._print(a) for a in e.args) + ")"

    def _print_Max(self, e: sp.Expr) -> str:
        return "max(" + ", ".join(self._print(a) for a in e.args) + ")"

    def _print_Piecewise(self, e: sp.Expr) -> str:
        *pieces, (last, last_cond) = e.args
        if last_cond is not sp.true:
            raise _Unprintable("holds a piecewise expression without an 'otherwise' value")
        text = self._print(last)
        for value, cond in reversed(pieces):
            if not isinstance(cond, sp.core.relational.Relational) or isinstance(
                cond, (sp.Eq, sp.Ne)
            ):
                raise _Unprintable(f"holds the condition {cond}; a condition is one <, <=, > or >=")
            text = f"where({self._print(cond)}, {self._print(value)}, {text})"
        return text

    def _print_Function(self, e: sp.Expr) -> str:
        name = e.func.__name__
        if name not in self._FUNCTIONS:
            raise _Unprintable(
                f"calls {name}, which a model's expressions cannot write (they know "
                "sin, cos, tan, asin, acos, atan, atan2, sinh, cosh, tanh, exp, log, sqrt, "
                "abs, sign, min, max and where)"
            )
        return f"{name}(" + ", ".join(self._print(a) for a in e.args) + ")"

    def emptyPrinter(self, e: Any) -> str:  # noqa: N802 (sympy's name)
        raise _Unprintable(f"holds {e!r} ({type(e).__name__}), which is not a real expression")

    def _print_ImaginaryUnit(self, e: Any) -> str:
        raise _Unprintable("is complex (holds I)")

    def _print_NaN(self, e: Any) -> str:
        raise _Unprintable("holds nan")

    def _print_Infinity(self, e: Any) -> str:
        raise _Unprintable("holds an infinity")

    _print_NegativeInfinity = _print_Infinity
    _print_ComplexInfinity = _print_Infinity


# --- the model's definition from functions -----------------------------------------------------
def _label(kind: str, fn: Any, extra: str = "") -> str:
    return f"{kind} function {describe(fn)}{extra}"


class _Assembler:
    """Turns the functions of :meth:`GeneralModel.from_functions` into its definition tables."""

    def __init__(self, states, parameters, delays, source):
        self.source = source
        self.tracer = Tracer(states, parameters, delays, source=source)
        self.labels: dict[str, str] = {}  # definition field -> the function that wrote it

    def rhs(self, fn: Callable, label: str, *, partial: bool) -> dict[str, str]:
        result = self.tracer.call(fn, "rhs", label)
        return self.tracer.values(result, label, partial=partial, allow_delayed=True)

    def scalar(self, fn: Callable, kind: str, label: str, *, allow_delayed=False) -> str:
        result = self.tracer.call(fn, kind, label)
        return self.tracer.value(result, label, allow_delayed=allow_delayed)

    def event(self, i: int, ev: Any) -> dict[str, Any]:
        if not isinstance(ev, Mapping):
            raise FunctionModelError(
                self.source, f"events[{i}]", f"must be a dict of the event's keys, got {ev!r}"
            )
        out = dict(ev)
        name = out.get("name", f"event{i}")
        surface = out.get("surface")
        if callable(surface):
            label = _label("surface", surface, f" of event {name!r}")
            out["surface"] = self.scalar(surface, "surface", label)
            self.labels[f"model.events.{name}.surface"] = label
        jump = out.get("jump")
        if callable(jump):
            label = _label("jump", jump, f" of event {name!r}")
            result = self.tracer.call(jump, "jump", label)
            out["jump"] = self.tracer.values(
                result, label, partial=True, allow_delayed=False, skip_identity=True
            )
            self.labels[f"model.events.{name}.jump"] = label
        return out


def definition_from_functions(
    rhs: Callable,
    *,
    states: Sequence[str],
    parameters: Mapping[str, float] | None = None,
    delays: Mapping[str, Any] | None = None,
    modes: Mapping[str, Mapping[str, float]] | None = None,
    mode_rhs: Mapping[str, Callable] | None = None,
    events: Sequence[Mapping[str, Any]] = (),
    initial: Mapping[str, float] | Sequence[float] | None = None,
    history: Any = "constant",
    source: str = "",
    trace_rhs: bool = True,
    units: Mapping[str, str] | None = None,
) -> tuple[dict[str, Any], dict[str, str]]:
    """Trace the functions into the definition tables :meth:`GeneralModel.from_dict` reads.

    Returns
    -------
    config : dict
        ``{"model": {...}, "initial": {...}}`` with every function replaced by its text.
    labels : dict
        For each field of ``config`` a function wrote, the function's name (for messages).

    Raises
    ------
    FunctionModelError
        A function has the wrong signature, returns the wrong keys or values, uses an
        undeclared name, or cannot be traced (the message says why).
    """
    if isinstance(states, str) or not isinstance(states, Sequence) or not states:
        raise FunctionModelError(source, "states", f"must be a list of names, got {states!r}")
    params = dict(parameters or {})
    delay_table = dict(delays or {})
    asm = _Assembler(list(states), list(params), list(delay_table), source)
    label = _label("rhs", rhs)
    if not trace_rhs:  # placeholders: the compiled functions replace them
        table: dict[str, Any] = {s: "0" for s in states}
    else:
        table = asm.rhs(rhs, label, partial=False)
    for s in states:
        asm.labels[f"model.rhs.{s}"] = label
    for mode, fn in (mode_rhs or {}).items() if trace_rhs else ():
        mlabel = _label("rhs", fn, f" of mode {mode!r}")
        table[mode] = asm.rhs(fn, mlabel, partial=True)
        asm.labels[f"model.rhs.{mode}"] = mlabel
    model: dict[str, Any] = {"type": "general", "states": list(states), "parameters": params}
    if delay_table:
        model["delays"] = {}
        for name, d in delay_table.items():
            if callable(d):
                dlabel = _label("delay", d, f" {name!r}")
                d = asm.scalar(d, "delay", dlabel)
                asm.labels[f"model.delays.{name}"] = dlabel
            model["delays"][name] = d
    if modes:
        model["modes"] = {k: dict(v) for k, v in modes.items()}
    model["rhs"] = table
    model["events"] = [asm.event(i, ev) for i, ev in enumerate(events)]
    if units:
        model["units"] = dict(units)
    init: dict[str, Any] = {}
    if initial is not None:
        if isinstance(initial, Mapping):
            init["state"] = dict(initial)
        else:
            values = list(initial)
            if len(values) != len(states):
                raise FunctionModelError(
                    source,
                    "initial",
                    f"has {len(values)} values; it must have {len(states)}, one per state",
                )
            init["state"] = dict(zip(states, values, strict=True))
    if callable(history):
        hlabel = _label("history", history)
        result = asm.tracer.call(history, "history", hlabel)
        init["history"] = asm.tracer.values(result, hlabel, partial=True, allow_delayed=False)
        asm.labels["initial.history"] = hlabel
    elif history is not None:
        init["history"] = history
    return {"model": model, "initial": init}, asm.labels


def relabel(exc: ModelDefinitionError, labels: Mapping[str, str]) -> ModelDefinitionError:
    """Return ``exc`` naming the user function that wrote its field (or ``exc`` itself)."""
    best = ""
    for fld in labels:
        if (
            exc.field == fld or exc.field.startswith(fld + ".") or exc.field.startswith(fld + " ")
        ) and len(fld) > len(best):
            best = fld
    if not best:
        return exc
    return FunctionModelError(exc.source, labels[best], f"{exc.field}: {exc.problem}")


def build_from_functions(rhs: Callable, *, method: str = "trace", source: str = "", **kw: Any):
    """Build the GeneralModel of :meth:`GeneralModel.from_functions` (which documents it)."""
    from .general import GeneralModel

    if method not in ("trace", "numba"):
        raise FunctionModelError(source, "method", f"must be 'trace' or 'numba', got {method!r}")
    if method == "numba":
        return numba_model(rhs, source=source, **kw)
    config, labels = definition_from_functions(rhs, source=source, **kw)
    try:
        return GeneralModel.from_dict(config, source=source)
    except ModelDefinitionError as exc:
        raise relabel(exc, labels) from None


# --- the numba route: functions compiled as they are ------------------------------------------
#: numba-compiled user functions, by the function (compiled once per process)
_JITTED: dict[int, tuple[Callable, Any]] = {}
#: the sympy function classes that stand for a compiled function's components
_CLASSES: dict[tuple, type] = {}


def compile_function(fn: Callable) -> Any:
    """``numba.njit(fn)``, once per function (this module's functions taught to numba)."""
    hit = _JITTED.get(id(fn))
    if hit is not None and hit[0] is fn:
        return hit[1]
    import numba

    _teach_numba()
    jitted = numba.njit(fn)
    _JITTED[id(fn)] = (fn, jitted)
    return jitted


_TAUGHT = False


def _teach_numba() -> None:
    """Register numba implementations of this module's functions (once)."""
    global _TAUGHT
    if _TAUGHT:
        return
    from numba.extending import overload

    def unary(math_fn):
        return lambda x: lambda x: math_fn(x)

    for name in ("sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh"):
        overload(DISPATCHERS[name])(unary(getattr(math, name)))
    for name in ("exp", "log", "sqrt"):
        overload(DISPATCHERS[name])(unary(getattr(math, name)))
    overload(DISPATCHERS["atan2"])(lambda a, b: lambda a, b: math.atan2(a, b))
    overload(DISPATCHERS["abs"])(lambda x: lambda x: builtins.abs(x))
    # numba has no float(bool): the branches give the same values (0.0 for nan, as Python)
    overload(DISPATCHERS["sign"])(
        lambda x: lambda x: 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)
    )
    overload(DISPATCHERS["minimum"])(lambda a, b: lambda a, b: builtins.min(a, b))
    overload(DISPATCHERS["maximum"])(lambda a, b: lambda a, b: builtins.max(a, b))
    overload(DISPATCHERS["where"])(lambda c, a, b: lambda c, a, b: a if c else b)
    _TAUGHT = True


class CompiledFunctions:
    """The Python functions of a model built with ``method="numba"`` and how they are called.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y, yd, p)``, in every mode without its own.
    mode_rhs : mapping of str to callable
        Right-hand sides of some modes.
    states, parameters, delays : tuple of str
        The names (delays in declared order).
    arguments : dict
        The keyword arguments of :meth:`GeneralModel.from_functions` with the traced
        functions as their text (:func:`_traced_arguments`): for ``replace`` and pickling.

    Notes
    -----
    The functions get ``y`` as a namedtuple of the states, ``yd`` a namedtuple (by delay) of
    such namedtuples, ``p`` a namedtuple of the parameters (an empty tuple for none); numba
    compiles attribute access, indexing and unpacking of namedtuples.
    """

    def __init__(self, rhs, mode_rhs, states, parameters, delays, arguments):
        from collections import namedtuple

        self.rhs = rhs
        self.mode_rhs = dict(mode_rhs or {})
        self.states, self.parameters, self.delays = states, parameters, delays
        self.arguments = arguments
        #: whether each function (by id) returns a dict by state name
        self.returns_dict: dict[int, bool] = {}
        self.Y = namedtuple("Y", states)
        self.YD = namedtuple("YD", delays) if delays else None
        self.P = namedtuple("P", parameters) if parameters else None

    def function(self, mode: str) -> Callable:
        """The function in force in ``mode``."""
        return self.mode_rhs.get(mode, self.rhs)

    def pack(self, t: float, flat: Sequence[float]) -> tuple:
        """``(t, y, yd, p)`` from the flat argument list of :meth:`flat_symbols`' order."""
        n, nd, npar = len(self.states), len(self.delays), len(self.parameters)
        flat = [float(v) for v in flat]
        y = self.Y(*flat[:n])
        yd: Any = ()
        if nd:
            yd = self.YD(*(self.Y(*flat[n + k * n : n + (k + 1) * n]) for k in range(nd)))
        ps = flat[n + nd * n : n + nd * n + npar]
        p: Any = self.P(*ps) if npar else ()
        return float(t), y, yd, p

    def flat_symbols(self) -> list[sp.Symbol]:
        """The symbols the components are functions of, after t: y, yd by delay, p."""
        out = [_sym(s) for s in self.states]
        out += [_delayed_symbol(d, s) for d in self.delays for s in self.states]
        out += [_sym(s) for s in self.parameters]
        return out

    def component(self, mode: str, i: int) -> type:
        """The sympy function class standing for component ``i`` in ``mode``."""
        fn = self.function(mode)
        key = (id(fn), self.states, self.parameters, self.delays, i)
        cls = _CLASSES.get(key)
        if cls is None or cls._fn is not fn:
            cls = _component_class(self, fn, i, f"{describe(fn).strip(chr(39))}")
            _CLASSES[key] = cls
        return cls


def _component_class(funcs: CompiledFunctions, fn: Callable, i: int, name: str) -> type:
    """A sympy function f_i(t, y..., yd..., p...) evaluated by calling ``fn`` (numerically)."""
    last: dict[str, Any] = {}

    def evaluate(*args: float) -> float:
        key = tuple(float(a) for a in args)
        if last.get("key") != key:
            result = fn(*funcs.pack(key[0], key[1:]))
            if isinstance(result, Mapping):
                result = [result[s] for s in funcs.states]
            last["key"], last["value"] = key, tuple(float(v) for v in result)
        return last["value"][i]

    def fdiff(self, argindex=1):
        return _difference_class(type(self), argindex - 1)(*self.args)

    safe = "".join(c if c.isalnum() else "_" for c in name)
    return type(
        f"_py_{safe}_{id(fn):x}_{i}",
        (sp.Function,),
        {
            "nargs": 1 + len(funcs.flat_symbols()),
            "_n": 1 + len(funcs.flat_symbols()),
            "_imp_": staticmethod(evaluate),
            "fdiff": fdiff,
            "_fn": fn,
        },
    )


def _difference_class(base: type, j: int) -> type:
    """Return the function class of d base / d(argument j) by a central difference.

    The step is eps**(1/3) relative (errors ~1e-10 relative for smooth functions): the orbit
    analysis' Jacobians of compiled functions.
    """
    key = ("diff", base, j)
    cls = _CLASSES.get(key)
    if cls is not None:
        return cls

    def evaluate(*args: float) -> float:
        a = [float(v) for v in args]
        h = 6.0e-6 * max(1.0, builtins.abs(a[j]))
        up, down = list(a), list(a)
        up[j] += h
        down[j] -= h
        return (base._imp_(*up) - base._imp_(*down)) / (up[j] - down[j])

    def fdiff(self, argindex=1):
        raise FunctionModelError(
            "", base.__name__, "second derivatives of a compiled function are not available"
        )

    cls = type(
        f"{base.__name__}_d{j}",
        (sp.Function,),
        {"nargs": base._n, "_n": base._n, "_imp_": staticmethod(evaluate), "fdiff": fdiff},
    )
    _CLASSES[key] = cls
    return cls


def numba_model(
    rhs: Callable,
    *,
    states: Sequence[str],
    parameters: Mapping[str, float] | None = None,
    delays: Mapping[str, Any] | None = None,
    modes: Mapping[str, Mapping[str, float]] | None = None,
    mode_rhs: Mapping[str, Callable] | None = None,
    events: Sequence[Mapping[str, Any]] = (),
    initial: Mapping[str, float] | Sequence[float] | None = None,
    history: Any = "constant",
    source: str = "",
    units: Mapping[str, str] | None = None,
):
    """Build a GeneralModel whose right-hand sides are Python functions compiled by numba.

    Everything but the right-hand sides is traced as for ``method="trace"``; each right-hand
    side is compiled by ``numba.njit`` and called at the start state to check it (it must
    return one finite value per state). See :meth:`GeneralModel.from_functions`.
    """
    import dataclasses

    from .expressions import Delayed, Expression
    from .general import GeneralModel

    config, labels = definition_from_functions(
        rhs,
        states=states,
        parameters=parameters,
        delays=delays,
        modes=modes,
        events=events,
        initial=initial,
        history=history,
        source=source,
        trace_rhs=False,
        units=units,
    )
    try:
        base = GeneralModel.from_dict(config, source=source)
    except ModelDefinitionError as exc:
        raise relabel(exc, labels) from None
    arguments = _traced_arguments(config, modes, mode_rhs, source)
    fns = {"": rhs, **dict(mode_rhs or {})}
    for mode, fn in fns.items():
        label = _label("rhs", fn, f" of mode {mode!r}" if mode else "")
        check_signature(fn, "rhs", source=source, field=label)
        if mode and mode not in base.mode_names:
            raise FunctionModelError(
                source, label, f"{mode!r} is not a mode ({', '.join(base.mode_names)})"
            )
    funcs = CompiledFunctions(
        rhs, mode_rhs, base.states, base.parameter_names(), tuple(n for n, _ in base.delays),
        arguments,
    )  # fmt: skip
    for mode in base.mode_names:
        _check_compiled(funcs, base, mode, source)
    t = _sym("t")
    args = [t, *funcs.flat_symbols()]
    delay_exprs = dict(base.delays)
    delayed = tuple(
        Delayed(s, delay_exprs[d].expr, _delayed_symbol(d, s))
        for d in funcs.delays
        for s in funcs.states
    )

    def expressions(mode: str) -> tuple:
        fn = funcs.function(mode)
        return tuple(
            Expression(
                f"<component {i} of the compiled function {describe(fn)}>",
                funcs.component(mode, i)(*args),
                delayed,
            )
            for i in range(len(funcs.states))
        )

    first = base.modes[0].name
    modes_out = tuple(
        dataclasses.replace(
            md,
            rhs=()
            if funcs.function(md.name) is funcs.function(first)
            else tuple(enumerate(expressions(md.name))),
        )
        for md in base.modes
    )
    return dataclasses.replace(base, rhs=expressions(first), modes=modes_out, functions=funcs)


def _traced_arguments(
    config: Mapping[str, Any],
    modes: Mapping[str, Mapping[str, float]] | None,
    mode_rhs: Mapping[str, Callable] | None,
    source: str,
) -> dict[str, Any]:
    """The keyword arguments of :func:`numba_model` with every traced function as its text.

    ``config`` is the traced definition: its delays, events, start state and history are
    the strings the functions printed, which :meth:`GeneralModel.from_functions` reads as
    they are into the same model (the tracing is symbolic in the parameters, so the text
    holds for any values). Only the right-hand sides stay functions: the arguments are then
    plain data and the functions, which pickle by reference (:func:`rebuild_numba_model`).
    """
    model, init = config["model"], config.get("initial", {})
    return dict(
        states=list(model["states"]),
        parameters=dict(model["parameters"]),
        delays=dict(model["delays"]) if "delays" in model else None,
        modes={k: dict(v) for k, v in modes.items()} if modes else None,
        mode_rhs=dict(mode_rhs) if mode_rhs else None,
        events=[dict(ev) for ev in model["events"]],
        initial=dict(init["state"]) if "state" in init else None,
        history=init.get("history"),
        source=source,
        units=dict(model["units"]) if "units" in model else None,
    )


def function_record(funcs: CompiledFunctions) -> dict[str, Any]:
    """What a file records of a model of compiled functions (no file can store the code).

    The right-hand sides by reference (``module:qualname``, the form pickling uses) and the
    rest of :meth:`GeneralModel.from_functions`' arguments as their traced text, with the
    parameter values: two models with the same record build the same runs, which is what a
    sweep's resumable store compares.
    """
    from ..serialize import to_json

    def ref(fn: Callable) -> str:
        return f"{getattr(fn, '__module__', '?')}:{getattr(fn, '__qualname__', repr(fn))}"

    rest = {k: v for k, v in funcs.arguments.items() if k != "mode_rhs"}
    return to_json(
        {
            "rhs": ref(funcs.rhs),
            "mode_rhs": {mode: ref(fn) for mode, fn in funcs.mode_rhs.items()},
            "arguments": rest,
        }
    )


def importable(fn: Any) -> bool:
    """Whether ``fn`` is found again by its module and qualified name (pickle by reference).

    False for a lambda, a closure, a function defined inside another function, or one
    replaced in its module after the model was built.
    """
    module = sys.modules.get(getattr(fn, "__module__", None) or "")
    qualname = getattr(fn, "__qualname__", None)
    if module is None or not qualname:
        return False
    obj: Any = module
    for part in qualname.split("."):
        obj = getattr(obj, part, None)
    return obj is fn


def rebuild_numba_model(rhs: Callable, arguments: Mapping[str, Any]):
    """The model of ``GeneralModel.from_functions(rhs, method="numba", **arguments)``.

    What a pickled model of compiled functions is rebuilt with (in a sweep's worker
    process): the same right-hand sides, found by reference, and the traced text of the
    rest (:func:`_traced_arguments`), so the same model and, compiled by numba from the
    same functions, the same runs.
    """
    return numba_model(rhs, **arguments)


def reduce_numba_model(funcs: CompiledFunctions, source: str) -> tuple:
    """The ``__reduce__`` value of a model of compiled functions (see :func:`importable`).

    Raises
    ------
    FunctionModelError
        If a right-hand side cannot be pickled by reference, naming it and what to do.
    """
    for mode, fn in {"": funcs.rhs, **funcs.mode_rhs}.items():
        if not importable(fn):
            raise FunctionModelError(
                source,
                _label("rhs", fn, f" of mode {mode!r}" if mode else ""),
                "the model (method='numba') cannot be pickled, so it cannot go to worker "
                "processes (vi.sweep with workers > 1 or a Dask scheduler): its function is "
                "not found by its module and name (a lambda, a closure or a function defined "
                "inside another function). Define the function at module level (in a module "
                "the workers can import, or at the top of the script), or build the model "
                "with method='trace'",
            )
    return (rebuild_numba_model, (funcs.rhs, dict(funcs.arguments)))


def _check_compiled(funcs: CompiledFunctions, model: Any, mode: str, source: str) -> None:
    """Compile the function in force in ``mode`` and check it at the start.

    It is called at t = 0 with the delayed states equal to the start state and the mode's
    parameters, and must return one finite value per state.
    """
    fn = funcs.function(mode)
    label = _label("rhs", fn, f" of mode {mode!r}" if fn is not funcs.rhs else "")
    values = {
        **model.parameters(),
        **dict(next(m for m in model.modes if m.name == mode).parameters),
    }
    flat = list(model.initial_state) * (1 + len(funcs.delays))
    flat += [values[p] for p in funcs.parameters]
    packed = funcs.pack(0.0, flat)
    try:
        result = compile_function(fn)(*packed)
    except Exception as exc:  # noqa: BLE001 (numba's typing errors: report them as one line)
        skip = ("Failed in", "During:", "File ", "<source", "^", "- ", "Resolution")
        lines = [ln.strip() for ln in str(exc).splitlines()]
        first = next((ln for ln in lines if ln and not ln.startswith(skip)), type(exc).__name__)
        raise FunctionModelError(
            source, label, f"numba cannot compile or run it: {first.strip()}"
        ) from exc
    returns_dict = hasattr(result, "keys")
    if returns_dict:  # a dict by state name (numba makes it a typed dict)
        keys = set(result.keys())
        unknown = sorted(keys - set(funcs.states))
        missing = [s for s in funcs.states if s not in keys]
        if unknown or missing:
            problem = (
                f"returns the key {unknown[0]!r}, which is not a state"
                if unknown
                else f"returns no value for {', '.join(missing)}"
            )
            raise FunctionModelError(
                source, label, f"{problem} (states: {', '.join(funcs.states)})"
            )
        result = [result[s] for s in funcs.states]
    funcs.returns_dict[id(fn)] = returns_dict
    try:
        out = [float(v) for v in result]
    except (TypeError, ValueError):
        raise FunctionModelError(
            source,
            label,
            f"returns {result!r}; compiled, it must return a tuple, list or array of "
            f"{len(funcs.states)} numbers in the order of the states ({', '.join(funcs.states)})",
        ) from None
    if len(out) != len(funcs.states):
        raise FunctionModelError(
            source,
            label,
            f"returns {len(out)} values; it must return {len(funcs.states)}, one per state "
            f"({', '.join(funcs.states)})",
        )
    bad = [s for s, v in zip(funcs.states, out, strict=True) if not math.isfinite(v)]
    if bad:
        raise FunctionModelError(
            source, label, f"d{bad[0]}/dt is not finite at the start state (t = 0)"
        )
