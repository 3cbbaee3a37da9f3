"""The delayed spectrum of a general model's orbit (vibroimpact.analysis.general).

Against the built-in delayed_spectrum of the same system: the paper's 1-DOF model with its
loop, written as a general model (examples/paper_1dof.toml). The built-in builds the
linearisation by hand (constant A_c and B_d from the gains, the two-case impulse from
G_v (v^- - v^+)); the general one differentiates the model's expressions with sympy and
evaluates the jump impulses from the field at the mixed delayed states.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_general_orbits import paper_general  # noqa: E402

LOOPS = [{"q": -0.01}, {"p": 0.004, "q": -0.01}, {"q": 0.02}, {"p": -0.01, "q": 0.0}]


@pytest.mark.parametrize("overrides", LOOPS)
def test_paper_1dof_delayed_spectrum_matches_builtin(overrides):
    """Both pieces' multipliers and the iterated rate against analysis.delayed_spectrum.

    Same discretisation (N = 24 Chebyshev points per flight), same start vector of the
    iteration, orbits equal to ~1e-12: the matrices agree to ~1e-13, so the dominant
    multipliers to 1e-11 (measured ~3e-14) and the rate, an average of 3000 log-norms of the
    same iteration, to 1e-10 (measured ~2e-15).
    """
    builtin = vi.preset("paper-1dof", **overrides)
    ref = an.delayed_spectrum(an.find_periodic_orbit(builtin))
    orbit = an.find_general_orbit(paper_general(builtin), period="T")
    spec = an.general_delayed_spectrum(orbit)
    for case in ("A", "B"):
        np.testing.assert_allclose(spec.multipliers[case], ref.multipliers[case], atol=1e-11)
        assert spec.radius[case] == pytest.approx(ref.radius[case], abs=1e-11)
    assert spec.rate == pytest.approx(ref.rate, abs=1e-10)
    assert spec.stable == ref.stable
