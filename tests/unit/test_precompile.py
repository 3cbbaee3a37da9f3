"""The split first compile (:mod:`vibroimpact.engine.precompile`).

Two kinds of checks. Without numba's compiler (fast): the plan's schedule (every task once,
never before its callees can be done, ``run`` left to the caller), the waiting rule (a worker
stops waiting for a dead or stalled peer and compiles the callee itself), and that a signature
written by numba reads back as the same types. With a cold start in a fresh process and an
empty ``NUMBA_CACHE_DIR`` (slow, about 40 s on an idle 2-core machine): the split actually ran
(the parent loaded helpers the child compiled), the cache then holds exactly the plan's
signatures (a plan gone stale with the kernels fails here), and the run is the warm kernels'
run and the Python engine's run to the bit.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from vibroimpact.engine import precompile as pc

pytest.importorskip("numba")


def _tasks(spec: dict[str, tuple[list[str], float]]) -> list[dict]:
    return [{"key": k, "callees": c, "seconds": s} for k, (c, s) in spec.items()]


def _check_schedule(functions: list[dict], order: list[list[str]]) -> None:
    """Every task but the last once; in each worker's order its own callees come first."""
    keys = [f["key"] for f in functions]
    flat = [k for w in order for k in w]
    assert sorted(flat) == sorted(keys[:-1])
    callees = {f["key"]: f["callees"] for f in functions}
    for w in order:
        seen: set[str] = set()
        for k in w:
            mine = [c for c in callees[k] if c in w]
            assert all(c in seen for c in mine), (k, mine, seen)
            seen.add(k)


def test_the_schedule_of_the_recorded_plan_is_complete_and_in_callee_order():
    """The shipped plan splits into two lists, each in an order its own callees allow.

    Also balanced to within the largest task: the recorded costs split so that neither worker
    has more than half of the helpers' total plus the largest helper (a list schedule's
    bound when the tasks are independent enough; a chain of helpers would break it).
    """
    data = pc.plan()
    assert data is not None
    funcs = data["functions"]
    assert funcs[-1]["name"] == "run"
    order = pc.schedule(funcs, 2, data["child_start"])
    _check_schedule(funcs, order)
    cost = {f["key"]: f["seconds"] for f in funcs}
    total = sum(cost[k] for k in cost if k != "run")
    biggest = max(cost[k] for k in cost if k != "run")
    for w in order:
        assert sum(cost[k] for k in w) <= total / 2 + biggest + data["child_start"]


def test_a_chain_stays_on_one_worker_and_independent_tasks_spread():
    """A chain a -> b -> c gains nothing from a second worker; two equal leaves do."""
    chain = _tasks({"a": ([], 1.0), "b": (["a"], 1.0), "c": (["b"], 1.0), "run": (["c"], 1.0)})
    order = pc.schedule(chain, 2)
    _check_schedule(chain, order)
    assert order[0] == ["a", "b", "c"] and order[1] == []
    leaves = _tasks({"a": ([], 1.0), "b": ([], 1.0), "run": (["a", "b"], 1.0)})
    order = pc.schedule(leaves, 2)
    _check_schedule(leaves, order)
    assert sorted(map(len, order)) == [1, 1]


def _worker0_idles(functions: list[dict], order: list[list[str]], start: float) -> list[str]:
    """The tasks of worker 0 that wait, before the child has started, for one of its callees.

    Worker 0 runs its list from time 0, the child (worker 1) its own from ``start``, each task
    after its callees; a task of worker 0 is listed when it became free for it before
    ``start`` and a callee on the child ends later. (Later in the lists the recorded costs
    decide, as in any list schedule.)
    """
    cost = {f["key"]: f["seconds"] for f in functions}
    callees = {f["key"]: f["callees"] for f in functions}
    done: dict[str, float] = {}
    free = [0.0, start]
    pos = [0, 0]
    idles = []
    while pos[0] < len(order[0]) or pos[1] < len(order[1]):
        for w in (0, 1):
            if pos[w] == len(order[w]):
                continue
            k = order[w][pos[w]]
            if all(c in done for c in callees[k] if c in cost and c != "run"):
                ready = max([done[c] for c in callees[k] if c in done], default=0.0)
                if w == 0 and free[0] < start < ready and any(c in order[1] for c in callees[k]):
                    idles.append(k)
                free[w] = done[k] = max(free[w], ready) + cost[k]
                pos[w] += 1
    return idles


def test_the_caller_does_not_idle_waiting_for_the_child_to_start():
    """Worker 0 starts at once, the child only after importing numba (``child_start``).

    ``run``'s head (the part of its compile before it needs its helpers,
    :data:`precompile.OVERLAP`) comes after worker 0's tasks, not before them: a schedule that
    put it first gave the first link of a chain to the child and the next to worker 0, which
    then idled while the child started and compiled the link. Checked on a chain of two
    (the child starting after half a task, a head of one task) and on the recorded plan.
    """
    chain = _tasks({"c1": ([], 1.0), "c2": (["c1"], 1.0), "run": (["c2"], 1.0)})
    order = pc.schedule(chain, 2, 0.5, 1.0)
    _check_schedule(chain, order)
    assert _worker0_idles(chain, order, 0.5) == []
    data = pc.plan()
    funcs = data["functions"]
    head = pc.OVERLAP * funcs[-1]["seconds"]
    order = pc.schedule(funcs, 2, data["child_start"], head)
    assert _worker0_idles(funcs, order, data["child_start"]) == []


def test_a_worker_compiles_a_ready_task_before_one_waiting_for_its_peer():
    """Of two tasks, the first needing a callee the peer has not cached: the second first.

    The peer is gone (``alive`` false), so the wait ends at once and the first task is then
    compiled here too: the order of the compiles tells whether the worker waited first.
    """
    log: list = []
    d = _FakeDispatcher(log)
    d._cache = _NoCache()
    tasks = {
        "theirs": {"disp": d, "sig": ("x",), "callees": []},
        "waits": {"disp": d, "sig": ("w",), "callees": ["theirs"]},
        "ready": {"disp": d, "sig": ("r",), "callees": []},
    }
    pc._magic = lambda: ()  # noqa: SLF001 - no numba target needed for the fakes
    try:
        pc._work(tasks, ["waits", "ready"], lambda: False)
    finally:
        del pc._magic
    assert log == [("r",), ("w",)]


class _NoCache:
    """A fake dispatcher's on-disk cache with nothing in it (its index is empty)."""

    class _cache_file:
        @staticmethod
        def _load_index():
            return {}


class _FakeDispatcher:
    """Enough of numba's Dispatcher for :func:`precompile._work`: overloads and compile."""

    def __init__(self, log):
        self.overloads = {}
        self.log = log

    def compile(self, sig):
        self.log.append(sig)
        self.overloads[tuple(sig)] = object()


def test_a_worker_does_not_wait_for_a_dead_peer():
    """A callee the peer was to compile: when the peer's process is gone, no waiting.

    The peer is a real process killed after 0.3 s; the callee never appears in the (fake)
    cache, so the worker must return from the wait when the process dies (the stall limit,
    120 s, would fail the time bound), and compile its own task.
    """
    log: list = []
    d = _FakeDispatcher(log)
    d._cache = _NoCache()
    tasks = {
        "theirs": {"disp": d, "sig": ("x",), "callees": []},
        "mine": {"disp": d, "sig": ("y",), "callees": ["theirs"]},
    }
    peer = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        t0 = time.monotonic()
        killer = subprocess.Popen(
            [sys.executable, "-c", f"import os, time; time.sleep(0.3); os.kill({peer.pid}, 9)"]
        )
        pc._magic = lambda: ()  # noqa: SLF001 - no numba target needed for the fakes
        pc._work(tasks, ["mine"], lambda: peer.poll() is None)
        waited = time.monotonic() - t0
    finally:
        peer.kill()
        peer.wait()
        killer.wait()
        del pc._magic
    assert log == [("y",)]
    assert waited < 30.0


def test_a_task_that_fails_to_compile_does_not_stop_the_others():
    """A stale plan's task (its recorded signature no longer the function's): the rest compile.

    The fake dispatcher raises numba's error for a signature of the wrong length; the worker
    must go on with its next tasks, not give up its list (the split then falls back to one
    process compiling everything while the child compiles the same).
    """
    log: list = []

    class _Stale(_FakeDispatcher):
        def compile(self, sig):
            if sig == ("stale",):
                raise TypeError("Signature mismatch: 6 argument types given, but function takes 7")
            super().compile(sig)

    d = _Stale(log)
    tasks = {k: {"disp": d, "sig": (k,), "callees": []} for k in ("a", "stale", "b")}
    tasks["b"]["callees"] = ["stale"]
    pc._magic = lambda: ()  # noqa: SLF001 - no numba target needed for the fakes
    try:
        pc._work(tasks, ["a", "stale", "b"], lambda: False)
    finally:
        del pc._magic
    assert log == [("a",), ("b",)]


def test_a_signature_reads_back_as_the_same_numba_types():
    """str() of a signature with arrays, tuples and scalars, read back: equal types."""
    from numba.core import types

    arr = types.Array(types.float64, 2, "C")
    ro = types.Array(types.int64, 1, "C", readonly=True)
    sig = (
        types.float64,
        arr,
        types.Tuple((ro, types.boolean, types.int64)),
        types.UniTuple(arr, 3),
    )
    assert pc._signature(str(sig)) == sig
    lit = (types.literal(False), types.literal(3), arr)  # literal arguments, as numba writes them
    assert pc._signature(str(lit)) == lit


def test_the_split_is_off_with_one_worker(monkeypatch):
    """``VIBROIMPACT_COMPILE_WORKERS=1`` is one process; a bad value counts as 1."""
    monkeypatch.setenv("VIBROIMPACT_COMPILE_WORKERS", "1")
    assert pc.workers() == 1
    monkeypatch.setenv("VIBROIMPACT_COMPILE_WORKERS", "two")
    assert pc.workers() == 1
    monkeypatch.setenv("VIBROIMPACT_COMPILE_WORKERS", "2")
    assert pc.workers() == 2


COLD = """
import glob, json, os, sys
import numpy as np
import vibroimpact as vi
from vibroimpact.engine import _kernels as K, precompile as pc
tr = vi.simulate(vi.preset("paper-1dof", q=-0.01), 60.0, engine="compiled")
hits = {n: sum(d._cache_hits.values()) for n, d in pc._dispatchers(K).items()}
cached, kinds = {}, {}
for n, d in pc._dispatchers(K).items():
    index = d._cache._cache_file._load_index()
    cached[n] = sorted(str(key[0]) for key in index)
    kinds[n] = sorted({d._cache._cache_file.load(key)[0][1] for key in index})
np.savez(sys.argv[1], t0=tr.t0, h=tr.h, y0=tr.y0, F=tr.F, imp=tr.impacts.t)
print(json.dumps({"hits": hits, "cached": cached, "kinds": kinds, "engine": tr.info["engine"]}))
"""

#: A later process with the cold start's cache: a new function calling a helper, and the
#: kernel's run loaded from the cache. (``kern``, not ``K``: test_kernel_wrappers.py takes
#: ``K.name(`` for a call from Python, and this helper is called from compiled code.)
LATER = """
import json, sys
import numba
import numpy as np
import vibroimpact as vi
from vibroimpact.engine import _kernels as kern

@numba.njit
def probe(masks, mask):
    return kern._slot_of(masks, mask)

tr = vi.simulate(vi.preset("paper-1dof", q=-0.01), 60.0, engine="compiled")
masks = np.array([1, 4, 6], dtype=np.int64)
found = [probe(masks, 4), probe(masks, 5)]
# counted after probe's compile, which asks for _slot_of (a count taken before it reads 0)
hits = {n: sum(d._cache_hits.values()) for n, d in (("run", kern.run), ("_slot_of", kern._slot_of))}
misses = sum(kern._slot_of._cache_misses.values())
print(json.dumps({"probe": found, "hits": hits, "misses": misses, "h": tr.h.tolist()}))
"""


@pytest.fixture(scope="module")
def cold_start(tmp_path_factory):
    """A split cold start in a fresh process: its cache directory, report and run."""
    tmp = tmp_path_factory.mktemp("cold")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(NUMBA_CACHE_DIR=str(tmp / "cache"), VIBROIMPACT_COMPILE_WORKERS="2")
    env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
    out = tmp / "cold.npz"
    res = subprocess.run(
        [sys.executable, "-c", COLD, str(out)],
        env=env,
        capture_output=True,
        text=True,
        timeout=1200,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    return env, json.loads(res.stdout.strip().splitlines()[-1]), np.load(out)


@pytest.mark.slow
def test_a_split_cold_start_gives_the_warm_run_to_the_bit(cold_start):
    """A cold start with the split: the run of warm kernels and of the Python engine, bitwise.

    In a fresh process with an empty NUMBA_CACHE_DIR and two workers: the parent must have
    loaded at least one helper from the cache (what the child compiled: a cold start without
    the split has no cache hit at all), every cached signature must be one of the plan's and
    every plan entry cached (the plan matches the kernels), and the 60 s paper run (steps,
    dense output, impacts) must equal to the bit both this process's compiled run (warm
    kernels) and the Python engine's (the twin, bit-identical by design).
    """
    import vibroimpact as vi

    _, info, cold = cold_start
    assert info["engine"] == "compiled"
    assert sum(info["hits"].values()) >= 1, info["hits"]
    expected = {}
    for f in pc.plan()["functions"]:
        expected.setdefault(f["name"], []).append(f["signature"])
    got = {n: s for n, s in info["cached"].items() if s}
    assert got == {n: sorted(s) for n, s in expected.items()}
    preset = vi.preset("paper-1dof", q=-0.01)
    for engine in ("compiled", "python"):
        tr = vi.simulate(preset, 60.0, engine=engine)
        for name, a in (("t0", tr.t0), ("h", tr.h), ("y0", tr.y0), ("F", tr.F)):
            np.testing.assert_array_equal(cold[name], a, err_msg=f"{engine} {name}")
        np.testing.assert_array_equal(cold["imp"], tr.impacts.t, err_msg=engine)


@pytest.mark.slow
def test_helpers_only_compiled_code_calls_are_cached_without_machine_code(cold_start):
    """The cold start caches the helpers without a CPython wrapper as LLVM IR only.

    numba's "bitcode" cache entries for them, its "object" entries (machine code) for ``run``
    and the functions called from Python. A later process loads ``run`` from that cache and
    gives the cold start's run to the bit, and compiles a new function calling a helper (numba
    emits machine code for a helper loaded as IR then): ``_slot_of`` is loaded from the cache
    (one hit, no miss), and its binary search finds mode 4 at index 1 of (1, 4, 6) and mode 5
    nowhere (-1).
    """
    env, info, cold = cold_start
    k = _kernels()
    names = pc._helper_names(k)
    lean = {n for n, d in pc._dispatchers(k).items() if d.py_func.__qualname__ in names}
    kinds = {n: k for n, k in info["kinds"].items() if k}
    assert {n for n, k in kinds.items() if k == ["bitcode"]} == lean & set(kinds)
    assert {n for n, k in kinds.items() if k == ["object"]} == set(kinds) - lean
    assert "run" in kinds and "_rhs" in lean & set(kinds)
    res = subprocess.run(
        [sys.executable, "-c", LATER], env=env, capture_output=True, text=True, timeout=600
    )
    assert res.returncode == 0, res.stderr[-3000:]
    later = json.loads(res.stdout.strip().splitlines()[-1])
    assert later["probe"] == [1, -1]
    assert later["hits"]["run"] == 1, later["hits"]
    assert later["hits"]["_slot_of"] == 1 and later["misses"] == 0, later
    np.testing.assert_array_equal(np.array(later["h"]), cold["h"])


def _kernels():
    from vibroimpact.engine import _kernels

    return _kernels


def test_the_compile_levels_read_from_the_environment(monkeypatch):
    """``H`` or ``H,R``; 3 is numba's default (None: left alone); garbage leaves numba alone."""
    monkeypatch.delenv("NUMBA_OPT", raising=False)
    monkeypatch.setenv("VIBROIMPACT_COMPILE_OPT", "1")
    assert pc.opt_levels() == (1, None)
    monkeypatch.setenv("VIBROIMPACT_COMPILE_OPT", "1,2")
    assert pc.opt_levels() == (1, 2)
    monkeypatch.setenv("VIBROIMPACT_COMPILE_OPT", "3,3")
    assert pc.opt_levels() == (None, None)
    monkeypatch.setenv("VIBROIMPACT_COMPILE_OPT", "fast")
    assert pc.opt_levels() == (None, None)
    monkeypatch.delenv("VIBROIMPACT_COMPILE_OPT")
    monkeypatch.setenv("NUMBA_OPT", "2")
    assert pc.opt_levels() == (None, None)


def test_the_level_is_numbas_again_after_the_block():
    """Inside the block numba's config.OPT is the level asked for; after it, what it was."""
    from numba.core import config

    before = int(config.OPT)
    with pc._opt_level(1):
        assert int(config.OPT) == 1
    assert int(config.OPT) == before
    with pytest.raises(RuntimeError), pc._opt_level(0):
        raise RuntimeError
    assert int(config.OPT) == before


def test_no_full_collection_inside_the_block_and_the_thresholds_back_after_it():
    """Inside the block the collector's thresholds are GC_THRESHOLDS (the oldest generation
    never reached); after it, an exception included, the thresholds it had before."""
    import gc

    before = gc.get_threshold()
    with pc._gc_relaxed():
        assert gc.get_threshold() == pc.GC_THRESHOLDS
        assert pc.GC_THRESHOLDS[2] >= 1000  # a full collection needs that many gen-1 ones
    assert gc.get_threshold() == before
    with pytest.raises(RuntimeError), pc._gc_relaxed():
        raise RuntimeError
    assert gc.get_threshold() == before


def test_quick_flags_compare_and_hash_as_numbas_own_methods():
    """Inside ``_quick_flags`` numba's compiler flags give numba's own values, == and hash.

    Flags with nothing set, options set to other values, an option set explicitly to its
    default (equal to the unset one by numba's rule), copies, and a subclass with an option
    of its own (a Flags copied from one holding it set does not list it): every pair compared
    and every object hashed and listed with numba's methods first, then inside the block,
    where they must agree in full; after the block the class has its own methods again.
    """
    from numba.core import targetconfig
    from numba.core.compiler import Flags

    class MoreFlags(Flags):
        more = targetconfig.Option(type=bool, default=False, doc="one more option")

    def flags(**set_):
        f = Flags()
        for k, v in set_.items():
            setattr(f, k, v)
        return f

    more = MoreFlags()
    more.more = True
    objs = [
        more,
        flags(),
        flags(nrt=True),
        flags(nrt=True, no_cpython_wrapper=True),
        flags(nrt=False),  # the default, set explicitly
        flags(error_model="numpy", nrt=True),
        Flags(flags(nrt=True)),
        MoreFlags(),
        MoreFlags(flags(nrt=True)),
        Flags(more),
    ]
    own = (
        [[a == b for b in objs] for a in objs],
        [hash(a) for a in objs],
        [a.values() for a in objs],
        [list(a.values()) for a in objs],
    )
    methods = dict(vars(targetconfig.TargetConfig))
    with pc._quick_flags():
        quick = (
            [[a == b for b in objs] for a in objs],
            [hash(a) for a in objs],
            [a.values() for a in objs],
            [list(a.values()) for a in objs],
        )
        assert targetconfig.TargetConfig.__eq__ is not methods["__eq__"]
    assert quick == own
    assert own[0][1][4] and not own[0][1][2]  # the cases above do differ
    for name in ("values", "__eq__", "__hash__"):
        assert vars(targetconfig.TargetConfig)[name] is methods[name]


TOY = """
import numba

@numba.njit(no_cpython_wrapper=True, no_cfunc_wrapper=True)
def toy_leaf(x):
    return 3.0 * x + 1.0

@numba.njit(no_cpython_wrapper=True, no_cfunc_wrapper=True)
def toy_mid(x):
    return toy_leaf(x) * toy_leaf(x + 1.0)

@numba.njit(no_cfunc_wrapper=True)
def toy_top(x):
    return toy_mid(x) - toy_leaf(x)
"""


def test_a_helpers_module_passes_see_its_own_function_and_callers_link_all(tmp_path, monkeypatch):
    """Inside the block a helper's module is optimised alone; its callers still link all of it.

    Three functions, ``toy_top`` (called from Python) -> ``toy_mid`` -> ``toy_leaf`` (helpers):
    when each library's module passes run, ``toy_mid``'s module defines ``toy_mid`` only (numba
    alone links ``toy_leaf`` in before them), ``toy_top``'s defines all three; after its
    finalize, ``toy_mid``'s module holds ``toy_leaf`` too (what a caller links and the cache
    keeps), and ``toy_top(2.0)`` is (7 * 10) - 7 = 63 exactly (small integers in binary).
    Fails on a block that links the callees before the module passes (numba's order).
    """
    from numba.core import codegen

    if not pc._finalize_known():
        pytest.skip("another numba's CPUCodeLibrary.finalize: the block leaves it numba's")
    (tmp_path / "toy_precompile_mod.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    import toy_precompile_mod as toy

    def defined(module) -> set[str]:
        names = {"toy_leaf", "toy_mid", "toy_top"}
        found = set()
        for fn in module.functions:
            if not fn.is_declaration:
                found |= {n for n in names if n in fn.name and "cpython" not in fn.name}
        return found

    seen: dict[str, set[str]] = {}
    original = codegen.CPUCodeLibrary._optimize_final_module

    def spy(self):
        seen[self.name] = defined(self._final_module)
        return original(self)

    monkeypatch.setattr(codegen.CPUCodeLibrary, "_optimize_final_module", spy)
    with pc._no_helper_machine_code(toy):
        assert toy.toy_top(2.0) == 63.0
    assert seen["toy_mid"] == {"toy_mid"}
    assert seen["toy_leaf"] == {"toy_leaf"}
    assert seen["toy_top"] == {"toy_top", "toy_mid", "toy_leaf"}
    mid = next(iter(toy.toy_mid.overloads.values())).library
    assert defined(mid._get_module_for_linking()) == {"toy_mid", "toy_leaf"}


def test_another_numbas_finalize_is_left_as_numba_has_it(monkeypatch):
    """Under a numba whose ``CPUCodeLibrary.finalize`` is not the one the block reproduces
    (its source's hash differs), the block replaces no ``finalize``, and puts back what it did.

    The block's own ``finalize`` copies numba 0.68's steps with the linking moved after the
    module passes; under another numba's method it could skip or repeat a step (a first compile
    that fails), so it must stand aside: the compile is then numba's own. Fails with the guard
    removed (the block's ``finalize`` is then on JITCodeLibrary inside it).
    """
    from numba.core import codegen

    monkeypatch.setattr(pc, "FINALIZE_SOURCE_SHA256", "0" * 64)
    assert not pc._finalize_known()
    before = dict(vars(codegen.JITCodeLibrary))
    with pc._no_helper_machine_code():
        assert "finalize" not in vars(codegen.JITCodeLibrary)
        assert codegen.JITCodeLibrary.finalize is codegen.CPUCodeLibrary.finalize
        # the block's other replacements still apply
        assert "serialize_using_object_code" in vars(codegen.JITCodeLibrary)
    assert dict(vars(codegen.JITCodeLibrary)) == before


def test_the_installed_numbas_finalize_is_known_or_said():
    """The hash names the installed numba's ``finalize`` (numba 0.68, the version the block was
    measured with), or a newer numba's differs and the block stands aside (previous test).

    A check that the constant is the hash of some real source: with numba 0.68 installed, a
    constant mistyped by one character fails here.
    """
    import numba

    if numba.__version__.startswith("0.68."):
        assert pc._finalize_known()
    else:
        pytest.skip(f"numba {numba.__version__}: the block's finalize stands aside if it differs")


#: A loop reading every third double: LLVM's loop strength reduction turns the index times 3
#: into a pointer advanced by 24 bytes (x86-64); without it the address is computed from the
#: index in each iteration. LLVM IR as llvmlite's LLVM reads it (opaque pointers).
_STRIDED_LOOP = r"""
define void @f(ptr %a, ptr %b, i64 %n) {
entry:
  br label %loop
loop:
  %i = phi i64 [0, %entry], [%i1, %loop]
  %j = mul i64 %i, 3
  %pa = getelementptr double, ptr %a, i64 %j
  %x = load double, ptr %pa
  %pb = getelementptr double, ptr %b, i64 %i
  store double %x, ptr %pb
  %i1 = add i64 %i, 1
  %c = icmp slt i64 %i1, %n
  br i1 %c, label %loop, label %exit
exit:
  ret void
}
"""


def _loop_assembly() -> str:
    import llvmlite.binding as ll

    ll.initialize_native_target()
    ll.initialize_native_asmprinter()
    tm = ll.Target.from_default_triple().create_target_machine(opt=3)
    return tm.emit_assembly(ll.parse_assembly(_STRIDED_LOOP))


def test_no_loop_strength_reduction_inside_the_block_and_llvms_default_after(monkeypatch):
    """The code generator's LSR is off inside the block (also nested), LLVM's default after.

    The same loop's machine code is compared: different inside
    :func:`precompile._no_loop_strength_reduction` (fails if the option is not set), the same
    as before once the outermost block ends (fails if an inner block's end set LSR back on
    while the outer still runs: the inner comparison, or if the option stayed set: the last),
    and the same as outside with ``VIBROIMPACT_COMPILE_LSR=1``. The general engine's first
    compile (:func:`precompile.first_compile` alone) keeps LSR, and so does an LLVM outside
    :data:`precompile.LSR_OPTION_LLVM`.
    """
    import llvmlite.binding as ll

    monkeypatch.delenv("VIBROIMPACT_COMPILE_LSR", raising=False)
    default = _loop_assembly()
    with pc._no_loop_strength_reduction():
        inside = _loop_assembly()
        with pc._no_loop_strength_reduction():
            pass
        after_inner = _loop_assembly()
    if ll.llvm_version_info[0] not in pc.LSR_OPTION_LLVM:  # an LLVM not known to have it
        assert inside == default
        return
    assert inside != default
    assert after_inner == inside
    assert _loop_assembly() == default
    with pc.first_compile():
        assert _loop_assembly() == default
    monkeypatch.setenv("VIBROIMPACT_COMPILE_LSR", "1")
    with pc._no_loop_strength_reduction():
        assert _loop_assembly() == default
