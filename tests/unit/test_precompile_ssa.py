"""The first compile's SSA reconstruction rewrites only the blocks naming a variable."""

from __future__ import annotations

import copy
import io

import pytest

from vibroimpact.engine import precompile as pc


def toy_many_defs(x, n):
    """Several variables assigned in several blocks, used after joins and in loops."""
    a = 0.0
    b = 1.0
    c = x
    for i in range(n):
        if x > i:
            a = a + x
            c = c * 0.5
        else:
            b = b - x
            a = a - 1.0
        if a > b:
            c = a
        while c > 10.0:
            c = c / 3.0
            b = b + 1.0
    if n > 3:
        a = b
    else:
        b = c
    return a + b + c


def _dump(func_ir) -> str:
    buf = io.StringIO()
    func_ir.dump(file=buf)
    return buf.getvalue()


def _ssa(func_ir):
    from numba.core import ssa

    return ssa.reconstruct_ssa(func_ir)


def test_the_installed_numbas_ssa_code_is_known_or_said():
    """The hash names the installed numba's SSA code (numba 0.68, measured with), or another
    numba's differs and the block stands aside (next test).

    With numba 0.68 installed, a constant mistyped by one character fails here.
    """
    import numba

    pc._ssa_known.clear()
    if numba.__version__.startswith("0.68."):
        assert pc._ssa_source_known()
    else:
        pytest.skip(f"numba {numba.__version__}: the block stands aside if its SSA code differs")


def test_another_numbas_ssa_is_left_as_numba_has_it(monkeypatch):
    """Under a numba whose SSA code is not the hashed one, the block changes nothing.

    Fails with the guard removed (the block's functions are then in numba's module).
    """
    from numba.core import ssa

    monkeypatch.setattr(pc, "SSA_SOURCE_SHA256", "0" * 64)
    monkeypatch.setattr(pc, "_ssa_known", [])
    own = ssa.__dict__["_run_ssa"], ssa.__dict__["_run_block_rewrite"]
    with pc._quick_ssa():
        assert (ssa.__dict__["_run_ssa"], ssa.__dict__["_run_block_rewrite"]) == own
    assert (ssa.__dict__["_run_ssa"], ssa.__dict__["_run_block_rewrite"]) == own


def test_the_ssa_form_is_numbas_to_the_statement_and_fewer_statements_are_visited(monkeypatch):
    """The same IR as numba's own reconstruction (its dump, names and phi nodes included), with
    fewer statements handed to the rewrite's handlers; numba's functions again after the block.

    Fails if a block that names the variable is skipped (``_mentioned`` without the
    assignments' targets, or without the values' variables: checked), and if the block skips
    nothing (the count).
    """
    from numba.core import compiler, ssa

    if not pc._ssa_source_known():
        pytest.skip("another numba's SSA code: the block stands aside")
    base = compiler.run_frontend(toy_many_defs)
    visited = [0]
    own_pass = ssa._run_ssa_block_pass

    def counted(states, blk, handler):
        visited[0] += len(blk.body)
        return own_pass(states, blk, handler)

    monkeypatch.setattr(ssa, "_run_ssa_block_pass", counted)
    expected = _dump(_ssa(copy.deepcopy(base)))
    numbas = visited[0]
    own = ssa.__dict__["_run_ssa"], ssa.__dict__["_run_block_rewrite"]
    visited[0] = 0
    with pc._quick_ssa():
        assert ssa.__dict__["_run_ssa"] is not own[0]
        got = _dump(_ssa(copy.deepcopy(base)))
    assert (ssa.__dict__["_run_ssa"], ssa.__dict__["_run_block_rewrite"]) == own
    assert got == expected
    assert "phi" in got  # the toy does need phi nodes
    assert visited[0] < 0.8 * numbas


def test_a_wrong_mention_changes_the_ssa_form(monkeypatch):
    """The comparison above can fail: with ``_mentioned`` leaving out the assignments' targets
    the reconstructed IR differs from numba's (the fault the identity test catches)."""
    from numba.core import compiler, ir

    if not pc._ssa_source_known():
        pytest.skip("another numba's SSA code: the block stands aside")
    base = compiler.run_frontend(toy_many_defs)
    expected = _dump(_ssa(copy.deepcopy(base)))
    right = pc._mentioned

    def no_targets(block):
        names = right(block)
        for stmt in block.body:
            if isinstance(stmt, ir.Assign):
                uses = {v.name for v in stmt.list_vars()} - {stmt.target.name}
                if stmt.target.name not in uses:
                    names.discard(stmt.target.name)
        return names

    monkeypatch.setattr(pc, "_mentioned", no_targets)
    with pc._quick_ssa():
        got = _dump(_ssa(copy.deepcopy(base)))
    assert got != expected


def test_a_compiled_function_under_the_block_computes_the_same():
    """A function compiled inside the block (its SSA rewritten there) gives numba's results."""
    import numba

    inside = numba.njit(toy_many_defs)
    outside = numba.njit(toy_many_defs)
    with pc._quick_ssa():
        inside.compile("(float64, int64)")
    outside.compile("(float64, int64)")
    for x, n in [(0.3, 7), (2.5, 2), (12.0, 5), (-1.0, 9), (4.0, 0)]:
        assert inside(x, n) == outside(x, n) == toy_many_defs(x, n)


# --- the IR's post-processing: lifetimes left to be asked for (precompile._lazy_lifetimes) -------


def test_the_installed_numbas_postprocessing_is_known_or_said():
    """With numba 0.68 installed, a mistyped constant fails here; another numba's stands aside."""
    import numba

    pc._postproc_known.clear()
    if numba.__version__.startswith("0.68."):
        assert pc._postproc_source_known()
    else:
        pytest.skip(f"numba {numba.__version__}: the block stands aside if its code differs")


def test_another_numbas_postprocessing_is_left_as_numba_has_it(monkeypatch):
    """Fails with the guard removed (the block's ``run`` is then on the class)."""
    from numba.core import postproc

    monkeypatch.setattr(pc, "POSTPROC_SOURCE_SHA256", "0" * 64)
    monkeypatch.setattr(pc, "_postproc_known", [])
    own = postproc.PostProcessor.__dict__["run"]
    with pc._lazy_lifetimes():
        assert postproc.PostProcessor.__dict__["run"] is own
    assert postproc.PostProcessor.__dict__["run"] is own


def test_the_post_processed_ir_is_numbas_and_no_lifetime_is_read():
    """numba's front end inside the block gives the IR it gives outside (its dump), and
    compiling the toy there computes no lifetime (:data:`.precompile.lazy_lifetimes_read`),
    with numba's results; numba's ``run`` again after the block.

    Fails if the block's ``run`` leaves out the control flow's canonical form where it
    matters, and if a pass of this compile read the lifetimes after all (the count).
    """
    import numba
    from numba.core import compiler, postproc

    if not pc._postproc_source_known():
        pytest.skip("another numba's post-processing: the block stands aside")
    own = postproc.PostProcessor.__dict__["run"]
    expected = _dump(compiler.run_frontend(toy_many_defs))
    read = pc.lazy_lifetimes_read[0]
    inside = numba.njit(toy_many_defs)
    with pc._lazy_lifetimes():
        assert postproc.PostProcessor.__dict__["run"] is not own
        got = _dump(compiler.run_frontend(toy_many_defs))
        inside.compile("(float64, int64)")
    assert postproc.PostProcessor.__dict__["run"] is own
    assert got == expected
    assert pc.lazy_lifetimes_read[0] == read
    for x, n in [(0.3, 7), (2.5, 2), (12.0, 5), (-1.0, 9)]:
        assert inside(x, n) == toy_many_defs(x, n)


def test_dels_and_generators_are_post_processed_by_numba():
    """A post-processing that emits ``del`` statements, or of a generator, is numba's own:
    the same dump and the block's entry variables filled. Fails without the block's guard
    (``emit_dels`` ignored: no ``del`` in the IR, no entry variables)."""
    from numba.core import compiler

    if not pc._postproc_source_known():
        pytest.skip("another numba's post-processing: the block stands aside")

    def gen(n):
        for i in range(n):
            yield i * 2

    for func, dels in ((toy_many_defs, True), (gen, False)):
        expected = compiler.run_frontend(func, emit_dels=dels)
        with pc._lazy_lifetimes():
            got = compiler.run_frontend(func, emit_dels=dels)
        assert _dump(got) == _dump(expected)
        assert len(got.block_entry_vars) == len(expected.block_entry_vars) > 0
        assert ("del " in _dump(got)) == dels
