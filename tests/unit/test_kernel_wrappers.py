"""Which kernel functions keep numba's CPython wrapper (``_kernels.CALLED_FROM_PYTHON``).

The helpers of ``engine/_kernels.py`` are compiled without the wrapper that calls them from
Python (it costs first-compile time and nothing calls them from Python). A helper that *is*
called from Python without it crashes the process, so this checks, from the sources, that
every function Python reaches keeps it: ``run``, the helpers the benchmarks and tests call,
and every kernel function the general engine's Python twin calls (it runs the ``py_func`` of
the primitives it takes from ``_kernels``; their bodies call other kernel functions, compiled,
from Python; what those call in turn is called from compiled code). Fails on a change that
drops one of those from the list.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

pytest.importorskip("numba")

from vibroimpact.engine import _kernels as K  # noqa: E402

ENGINE = Path(K.__file__).parent
ROOT = ENGINE.parents[2]


def _calls() -> tuple[dict[str, set[str]], set[str]]:
    """Each decorated kernel function's callees (by name) and the inlined ones."""
    src = (ENGINE / "_kernels.py").read_text()
    calls: dict[str, set[str]] = {}
    inline: set[str] = set()
    for node in ast.parse(src).body:
        if isinstance(node, ast.FunctionDef) and node.decorator_list:
            dec = ast.get_source_segment(src, node.decorator_list[0]) or ""
            if not dec.startswith("njit("):
                continue
            calls[node.name] = {
                n.func.id
                for n in ast.walk(node)
                if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
            }
            if "inline=" in dec:
                inline.add(node.name)
    return calls, inline


def _reached_from_python() -> set[str]:
    calls, _ = _calls()
    general = (ENGINE / "_general_kernels.py").read_text()
    twin_roots = set(re.findall(r"_prim\(_k\.(\w+)\)", general))
    assert twin_roots, "the general kernels take no primitive from _kernels any more?"
    direct = {"run"}
    for path in [*(ROOT / "benchmarks").glob("*.py"), *(ROOT / "tests").rglob("*.py")]:
        direct |= set(re.findall(r"\b(?:K|_kernels)\.(\w+)\(", path.read_text()))
    reached = {f for f in direct if f in calls}
    for root in twin_roots:  # the twin runs the root's py_func: its callees are called from Python
        reached |= {c for c in calls.get(root, ()) if c in calls}
    return reached


def test_every_function_python_calls_keeps_its_wrapper():
    _, inline = _calls()
    missing = sorted(f for f in _reached_from_python() - inline if f not in K.CALLED_FROM_PYTHON)
    assert not missing, f"called from Python but compiled without a CPython wrapper: {missing}"


def test_the_dispatchers_carry_the_flag_the_list_says():
    """The list is what the decorators did (and the helpers left out really lose the wrapper)."""
    from numba.core.dispatcher import Dispatcher

    calls, inline = _calls()
    for name in calls:
        disp = getattr(K, name)
        assert isinstance(disp, Dispatcher), name
        wrapped = not disp.targetoptions.get("no_cpython_wrapper", False)
        assert wrapped == (name in K.CALLED_FROM_PYTHON or name in inline), name
