"""A sweep point of a built-in model builds its LinearSystem once (the summary and the run share
it through ``simulation``'s cache of systems by exact field values): ~34 us a build, twice per
point before. The count is of ``OneDOF.system`` calls, so a point that asks the model again
fails; the point's result is the one of a fresh process's run (tests/unit/test_sweep.py)."""

from __future__ import annotations

from unittest import mock

import vibroimpact as vi
from vibroimpact.models import OneDOF
from vibroimpact.sweep.point import compute_point
from vibroimpact.sweep.settings import SweepSettings


def test_a_point_builds_its_system_once():
    model = vi.preset("paper-1dof").replace(omega_ratio=0.913579)  # a value no other test uses
    with mock.patch.object(OneDOF, "system", autospec=True, side_effect=OneDOF.system) as built:
        out = compute_point(0, model, SweepSettings(), vi.SolverOptions())
    assert out["status"] == "success"
    assert built.call_count == 1
