"""The first compile's copy of an inlined function's IR: one memo (precompile._one_copy_memo)."""

from __future__ import annotations

import pytest

from vibroimpact.engine import precompile as pc

TOY = """
import numba

@numba.njit(inline="always")
def toy_branchy(x):
    if x > 0.0:
        y = 2.0 * x
    else:
        y = -x
    for i in range(3):
        y += i
    return y

@numba.njit
def toy_caller(x):
    return toy_branchy(x) + toy_branchy(-x)
"""


def test_the_installed_numbas_inline_ir_is_known_or_said():
    """The hash names the installed numba's ``inline_ir`` (numba 0.68, measured with), or
    another numba's differs and the block stands aside (next test).

    With numba 0.68 installed, a constant mistyped by one character fails here.
    """
    import numba

    if numba.__version__.startswith("0.68."):
        assert pc._inline_ir_one_memo() is not None
    else:
        pytest.skip(f"numba {numba.__version__}: the block's inline_ir stands aside if it differs")


def test_another_numbas_inline_ir_is_left_as_numba_has_it(monkeypatch):
    """Under a numba whose ``inline_ir`` source is not the hashed one, the block changes nothing.

    Fails with the guard removed (the rewritten method is then on the class inside the block).
    """
    from numba.core import inline_closurecall as icc

    monkeypatch.setattr(pc, "INLINE_IR_SOURCE_SHA256", "0" * 64)
    monkeypatch.setattr(pc, "_inline_ir", [])
    own = icc.InlineWorker.__dict__["inline_ir"]
    with pc._one_copy_memo():
        assert icc.InlineWorker.__dict__["inline_ir"] is own
    assert icc.InlineWorker.__dict__["inline_ir"] is own


def test_an_inlined_functions_ir_is_copied_once_with_one_memo_and_computes_the_same(
    tmp_path, monkeypatch
):
    """Inside the block, an inlined function's IR is copied once, all its blocks with one memo.

    ``toy_branchy`` (inline="always", an if/else and a loop: several blocks) inlined twice into
    ``toy_caller``: each inlining deep-copies the callee's blocks with one memo (so the copy's
    blocks share one scope, as the original's do; numba's own copy gives each block a memo and
    a scope of its own), and only once (numba copies it a second time for the first item of
    what ``inline_ir`` returns, which its callers discard: None here); ``toy_caller(1.5)`` is
    (3 + 3) + (1.5 + 3) = 10.5 exactly, and numba's own method is back after the block. Fails
    on numba's per-block copy (a memo per block) and with the second copy made.
    """
    import copy
    import types as pytypes

    from numba.core import inline_closurecall as icc
    from numba.core import ir

    if pc._inline_ir_one_memo() is None:
        pytest.skip("another numba's inline_ir: the block leaves it numba's")
    (tmp_path / "toy_inline_mod.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    import toy_inline_mod as toy

    own = icc.InlineWorker.__dict__["inline_ir"]
    memos: list[list[int]] = []  # per inlined call: the memo of each block's copy
    firsts: list = []

    def deepcopy(x, memo=None):
        if isinstance(x, ir.Block):  # no memo: a memo of its own (a distinct mark)
            memos[-1].append(id(memo) if memo is not None else -1 - len(memos[-1]))
        return copy.deepcopy(x, memo)

    # the rewritten inline_ir reads ``copy`` from numba's module globals
    monkeypatch.setattr(icc, "copy", pytypes.SimpleNamespace(deepcopy=deepcopy))
    with pc._one_copy_memo():
        rewritten = icc.InlineWorker.inline_ir
        assert rewritten is not own

        def spy(self, *args, **kwargs):
            memos.append([])
            out = rewritten(self, *args, **kwargs)
            firsts.append(out[0])
            return out

        icc.InlineWorker.inline_ir = spy
        assert toy.toy_caller(1.5) == 10.5
    assert icc.InlineWorker.__dict__["inline_ir"] is own
    assert firsts == [None, None]
    assert len(memos) == 2
    for ids in memos:  # one copy of the callee's blocks (more than one block), one memo
        assert len(ids) > 1
        assert len(set(ids)) == 1
