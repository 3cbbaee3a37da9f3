"""A general model's functions as compiled code, generated once per model and cached on disk.

The engine kernels are compiled once for all models; a general model
(:class:`~vibroimpact.models.general.GeneralModel`) brings its own right-hand side, event
surfaces and jump maps. They are printed as Python source (from the whitelisted, parsed
expressions: no user text reaches the source), written to a module in the user's cache
directory named by the hash of the source, and compiled by numba as C callbacks
(``numba.cfunc``) with fixed signatures. The kernels take them as first-class function
arguments of those signatures, so a new model costs the compile of its own small functions
(about a second), never the kernels' compile; a second process loads both from the cache.

The same source also runs as plain Python (:attr:`UserCode.py_rhs` ...), for the Python
engine twin.

Signatures (all arrays are C pointers to float64; ``mode`` is the mode's index)::

    rhs(t, y, yd, p, mode, out)        out[i] = d y_i / dt
    surfaces(t, y, p, mode, out)       out[k] = g_k(t, y)
    jump(k, t, y, p, out)              out = y after event k's jump map

``yd`` holds the delayed states, one slot per distinct (state, delay) pair in
:attr:`UserCode.delayed`; ``p`` is the parameter vector of the current mode
(:meth:`UserCode.parameter_table`).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import sympy as sp

from ..models.expressions import Expression, to_python
from ..models.general import GeneralModel
from .compiled import cache_directory  # one cache directory for all compiled code

__all__ = ["UserCode", "compile_model", "cache_directory"]

#: Bump when the generated source's layout changes (it is part of every module's hash).
CODEGEN_VERSION = 2


@dataclass(frozen=True)
class UserCode:
    """The compiled functions of one general model, and the tables the engine needs.

    Attributes
    ----------
    module : module
        The generated module (its source is ``module.__file__``).
    delayed : tuple of (int, int)
        For each delayed slot: (state index, delay index into :attr:`delays`).
    delays : tuple of sympy.Expr
        The distinct delays, expressions of the parameters.
    n_events : int
        The number of event surfaces.
    """

    module: ModuleType
    delayed: tuple[tuple[int, int], ...]
    delays: tuple[sp.Expr, ...]
    n_events: int

    @property
    def rhs(self) -> Any:
        """The compiled right-hand side (a numba cfunc)."""
        return self.module.rhs

    @property
    def surfaces(self) -> Any:
        """The compiled event surfaces (a numba cfunc)."""
        return self.module.surfaces

    @property
    def jump(self) -> Any:
        """The compiled jump maps (a numba cfunc)."""
        return self.module.jump

    @property
    def py_rhs(self) -> Any:
        """The right-hand side as plain Python on numpy arrays (the Python twin)."""
        return self.module.py_rhs

    @property
    def py_surfaces(self) -> Any:
        """The event surfaces as plain Python on numpy arrays."""
        return self.module.py_surfaces

    @property
    def py_jump(self) -> Any:
        """The jump maps as plain Python on numpy arrays."""
        return self.module.py_jump

    @staticmethod
    def parameter_table(model: GeneralModel) -> np.ndarray:
        """Return the parameter vector of each mode, shape (n_modes, n_parameters)."""
        base = model.parameters()
        names = list(base)
        rows = []
        for md in model.modes:
            values = {**base, **dict(md.parameters)}
            rows.append([values[n] for n in names])
        return np.array(rows, dtype=float).reshape(len(model.modes), len(names))

    def delay_values(self, model: GeneralModel) -> np.ndarray:
        """Return the distinct delays' values for ``model``'s parameters, shape (n_delays,)."""
        p = {sp.Symbol(k, real=True): v for k, v in model.parameters().items()}
        return np.array([float(sp.sympify(d).xreplace(p)) for d in self.delays], dtype=float)


def _symbols(model: GeneralModel) -> dict[sp.Symbol, str]:
    sym = {sp.Symbol(n, real=True): f"y[{i}]" for i, n in enumerate(model.states)}
    sym.update({sp.Symbol(n, real=True): f"p[{i}]" for i, n in enumerate(model.parameters())})
    sym[sp.Symbol("t", real=True)] = "t"
    return sym


class _Source:
    """Prints the generated module: plain Python functions, then their cfunc wrappers."""

    def __init__(self, model: GeneralModel):
        self.model = model
        funcs = model.functions
        # the distinct compiled functions, in the order the modes use them (_jit0, _py0, ...)
        self.functions: list[Any] = []
        for md in model.modes if funcs is not None else ():
            fn = funcs.function(md.name)
            if all(fn is not f for f in self.functions):
                self.functions.append(fn)
        self.sym = _symbols(model)
        self.delayed: list[tuple[int, int]] = []
        self.delays: list[sp.Expr] = []

    def slot(self, d: Any) -> int:
        """The yd slot of a delayed state (registered on first use)."""
        for j, dd in enumerate(self.delays):
            if sp.simplify(dd - d.delay) == 0:
                k = j
                break
        else:
            self.delays.append(d.delay)
            k = len(self.delays) - 1
        key = (self.model.states.index(d.state), k)
        if key not in self.delayed:
            self.delayed.append(key)
        return self.delayed.index(key)

    def code(self, e: Expression) -> str:
        sym = dict(self.sym)
        for d in e.delayed:
            sym[d.symbol] = f"yd[{self.slot(d)}]"
        return to_python(e.expr, sym)

    def call_body(self, jit: bool) -> list[str]:
        """Print the right-hand side of a model of compiled Python functions.

        The function in force (method="numba") is called with namedtuples of the states,
        the delayed states and the parameters; the slots follow the declared delays, then
        the states.
        """
        m, funcs = self.model, self.model.functions
        n = m.n_states
        slots = [self.slot(d) for d in m.rhs[0].delayed]
        ys = ", ".join(f"y[{i}]" for i in range(n))
        if funcs.delays:
            per = [
                "_StateT(" + ", ".join(f"yd[{j}]" for j in slots[k * n : (k + 1) * n]) + ")"
                for k in range(len(funcs.delays))
            ]
            yd = "_DelayedT(" + ", ".join(per) + ")"
        else:
            yd = "()"
        ps = "_ParamsT(" + ", ".join(f"p[{i}]" for i in range(len(funcs.parameters))) + ")"
        if not funcs.parameters:
            ps = "()"
        lines = []
        for k, md in enumerate(m.modes):
            fn = funcs.function(md.name)
            index = next(j for j, f in enumerate(self.functions) if f is fn)
            name = f"_{'jit' if jit else 'py'}{index}"
            by_name = funcs.returns_dict.get(id(fn), False)
            lines.append(f"    {'if' if k == 0 else 'elif'} mode == {k}:")
            lines.append(f"        r = {name}(t, _StateT({ys}), {yd}, {ps})")
            lines += [
                f"        out[{i}] = r[{m.states[i]!r}]"
                if by_name
                else f"        out[{i}] = r[{i}]"
                for i in range(n)
            ]
        lines.append("    else:")
        lines.append("        for i in range(len(out)):")
        lines.append("            out[i] = math.nan")
        return lines

    def rhs_body(self, jit: bool = True) -> list[str]:
        m = self.model
        if m.functions is not None:
            return self.call_body(jit)
        lines = []
        for k, md in enumerate(m.modes):
            over = dict(md.rhs)
            lines.append(f"    {'if' if k == 0 else 'elif'} mode == {k}:")
            for i in range(m.n_states):
                lines.append(f"        out[{i}] = {self.code(over.get(i, m.rhs[i]))}")
        lines.append("    else:")
        lines.append("        for i in range(len(out)):")
        lines.append("            out[i] = math.nan")
        return lines

    def surfaces_body(self) -> list[str]:
        lines = [
            f"    out[{k}] = {self.code(ev.surface)}" for k, ev in enumerate(self.model.events)
        ]
        return lines or ["    pass"]

    def jump_body(self) -> list[str]:
        m = self.model
        lines = ["    for i in range(len(y)):", "        out[i] = y[i]"]
        for k, ev in enumerate(m.events):
            if not ev.jump:
                continue
            lines.append(f"    if k == {k}:")
            for i, e in ev.jump:
                lines.append(f"        out[{i}] = {self.code(e)}")
        return lines

    def module(self) -> str:
        m = self.model
        n, n_p = m.n_states, len(m.parameters())
        rhs, surf, jump = self.rhs_body(), self.surfaces_body(), self.jump_body()
        py_rhs = self.rhs_body(jit=False)
        # compiled Python functions are globals of the module, not source: nothing to cache
        cache = "False" if m.functions is not None else "True"
        n_yd, n_ev = len(self.delayed), len(m.events)
        head = [
            f'"""Generated by vibroimpact (codegen {CODEGEN_VERSION}) for a general model."""',
            "import math",
            "from numba import carray, cfunc, types",
            "",
            "_D = types.float64",
            "_P = types.CPointer(types.float64)",
            "SIG_RHS = types.void(_D, _P, _P, _P, types.intp, _P)",
            "SIG_SURFACES = types.void(_D, _P, _P, types.intp, _P)",
            "SIG_JUMP = types.void(types.intp, _D, _P, _P, _P)",
            "",
            "",
            "def py_rhs(t, y, yd, p, mode, out):",
            *py_rhs,
            "",
            "",
            "def py_surfaces(t, y, p, mode, out):",
            *surf,
            "",
            "",
            "def py_jump(k, t, y, p, out):",
            *jump,
            "",
        ]
        wrappers = [
            "",
            f"@cfunc(SIG_RHS, cache={cache})",
            "def rhs(t, y_, yd_, p_, mode, out_):",
            f"    y = carray(y_, ({n},))",
            f"    yd = carray(yd_, ({max(n_yd, 1)},))",
            f"    p = carray(p_, ({max(n_p, 1)},))",
            f"    out = carray(out_, ({n},))",
            *rhs,
            "",
            "",
            f"@cfunc(SIG_SURFACES, cache={cache})",
            "def surfaces(t, y_, p_, mode, out_):",
            f"    y = carray(y_, ({n},))",
            f"    p = carray(p_, ({max(n_p, 1)},))",
            f"    out = carray(out_, ({max(n_ev, 1)},))",
            *surf,
            "",
            "",
            f"@cfunc(SIG_JUMP, cache={cache})",
            "def jump(k, t, y_, p_, out_):",
            f"    y = carray(y_, ({n},))",
            f"    p = carray(p_, ({max(n_p, 1)},))",
            f"    out = carray(out_, ({n},))",
            *jump,
            "",
        ]
        return "\n".join(head + wrappers)


def compile_model(model: GeneralModel, *, directory: str | os.PathLike | None = None) -> UserCode:
    """Generate, cache and compile the functions of ``model``.

    Parameters
    ----------
    model : GeneralModel
    directory : Path, optional
        Where to keep the generated module (default :func:`cache_directory`).

    Returns
    -------
    UserCode
        Its functions compile on first call of ``compile_model`` for this model's equations
        (parameter values are arguments, so :meth:`GeneralModel.replace` reuses the code).
    """
    src = _Source(model)
    text = src.module()
    if model.functions is not None:
        return _compile_functions(model, src, text)
    digest = hashlib.sha256(text.encode()).hexdigest()[:20]
    root = Path(directory if directory is not None else cache_directory()) / "models"
    root.mkdir(parents=True, exist_ok=True)
    path = root / f"model_{digest}.py"
    if not path.exists() or path.read_text() != text:
        tmp = root / f".model_{digest}.{os.getpid()}.tmp"
        tmp.write_text(text)
        os.replace(tmp, path)
    name = f"vibroimpact_usermodel_{digest}"
    module = sys.modules.get(name)
    if module is None:
        spec = importlib.util.spec_from_file_location(name, path)
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return UserCode(module, tuple(src.delayed), tuple(src.delays), len(model.events))


#: modules of compiled-function models, by their source and functions (numba compiles each once)
_FUNCTION_MODULES: dict[tuple, ModuleType] = {}


def _compile_functions(model: GeneralModel, src: _Source, text: str) -> UserCode:
    """Return the code of a model of compiled Python functions.

    The generated source is executed with the user's functions (``numba.njit`` of each, and
    the plain one for the Python twin) and the namedtuple types as globals. It is kept in
    memory only: the functions are objects, not source a file could cache.
    """
    from ..models.functions import compile_function

    funcs = model.functions
    key = (text, *(id(f) for f in src.functions))
    module = _FUNCTION_MODULES.get(key)
    if module is None or any(
        getattr(module, f"_py{i}") is not f for i, f in enumerate(src.functions)
    ):
        digest = hashlib.sha256(text.encode()).hexdigest()[:20]
        module = ModuleType(f"vibroimpact_usermodel_functions_{digest}")
        module.__dict__.update({"_StateT": funcs.Y, "_DelayedT": funcs.YD, "_ParamsT": funcs.P})
        for i, f in enumerate(src.functions):
            module.__dict__[f"_jit{i}"] = compile_function(f)
            module.__dict__[f"_py{i}"] = f
        exec(compile(text, f"<{module.__name__}>", "exec"), module.__dict__)
        _FUNCTION_MODULES[key] = module
    return UserCode(module, tuple(src.delayed), tuple(src.delays), len(model.events))
