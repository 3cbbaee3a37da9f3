"""The sweep's check of a built-in model's point without building its system (``_admits``).

A sweep checks every point before any result is stored: the point's ``LinearSystem`` must build
and the start must be on the admissible side of the stops. ``OneDOF._admits`` and
``TwoDOF._admits`` decide that from the model's fields; wherever they say True the full check
(``model.system().check_state(x0)``, the independent method) must pass. The cases below are
the edges of every condition the full check applies (a frequency or delay that overflows or
underflows, masses outside the range where definiteness is read off the diagonal, a start on,
beside or beyond the stop, -0.0), each compared exactly: no tolerance, the verdict is a boolean.
"""

from __future__ import annotations

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.errors import ParameterError
from vibroimpact.models import OneDOF, TwoDOF
from vibroimpact.sweep.run import _point_models


def _full_check(model, x0) -> bool:
    """True when building the system and checking the start pass (the sweep's full check)."""
    try:
        system = model.system()
        system.check_state(np.zeros(system.n_dof) if x0 is None else np.array(x0))
    except (ParameterError, ArithmeticError):
        return False
    return True


_ONE = [
    {},
    {"s": -0.001},  # at rest beyond the stop
    {"s": 0.0},  # at rest on the stop
    {"s": -0.0},
    {"m": 5e-324},  # alpha overflows: omega = ratio * alpha is inf
    {"m": 1e100, "k1": 0.0, "k2": 1e-300},  # alpha underflows: omega 0
    {"k": 10**400},  # the delay does not fit a float
    {"omega_ratio": None, "omega": 1e-300, "k": 10**10},  # the delay overflows to inf
    {"omega_ratio": None, "omega": 1e100},
    {"k2": 1e100, "y0": 1e100, "p": -1e100, "q": 1e100},
    {"R": 0.0, "c1": 0.0, "k1": 0.0},
]
_ONE_STARTS = [None, (0.0,), (0.0005,), (0.00051,), (-3.0,), (-0.0,)]

_TWO = [
    {},
    {"s": -0.01},
    {"s": 0.0},
    {"f": 0.05},
    {"m1": 1e-150, "m2": 1e-150},  # decided by LAPACK, outside the diagonal's range
    {"m1": 1e100, "m2": 1e100},
    {"m1": 1e100, "m2": 1e-100},
    {"k": 10**400},
    {"omega": 1e-300, "k": 10**10},
    {"omega": 1e100, "p1": 1e100, "q1": -1e100, "P0": 1e100},
]
_TWO_STARTS = [None, (0.0, 0.0), (0.0, 0.28), (0.0, 0.2800001), (1.0, -1.0), (5.0, 0.1)]


def _cases():
    for fields in _ONE:
        for x0 in _ONE_STARTS:
            yield vi.preset("paper-1dof").replace(**fields), x0
    for fields in _TWO:
        for x0 in _TWO_STARTS:
            yield vi.preset("paper-2dof").replace(**fields), x0


def test_the_fast_verdict_is_the_full_checks():
    """``_admits`` says True exactly where the full check passes, except where it may not
    decide: masses whose definiteness LAPACK decides (``system.diagonal_decides`` false), where it
    must say False (unsure). The cases must include both verdicts, so neither a check that
    always passes nor one that always falls back can pass this test."""
    verdicts = []
    for model, x0 in _cases():
        full = _full_check(model, x0)
        fast = model._admits(x0)
        unsure = isinstance(model, TwoDOF) and not 1e-140 <= max(model.m1, model.m2) <= 1e140
        if unsure:
            assert fast is False, (model, x0)
        else:
            assert fast is full, (model, x0)
        verdicts.append(full)
    assert any(verdicts) and not all(verdicts)


def test_a_subclass_is_checked_by_its_own_system():
    """A subclass may build another system: it always gets the full check."""

    class Shifted(OneDOF):
        pass

    assert Shifted(omega_ratio=0.9)._admits(None) is False
    assert OneDOF(omega_ratio=0.9)._admits(None) is True


@pytest.mark.parametrize(
    ("preset", "param", "values", "x0"),
    [
        ("paper-1dof", "s", [0.001, -0.001], None),
        ("paper-1dof", "omega_ratio", [0.9, 1.1], (0.001,)),
        ("paper-2dof", "s", [0.3, -0.01], None),
    ],
)
def test_a_sweep_reports_the_same_error_for_a_bad_start(preset, param, values, x0):
    """The sweep's checks raise the full check's error, naming the swept value: the fast path
    only skips points it has proved good."""
    model = vi.preset(preset)
    with pytest.raises(ParameterError) as fast:
        _point_models(model, [(param, np.array(values))], x0)
    bad = values[1] if param == "s" else values[0]
    pm = model.replace(**{param: bad})
    system = pm.system()
    with pytest.raises(ParameterError) as full:
        system.check_state(np.zeros(system.n_dof) if x0 is None else np.array(x0))
    assert fast.value.name == param and fast.value.value == bad
    assert fast.value.valid == f"the start {'at rest' if x0 is None else f'x0 = {list(x0)}'} " + (
        f"is not admissible: {full.value.valid}"
    )
