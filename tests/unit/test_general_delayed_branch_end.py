"""A general branch continued with its delayed rate up to the grazing that ends it.

At the grazing end the event is tangential: the saltation matrix, and so the delayed
spectrum, do not exist there. The branch must still be returned, that point's rate NaN (and
its stability then the frozen-delay verdict, also undefined: False), the others' rates finite.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vibroimpact import analysis as an
from vibroimpact.analysis.general import continue_general_orbit
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_a_delayed_branch_that_ends_at_a_grazing_is_returned():
    """paper_1dof from P0 = 0.0003 down to its grazing (8.44e-5), delayed=True: status
    'grazing', the last rate NaN, every other rate finite and > 1 (this part of the branch
    is unstable under the loop: past its delayed-stability change at P0 = 0.0011)."""
    model = load_general_model(EXAMPLES / "paper_1dof.toml").replace(P0=0.0003)
    orbit = an.find_general_orbit(model, simulator="frozen")
    br = continue_general_orbit(orbit, "P0", 0.0, step=0.25, max_step=0.5, delayed=True, N=12)
    assert br.status == "grazing" and br.special[-1].kind == "grazing"
    assert np.isnan(br.rates[-1]) and np.all(np.isfinite(br.rates[:-1]))
    assert np.all(br.rates[:-1] > 1.0) and not br.stable[-1]
