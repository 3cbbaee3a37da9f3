"""Shared test setup: a non-interactive matplotlib backend and the hypothesis profiles.

Hypothesis profiles (tests/property):

* ``gate``: a fixed, modest number of examples per property test, derandomized, so the default
  run (``python -m pytest -q``) is short and the same on every machine;
* ``wide``: many more examples, for ``python -m pytest -m slow``.

The property tests take the ``hypothesis_profile`` fixture, which runs each of them twice: once
with the profile loaded for the gate (``gate``, or the one named by the environment variable
``VIBROIMPACT_HYPOTHESIS_PROFILE``) and once, marked ``slow``, with ``wide``.

The gate runs on two pytest-xdist workers (``-n 2`` in pyproject's addopts). From an empty
numba cache both would compile the same kernels at once (each on both cores, through the
compile plan's child process): twice the work for the same cache. So each worker first loads
the kernels, each family under its own file lock (:func:`_kernels_loaded_once`): one worker
compiles a family, the other waits for it and then loads it from the cache.
"""

import fcntl
import os
from pathlib import Path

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


def _builtin_kernels() -> None:
    import vibroimpact as vi

    vi.simulate(vi.preset("paper-1dof"), 1.0)
    vi.simulate(vi.preset("paper-2dof"), 1.0)


def _general_and_sweep_kernels() -> None:
    import vibroimpact as vi
    from vibroimpact.models.general import load_general_model
    from vibroimpact.sweep import SweepSettings

    examples = Path(__file__).resolve().parents[1] / "examples"
    vi.simulate(load_general_model(examples / "paper_1dof.toml"), 1.0)
    vi.sweep(
        vi.preset("paper-1dof"),
        "omega_ratio",
        [0.9, 1.0],
        settings=SweepSettings(transient_periods=4, keep=2),
        workers=1,
        progress=False,
    )


#: The kernels' families, each compiled once under its own lock.
_FAMILIES = (_builtin_kernels, _general_and_sweep_kernels)


@pytest.fixture(scope="session", autouse=True)
def _kernels_loaded_once(tmp_path_factory, worker_id):
    """Under pytest-xdist: each family of kernels is compiled by one worker, loaded by the rest.

    Worker i takes the families in an order rotated by i, so from an empty cache the first two
    workers compile different families at once; a worker that finds a family's lock taken
    waits for it, then loads that family from the cache.
    """
    if worker_id == "master":  # one process (-n 0): it compiles when a test first asks
        yield
        return
    root = tmp_path_factory.getbasetemp().parent
    i = int(worker_id.removeprefix("gw"))
    for j in range(len(_FAMILIES)):
        family = _FAMILIES[(i + j) % len(_FAMILIES)]
        with open(root / f"kernels-{family.__name__}.lock", "w") as f:
            fcntl.flock(f, fcntl.LOCK_EX)
            try:
                family()
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)
    yield
