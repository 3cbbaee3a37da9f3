"""The report's verdict rules on chosen numbers, without running the reproduction.

Each rule is checked on both sides of its tolerance (0.5 s for settling times, 1e-3 for
|gamma|: vibroimpact.report.verdicts states them once), with the expected side computed here
from |ours - paper| <= tol, so a verdict that ignored the numbers would fail.
"""

from __future__ import annotations

import pytest

from vibroimpact.report import GAMMA_DIGITS, PLOT_READING
from vibroimpact.report.verdicts import (
    correction_verdict,
    gamma_verdict,
    settling_verdict,
    supervisor_claims,
)


@pytest.mark.parametrize("offset", [-0.51, -0.49, -0.1, 0.0, 0.3, 0.49, 0.51, 5.83])
def test_settling_verdict_follows_the_distance(offset):
    paper = 68.5
    vd = settling_verdict("k", paper, paper + offset)
    expected = abs(offset) <= PLOT_READING
    assert vd.holds is expected
    assert vd.text.startswith("reproduces" if expected else "does NOT reproduce")
    assert f"{abs(offset):.2f} s" in vd.text


def test_settling_verdict_of_a_run_that_never_settles():
    vd = settling_verdict("k", 42.5, None)
    assert not vd.holds and vd.text == "not settled"


@pytest.mark.parametrize("ours", [0.6339, 0.6341, 0.635, 0.63558, 0.6359, 0.6361, 0.5716])
def test_gamma_verdict_follows_the_distance(ours):
    vd = gamma_verdict("k", 0.635, ours)
    assert vd.holds is (abs(ours - 0.635) <= GAMMA_DIGITS)


def test_gamma_verdict_says_how_the_paper_printed_it():
    # 0.63558 truncates to the printed 0.635 and rounds to 0.636; 0.6352 rounds to it
    assert "truncated" in gamma_verdict("k", 0.635, 0.63558).text
    assert "rounded" in gamma_verdict("k", 0.635, 0.6352).text


def test_correction_verdict_follows_its_check():
    good = {
        "correction.eq5.v_minus.rel_diff": 8e-15,
        "correction.eq6.L": -49.9,
        "correction.eq6.M": -137.9,
        "correction.eq5.v_minus.printed": 0.0067650684872851,
        "correction.eq5.v_minus.shooting": 0.0067650684872850,
    }
    assert correction_verdict("eq56", good).text.startswith("correct as printed")
    bad = {**good, "correction.eq5.v_minus.rel_diff": 1e-4}
    assert not correction_verdict("eq56", bad).holds
    eq3 = {
        "correction.eq3.F1.printed": 0.0248,
        "correction.eq3.F1.corrected": 0.0593,
        "correction.eq3.F1.printed_ratio": 0.4189,
        "correction.eq3.F1.residual": 0.0,
        "correction.eq3.F1.printed_orbit_miss": 0.0023,
    }
    assert correction_verdict("eq3", eq3).holds
    assert not correction_verdict("eq3", {**eq3, "correction.eq3.F1.printed_ratio": 1.0}).holds


def test_supervisor_claims_follow_the_intervals():
    v = {"1dof.coefficient.T": 2.2, "supervisor.loop_intervals": [[0.04, 40.1], [100.0, 138.6]]}
    vd = supervisor_claims(v, kick_t=100.0, t_end=200.0)
    assert vd.holds and "on again at the kick and off at 138.6 s" in vd.text
    v1 = {**v, "supervisor.loop_intervals": [[0.04, 40.1]]}
    assert not supervisor_claims(v1, 100.0, 200.0).holds
    v2 = {**v, "supervisor.loop_intervals": [[0.04, 40.1], [100.0, 200.0]]}
    assert "still on at the end" in supervisor_claims(v2, 100.0, 200.0).text
