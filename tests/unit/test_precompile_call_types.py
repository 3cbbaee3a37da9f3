"""The first compile types a call numba has typed once from a memo, with numba's side effect."""

from __future__ import annotations

import math

import numba
import pytest
from numba.core import compiler, targetconfig, types
from numba.core.registry import cpu_target
from numba.extending import overload

from vibroimpact.engine import precompile as pc


def toy_reciprocal(x):  # typed through numba's @overload machinery only
    raise NotImplementedError


@overload(toy_reciprocal, jit_options={"cache": False})
def _toy_reciprocal(x):
    def impl(x):
        return 1.0 / x

    return impl


def toy_many_calls(x, n):
    """The same operators and functions on the same types at many call sites."""
    a = 0.0
    for i in range(n):
        a = a + abs(x - i) * 0.5
        a = a - max(a, x) / 3.0
        a = a + math.sqrt(abs(a)) + math.cos(x) * math.sin(x)
        if a > 10.0:
            a = a - 1.0
        a = a + abs(x + i) * 0.25 + max(x, 1.0)
        j = (i * 7) % 5  # the same operators on integers and on floats
        a = a + j + x % 1.5 + max(i, 2) + abs(j - 3)
    return a


def _flags(error_model: str):
    f = compiler.Flags()
    f.error_model = error_model
    return f


def _typed(fnty, flags):
    ctx = cpu_target.typing_context
    with targetconfig.ConfigStack().enter(flags):
        sig = fnty.get_call_type(ctx, (types.float64,), {})
    return sig, fnty._impl_keys[sig.args]


def test_the_installed_numbas_get_call_type_is_known_or_said():
    """The hash names the installed numba's method (numba 0.68, measured with), or another
    numba's differs and the block stands aside (next test). A mistyped constant fails here."""
    pc._call_type_known.clear()
    if numba.__version__.startswith("0.68."):
        assert pc._call_type_source_known()
    else:
        pytest.skip(f"numba {numba.__version__}: the block stands aside if its method differs")


def test_another_numbas_get_call_type_is_left_as_numba_has_it(monkeypatch):
    """Fails with the guard removed (the block's method is then numba's class attribute)."""
    from numba.core.types import functions

    monkeypatch.setattr(pc, "CALL_TYPE_SOURCE_SHA256", "0" * 64)
    monkeypatch.setattr(pc, "_call_type_known", [])
    own = functions.BaseFunction.__dict__["get_call_type"]
    with pc._memo_call_types():
        assert functions.BaseFunction.__dict__["get_call_type"] is own
    assert functions.BaseFunction.__dict__["get_call_type"] is own


def test_a_call_typed_again_under_other_flags_lowers_with_its_own_implementation():
    """numba compiles an @overload's implementation for the flags in force and records it under
    the argument types alone (``_impl_keys``): typed under error_model 'numpy', then 'python',
    then 'numpy' again, the last call must leave the 'numpy' implementation recorded, as numba's
    own typing does. Fails if a memo hit does not set the recorded implementation again (the
    'python' one would then be lowered into a 'numpy' function: a division by zero raising
    where it must give inf)."""
    if not pc._call_type_source_known():
        pytest.skip("another numba: the block stands aside")
    ctx = cpu_target.typing_context
    ctx.refresh()  # the overload registered at this module's import
    fnty = ctx.resolve_value_type(toy_reciprocal)
    numpy_, python_ = _flags("numpy"), _flags("python")
    own = [_typed(fnty, numpy_), _typed(fnty, python_), _typed(fnty, numpy_)]
    assert own[0][1] is not own[1][1]  # two implementations: the test can tell them apart
    assert own[2][1] is own[0][1]
    before = list(pc.call_types_seen)
    with pc._memo_call_types():
        seen = [_typed(fnty, numpy_), _typed(fnty, python_), _typed(fnty, numpy_)]
    assert pc.call_types_seen[0] - before[0] == 1  # the third call came from the memo
    assert [s for s, _ in seen] == [s for s, _ in own]
    assert [k for _, k in seen] == [k for _, k in own]


def test_a_function_compiled_inside_the_block_is_numbas_to_the_instruction():
    """The same optimised LLVM IR for a function typed with and without the memo, and most of
    its typed calls answered from it (so the comparison exercises the memo). Fails if the memo
    answered a call of other argument types (keyed on their number only, say: the integer and
    the float ``%`` would then share one signature)."""
    if not pc._call_type_source_known():
        pytest.skip("another numba: the block stands aside")

    def compiled_ir() -> str:
        f = numba.njit(cache=False)(toy_many_calls)
        assert f(0.3, 7) == toy_many_calls(0.3, 7)
        return f.inspect_llvm(f.signatures[0])

    own = compiled_ir()
    before = list(pc.call_types_seen)
    with pc._memo_call_types():
        memo = compiled_ir()
    hits, misses = (pc.call_types_seen[i] - before[i] for i in (0, 1))
    assert hits > misses > 0
    # numba names a function by a counter of its compiles: the names differ, nothing else
    assert _unnamed(memo) == _unnamed(own)


def _unnamed(ir: str) -> str:
    import re

    return re.sub(r"toy_many_calls\w*", "F", re.sub(r"B\d+v\d+B\d+\w*", "N", ir))
