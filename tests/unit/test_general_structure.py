"""The general engine's kernels: one compile for all models, and a cache key that covers them."""

from __future__ import annotations

import pytest

import vibroimpact as vi
from general_models import BALL, FLIGHT, MODE_SWITCH, model
from vibroimpact.engine import general


def test_the_general_kernels_cache_key_covers_what_they_compile_in():
    """numba keys the kernels' cache on _general_kernels.py alone: the hash of the files they
    compile in (the _kernels primitives, chatter.py, codes.py) must be written there, or a
    change in those would leave stale machine code in the cache."""
    k = pytest.importorskip("vibroimpact.engine._general_kernels")
    assert set(k.DEPENDENCIES) >= {"_kernels.py", "chatter.py", "codes.py"}
    assert k.dependency_hash() == k.DEPENDENCY_HASH, (
        "_kernels.py, chatter.py or codes.py changed: set _general_kernels.DEPENDENCY_HASH to "
        f"{k.dependency_hash()!r} (this also invalidates numba's cache of the general kernels)"
    )


def test_one_compiled_kernel_runs_every_model():
    """Models with other states, delays, modes and events reuse the one specialisation of run.

    The model's functions are first-class function arguments of one fixed signature, and
    every other argument's type is the same for all models, so a new model never compiles
    the kernel again (only its own small functions: engine/usercode.py).
    """
    k = general.compiled_kernels()
    vi.simulate(model(FLIGHT), 1.0, engine="compiled")
    before = len(k.run.signatures)
    for m, t_end in ((model(MODE_SWITCH), 5.0), (model(BALL), 1.0), (model(FLIGHT, H=1.0), 1.0)):
        assert vi.simulate(m, t_end, engine="compiled").info["engine"] == "compiled"
    assert len(k.run.signatures) == before == 1


def test_the_python_twin_is_the_same_source_run_as_python():
    py = general.python_kernels()
    assert py.PYTHON_TWIN and not general.compiled_kernels().PYTHON_TWIN
    assert py.__file__ == general.compiled_kernels().__file__
    assert not hasattr(py.run, "signatures")  # a plain function
    assert isinstance(py.rhs, type(lambda: None))
