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

    def rhs_body(self) -> list[str]:
        m = self.model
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
            *rhs,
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
            "@cfunc(SIG_RHS, cache=True)",
            "def rhs(t, y_, yd_, p_, mode, out_):",
            f"    y = carray(y_, ({n},))",
            f"    yd = carray(yd_, ({max(n_yd, 1)},))",
            f"    p = carray(p_, ({max(n_p, 1)},))",
            f"    out = carray(out_, ({n},))",
            *rhs,
            "",
            "",
            "@cfunc(SIG_SURFACES, cache=True)",
            "def surfaces(t, y_, p_, mode, out_):",
            f"    y = carray(y_, ({n},))",
            f"    p = carray(p_, ({max(n_p, 1)},))",
            f"    out = carray(out_, ({max(n_ev, 1)},))",
            *surf,
            "",
            "",
            "@cfunc(SIG_JUMP, cache=True)",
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
