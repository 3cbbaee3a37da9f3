"""The bit-identity check of two runs of the built-in engines (compiled against the Python twin).

Shared by the identity tests (tests/unit, tests/property/test_compiled_fuzz.py): the same
steps, impacts, events and counters, to the bit.
"""

from __future__ import annotations

import numpy as np


def assert_same_run(ref, fast):
    """Same steps, impacts, events and counters, to the bit."""
    assert fast.status is ref.status
    assert fast.message == ref.message
    assert fast.n_steps == ref.n_steps
    assert fast.info["n_rejected"] == ref.info["n_rejected"]
    assert fast.info["n_fev"] == ref.info["n_fev"]
    for name in ("t", "dof", "stop", "v_minus", "v_plus"):
        np.testing.assert_array_equal(getattr(fast.impacts, name), getattr(ref.impacts, name))
    assert fast.events == ref.events
    np.testing.assert_array_equal(fast.loop_intervals, ref.loop_intervals)
    assert fast.t_end == ref.t_end
    for name in ("t0", "h", "y0", "F"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name))
