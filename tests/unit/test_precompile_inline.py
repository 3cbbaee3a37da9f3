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


def test_an_inlined_functions_copy_shares_one_scope_and_computes_the_same(tmp_path, monkeypatch):
    """Inside the block, the copy of an inlined function's IR has one scope for all its blocks.

    ``toy_branchy`` (inline="always", an if/else and a loop: several blocks) inlined twice into
    ``toy_caller``: the unmutated copy ``inline_ir`` returns has all its blocks on one scope
    object (numba's own copy gives each block a copy of its own), ``toy_caller(1.5)`` is
    (3 + 3) + (1.5 + 3) = 10.5 exactly, and numba's own method is back after the block. Fails
    on numba's per-block copy (a scope per block).
    """
    from numba.core import inline_closurecall as icc

    if pc._inline_ir_one_memo() is None:
        pytest.skip("another numba's inline_ir: the block leaves it numba's")
    (tmp_path / "toy_inline_mod.py").write_text(TOY)
    monkeypatch.syspath_prepend(str(tmp_path))
    import toy_inline_mod as toy

    own = icc.InlineWorker.__dict__["inline_ir"]
    scopes: list[int] = []
    with pc._one_copy_memo():
        rewritten = icc.InlineWorker.inline_ir
        assert rewritten is not own

        def spy(self, *args, **kwargs):
            out = rewritten(self, *args, **kwargs)
            blocks = out[0].blocks.values()
            assert len(blocks) > 1
            scopes.append(len({id(b.scope) for b in blocks}))
            return out

        icc.InlineWorker.inline_ir = spy
        assert toy.toy_caller(1.5) == 10.5
    assert icc.InlineWorker.__dict__["inline_ir"] is own
    assert scopes == [1, 1]
