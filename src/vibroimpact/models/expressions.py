"""User equations as text: parsed safely, checked against the model's names, turned into code.

A general model (issue 12) writes its right-hand sides, event surfaces and jump maps as
expression strings such as ``"-c*v - a2*x + P0*cos(w*t) + Q*(v - v(t - T))"``. This module
turns one such string into an :class:`Expression`:

* The text is parsed by Python's :mod:`ast` and only a whitelist of node types is accepted
  (numbers, names, ``+ - * / **``, unary signs, comparisons inside ``where``, calls of the
  functions in :data:`FUNCTIONS`, delayed states). Nothing is ever passed to ``eval``: the
  sympy expression is built node by node from the tree, so a string cannot run code.
* Every name must be declared: a state, a parameter, a delay, ``t``, or the constants ``pi``
  and ``e`` (a declared name of the same spelling wins). A delayed state is written
  ``v(t - T)``: a state called with ``t`` minus a delay (a declared delay name, a number, or an
  expression of the parameters).
* :func:`to_python` prints the expression as scalar Python source over the ``math`` module
  (numba compiles it), with the states, delayed states and parameters read from arrays.

Errors are :class:`ModelDefinitionError`: one line naming the source (file), the field and
the problem, e.g. ``my_model.toml: model.rhs.v: unknown name 'k'``.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import sympy as sp
from sympy.printing.precedence import PRECEDENCE
from sympy.printing.pycode import PythonCodePrinter

from ..errors import VibroimpactError

__all__ = [
    "FUNCTIONS",
    "ModelDefinitionError",
    "Names",
    "Expression",
    "Delayed",
    "parse_expression",
    "to_python",
    "check_finite",
    "declared",
]


class ModelDefinitionError(VibroimpactError, ValueError):
    """A user model's definition is invalid: names the source, the field and the problem."""

    def __init__(self, source: str, field: str, problem: str):
        self.source = source
        self.field = field
        self.problem = problem
        where = f"{source}: {field}" if source else field
        super().__init__(f"{where}: {problem}")


def _sign(x: sp.Expr) -> sp.Expr:
    return sp.sign(x)


#: The functions an expression may call, by the name it is written with.
FUNCTIONS: dict[str, tuple[int, object]] = {
    # name: (number of arguments, 0 = two or more; sympy constructor)
    "sin": (1, sp.sin),
    "cos": (1, sp.cos),
    "tan": (1, sp.tan),
    "asin": (1, sp.asin),
    "acos": (1, sp.acos),
    "atan": (1, sp.atan),
    "atan2": (2, sp.atan2),
    "sinh": (1, sp.sinh),
    "cosh": (1, sp.cosh),
    "tanh": (1, sp.tanh),
    "exp": (1, sp.exp),
    "log": (1, sp.log),
    "sqrt": (1, sp.sqrt),
    "abs": (1, sp.Abs),
    "sign": (1, _sign),
    "min": (0, sp.Min),
    "max": (0, sp.Max),
}

_CONSTANTS = {"pi": sp.pi, "e": sp.E}
_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}
_COMPARE = {
    ast.Lt: sp.StrictLessThan,
    ast.LtE: sp.LessThan,
    ast.Gt: sp.StrictGreaterThan,
    ast.GtE: sp.GreaterThan,
}


@dataclass(frozen=True)
class Names:
    """The names an expression may use.

    Parameters
    ----------
    states : tuple of str
        The state vector, in order.
    parameters : tuple of str
        Named parameters.
    delays : mapping of str to sympy expression
        Declared delays, each an expression of the parameters (or a number).
    time : bool
        Whether ``t`` may appear (False for delays and parameter expressions).
    delayed : bool
        Whether delayed states ``x(t - tau)`` may appear (False in jump maps and surfaces).
    """

    states: tuple[str, ...] = ()
    parameters: tuple[str, ...] = ()
    delays: Mapping[str, sp.Expr] | None = None
    time: bool = True
    delayed: bool = True

    def symbol(self, name: str) -> sp.Symbol:
        """Return the sympy symbol that stands for ``name`` in parsed expressions."""
        return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class Delayed:
    """A delayed state ``state(t - delay)`` used in an expression.

    ``symbol`` stands for it in :attr:`Expression.expr`; ``delay`` is the delay as an
    expression of the parameters (a declared delay name is replaced by its definition).
    """

    state: str
    delay: sp.Expr
    symbol: sp.Symbol


@dataclass(frozen=True)
class Expression:
    """One parsed user expression.

    Attributes
    ----------
    text : str
        The text as written.
    expr : sympy.Expr
        The expression; delayed states appear as the symbols of :attr:`delayed`.
    delayed : tuple of Delayed
        The delayed states it uses, in order of first appearance.
    """

    text: str
    expr: sp.Expr
    delayed: tuple[Delayed, ...] = ()

    @property
    def names(self) -> frozenset[str]:
        """The declared names the expression uses (delayed-state symbols excluded)."""
        own = {d.symbol for d in self.delayed}
        return frozenset(str(s) for s in self.expr.free_symbols if s not in own)


def _delayed_symbol(state: str, index: int) -> sp.Symbol:
    return sp.Symbol(f"_delayed_{index}_{state}", real=True)


class _Builder:
    """Builds a sympy expression from a whitelisted Python expression tree."""

    def __init__(self, names: Names, source: str, field: str):
        self.names = names
        self.source = source
        self.field = field
        self.delayed: list[Delayed] = []

    def fail(self, problem: str) -> ModelDefinitionError:
        return ModelDefinitionError(self.source, self.field, problem)

    def build(self, node: ast.AST, *, in_where: bool = False) -> sp.Expr:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise self.fail(f"{node.value!r} is not a number")
            return sp.Float(node.value) if isinstance(node.value, float) else sp.Integer(node.value)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](self.build(node.left), self.build(node.right))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            operand = self.build(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.Call):
            return self.call(node)
        if isinstance(node, ast.Compare):
            if not in_where:
                raise self.fail("a comparison may only stand as the condition of where(...)")
            return self.compare(node)
        raise self.fail(f"{type(node).__name__} is not allowed ({ast.unparse(node)!r})")

    def name(self, name: str) -> sp.Expr:
        n = self.names
        if name == "t":
            if not n.time:
                raise self.fail("'t' is not allowed here (constant expressions only)")
            return sp.Symbol("t", real=True)
        if name in n.states or name in n.parameters:
            return n.symbol(name)
        if n.delays is not None and name in n.delays:
            return n.delays[name]
        if name in _CONSTANTS:  # after the declared names: a parameter may be called e
            return _CONSTANTS[name]
        if name in FUNCTIONS or name == "where":
            raise self.fail(f"'{name}' is a function: call it, e.g. {name}(x)")
        raise self.fail(f"unknown name '{name}' (declare it as a state or a parameter)")

    def compare(self, node: ast.Compare) -> sp.Basic:
        if len(node.ops) != 1 or type(node.ops[0]) not in _COMPARE:
            raise self.fail("a condition is one comparison with <, <=, > or >=")
        left, right = self.build(node.left), self.build(node.comparators[0])
        return _COMPARE[type(node.ops[0])](left, right)

    def call(self, node: ast.Call) -> sp.Expr:
        if not isinstance(node.func, ast.Name) or node.keywords:
            raise self.fail(f"only named functions may be called ({ast.unparse(node)!r})")
        fname = node.func.id
        if fname in self.names.states:
            return self.delayed_state(fname, node)
        if fname == "where":
            if len(node.args) != 3:
                raise self.fail("where(condition, value_if_true, value_if_false) takes 3 arguments")
            cond = self.build(node.args[0], in_where=True)
            return sp.Piecewise((self.build(node.args[1]), cond), (self.build(node.args[2]), True))
        if fname not in FUNCTIONS:
            known = ", ".join(sorted([*FUNCTIONS, "where"]))
            raise self.fail(f"unknown function '{fname}' (known: {known})")
        nargs, ctor = FUNCTIONS[fname]
        if (nargs and len(node.args) != nargs) or (not nargs and len(node.args) < 2):
            want = f"{nargs} argument{'s' if nargs > 1 else ''}" if nargs else "2 or more arguments"
            raise self.fail(f"{fname}() takes {want}, got {len(node.args)}")
        return ctor(*(self.build(a) for a in node.args))  # type: ignore[operator]

    def delayed_state(self, state: str, node: ast.Call) -> sp.Expr:
        if not self.names.delayed:
            raise self.fail(f"a delayed state {state}(t - tau) is not allowed here")
        arg = node.args[0] if len(node.args) == 1 else None
        ok = (
            arg is not None
            and isinstance(arg, ast.BinOp)
            and isinstance(arg.op, ast.Sub)
            and isinstance(arg.left, ast.Name)
            and arg.left.id == "t"
        )
        if not ok:
            raise self.fail(
                f"a delayed state is written {state}(t - tau), got {ast.unparse(node)!r}"
            )
        inner = _Builder(
            Names(parameters=self.names.parameters, delays=self.names.delays, time=False),
            self.source,
            self.field,
        )
        delay = sp.simplify(inner.build(arg.right))
        if delay.is_number and not float(delay) > 0:  # type: ignore[arg-type]
            raise self.fail(f"the delay in {ast.unparse(node)!r} must be > 0, got {delay}")
        for d in self.delayed:
            if d.state == state and sp.simplify(d.delay - delay) == 0:
                return d.symbol
        d = Delayed(state, delay, _delayed_symbol(state, len(self.delayed)))
        self.delayed.append(d)
        return d.symbol


def parse_expression(text: object, names: Names, *, field: str, source: str = "") -> Expression:
    """Parse one user expression, checking every name it uses.

    Parameters
    ----------
    text : str or number
        The expression, e.g. ``"-c*v - a2*x + Q*(v - v(t - T))"``; a number is taken as is.
    names : Names
        The names it may use.
    field : str
        Where it stands, for error messages (e.g. ``"model.rhs.v"``).
    source : str, optional
        The file it comes from, for error messages.

    Returns
    -------
    Expression

    Raises
    ------
    ModelDefinitionError
        On a syntax error, a construct outside the whitelist, or an undeclared name.

    Examples
    --------
    >>> n = Names(states=("x", "v"), parameters=("c", "T"))
    >>> e = parse_expression("-c*v - x + v(t - T)", n, field="rhs.v")
    >>> sorted(e.names), [d.state for d in e.delayed]
    (['c', 'v', 'x'], ['v'])
    >>> parse_expression("__import__('os')", n, field="rhs.v")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vibroimpact.models.expressions.ModelDefinitionError: rhs.v: unknown function '__import__' ...
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise ModelDefinitionError(source, field, f"must be an expression string, got {text!r}")
    string = str(text)
    try:
        tree = ast.parse(string.strip(), mode="eval")
    except SyntaxError as exc:
        raise ModelDefinitionError(
            source, field, f"cannot parse {string!r}: {exc.msg} at column {exc.offset}"
        ) from None
    builder = _Builder(names, source, field)
    expr = sp.sympify(builder.build(tree.body))
    return Expression(string, expr, tuple(builder.delayed))


# --- code generation --------------------------------------------------------------------------
#: integer powers up to this one are printed as products (see ``_ScalarPrinter._print_Pow``)
MAX_EXPANDED_POWER = 16


class _ScalarPrinter(PythonCodePrinter):
    """Scalar Python over the math module, for numba: sign, min/max and where written out."""

    def __init__(self, symbols: Mapping[sp.Symbol, str]):
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})
        self.symbols = {str(k): v for k, v in symbols.items()}

    def _print_Symbol(self, e: sp.Symbol) -> str:
        if e.name not in self.symbols:
            raise KeyError(f"no code for the symbol {e.name!r}")
        return self.symbols[e.name]

    def _print_sign(self, e: sp.Expr) -> str:
        # a conditional expression, not float(bool): numba has no float(bool); sign(nan) = 0
        a = self._print(e.args[0])
        return f"(1.0 if ({a}) > 0.0 else (-1.0 if ({a}) < 0.0 else 0.0))"

    def _print_Min(self, e: sp.Expr) -> str:
        return "min(" + ", ".join(self._print(a) for a in e.args) + ")"

    def _print_Max(self, e: sp.Expr) -> str:
        return "max(" + ", ".join(self._print(a) for a in e.args) + ")"

    def _print_Abs(self, e: sp.Expr) -> str:
        return f"abs({self._print(e.args[0])})"

    def _print_Pow(self, e: sp.Expr, rational: bool = False) -> str:
        # An integer power as written-out products: numba would expand x**3 into
        # multiplications and CPython call pow, which differ in the last bit; the same
        # products in both twins keep them bitwise equal.
        base, n = e.args
        if n.is_Integer and 2 <= abs(int(n)) <= MAX_EXPANDED_POWER:
            b = self.parenthesize(base, PRECEDENCE["Mul"] + 1)
            prod = "*".join([b] * abs(int(n)))
            return f"({prod})" if n > 0 else f"(1.0/({prod}))"
        return super()._print_Pow(e, rational=rational)


def to_python(expr: sp.Expr, symbols: Mapping[sp.Symbol, str]) -> str:
    """Print ``expr`` as scalar Python source, each symbol replaced by the text it maps to.

    Examples
    --------
    >>> x, c = sp.symbols("x c", real=True)
    >>> to_python(-c * sp.sign(x), {x: "y[0]", c: "p[1]"})
    '-p[1]*(1.0 if (y[0]) > 0.0 else (-1.0 if (y[0]) < 0.0 else 0.0))'
    """
    return _ScalarPrinter(symbols).doprint(sp.sympify(expr))


def check_finite(value: float, *, field: str, source: str = "", at: str = "at the start") -> float:
    """Return ``value`` if finite, else raise :class:`ModelDefinitionError` naming the field."""
    if not math.isfinite(value):
        raise ModelDefinitionError(source, field, f"is not finite {at} (value {value!r})")
    return value


def declared(names: Iterable[str], *, what: str, field: str, source: str = "") -> tuple[str, ...]:
    """Check a list of declared names (identifiers, unique, not reserved); return it as a tuple."""
    out: list[str] = []
    reserved = {"t", "where", *FUNCTIONS}
    for name in names:
        if not isinstance(name, str) or not name.isidentifier():
            raise ModelDefinitionError(source, field, f"{what} name {name!r} is not an identifier")
        if name in reserved:
            raise ModelDefinitionError(source, field, f"{what} name '{name}' is reserved")
        if name.startswith("_"):
            raise ModelDefinitionError(
                source, field, f"{what} name '{name}' must not start with '_'"
            )
        if name in out:
            raise ModelDefinitionError(source, field, f"{what} name '{name}' is declared twice")
        out.append(name)
    return tuple(out)
