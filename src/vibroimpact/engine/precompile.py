"""The first compile of the kernels on two cores: a child process compiles part of them.

numba compiles :func:`._kernels.run` and its ~50 cached helpers one after another in one
process: about half of it numba's own front end (type inference, inlining, lowering to LLVM IR
in Python), the rest LLVM (each helper's library links its callees' code and optimises and
emits it again; ``run``'s holds all of it). From an empty cache this module splits that work:
when numba is about to compile ``run`` (a cache miss), a child process (the same interpreter,
the same ``sys.path`` and environment, so the same numba cache directory) compiles part of the
helpers into numba's on-disk cache while this process compiles the others; a worker that needs
a helper the other compiles waits for it to appear in the cache and loads it from there
(numba's ``Dispatcher.compile`` looks in the cache before it compiles). Then this process
compiles ``run`` itself, without waiting for the child to finish: numba's type inference of
``run`` asks for each helper in turn, and a helper still being compiled by the child is waited
for only then. The machine code is numba's own, compiled for the same signatures, and a later
process loads the cached kernels as before: what is cached and under which key does not change.

Which helper goes where is planned from ``_compile_plan.py`` (the helpers' signatures, who
calls whom, and what each cost to compile), recorded by ``python -m
vibroimpact.engine.precompile --record`` from a compile in a fresh process; a test checks that
the recorded signatures are still the kernels' own. A stale or missing plan, a child that
fails, is killed or stalls only costs time: this process then compiles what is missing itself.
The child's output goes nowhere (the library prints nothing). ``VIBROIMPACT_COMPILE_WORKERS=1``
switches the split off (one process, numba's own order).

Both processes compile with Python's garbage collector making no full collection
(:data:`GC_THRESHOLDS`): numba's compile allocates millions of long-lived objects, and the
collector's repeated scans of them were a tenth of the compile's CPU time. And in both the
helpers only compiled code calls get no machine code of their own (:func:`_no_helper_machine_code`:
their optimised IR is cached, and ``run`` emits the code of all of them), a tenth of the
process's CPU and a seventh of the child's; and their module passes optimise their own function
alone, the callees' IR linked after them (``run``'s module optimises the whole, as before),
another ~2 s of each process's CPU. numba's compiler flags compare and hash without
rebuilding their dicts (:func:`_quick_flags`; they are compared on every typed call of a numpy
or math function: ~8 % of a first compile's CPU before), numba copies the IR of an
``inline="always"`` function it inlines once, with one memo, not twice with one per block
(:func:`_one_copy_memo`: each block's copy copied the function's whole scope again), and a
call numba has typed once is typed again from a memo (:func:`_memo_call_types`: ~18,800
typed calls, ~500 distinct, a seventh of a serial first compile's CPU). And the built-in
kernels' machine code is emitted without LLVM's loop strength reduction
(:func:`_no_loop_strength_reduction`: a quarter less of ``run``'s code generation, and a
kernel ~4 % faster on the machine measured).

Measured (``benchmarks/bench_compile.py``; the per-function table, ``--profile``, and the cold
starts are in docs/engine.md, "The first compile"): ``run``'s own compile is about a third of
the total and cannot be split, so on two cores the first run takes at least ``run``'s compile
plus half of the helpers'. numba's LLVM level for the helpers (``VIBROIMPACT_COMPILE_OPT``) or
no loop vectoriser changed the CPU time by 2-5 %, so :data:`OPT_LEVELS` is numba's.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["install", "plan", "schedule", "workers", "record"]

PLAN_FILE = Path(__file__).with_name("_compile_plan.py")

#: How long a worker waits for a helper the other one compiles without any sign of progress
#: (a new helper in the cache) before it compiles the helper itself (seconds).
STALL = 120.0
#: How often a waiting worker looks at the cache (seconds).
POLL = 0.05
#: The fraction of ``run``'s own recorded compile time spent before it needs its helpers
#: (numba's type inference of ``run``, which asks for them one by one; its lowering and LLVM
#: come after all of them). The child may still compile helpers during it, so the schedule
#: gives the child that much more.
OVERLAP = 0.15

_installed: set[int] = set()


def workers() -> int:
    """The processes a first compile uses: ``VIBROIMPACT_COMPILE_WORKERS``, else 1 or 2 by cores."""
    env = os.environ.get("VIBROIMPACT_COMPILE_WORKERS", "").strip()
    if env:
        try:
            return max(1, int(env))
        except ValueError:
            return 1
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return 2 if cores >= 2 else 1


def plan() -> dict | None:
    """The recorded compile plan (``{'functions': [...]}``), or None if it cannot be read."""
    try:
        from ._compile_plan import PLAN

        data = json.loads(json.dumps(PLAN))  # a copy
        funcs = data["functions"]
        for f in funcs:
            f["name"], f["signature"], f["callees"], f["seconds"]  # noqa: B018 - the keys
    except (ImportError, ValueError, KeyError, TypeError):
        return None
    return data


def schedule(
    functions: list[dict], n_workers: int = 2, start: float = 0.0, head: float = 0.0
) -> list[list[str]]:
    """Split the plan's compile tasks between ``n_workers`` processes (worker 0 is the caller).

    A list schedule on the recorded costs (HEFT): the tasks by decreasing length of the chain
    of costs from them up to the kernel ``run`` (the last task, left out here: worker 0
    compiles it after all others), each on the worker where it would finish first, after its
    callees. Returns each worker's task keys in order; a worker compiles its tasks in that
    order, waiting for callees another worker compiles.

    Parameters
    ----------
    functions : list of dict
        The plan's tasks (``key``, ``callees``, ``seconds``), in an order where each task's
        callees come before it (the plan's), ``run`` last.
    n_workers : int
        The processes.
    start : float
        When the other workers can start (seconds: a new process imports numba first).
    head : float
        Work of worker 0 beside its tasks that the others can overlap (seconds: the part of
        ``run``'s compile before it needs its helpers, :data:`OVERLAP`).
    """
    cost = {f["key"]: max(float(f["seconds"]), 0.0) for f in functions[:-1]}
    index = {k: i for i, k in enumerate(cost)}
    callees = {
        k: [c for c in f["callees"] if c in cost] for k, f in zip(cost, functions[:-1], strict=True)
    }
    callers: dict[str, list[str]] = {k: [] for k in cost}
    for k, cs in callees.items():
        for c in cs:
            callers[c].append(k)
    rank: dict[str, float] = {}
    for k in reversed(list(cost)):
        rank[k] = cost[k] + max((rank[c] for c in callers[k]), default=0.0)
    # worker 0 is free at once, the others once started; worker 0's head comes after its
    # tasks, so it counts only where a task would end (a worker 0 that idled at the start,
    # waiting for a callee a worker still importing numba compiles, is what it must avoid)
    free_at = [0.0] + [float(start)] * (n_workers - 1)
    bias = [float(head)] + [0.0] * (n_workers - 1)
    done_at: dict[str, float] = {}
    order: list[list[str]] = [[] for _ in range(n_workers)]
    for k in sorted(cost, key=lambda x: (-rank[x], index[x])):
        ready = max((done_at[c] for c in callees[k]), default=0.0)
        w = min(range(n_workers), key=lambda i: (max(free_at[i], ready) + bias[i], i))
        done_at[k] = free_at[w] = max(free_at[w], ready) + cost[k]
        order[w].append(k)
    return order


# --- the running side -----------------------------------------------------------------------------


def install(kernels: Any) -> None:
    """Make the first compile of ``kernels.run`` in this process use :func:`workers` processes.

    Cheap and idempotent: wraps the ``compile`` method of the ``run`` dispatcher (numba calls
    it on a call with no matching compiled version, before it looks in its cache); nothing is
    compiled or started until then, and only when ``run`` has no compile marker
    (:func:`.numba_cache.kernels_cached`: it was not compiled into this cache before).
    """
    from .numba_cache import kernels_cached

    disp = getattr(kernels, "run", None)
    if disp is None or id(disp) in _installed or not hasattr(disp, "compile"):
        return
    _installed.add(id(disp))
    original = disp.compile
    state: dict[str, bool] = {"tried": False}

    def compile(sig):
        if not state["tried"]:
            state["tried"] = True
            try:
                state["cold"] = not kernels_cached(disp)  # no marker: numba will compile run
            except Exception:
                pass
        if state.get("cold"):
            state["cold"] = False
            with first_compile(kernels), _no_loop_strength_reduction():
                try:
                    _compile_helpers(kernels, workers())
                except Exception:  # the split only saves time: numba compiles what is missing
                    pass
                try:
                    with _opt_level(opt_levels()[1]):
                        return original(sig)
                finally:
                    _release(kernels)
        return original(sig)

    disp.compile = compile


#: Python's garbage collector thresholds during a first compile (``gc.set_threshold``): the
#: two young generations as Python's defaults, the oldest never collected. numba's front end
#: and lowering allocate millions of objects that live until a function's compile ends, and
#: with the default thresholds the collector scanned the growing old generation again and
#: again: 22 full collections, 3.9 of the 4.6 s the collector took in a serial first compile
#: of 40.5 s CPU (measured with ``gc.callbacks``; 0.7 s with these thresholds). The cost is
#: memory: the cycles that outlive the young generations wait for the next full collection
#: after the compile, ~590 MB at the peak instead of ~440 MB. The previous thresholds are
#: restored after the compile.
GC_THRESHOLDS = (700, 10, 1_000_000)


def loop_strength_reduction() -> bool:
    """Whether a first compile keeps LLVM's loop strength reduction (default: it does not).

    ``VIBROIMPACT_COMPILE_LSR=1`` keeps it (numba's code generation as it is, for the
    benchmark's A/B on another machine); unset or ``0``: off (:func:`_no_loop_strength_reduction`).
    """
    return os.environ.get("VIBROIMPACT_COMPILE_LSR", "").strip() not in ("", "0")


_lsr_off = [0]  # the depth of nested blocks of _no_loop_strength_reduction

#: The LLVM major versions whose ``-disable-lsr`` option :func:`_no_loop_strength_reduction`
#: sets (LLVM's code generator has had it since long before 14, the LLVM of numba 0.60, and
#: 22 is the one measured). llvmlite hands the option to LLVM's parser without an error
#: stream, and LLVM's parser then ends the process on an option it does not know unless the
#: build swallows unknown options (llvmlite 0.50's does: nothing printed, nothing changed); so
#: under another LLVM the code generator is left as it is (the first compile ~1 s longer).
LSR_OPTION_LLVM = range(14, 23)


@contextlib.contextmanager
def _no_loop_strength_reduction():
    """LLVM's code generator without its loop strength reduction inside the block.

    The block of the built-in kernels' first compile (:func:`install`, ``_child``), not of the
    general engine's: its kernel was not shown faster without LSR (the paper's 1-DOF model
    written as a general model 1.02 times as long, the 2-DOF one 1.00, seven interleaved
    pairs), and its compile is not a target.

    LLVM's LSR pass (in the code generator, after the IR passes: it rewrites the address
    arithmetic of loops around fewer induction variables) took 0.53 of the 3.0 s that LLVM
    spent emitting ``run``'s machine code (``-time-passes`` on its optimised module), the
    longest pass after instruction selection, and on the kernels' loops (the stages' fixed
    loops, the history's lookups) its rewrite made slower code on the machine measured: with
    ``-disable-lsr`` the kernel alone took 0.96 times as long on both paper runs (the medians of
    8 interleaved pairs of ``benchmarks/bench_kernel.py CASE 9 10 1e-9``, each side's cache from
    its own first compile), and the first compile from an empty cache ~0.95 times as long
    (alternated probes; docs/engine.md, "Session 15"). It changes address arithmetic only: the
    floating-point operations and their order are the same, and the kernels' results the same
    to the bit (the cold-start tests).

    ``-disable-lsr`` is an LLVM command-line option: global to the process, so it is set for
    the block only and set back (``-disable-lsr=false``, LLVM's default; a process that set it
    itself gets the default back) when the outermost of nested blocks ends; numba's compiles
    of other code meanwhile, in other threads, would be compiled without LSR too.
    ``VIBROIMPACT_COMPILE_LSR=1`` keeps LSR (:func:`loop_strength_reduction`), and so does an
    LLVM outside :data:`LSR_OPTION_LLVM`.
    """
    import llvmlite.binding as ll

    if loop_strength_reduction() or ll.llvm_version_info[0] not in LSR_OPTION_LLVM:
        yield
        return

    if _lsr_off[0] == 0:
        ll.set_option("", "-disable-lsr")
    _lsr_off[0] += 1
    try:
        yield
    finally:
        _lsr_off[0] -= 1
        if _lsr_off[0] == 0:
            ll.set_option("", "-disable-lsr=false")


@contextlib.contextmanager
def _gc_relaxed():
    """Python's collector at :data:`GC_THRESHOLDS` inside the block, as before after it."""
    import gc

    saved = gc.get_threshold()
    gc.set_threshold(*GC_THRESHOLDS)
    try:
        yield
    finally:
        gc.set_threshold(*saved)


@contextlib.contextmanager
def _quick_flags():
    """Inside the block, numba's compiler flags compare and hash without rebuilding dicts.

    numba keys the implementations of its ``@overload`` functions on the compiler flags in
    force (``templates._OverloadFunctionTemplate._get_impl``, for every typed call of a numpy
    or math function), and a ``TargetConfig`` compares by building the dict of all its options
    twice, each read through a property, and hashes the same way: ~100,000 comparisons and
    50,000 hashes in a first compile, ~2 s of its CPU time (timed per call). Here the same
    values: the dict of the class's defaults updated with the options set, equal at once when
    both sides are of one class with the same options set, and the hash of the sorted option
    names, which is what ``hash(tuple(sorted(self.values())))`` hashes (a dict iterates its
    keys). The class's own methods again after the block.
    """
    from numba.core import targetconfig

    cls = targetconfig.TargetConfig
    defaults: dict[type, dict] = {}
    hashes: dict[type, int] = {}

    def values(self):
        kind = type(self)
        d = defaults.get(kind)
        if d is None:
            d = defaults[kind] = {k: o.default for k, o in kind.options.items()}
        d = dict(d)
        for k, v in self._values.items():
            if k in d:
                d[k] = v
        return d

    def __eq__(self, other):
        if not isinstance(other, cls):
            return NotImplemented
        if type(self) is type(other) and self._values == other._values:
            return True
        return values(self) == values(other)

    def __hash__(self):
        kind = type(self)
        h = hashes.get(kind)
        if h is None:
            h = hashes[kind] = hash(tuple(sorted(kind.options)))
        return h

    own = {n: cls.__dict__[n] for n in ("values", "__eq__", "__hash__")}
    cls.values, cls.__eq__, cls.__hash__ = values, __eq__, __hash__
    try:
        yield
    finally:
        for n, f in own.items():
            setattr(cls, n, f)


def _helper_names(*modules: Any) -> frozenset:
    """The qualified names (numba's library names) of the functions only compiled code calls.

    The dispatchers of ``modules`` without a CPython wrapper, less any name that one of them
    with a wrapper also has (a library is known by its name only, and a function called from
    Python needs its machine code).
    """
    disps = [d for m in modules for d in _dispatchers(m).values()]
    wrapped = {
        d.py_func.__qualname__ for d in disps if not d.targetoptions.get("no_cpython_wrapper")
    }
    return (
        frozenset(
            d.py_func.__qualname__ for d in disps if d.targetoptions.get("no_cpython_wrapper")
        )
        - wrapped
    )


@contextlib.contextmanager
def first_compile(*modules: Any):
    """The first compile of kernels in ``modules``: no full collections, no helper machine code.

    :func:`_gc_relaxed`, :func:`_quick_flags`, :func:`_one_copy_memo`, :func:`_quick_ssa`,
    :func:`_lazy_lifetimes`, :func:`_memo_call_types` and :func:`_no_helper_machine_code`
    together: the first compile of this process (:func:`install`), of the child (``_child``)
    and of the general engine (``general.simulate_general``). The built-in kernels' (the first
    two) also without LLVM's loop strength reduction (:func:`_no_loop_strength_reduction`).
    """
    with (
        _gc_relaxed(),
        _quick_flags(),
        _one_copy_memo(),
        _quick_ssa(),
        _lazy_lifetimes(),
        _memo_call_types(),
        _no_helper_machine_code(*modules),
    ):
        yield


#: The SHA-256 of numba's ``InlineWorker.inline_ir`` source (dedented) that
#: :func:`_one_copy_memo` rewrites (numba 0.68). Under another numba whose method differs,
#: numba's own is left in place (the compile then takes longer, and compiles the same).
INLINE_IR_SOURCE_SHA256 = "a16b53c6f9e858e6acbd54f71eaad377dbe552fab09acc9124f558d07f86567a"

#: What :func:`_one_copy_memo` changes in ``inline_ir``'s source: its ``copy_ir`` deep-copies
#: the callee's blocks with one memo (the dedented source's lines, as numba 0.68 has them).
_COPY_IR = (
    """        kernel_copy.blocks = {}
        for block_label, block in the_ir.blocks.items():
            new_block = copy.deepcopy(the_ir.blocks[block_label])
""",
    """        kernel_copy.blocks = {}
        memo = {}
        for block_label, block in the_ir.blocks.items():
            new_block = copy.deepcopy(the_ir.blocks[block_label], memo)
""",
)
#: And its second copy, "an unmutated copy of the callee_ir to return", is not made: the first
#: item of what ``inline_ir`` returns, which both of numba 0.68's callers (the untyped
#: ``InlineInlinables`` and the typed ``InlineOverloads`` passes) discard (``_, _, _, new_blocks
#: = ...``); it is None here. Half of the copying of an inlined function's IR.
_ORIGINAL_COPY = (
    "    callee_ir_original = copy_ir(callee_ir)\n",
    "    callee_ir_original = None  # numba's callers discard it\n",
)
_inline_ir: list = []  # numba's inline_ir rewritten (None: not this numba's), once per process


def _source(objects) -> str:
    """The dedented sources of numba's ``objects()``, concatenated.

    "" if one cannot be read: a frozen or stripped installation, or another numba without one
    of them (its hash then matches no constant).
    """
    import inspect
    import textwrap

    try:
        return "".join(textwrap.dedent(inspect.getsource(o)) for o in objects())
    except (OSError, TypeError, AttributeError):
        return ""


def _hashed(objects, sha256: str) -> bool:
    """Whether the sources of numba's ``objects()`` (:func:`_source`) have this SHA-256."""
    import hashlib

    return hashlib.sha256(_source(objects).encode()).hexdigest() == sha256


def _inline_ir_one_memo():
    """The ``InlineWorker.inline_ir`` of numba with one deep-copy memo a callee (None: unknown).

    Built from numba's own source when it is the one hashed in
    :data:`INLINE_IR_SOURCE_SHA256`, with :data:`_COPY_IR`'s and :data:`_ORIGINAL_COPY`'s lines
    changed, in the globals of numba's module (``copy``, ``ir_utils``, ...: the same names as
    numba's own function).
    """
    if _inline_ir:
        return _inline_ir[0]
    import hashlib

    from numba.core import inline_closurecall as icc

    new = None
    source = _source(lambda: (icc.InlineWorker.inline_ir,))
    if (
        hashlib.sha256(source.encode()).hexdigest() == INLINE_IR_SOURCE_SHA256
        and source.count(_COPY_IR[0]) == 1
        and source.count(_ORIGINAL_COPY[0]) == 1
    ):
        names: dict = {}
        source = source.replace(*_COPY_IR).replace(*_ORIGINAL_COPY)
        code = compile(source, icc.__file__, "exec")
        exec(code, vars(icc), names)  # noqa: S102 - numba's own source, hashed, one line changed
        new = names["inline_ir"]
    _inline_ir.append(new)
    return new


@contextlib.contextmanager
def _one_copy_memo():
    """Inside the block, numba copies an inlined function's IR with one memo, not one a block.

    numba inlines an ``inline="always"`` function by deep-copying its IR twice
    (``InlineWorker.inline_ir``'s ``copy_ir``), each block with a memo of its own: every block's
    copy copies the function's whole scope again (its map of all the variables, each with its
    scope and location), so a copy costs the blocks times the variables. With one memo for all
    the blocks the scope and each variable are copied once, and the blocks of the copy share
    them as the original's blocks do (numba's inlining then reads the callee's scope from the
    first block, which is now every block's). 101 inlined calls in a first compile: their
    ``inline_ir`` 1.86 -> 0.85 s CPU; ``run``'s machine code and its module's IR the same, to
    the byte (docs/engine.md, "The first compile"). And the second copy numba makes for its
    callers, who discard it, is not made (:data:`_ORIGINAL_COPY`). numba's own method again
    after the block.
    """
    from numba.core import inline_closurecall as icc

    new = _inline_ir_one_memo()
    if new is None:
        yield
        return
    cls = icc.InlineWorker
    own = cls.__dict__["inline_ir"]
    cls.inline_ir = new
    try:
        yield
    finally:
        cls.inline_ir = own


#: The SHA-256 of the sources (dedented, concatenated) of numba's SSA reconstruction that
#: :func:`_quick_ssa` relies on: ``ssa._run_ssa``, ``_run_block_rewrite``, ``_fresh_vars``,
#: ``_fix_ssa_vars``, ``_FreshVarHandler``, ``_FixSSAVars``, ``_CacheListVars`` (numba 0.68).
#: Under another numba whose code differs, numba's own is left in place.
SSA_SOURCE_SHA256 = "dfc9441bd736bf13bf71a103b644d8b1158b577635e1941d8a105682b09ea9bf"
_ssa_known: list = []  # whether numba's SSA code is the hashed one, once per process


def _ssa_source_known() -> bool:
    if _ssa_known:
        return _ssa_known[0]
    from numba.core import ssa

    objects = lambda: (  # noqa: E731
        ssa._run_ssa,
        ssa._run_block_rewrite,
        ssa._fresh_vars,
        ssa._fix_ssa_vars,
        ssa._FreshVarHandler,
        ssa._FixSSAVars,
        ssa._CacheListVars,
    )
    _ssa_known.append(_hashed(objects, SSA_SOURCE_SHA256))
    return _ssa_known[0]


def _mentioned(block: Any) -> set:
    """The names of the variables ``block``'s statements assign or use (as numba's SSA reads them).

    An assignment's target, the variables of its value, every variable of another statement.
    """
    from numba.core import ir

    names = set()
    for stmt in block.body:
        if isinstance(stmt, ir.Assign):
            names.add(stmt.target.name)
            value = stmt.value
            if isinstance(value, ir.Var):
                names.add(value.name)
            elif isinstance(value, ir.Inst):
                names.update(v.name for v in value.list_vars())
        else:
            names.update(v.name for v in stmt.list_vars())
    return names


@contextlib.contextmanager
def _quick_ssa():
    """Inside the block, numba's SSA reconstruction rewrites only the blocks that name a variable.

    numba makes a function's IR single-assignment one variable at a time (``ssa._run_ssa``):
    for each variable assigned more than once it rewrites every block twice, once to give each
    assignment a fresh name (``_fresh_vars``) and once to point each use at its reaching
    definition, with phi nodes where needed (``_fix_ssa_vars``): the variables times all the
    statements (1.4 million handler calls in a first compile). Both handlers return a statement
    that neither assigns nor uses the variable unchanged and record nothing for it, and where a
    phi goes is decided from the definitions and the control flow alone, so here a block that
    does not name the variable is copied as it is (a new block with the same statements, as
    numba's rewrite builds it) and only the others go through numba's own rewrite, in numba's
    order. Which blocks name a variable is taken once per function, before the first variable:
    the rewrite of one variable renames only that variable's assignments and uses and adds phi
    nodes of it alone, so another variable's blocks stay the same. The IR is the same, to the
    statement and the variable name (every library's optimised LLVM module of a first compile
    compared, tests/unit/test_precompile_ssa.py); numba's own functions again after the block.
    """
    if not _ssa_source_known():
        yield
        return
    from numba.core import ir, ssa

    own_run, own_rewrite = ssa.__dict__["_run_ssa"], ssa.__dict__["_run_block_rewrite"]
    mentions: list = []  # per _run_ssa call in progress: the names each block's statements use

    def _run_block_rewrite(blocks, states, handler):
        names = mentions[-1] if mentions else None
        varname = states.get("varname")
        if names is None or varname is None:
            return own_rewrite(blocks, states, handler)
        newblocks = {}
        todo = {}
        for label, blk in blocks.items():
            if varname in names.get(label, ()):
                todo[label] = blk
                newblocks[label] = None  # its place in the order
            else:
                copy = ir.Block(scope=blk.scope, loc=blk.loc)
                copy.body = list(blk.body)
                newblocks[label] = copy
        if todo:
            newblocks.update(own_rewrite(todo, states, handler))
        return newblocks

    def _run_ssa(blocks):
        mentions.append({label: _mentioned(b) for label, b in blocks.items()} if blocks else None)
        try:
            return own_run(blocks)
        finally:
            mentions.pop()

    ssa._run_ssa, ssa._run_block_rewrite = _run_ssa, _run_block_rewrite
    try:
        yield
    finally:
        ssa._run_ssa, ssa._run_block_rewrite = own_run, own_rewrite


#: The SHA-256 of numba's ``PostProcessor.run`` and ``VariableLifetime`` sources (dedented,
#: concatenated) that :func:`_lazy_lifetimes` relies on (numba 0.68). Under another numba whose
#: code differs, numba's own is left in place.
POSTPROC_SOURCE_SHA256 = "99233de876aa1f6ac40fdad6c9467f29e67c9b9f50425479ea6b142bd553ec51"
_postproc_known: list = []


def _postproc_source_known() -> bool:
    if _postproc_known:
        return _postproc_known[0]
    from numba.core import postproc

    objects = lambda: (postproc.PostProcessor.run, postproc.VariableLifetime)  # noqa: E731
    _postproc_known.append(_hashed(objects, POSTPROC_SOURCE_SHA256))
    return _postproc_known[0]


#: How many times a :func:`_lazy_lifetimes` lifetime was computed after all (its readers: numba's
#: ``literal_unroll``, loop and with lifting; the kernels use none of them), for the tests.
lazy_lifetimes_read = [0]


@contextlib.contextmanager
def _lazy_lifetimes():
    """Inside the block, numba's IR post-processing leaves the variables' lifetimes to be asked for.

    numba post-processes a function's IR after most of its passes (``PostProcessor.run``, 1,505
    times in a first compile): it canonicalises the control flow, then computes the uses and
    definitions, the live and dead variables of every block and from them the variables live
    on entry to each block (``func_ir.block_entry_vars``), ~6.5 s CPU of a ~55 s serial first
    compile (timed per call, load ~4). Only numba's object-mode lowering and generators read the
    entry variables, and the lifetimes (``func_ir.variable_lifetime``, computed on demand by its
    own properties: numba itself sets it so after some passes) only ``literal_unroll``, loop
    and with lifting and ``del`` insertion. Here a function that is not a generator, post-processed
    without ``del`` statements, gets the canonical control flow and a lifetime computed when
    first read (:data:`lazy_lifetimes_read` counts those), and no entry variables; anything
    else is post-processed by numba's own method. The built-in kernels' IR is the same (every
    library's optimised LLVM module of a first compile compared); in the general engine's
    ``impact`` two independent copies into phi variables (``$phi1098.3 = evn`` and
    ``$phi1098.4 = pc``) come in the other order: numba orders them by its IR objects'
    addresses (the old blocks numba kept alive through ``block_entry_vars`` moved them; keeping
    them alive here too gave a third order), which changes no value
    (tests/unit/test_precompile_ssa.py).
    """
    if not _postproc_source_known():
        yield
        return
    from numba.core import postproc, transforms

    cls = postproc.PostProcessor
    own = cls.__dict__["run"]

    class _Lifetime(postproc.VariableLifetime):
        def __getattribute__(self, name):
            if name in ("cfg", "usedefs", "livemap", "deadmaps") and name not in vars(self):
                lazy_lifetimes_read[0] += 1
            return super().__getattribute__(name)

    def run(self, emit_dels: bool = False, extend_lifetimes: bool = False):
        if emit_dels or self.func_ir.is_generator:
            return own(self, emit_dels, extend_lifetimes)
        self.func_ir.blocks = transforms.canonicalize_cfg(self.func_ir.blocks)
        self.func_ir.variable_lifetime = _Lifetime(self.func_ir.blocks)
        self.func_ir.generator_info = None

    cls.run = run
    try:
        yield
    finally:
        cls.run = own


#: The SHA-256 of numba's ``BaseFunction.get_call_type`` source (dedented) whose result and
#: side effect :func:`_memo_call_types` keeps (numba 0.68). Under another numba whose method
#: differs, numba's own is left alone.
CALL_TYPE_SOURCE_SHA256 = "572b9cbe7d2f416667d963bd2fd7fa1474a4c2ce34f8be8bb436b3c6b43a2980"
_call_type_known: list = []

#: A first compile's typed calls of numba's function types, for the tests: (answered from the
#: memo, resolved by numba's templates).
call_types_seen = [0, 0]


def _call_type_source_known() -> bool:
    if _call_type_known:
        return _call_type_known[0]
    from numba.core.types import functions

    objects = lambda: (functions.BaseFunction.get_call_type,)  # noqa: E731
    _call_type_known.append(_hashed(objects, CALL_TYPE_SOURCE_SHA256))
    return _call_type_known[0]


@contextlib.contextmanager
def _memo_call_types():
    """Inside the block, a call numba has typed once is typed again from a memo.

    numba types every call of one of its function types (an operator on scalars, ``abs``,
    ``max``, a math or numpy function: ``BaseFunction.get_call_type``) by trying the function's
    templates in turn until one accepts the arguments (numba's ``operator.add`` has dozens),
    and does it again at each call site: ~18,800 typed calls in the built-in kernels' first
    compile, of which ~500 distinct, ~5 s of a ~40 s serial first compile's CPU. Here the
    answer is kept, keyed on everything numba's answer depends on: the function type, the
    typing context, the local target, the argument types (literal values included) and the
    keyword arguments, and the compiler flags in force (numba compiles an ``@overload``'s
    implementation for the flags of the function being compiled: ``_nrt``, ``error_model``,
    ...). numba's side effect is kept too: the implementation key it records for those
    argument types (``_impl_keys``, read by the lowering of this very call), which a call
    typed under other flags in between may have replaced, is set again to the one this call
    had. A call numba fails to type is not kept (it fails again, with numba's message).
    numba's own method again after the block; the optimised LLVM module of every library
    of the first compile is the same, to the byte (docs/engine.md, "The first compile").
    """
    if not _call_type_source_known():
        yield
        return
    from numba.core import targetconfig
    from numba.core.target_extension import get_local_target
    from numba.core.types import functions

    cls = functions.BaseFunction
    own = cls.__dict__["get_call_type"]
    memo: dict = {}
    top = targetconfig.ConfigStack.top_or_none

    def get_call_type(self, context, args, kws):
        try:
            key = (
                self,
                context,
                get_local_target(context),
                tuple(args),
                tuple(sorted(kws.items())),
                top(),
            )
            hit = memo.get(key)
        except TypeError:  # an unhashable argument: numba's own way
            return own(self, context, args, kws)
        if hit is not None:
            sig, impl = hit
            self._impl_keys[sig.args] = impl
            call_types_seen[0] += 1
            return sig
        sig = own(self, context, args, kws)
        call_types_seen[1] += 1
        if sig is None:
            return sig
        memo[key] = (sig, self._impl_keys[sig.args])
        return sig

    cls.get_call_type = get_call_type
    try:
        yield
    finally:
        cls.get_call_type = own


#: The SHA-256 of numba's ``CPUCodeLibrary.finalize`` source (dedented) that the helpers'
#: ``finalize`` in :func:`_no_helper_machine_code` reproduces with the linking moved after the
#: module passes (numba 0.68). Under another numba whose method differs, numba's own
#: ``finalize`` is left in place: the first compile then takes longer, and compiles the same.
FINALIZE_SOURCE_SHA256 = "751235266d09e80743e8e5bdcb4354da02b05e024b3c4143a3d9b1f5839694e5"


def _finalize_known() -> bool:
    """Whether numba's ``CPUCodeLibrary.finalize`` is the one hashed in the constant above."""
    from numba.core import codegen

    return _hashed(lambda: (codegen.CPUCodeLibrary.finalize,), FINALIZE_SOURCE_SHA256)


@contextlib.contextmanager
def _no_helper_machine_code(*modules: Any):
    """Inside the block, the libraries of helpers only compiled code calls emit no machine code.

    numba finalizes each function's library (links its callees' optimised LLVM IR, optimises
    the module and adds it to its execution engine, which emits machine code for it) and caches
    the machine code with the optimised IR. A helper without a CPython wrapper is never run on
    its own: its callers link its optimised IR and emit their own machine code of it (``run``'s
    module holds every helper's), so its own machine code is never executed. Here such a
    library is not added to the engine, and it is cached as its optimised IR (numba's
    "bitcode" cache format) instead of machine code. A process that later loads such a cache
    entry outside this block (the general kernel's compile links some helpers) has numba emit
    its machine code then, as for any bitcode entry.

    And such a library's module passes optimise its own function alone: its callees' IR is
    linked in after them, not before. numba links a library's callees first and optimises the
    whole, so every intermediate library optimised again the code of all the helpers below it
    (``run``'s module links them all and optimises the whole once more, inlining across every
    level): a third of the helpers' compile time. The module a caller links is still the
    helper with all its callees (numba's cache entry too), each function optimised, and
    ``run``'s module passes see every function as before: its machine code differs in places
    (the functions' sizes within 0.2 % in all, the same numbers; docs/engine.md, "The first
    compile").

    The environment pointer of a function whose library is not in the engine has no address
    (numba's ``set_env`` would write to address 0): it is left unset, as it is for the copies of
    the helpers linked into ``run``'s module (none of these helpers uses its environment).
    """
    from numba.core import codegen

    names = _helper_names(*modules)
    lib, cg = codegen.JITCodeLibrary, codegen.JITCPUCodegen
    saved = (
        lib._finalize_final_module,
        lib.serialize_using_object_code,
        cg.set_env,
        codegen.CPUCodeLibrary.finalize,
    )

    def finalize(self):
        if self.name not in names:
            return saved[3](self)
        self._codegen._check_llvm_bugs()
        self._raise_if_finalized()
        self._optimize_final_module()
        seen = set()
        for library in self._linking_libraries:
            if library not in seen:
                seen.add(library)
                self._reload_init.update(library._reload_init)
                self._final_module.link_in(library._get_module_for_linking(), preserve=True)
        self._final_module.verify()
        self._finalize_final_module()

    def _finalize_final_module(self):
        if self.name not in names:
            return saved[0](self)
        self._finalize_dynamic_globals()
        self._verify_declare_only_symbols()
        self._finalized = True

    def serialize_using_object_code(self):
        if self.name not in names:
            return saved[1](self)
        return self.serialize_using_bitcode()

    def set_env(self, env_name, env):
        if self._engine.get_global_value_address(env_name):
            saved[2](self, env_name, env)

    patches = (
        *(((lib, "finalize", finalize),) if _finalize_known() else ()),
        (lib, "_finalize_final_module", _finalize_final_module),
        (lib, "serialize_using_object_code", serialize_using_object_code),
        (cg, "set_env", set_env),
    )
    own = [(cls, name, cls.__dict__.get(name)) for cls, name, _ in patches]
    for cls, name, f in patches:
        setattr(cls, name, f)
    try:
        yield
    finally:
        for cls, name, f in own:  # the class's own attribute again, or the inherited one
            if f is None:
                delattr(cls, name)
            else:
                setattr(cls, name, f)


def _dispatchers(kernels: Any) -> dict:
    from numba.core.dispatcher import Dispatcher

    return {n: o for n, o in vars(kernels).items() if isinstance(o, Dispatcher)}


def _signature(text: str):
    """The numba argument types written by ``str`` of a dispatcher's signature."""
    from numba.core import types

    names = {
        "Array": types.Array,
        "Tuple": types.Tuple,
        "UniTuple": types.UniTuple,
        "float64": types.float64,
        "int64": types.int64,
        "bool": types.boolean,
        "True": True,
        "False": False,
    }
    names["literal"] = types.literal
    text = re.sub(r"Literal\[\w+\]\(([^()]*)\)", r"literal(\1)", text)  # a literal argument
    sig = eval(text, {"__builtins__": {}}, names)  # noqa: S307 - our own plan file's types
    return tuple(sig) if isinstance(sig, tuple) else (sig,)


def _tasks(kernels: Any, data: dict | None) -> list[dict] | None:
    """The plan's tasks with their dispatchers and signatures, or None if it does not fit."""
    if data is None:
        return None
    disps = _dispatchers(kernels)
    tasks = []
    for f in data["functions"]:
        if f["name"] not in disps:
            return None
        tasks.append(dict(f, disp=disps[f["name"]], sig=_signature(f["signature"])))
    if not tasks or tasks[-1]["name"] != "run":
        return None
    return tasks


def _cached(task: dict, magic: tuple) -> bool:
    """Whether ``task``'s dispatcher has its signature in numba's cache index (for this CPU)."""
    disp, sig = task["disp"], task["sig"]
    if tuple(sig) in disp.overloads:
        return True
    try:
        index = disp._cache._cache_file._load_index()
    except Exception:
        return False
    return any(key[0] == sig and key[1] == magic for key in index)


def _magic() -> tuple:
    from numba.core.registry import cpu_target

    return cpu_target.target_context.codegen().magic_tuple()


def _work(tasks: dict, mine: list[str], alive) -> None:
    """Compile ``mine`` in order; for a callee in another worker's list, wait for the cache.

    ``alive()``: whether the other worker still runs (a dead or stalled one is not waited for:
    the callee is then compiled here). A task whose callees the other worker has not cached
    yet is passed over for the next one in ``mine`` that is ready (its own callees compiled
    here, the others in the cache): the plan's costs are CPU seconds, and a peer slowed by
    the load or by its start is waited for only when no task of this worker is ready. A task
    whose compile fails (a plan recorded before a helper's signature changed) is passed over:
    the other tasks are still compiled here, and numba compiles the helper for the signature
    its callers need when they need it.
    """
    magic = _magic()
    own = set(mine)
    done: set[str] = set()
    seen: set[str] = set()  # the other worker's tasks found in the cache

    def ready(key: str) -> bool:
        for c in tasks[key]["callees"]:
            if c not in tasks:
                continue
            if c in own:
                if c not in done:
                    return False
            elif c not in seen:
                if not _cached(tasks[c], magic):
                    return False
                seen.add(c)
        return True

    pending = list(mine)
    while pending:
        key = next((k for k in pending if ready(k)), pending[0])
        for c in tasks[key]["callees"]:  # the first pending task's own callees are done
            if c not in own and c in tasks and c not in seen:
                _wait(tasks[c], magic, alive)
        pending.remove(key)
        t = tasks[key]
        try:
            t["disp"].compile(t["sig"])
        except Exception:  # a stale plan's signature: numba compiles the real one on demand
            pass
        done.add(key)


def _wait(task: dict, magic: tuple, alive) -> None:
    since = time.monotonic()
    while not _cached(task, magic):
        if not alive() or time.monotonic() - since > STALL:
            return
        time.sleep(POLL)


#: The LLVM optimisation levels of a first compile: (the helpers, ``run``). ``run``'s module
#: holds the code of every helper it calls (numba links their optimised IR in and optimises
#: the whole again), so the helpers' own level hardly shows in the cached kernel.
OPT_LEVELS = (3, 3)


def opt_levels() -> tuple[int | None, int | None]:
    """The LLVM levels (helpers, ``run``) of a first compile; None: numba's ``NUMBA_OPT``.

    ``VIBROIMPACT_COMPILE_OPT`` = ``H`` or ``H,R`` (each 0-3) overrides :data:`OPT_LEVELS` (for
    the benchmark); an explicit ``NUMBA_OPT`` leaves numba's level alone.
    """
    env = os.environ.get("VIBROIMPACT_COMPILE_OPT", "").strip()
    if env:
        parts = [p.strip() for p in env.split(",")]
        if 1 <= len(parts) <= 2 and all(p in ("0", "1", "2", "3") for p in parts):
            levels = [int(p) for p in parts] + [3]
            return _levels(levels[0], levels[1])
        return None, None
    if os.environ.get("NUMBA_OPT"):
        return None, None
    return _levels(*OPT_LEVELS)


def _levels(helpers: int, run: int) -> tuple[int | None, int | None]:
    return tuple(None if lv == 3 else lv for lv in (helpers, run))  # None: numba's 3


@contextlib.contextmanager
def _opt_level(level: int | None):
    """Set numba's LLVM optimisation level to ``level`` inside the block (None: unchanged).

    numba reads ``config.OPT`` each time it builds a pass pipeline, so this applies to what
    is compiled inside the block, in this process.
    """
    if level is None:
        yield
        return
    from numba.core import config

    saved = config.OPT
    config.OPT = config._OptLevel(level)
    try:
        yield
    finally:
        config.OPT = saved


def _compile_helpers(kernels: Any, n_workers: int) -> None:
    """Compile the caller's part of a split first compile (``run``'s helpers, not ``run``)."""
    if n_workers < 2 and opt_levels()[0] is None:
        return  # nothing to change: numba compiles the helpers in its own order
    data = plan()
    tasks = _tasks(kernels, data)
    if tasks is None:
        return
    by_key = {t["key"]: t for t in tasks}
    head = OVERLAP * max(float(tasks[-1]["seconds"]), 0.0)
    order = schedule(tasks, min(n_workers, 2), float(data.get("child_start", 0.0)), head)
    mine = order[0]
    theirs = order[1] if len(order) > 1 else []
    child = _start_child(kernels, theirs, mine) if theirs and n_workers > 1 else None
    if child is None:
        with _opt_level(opt_levels()[0]):
            _work(by_key, [t["key"] for t in tasks[:-1]], lambda: False)
        return
    alive = lambda: child.poll() is None  # noqa: E731
    try:
        with _opt_level(opt_levels()[0]):
            _work(by_key, mine, alive)
    except BaseException:
        _stop(child)
        raise
    # run's compile starts now: its type inference asks for each helper in turn (numba
    # compiles a callee when it types a call to it), so a helper the child still compiles is
    # waited for only when run reaches it, and run's own typing overlaps the child's work
    _await_child(kernels, [by_key[k] for k in theirs], alive, child)


def _stop(child) -> None:
    if child.poll() is None:
        child.kill()
    child.wait()


def _await_child(kernels: Any, theirs: list[dict], alive, child) -> None:
    """Make each dispatcher in ``theirs`` wait for the child's cache entry before it compiles.

    Until ``run`` is compiled (:func:`install` calls :func:`_release`): numba then loads the
    entry from the cache instead of compiling it again. The child is stopped then too.
    """
    magic = _magic()
    wrapped: list[tuple[Any, Any]] = []
    for disp in {id(t["disp"]): t["disp"] for t in theirs}.values():
        mine = [t for t in theirs if t["disp"] is disp]
        original = disp.compile

        def compile(sig, _mine=mine, _original=original):
            for t in _mine:
                if tuple(t["sig"]) == tuple(sig):
                    _wait(t, magic, alive)
            return _original(sig)

        disp.compile = compile
        wrapped.append((disp, original))
    _pending[id(kernels)] = (wrapped, child)


#: The helpers waiting for the child (their original ``compile``) and the child, per kernels
#: module, while ``run`` compiles.
_pending: dict[int, tuple[list, Any]] = {}


def _release(kernels: Any) -> None:
    """Undo :func:`_await_child`: the helpers' own ``compile`` again, the child stopped."""
    wrapped, child = _pending.pop(id(kernels), ([], None))
    for disp, original in wrapped:
        disp.compile = original
    if child is not None:
        _stop(child)


def _start_child(kernels: Any, theirs: list[str], mine: list[str]):
    """The child process compiling ``theirs`` (None if it cannot be started)."""
    if not sys.executable:
        return None
    payload = json.dumps(
        {
            "path": [p for p in sys.path if isinstance(p, str)],
            "file": str(Path(kernels.__file__).resolve()),
            "module": kernels.__name__,
            "mine": theirs,
            "parent": os.getpid(),
        }
    )
    code = "import sys, json; a = json.loads(sys.argv[1]); sys.path[:0] = a['path']; " + (
        "from vibroimpact.engine.precompile import _child; _child(a)"
    )
    try:
        return subprocess.Popen(
            [sys.executable, "-c", code, payload],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            close_fds=True,
            # its own session: a background worker, scheduled as its own group (Linux
            # autogroups) so that it really runs beside this process on a busy desktop too
            start_new_session=True,
        )
    except OSError:
        return None


def _die_with_parent() -> None:  # pragma: no cover - runs in the child process
    """On Linux, have the kernel kill this process when its parent dies (prctl PDEATHSIG)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)
    except Exception:
        pass


def _child(args: dict) -> None:  # pragma: no cover - runs in the child process
    """The child's side: compile its part into the cache, then exit (any failure: exit)."""
    import importlib

    _die_with_parent()
    kernels = importlib.import_module(args["module"])
    if str(Path(kernels.__file__).resolve()) != args["file"]:
        sys.exit(3)  # another copy of the sources: its cache entries would not help
    tasks = _tasks(kernels, plan())
    if tasks is None:
        sys.exit(4)
    parent = int(args["parent"])
    with first_compile(kernels), _no_loop_strength_reduction(), _opt_level(opt_levels()[0]):
        _work({t["key"]: t for t in tasks}, list(args["mine"]), lambda: os.getppid() == parent)


# --- recording the plan ---------------------------------------------------------------------------


def _children_cpu() -> float | None:
    """The CPU seconds of this process's finished children (None where not available)."""
    try:
        import resource
    except ImportError:
        return None
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def record(out: Path = PLAN_FILE) -> dict:
    """Compile the kernels from an empty cache in this process and write the plan to ``out``.

    Call in a fresh process (nothing compiled yet): ``python -m vibroimpact.engine.precompile
    --record``, which points ``NUMBA_CACHE_DIR`` at an empty temporary directory first. The
    plan holds, in the order numba finished them, each cached kernel function's signature (of
    the paper's 1-DOF run), the functions it links (its callees) and the CPU seconds its own
    compile took (its callees' compiles subtracted), and how long a new process takes to import
    the kernels (``child_start``, its CPU seconds where the platform reports them). CPU
    seconds, not wall: on a loaded machine they still give the costs' ratios, which are all
    the schedule uses.
    """
    import numba
    from numba.core import event as ev

    t0 = time.perf_counter()
    c0 = _children_cpu()
    subprocess.run(
        [sys.executable, "-c", "import vibroimpact.engine._kernels"],
        check=True,
        env=dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p)),
    )
    child_start = time.perf_counter() - t0
    if c0 is not None:
        child_start = _children_cpu() - c0
    import vibroimpact as vi

    from . import _kernels as kernels

    disps = _dispatchers(kernels)
    ours = {id(d): n for n, d in disps.items()}
    stack: list[list] = []
    own: dict[tuple, float] = {}

    class _Timer(ev.Listener):
        def on_start(self, event):
            if id(event.data["dispatcher"]) in ours:
                stack.append(
                    [event.data["dispatcher"], tuple(event.data["args"]), time.process_time(), 0.0]
                )

        def on_end(self, event):
            if id(event.data["dispatcher"]) not in ours:
                return
            disp, args, start, inner = stack.pop()
            took = time.process_time() - start
            own[(ours[id(disp)], args)] = took - inner
            if stack:
                stack[-1][3] += took

    with ev.install_listener("numba:compile", _Timer()):
        vi.simulate(vi.preset("paper-1dof", q=-0.01), 150.0)
    keys = {}
    for name, args in own:
        sigs = list(disps[name].overloads)
        keys[(name, args)] = name if len(sigs) == 1 else f"{name}#{sigs.index(args)}"
    lib_key = {id(disps[n].overloads[a].library): keys[(n, a)] for (n, a) in own}
    functions = []
    for (name, args), seconds in own.items():
        lib = disps[name].overloads[args].library
        linked = [lib_key[id(x)] for x in lib._linking_libraries if id(x) in lib_key]
        functions.append(
            {
                "key": keys[(name, args)],
                "name": name,
                "signature": str(args),
                "callees": sorted(set(linked)),
                "seconds": round(seconds, 3),
            }
        )
    data = {
        "numba": numba.__version__,
        "recorded_with": "python -m vibroimpact.engine.precompile --record",
        "child_start": round(child_start, 3),
        "functions": functions,
    }
    text = (
        '"""The compile plan of :mod:`.precompile`: ``python -m vibroimpact.engine.precompile'
        ' --record``."""\n\n'
        "# ruff: noqa: E501\n"
        "# fmt: off\n"
        f"PLAN = {json.dumps(data, indent=1)}\n"
    )
    Path(out).write_text(text)
    return data


if __name__ == "__main__":  # pragma: no cover - the recording command
    if sys.argv[1:2] == ["--record"] and "numba" not in sys.modules:
        import tempfile

        with tempfile.TemporaryDirectory() as tmp:
            os.environ["NUMBA_CACHE_DIR"] = tmp
            os.environ["VIBROIMPACT_COMPILE_WORKERS"] = "1"
            out = Path(sys.argv[2]) if len(sys.argv) > 2 else PLAN_FILE
            d = record(out)
            total = sum(f["seconds"] for f in d["functions"])
            print(f"{out}: {len(d['functions'])} functions, {total:.1f} s")
    else:
        print("usage: python -m vibroimpact.engine.precompile --record [FILE]")
