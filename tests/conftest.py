"""Shared test setup: a non-interactive matplotlib backend and the hypothesis profiles.

Hypothesis profiles (tests/property):

* ``gate``: a fixed, modest number of examples per property test, derandomized, so the default
  run (``python -m pytest -q``) is short and the same on every machine;
* ``wide``: many more examples, for ``python -m pytest -m slow``.

The property tests take the ``hypothesis_profile`` fixture, which runs each of them twice: once
with the profile loaded for the gate (``gate``, or the one named by the environment variable
``VIBROIMPACT_HYPOTHESIS_PROFILE``) and once, marked ``slow``, with ``wide``.
"""

import os

import pytest
from hypothesis import HealthCheck, settings

os.environ.setdefault("MPLBACKEND", "Agg")

_COMMON = dict(
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
#: examples per property test in the default gate: each costs 0.01-1 s, so a property test
#: stays near 10 s on two cores while drawing every parameter range
GATE_EXAMPLES = 25
#: examples per property test with -m slow (8 times the gate)
WIDE_EXAMPLES = 200

settings.register_profile("gate", max_examples=GATE_EXAMPLES, **_COMMON)
settings.register_profile("wide", max_examples=WIDE_EXAMPLES, **_COMMON)
settings.load_profile(os.environ.get("VIBROIMPACT_HYPOTHESIS_PROFILE", "gate"))


@pytest.fixture(params=["default", pytest.param("wide", marks=pytest.mark.slow)])
def hypothesis_profile(request) -> settings:
    """The hypothesis settings to run a property test with (see the module docstring)."""
    return settings.default if request.param == "default" else settings.get_profile("wide")
