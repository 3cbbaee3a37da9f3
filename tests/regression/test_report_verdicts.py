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


#: Check values of the corrections (inputs of the rules, from a quick run of the report).
CHECKS = {
    "1dof.parameter.s": 0.0005,
    "correction.eq3.F1.printed": 0.02481944990572744,
    "correction.eq3.F1.corrected": 0.05925468422645919,
    "correction.eq3.F1.residual": 0.0,
    "correction.eq3.F1.printed_ratio": 0.41886055473475514,
    "correction.eq3.F1.printed_orbit_miss": 0.0023134268455882326,
    "correction.eq5.D.difference": -6.938893903907228e-18,
    "correction.eq5.D.value": -0.021544489751077568,
    "correction.eq4.residual": 3.0357660829594124e-17,
    "correction.eq6.L": -49.87795336501542,
    "correction.eq6.M": -137.90152639056308,
    "correction.eq5.v_minus.printed": 0.0067650684872851505,
    "correction.eq5.v_minus.shooting": 0.006765068487285096,
    "correction.eq5.v_minus.rel_diff": 8.077344611657973e-15,
    "correction.eq8.h_e": 0.010010066617640577,
    "correction.eq8.alpha_e": 2.8281100051479076,
    "correction.eq8.h_exact": 0.009896650790052966,
    "correction.eq8.alpha_exact": 2.8281067661870445,
    "correction.eq8.half_c": 0.01,
    "correction.eq9.F.printed": 0.024957231964126563,
    "correction.eq9.F.corrected": 0.059847684202165394,
    "correction.eq15.corrected": 0.6355771985826132,
    "correction.eq15.printed": 0.5715649232283547,
    "correction.eq15.vs_impact_map": 6.799832799771533e-15,
    "correction.eq16.product_identity": 1.1102230246251565e-16,
    "correction.eq16.b2_identity": 6.2195942235620026e-15,
    "correction.eq16.b0_identity": 6.127226939643628e-15,
}
#: One change per correction that its rule must notice.
BREAK = {
    "eq3": {"correction.eq3.F1.printed_ratio": 1.0},
    "eq5": {"correction.eq4.residual": 1e-6},
    "eq56": {"correction.eq5.v_minus.rel_diff": 1e-6},
    "eq8": {"correction.eq8.h_exact": 0.0101},
    "eq9": {"correction.eq9.F.printed": 0.059847684202165394},
    "eq15": {"correction.eq15.printed": 0.6355771985826132},
    "eq16": {"correction.eq16.b0_identity": 1e-5},
}


@pytest.mark.parametrize("key", sorted(BREAK))
def test_each_correction_verdict_turns_with_its_check(key):
    good = correction_verdict(key, CHECKS)
    bad = correction_verdict(key, {**CHECKS, **BREAK[key]})
    assert good.holds and not bad.holds
    assert bad.text != good.text and "{" not in bad.text.replace("e^{", "")
