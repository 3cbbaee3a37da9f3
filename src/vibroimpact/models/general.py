"""A user's own model: states, equations, delays, modes, events and jump maps (issue 12).

:class:`GeneralModel` is the frozen, validated definition of a hybrid delay system written by
the user, from Python (:meth:`GeneralModel.from_dict`) or from TOML
(:func:`load_general_model`, the ``[model]`` table with ``type = "general"``)::

    [model]
    type = "general"
    states = ["x", "v"]
    parameters = { c = 0.02, a2 = 8.0, P0 = 0.01, w = 2.8, Q = -0.01, s = 0.0005, R = 0.65 }
    delays = { T = "2*pi/w" }

    [model.rhs]
    x = "v"
    v = "-c*v - a2*x + P0*cos(w*t) + Q*(v - v(t - T))"

    [[model.events]]
    name = "impact"
    surface = "x - s"
    direction = 1
    jump = { v = "-R*v" }
    impact = { position = "x", velocity = "v", stop = "s" }

    [initial]
    state = { x = 0.0, v = 0.0 }

Every expression is parsed by :mod:`vibroimpact.models.expressions` (a whitelisted syntax,
never ``eval``) and every name is checked; errors are one line naming the file, the field and
the problem (:class:`~vibroimpact.models.expressions.ModelDefinitionError`). The definition
as given is kept (:meth:`GeneralModel.definition`), so a result file can store it and rebuild
the model on load.

This module holds the definition only; the engines run it through its compiled functions.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import sympy as sp

from .expressions import (
    Expression,
    ModelDefinitionError,
    Names,
    declared,
    parse_expression,
    to_python,
)

__all__ = ["EventDef", "ImpactDef", "ModeDef", "GeneralModel", "load_general_model"]

_MODEL_KEYS = ("type", "states", "parameters", "delays", "modes", "rhs", "events", "units")
_EVENT_KEYS = ("name", "surface", "direction", "modes", "jump", "mode", "terminal", "impact")
_INITIAL_KEYS = ("state", "history")


@dataclass(frozen=True)
class ImpactDef:
    """An event declared as a rigid-stop impact: the engine's stop treatment applies.

    Attributes
    ----------
    position, velocity : int
        Indices of the position state that meets the stop and of its velocity.
    stop : Expression
        The stop position, an expression of the parameters.
    restitution : Expression
        R in the jump ``velocity -> -R velocity`` (read off the event's jump map, which must
        have that form).
    side : int
        +1: the stop is above (the surface ``position - stop`` is crossed upwards); -1: below.
    """

    position: int
    velocity: int
    stop: Expression
    restitution: Expression
    side: int


@dataclass(frozen=True)
class EventDef:
    """One event surface g(t, y) = 0 and what happens when it is crossed.

    Attributes
    ----------
    name : str
    surface : Expression
        g(t, y): the event fires where it crosses zero (no delayed states).
    direction : int
        +1: g crosses upwards, -1: downwards, 0: both.
    modes : tuple of str
        The modes in which the event is active (all when empty).
    jump : tuple of (int, Expression)
        New values of some states (index, expression of the states before the event).
    mode : str or None
        The mode after the event (None: unchanged).
    terminal : bool
        Whether the run ends at this event.
    impact : ImpactDef or None
        Set when the event is a rigid-stop impact.
    """

    name: str
    surface: Expression
    direction: int = 0
    modes: tuple[str, ...] = ()
    jump: tuple[tuple[int, Expression], ...] = ()
    mode: str | None = None
    terminal: bool = False
    impact: ImpactDef | None = None


@dataclass(frozen=True)
class ModeDef:
    """A named mode: parameter values it sets and right-hand sides it replaces.

    Attributes
    ----------
    name : str
    parameters : tuple of (str, float)
        Parameter values in force while in this mode.
    rhs : tuple of (int, Expression)
        Right-hand sides replaced in this mode (state index, expression).
    """

    name: str
    parameters: tuple[tuple[str, float], ...] = ()
    rhs: tuple[tuple[int, Expression], ...] = ()


def _table(value: Any, *, source: str, field: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ModelDefinitionError(source, field, f"must be a table, got {value!r}")
    return dict(value)


def _unknown_keys(table: Mapping[str, Any], valid: tuple[str, ...], *, source: str, field: str):
    for key in table:
        if key not in valid:
            raise ModelDefinitionError(
                source, f"{field}.{key}", "unknown key; valid keys are: " + ", ".join(valid)
            )


def _number(value: Any, *, source: str, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelDefinitionError(source, field, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ModelDefinitionError(source, field, f"must be finite, got {value!r}")
    return v


def evaluate_expression(
    expr: sp.Expr, values: Mapping[str, float], *, source: str, field: str
) -> float:
    """Evaluate in double precision, as the engines will (sympy's evalf works in decimal)."""
    expr = sp.sympify(expr)
    symbols = sorted(expr.free_symbols, key=str)
    missing = [str(x) for x in symbols if str(x) not in values]
    if missing:
        raise ModelDefinitionError(source, field, f"uses '{missing[0]}', which has no value here")
    # the code is printed by to_python from a tree parse_expression whitelisted: no user text
    code = to_python(expr, {x: f"_values[{i}]" for i, x in enumerate(symbols)})
    args = [float(values[str(x)]) for x in symbols]
    try:
        v = float(
            eval(
                code,
                {
                    "math": math,
                    "__builtins__": {},
                    "min": min,
                    "max": max,
                    "abs": abs,
                    "float": float,
                },
                {"_values": args},
            )
        )
    except (ValueError, ZeroDivisionError, OverflowError, TypeError) as exc:
        raise ModelDefinitionError(source, field, f"is not a finite real number ({exc})") from None
    if not math.isfinite(v):
        raise ModelDefinitionError(source, field, f"is not a finite real number ({v})")
    return v


@dataclass(frozen=True)
class GeneralModel:
    """A hybrid delay system written by the user (see the module docstring for the format).

    Build it with :meth:`from_dict` or :func:`load_general_model`; change parameter values
    with :meth:`replace`. The attributes are the validated definition.

    Attributes
    ----------
    states : tuple of str
    parameter_values : tuple of (str, float)
    delays : tuple of (str, Expression)
        Named delays, expressions of the parameters.
    modes : tuple of ModeDef
        The first is the initial mode; a model without modes has one mode, ``"default"``.
    rhs : tuple of Expression
        d(state)/dt, one per state, in the order of :attr:`states`.
    events : tuple of EventDef
    initial_state : tuple of float
        The state at the start.
    history : tuple of Expression or None
        The state before the start as expressions in t (None: constant, the initial state).
    source : str
        Where the definition came from (a file name), for messages.
    units : tuple of (str, str)
        Units declared for the time ``t`` and the states (``[model] units = { t = "s",
        x = "m" }``), for printed output only: the equations are unit-free. Empty: none
        declared (:meth:`unit` gives "").

    Examples
    --------
    >>> m = GeneralModel.from_dict({
    ...     "model": {"type": "general", "states": ["x", "v"],
    ...               "parameters": {"k": 4.0}, "rhs": {"x": "v", "v": "-k*x"}},
    ...     "initial": {"state": {"x": 1.0, "v": 0.0}}})
    >>> m.parameters(), m.replace(k=9.0).parameters()
    ({'k': 4.0}, {'k': 9.0})
    """

    states: tuple[str, ...]
    parameter_values: tuple[tuple[str, float], ...]
    delays: tuple[tuple[str, Expression], ...]
    modes: tuple[ModeDef, ...]
    rhs: tuple[Expression, ...]
    events: tuple[EventDef, ...]
    initial_state: tuple[float, ...]
    history: tuple[Expression, ...] | None
    source: str = ""
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)
    functions: Any = field(default=None, repr=False, compare=False)
    units: tuple[tuple[str, str], ...] = ()

    # --- construction -------------------------------------------------------------------
    @classmethod
    def from_dict(cls, config: Mapping[str, Any], *, source: str = "") -> GeneralModel:
        """Build a model from a parsed definition (the dict a TOML file gives).

        Parameters
        ----------
        config : mapping
            With a ``model`` table (``type = "general"``) and optionally an ``initial`` table.
        source : str, optional
            The file it came from, for error messages.
        """
        top = _table(config, source=source, field="(top level)")
        model = _table(top.get("model"), source=source, field="model")
        if model.get("type") != "general":
            raise ModelDefinitionError(
                source, "model.type", f'must be "general", got {model.get("type")!r}'
            )
        _unknown_keys(model, _MODEL_KEYS, source=source, field="model")
        return _Parser(source).model(
            model, _table(top.get("initial"), source=source, field="initial"), top
        )

    @classmethod
    def from_functions(
        cls,
        rhs: Callable[..., Any],
        *,
        states: Sequence[str],
        parameters: Mapping[str, float] | None = None,
        delays: Mapping[str, Any] | None = None,
        modes: Mapping[str, Mapping[str, float]] | None = None,
        mode_rhs: Mapping[str, Callable[..., Any]] | None = None,
        events: Sequence[Mapping[str, Any]] = (),
        initial: Mapping[str, float] | Sequence[float] | None = None,
        history: Any = "constant",
        method: str = "trace",
        source: str = "",
        units: Mapping[str, str] | None = None,
    ) -> GeneralModel:
        """Build a model whose equations are Python functions (see :mod:`.functions`).

        Parameters
        ----------
        rhs : callable
            ``rhs(t, y, yd, p)``: the derivatives, a tuple or list in the order of ``states``
            or a dict by state name. ``y.x`` (or ``y[0]``) is the state ``x``, ``yd.T.x`` the
            state ``x`` at ``t - T`` for a declared delay ``T``, ``p.c`` the parameter ``c``.
        states : sequence of str
            The state vector, in order.
        parameters : mapping, optional
            ``name: value``.
        delays : mapping, optional
            ``name: value``: a number, an expression string of the parameters (``"2*pi/w"``)
            or a function ``delay(p)``.
        modes : mapping, optional
            ``mode: {parameter: value}`` as the TOML table ``[model.modes]`` (the first is the
            initial mode).
        mode_rhs : mapping, optional
            ``mode: rhs function`` replacing the right-hand sides in that mode (a dict
            return may list only the states it replaces).
        events : sequence of mapping, optional
            Each with the keys of a TOML ``[[model.events]]`` table; ``surface`` may be a
            function ``surface(t, y, p)`` and ``jump`` a function ``jump(t, y, p)``
            returning the new values (a dict of the states that change, or the whole state).
        initial : mapping or sequence, optional
            The state at t = 0 (0 for the states not given).
        history : "constant", mapping or callable, optional
            The state before t = 0: constant, expression strings by state, or a function
            ``history(t, p)`` returning the states (a dict may list some only).
        method : {"trace", "numba"}
            ``"trace"``: the functions are traced with sympy into the model's expressions
            (the model is then the same as written with strings; :meth:`definition` gives
            them as text). ``"numba"``: the right-hand side is compiled as it is (for code
            that cannot be traced, such as an ``if`` on a state); events must still trace.
        source : str, optional
            Where the model comes from, for messages.
        units : mapping, optional
            ``name: unit`` for ``"t"`` and states, as the TOML table ``units`` (printed
            output only).

        Raises
        ------
        FunctionModelError
            (a :class:`ModelDefinitionError` and a :class:`~vibroimpact.errors.ParameterError`)
            naming the function and the problem: a wrong signature, wrong keys or number of
            values returned, an undeclared name, a value that is not finite at the start, or
            a function that cannot be traced (and why).

        Examples
        --------
        >>> from vibroimpact.models.functions import cos
        >>> def rhs(t, y, yd, p):
        ...     return (y.v, -p.c*y.v - p.k*y.x + p.F*cos(p.w*t) + p.q*(y.v - yd.T.v))
        >>> m = GeneralModel.from_functions(
        ...     rhs, states=["x", "v"], delays={"T": "2*pi/w"},
        ...     parameters={"c": 0.1, "k": 1.0, "F": 0.5, "w": 1.3, "q": -0.05})
        >>> m.definition()["model"]["rhs"]["v"]
        'F*cos(t*w) - c*v - k*x + q*(-v(t - T) + v)'
        """
        from .functions import build_from_functions

        return build_from_functions(
            rhs,
            states=states,
            parameters=parameters,
            delays=delays,
            modes=modes,
            mode_rhs=mode_rhs,
            events=events,
            initial=initial,
            history=history,
            method=method,
            source=source,
            units=units,
        )

    def replace(self, **params: float) -> GeneralModel:
        """Return the model with some parameter values changed (names as declared)."""
        values = dict(self.parameter_values)
        if self.functions is not None:  # compiled functions: build it again, new values
            for name in params:
                if name not in values:
                    raise ModelDefinitionError(
                        self.source,
                        f"parameter {name!r}",
                        "unknown parameter; the model's parameters are: " + ", ".join(values),
                    )
            kw = dict(self.functions.arguments)
            kw["parameters"] = {**values, **params}
            return GeneralModel.from_functions(self.functions.rhs, method="numba", **kw)
        for name, value in params.items():
            if name not in values:
                raise ModelDefinitionError(
                    self.source,
                    f"parameter {name!r}",
                    "unknown parameter; the model's parameters are: " + ", ".join(values),
                )
            values[name] = _number(value, source=self.source, field=f"parameter {name!r}")
        raw = {**self.raw, "model": {**self.raw["model"], "parameters": values}}
        return GeneralModel.from_dict(raw, source=self.source)

    def __reduce_ex__(self, protocol: Any) -> Any:
        """Pickle the model; one of compiled functions by reference to them.

        A model built with ``from_functions(..., method="numba")`` is rebuilt from its
        right-hand side functions (pickled by reference: module and name) and the text of
        its other parts, so a sweep's worker process gets the same model (and the same
        runs). A lambda or a closure cannot be found by reference: pickling raises a
        :class:`~vibroimpact.models.functions.FunctionModelError` naming it.
        """
        if self.functions is None:
            return super().__reduce_ex__(protocol)
        from .functions import reduce_numba_model

        return reduce_numba_model(self.functions, self.source)

    # --- what the model knows -----------------------------------------------------------
    def parameters(self) -> dict[str, float]:
        """Return the parameter values by name."""
        return dict(self.parameter_values)

    def parameter_names(self) -> tuple[str, ...]:
        """Return the names :meth:`replace` accepts (what a sweep may vary), in declared order."""
        return tuple(name for name, _ in self.parameter_values)

    def definition(self) -> dict[str, Any]:
        """Return the definition as given (with the current parameter values): TOML-able.

        Raises
        ------
        ModelDefinitionError
            For a model whose right-hand side is a compiled Python function
            (``from_functions(..., method="numba")``): it has no text form, so no file can
            store it.
        """
        if self.functions is not None:
            from .functions import FunctionModelError

            raise FunctionModelError(
                self.source,
                f"rhs function {self.functions.rhs.__qualname__!r}",
                "is compiled as Python code (method='numba'), which no file can store; build "
                "the model with method='trace' (an if on a state written with where()) to "
                "save it",
            )
        return {**self.raw, "model": {**self.raw["model"], "parameters": self.parameters()}}

    def delay_values(self) -> dict[str, float]:
        """Return each named delay's value (all are > 0)."""
        p = self.parameters()
        return {
            name: evaluate_expression(e.expr, p, source=self.source, field=f"model.delays.{name}")
            for name, e in self.delays
        }

    def unit(self, name: str) -> str:
        """Return the declared unit of the time ``"t"`` or of a state ("" if none declared)."""
        return dict(self.units).get(name, "")

    @property
    def n_states(self) -> int:
        """The number of states."""
        return len(self.states)

    @property
    def mode_names(self) -> tuple[str, ...]:
        """The modes' names; the first is the initial mode."""
        return tuple(m.name for m in self.modes)


def load_general_model(path: str | Path) -> GeneralModel:
    """Read a general model from a TOML file (see the module docstring for the format)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ModelDefinitionError(str(path), "(file)", f"cannot be read: {exc.strerror}") from None
    try:
        config = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ModelDefinitionError(str(path), "(file)", f"is not valid TOML: {exc}") from None
    return GeneralModel.from_dict(config, source=str(path))


class _Parser:
    """Turns the definition's tables into the validated parts of a GeneralModel."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, field: str, problem: str) -> ModelDefinitionError:
        return ModelDefinitionError(self.source, field, problem)

    def model(
        self, m: dict[str, Any], initial: dict[str, Any], raw: Mapping[str, Any]
    ) -> GeneralModel:
        src = self.source
        states_in = m.get("states")
        if not isinstance(states_in, list) or not states_in:
            raise self.fail("model.states", f"must be a non-empty list of names, got {states_in!r}")
        states = declared(states_in, what="state", field="model.states", source=src)
        params_in = _table(m.get("parameters"), source=src, field="model.parameters")
        pnames = declared(params_in, what="parameter", field="model.parameters", source=src)
        clash = set(pnames) & set(states)
        if clash:
            raise self.fail("model.parameters", f"'{sorted(clash)[0]}' is also a state")
        values = {
            k: _number(v, source=src, field=f"model.parameters.{k}") for k, v in params_in.items()
        }
        delays = self.delays(m, pnames, values, taken=set(states) | set(pnames))
        names = Names(states=states, parameters=pnames, delays={k: e.expr for k, e in delays})
        modes = self.modes(m, states, names, values)
        rhs = self.rhs(m, states, names, modes)
        events = self.events(m, states, pnames, modes)
        init, history = self.initial(initial, states, pnames)
        units = self.units(m, states)
        model = GeneralModel(
            states=states,
            parameter_values=tuple(values.items()),
            delays=delays,
            modes=modes,
            rhs=rhs,
            events=events,
            initial_state=init,
            history=history,
            source=src,
            raw=dict(raw),
            units=units,
        )
        self.check_start(model)
        return model

    def units(self, m, states) -> tuple[tuple[str, str], ...]:
        """The ``units`` table: a short text for ``t`` and for some states (printing only)."""
        table = _table(m.get("units"), source=self.source, field="model.units")
        out = []
        for name, unit in table.items():
            if name != "t" and name not in states:
                raise self.fail(
                    f"model.units.{name}",
                    f"is not t or a state (states: {', '.join(states)})",
                )
            if not isinstance(unit, str) or not unit.isprintable() or len(unit) > 32:
                raise self.fail(
                    f"model.units.{name}",
                    f'must be a short text such as "s" or "m/s" (up to 32 printable '
                    f"characters), got {unit!r}",
                )
            out.append((name, unit))
        return tuple(out)

    def delays(self, m, pnames, values, taken) -> tuple[tuple[str, Expression], ...]:
        table = _table(m.get("delays"), source=self.source, field="model.delays")
        dnames = declared(table, what="delay", field="model.delays", source=self.source)
        const = Names(parameters=pnames, time=False, delayed=False)
        out = []
        for name in dnames:
            fld = f"model.delays.{name}"
            if name in taken:
                raise self.fail(fld, f"'{name}' is also a state or a parameter")
            e = parse_expression(table[name], const, field=fld, source=self.source)
            if not evaluate_expression(e.expr, values, source=self.source, field=fld) > 0.0:
                raise self.fail(fld, f"must be > 0 (it is {table[name]!r})")
            out.append((name, e))
        return tuple(out)

    def modes(self, m, states, names, values) -> tuple[ModeDef, ...]:
        table = _table(m.get("modes"), source=self.source, field="model.modes")
        if not table:
            table = {"default": {}}
        mnames = declared(table, what="mode", field="model.modes", source=self.source)
        rhs_table = _table(m.get("rhs"), source=self.source, field="model.rhs")
        out = []
        for name in mnames:
            fld = f"model.modes.{name}"
            sets = _table(table[name], source=self.source, field=fld)
            for k in sets:
                if k not in values:
                    raise self.fail(
                        f"{fld}.{k}", "unknown parameter (a mode may set declared parameters only)"
                    )
            pv = tuple(
                (k, _number(v, source=self.source, field=f"{fld}.{k}")) for k, v in sets.items()
            )
            over = _table(rhs_table.get(name), source=self.source, field=f"model.rhs.{name}")
            rhs = tuple(
                (
                    self.state_index(states, k, f"model.rhs.{name}.{k}"),
                    parse_expression(v, names, field=f"model.rhs.{name}.{k}", source=self.source),
                )
                for k, v in over.items()
            )
            out.append(ModeDef(name, pv, rhs))
        return tuple(out)

    def state_index(self, states, name, fld) -> int:
        if name not in states:
            raise self.fail(fld, f"'{name}' is not a state (states: {', '.join(states)})")
        return states.index(name)

    def rhs(self, m, states, names, modes) -> tuple[Expression, ...]:
        table = _table(m.get("rhs"), source=self.source, field="model.rhs")
        mode_names = {md.name for md in modes}
        for k, v in table.items():
            if isinstance(v, Mapping):
                if k not in mode_names:
                    raise self.fail(
                        f"model.rhs.{k}",
                        f"'{k}' is not a mode (a table under model.rhs replaces the "
                        "right-hand sides of a mode)",
                    )
            elif k not in states:
                raise self.fail(
                    f"model.rhs.{k}", f"'{k}' is not a state (states: {', '.join(states)})"
                )
        out = []
        for name in states:
            if name not in table or isinstance(table[name], Mapping):
                raise self.fail(f"model.rhs.{name}", "missing: every state needs its derivative")
            out.append(
                parse_expression(table[name], names, field=f"model.rhs.{name}", source=self.source)
            )
        return tuple(out)

    def events(self, m, states, pnames, modes) -> tuple[EventDef, ...]:
        items = m.get("events", [])
        if not isinstance(items, list):
            raise self.fail("model.events", "must be a list of tables ([[model.events]])")
        mode_names = tuple(md.name for md in modes)
        plain = Names(states=states, parameters=pnames, delayed=False)
        out, seen = [], set()
        for i, ev in enumerate(items):
            fld = f"model.events[{i}]"
            ev = _table(ev, source=self.source, field=fld)
            _unknown_keys(ev, _EVENT_KEYS, source=self.source, field=fld)
            name = ev.get("name", f"event{i}")
            if not isinstance(name, str) or not name or name in seen:
                raise self.fail(f"{fld}.name", f"must be a unique non-empty string, got {name!r}")
            seen.add(name)
            fld = f"model.events.{name}"
            if "surface" not in ev:
                raise self.fail(
                    f"{fld}.surface", "missing: the event fires where this crosses zero"
                )
            surface = parse_expression(
                ev["surface"], plain, field=f"{fld}.surface", source=self.source
            )
            direction = ev.get("direction", 0)
            if direction not in (-1, 0, 1) or isinstance(direction, bool):
                raise self.fail(f"{fld}.direction", f"must be +1, -1 or 0, got {direction!r}")
            active = ev.get("modes", [])
            if not isinstance(active, list) or any(a not in mode_names for a in active):
                raise self.fail(
                    f"{fld}.modes",
                    f"must list modes of the model ({', '.join(mode_names)}), got {active!r}",
                )
            jump_t = _table(ev.get("jump"), source=self.source, field=f"{fld}.jump")
            jump = tuple(
                (
                    self.state_index(states, k, f"{fld}.jump.{k}"),
                    parse_expression(v, plain, field=f"{fld}.jump.{k}", source=self.source),
                )
                for k, v in jump_t.items()
            )
            after = ev.get("mode")
            if after is not None and after not in mode_names:
                raise self.fail(f"{fld}.mode", f"{after!r} is not a mode ({', '.join(mode_names)})")
            terminal = ev.get("terminal", False)
            if not isinstance(terminal, bool):
                raise self.fail(f"{fld}.terminal", f"must be true or false, got {terminal!r}")
            impact = None
            if "impact" in ev:
                impact = self.impact(
                    ev["impact"], fld, states, pnames, surface, int(direction), jump
                )
            out.append(
                EventDef(
                    name, surface, int(direction), tuple(active), jump, after, terminal, impact
                )
            )
        return tuple(out)

    def impact(self, spec, fld, states, pnames, surface, direction, jump) -> ImpactDef:
        spec = _table(spec, source=self.source, field=f"{fld}.impact")
        _unknown_keys(
            spec, ("position", "velocity", "stop"), source=self.source, field=f"{fld}.impact"
        )
        for key in ("position", "velocity", "stop"):
            if key not in spec:
                raise self.fail(f"{fld}.impact.{key}", "missing")
        ip = self.state_index(states, spec["position"], f"{fld}.impact.position")
        iv = self.state_index(states, spec["velocity"], f"{fld}.impact.velocity")
        const = Names(parameters=pnames, time=False, delayed=False)
        stop = parse_expression(spec["stop"], const, field=f"{fld}.impact.stop", source=self.source)
        x, s = sp.Symbol(states[ip], real=True), stop.expr
        g = surface.expr
        if sp.simplify(g - (x - s)) == 0:
            orientation = 1
        elif sp.simplify(g - (s - x)) == 0:
            orientation = -1
        else:
            orientation = 0
        if orientation == 0 or direction == 0:
            raise self.fail(
                f"{fld}.impact",
                f"a rigid-stop impact needs surface = {states[ip]} - stop (or stop - "
                f"{states[ip]}) and direction +1 or -1; "
                f"got {surface.text!r}, direction {direction}",
            )
        side = orientation * direction  # +1: the stop is above the motion, -1: below
        jumps = dict(jump)
        if set(jumps) != {iv}:
            raise self.fail(
                f"{fld}.jump",
                "a rigid-stop impact jumps the velocity only: "
                f'{{ {states[iv]} = "-R*{states[iv]}" }}',
            )
        v = sp.Symbol(states[iv], real=True)
        new = sp.expand(jumps[iv].expr)
        R = sp.simplify(-new / v)
        if R.free_symbols - {sp.Symbol(p, real=True) for p in pnames}:
            raise self.fail(
                f"{fld}.jump.{states[iv]}",
                f"a rigid-stop impact's jump must be -R*{states[iv]} with R an expression of "
                f"the parameters, got {jumps[iv].text!r}",
            )
        restitution = Expression(str(R), R)
        return ImpactDef(ip, iv, stop, restitution, side)

    def initial(
        self, initial, states, pnames
    ) -> tuple[tuple[float, ...], tuple[Expression, ...] | None]:
        _unknown_keys(initial, _INITIAL_KEYS, source=self.source, field="initial")
        state = _table(initial.get("state"), source=self.source, field="initial.state")
        for k in state:
            self.state_index(states, k, f"initial.state.{k}")
        init = tuple(
            _number(state.get(k, 0.0), source=self.source, field=f"initial.state.{k}")
            for k in states
        )
        hist = initial.get("history", "constant")
        if hist == "constant":
            return init, None
        table = _table(hist, source=self.source, field="initial.history")
        for k in table:
            self.state_index(states, k, f"initial.history.{k}")
        in_t = Names(parameters=pnames, delayed=False)
        exprs = tuple(
            parse_expression(
                table.get(k, repr(init[i])), in_t, field=f"initial.history.{k}", source=self.source
            )
            for i, k in enumerate(states)
        )
        return init, exprs

    def check_start(self, model: GeneralModel) -> None:
        """Every right-hand side, surface and jump is finite at the start state (t = 0)."""
        values = {
            **model.parameters(),
            "t": 0.0,
            **dict(zip(model.states, model.initial_state, strict=True)),
        }

        def at_start(e: Expression, fld: str) -> None:
            subs = dict(values)
            for d in e.delayed:
                subs[str(d.symbol)] = values[d.state]  # constant history: the start state
            evaluate_expression(
                e.expr, subs, source=self.source, field=f"{fld} (at the start state)"
            )

        for name, e in zip(model.states, model.rhs, strict=True):
            at_start(e, f"model.rhs.{name}")
        for md in model.modes:
            for i, e in md.rhs:
                at_start(e, f"model.rhs.{md.name}.{model.states[i]}")
        for ev in model.events:
            at_start(ev.surface, f"model.events.{ev.name}.surface")
            for i, e in ev.jump:
                at_start(e, f"model.events.{ev.name}.jump.{model.states[i]}")
