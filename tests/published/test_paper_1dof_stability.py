"""Section 3.2 of the paper: |gamma_1,2| = 0.635 without the loop and 0.574 with q = -0.01.

Case: m = 1, c1 = 0.02, k1 = 7, k2 = 1, omega/alpha = 0.99, y0 = 0.01, R = 0.65, s = 0.0005,
k = 1 (the OneDOF defaults), p = 0. Eqs. (15)-(16) on the orbit (9); branch 1 of eq. (5) is
the admissible orbit (branch 2 has v- < 0).
"""

from __future__ import annotations

import math

import pytest

from vibroimpact.analysis import (
    equivalent_linearisation,
    impact_map_multipliers_closed_form,
    paper_characteristic,
)
from vibroimpact.models import OneDOF
from vibroimpact.paper import printed

UNCONTROLLED = OneDOF(omega_ratio=0.99)
CONTROLLED = OneDOF(omega_ratio=0.99, q=-0.01)


def test_without_loop_reproduces_0635():
    # The paper prints 0.635 (3 digits, apparently truncated): we get 0.635577 from eq. (15)
    # with the b1 -> b2 typo fixed, and the same from the exact impact map (to 1e-12: both
    # exact). Tolerance 1e-3: the printed precision.
    p = paper_characteristic(UNCONTROLLED, 1)
    e = impact_map_multipliers_closed_form(UNCONTROLLED, 1)
    assert p.orbit.admissible and p.stable
    assert p.abs_gamma == pytest.approx(0.635, abs=1e-3)
    assert e.abs_gamma == pytest.approx(p.abs_gamma, rel=1e-12)
    # complex pair: |gamma| = R exp(-beta c) exactly (product of the roots R^2 exp(-2 beta c))
    beta = math.pi / UNCONTROLLED.omega
    assert p.abs_gamma == pytest.approx(
        UNCONTROLLED.R * math.exp(-beta * UNCONTROLLED.c), rel=1e-12
    )
    assert p.gamma[0].imag != 0.0


def test_with_loop_does_not_reproduce_0574():
    # The published 0.574 does NOT reproduce. Eq. (15)-(16) on the orbit (9) with h_e, alpha_e of
    # eq. (8) gives 0.635563, and the exact impact map of the same equivalent linear oscillator
    # gives the same (rel 1e-10): the value is pinned here, computed these two ways.
    # Reason (docs/corrections.md): b0 / b2 = R^2 exp(-4 beta h_e) identically, so a complex pair
    # has |gamma| = R exp(-2 beta h_e), and a real pair has max |gamma| >= that. The loop enters
    # only through h_e = c/2 - Q (1 - cos alpha T)/2 = 0.010010, which would have to be 0.0554 to
    # give 0.574; no T makes |Q (1 - cos alpha T)| / 2 exceed |Q| = 0.01.
    p = paper_characteristic(CONTROLLED, 1)
    e = impact_map_multipliers_closed_form(CONTROLLED, 1, linearised=True)
    assert p.orbit.admissible and p.stable
    assert p.abs_gamma == pytest.approx(0.6355628421, rel=1e-8)
    assert e.abs_gamma == pytest.approx(p.abs_gamma, rel=1e-10)
    assert abs(p.abs_gamma - 0.574) > 0.06
    lin = equivalent_linearisation(CONTROLLED)
    beta = math.pi / CONTROLLED.omega
    assert p.abs_gamma == pytest.approx(CONTROLLED.R * math.exp(-2 * beta * lin.h_e), rel=1e-12)
    h_needed = math.log(CONTROLLED.R / 0.574) / (2 * beta)
    assert h_needed == pytest.approx(0.0554, abs=1e-4)
    assert CONTROLLED.c / 2 + abs(CONTROLLED.Q) < h_needed
    # with the exact DDE root instead of eq. (8) it is 0.635725: still not 0.574
    d = paper_characteristic(CONTROLLED, 1, method="dde")
    assert d.abs_gamma == pytest.approx(0.6357246081, rel=1e-8)


def test_printed_equation_15_literally():
    # Read literally (b1 g^2 + b1 g + b0 = 0), eq. (15) gives 0.5716 without and 0.5715 with the
    # loop: neither pair matches (0.635, 0.574), so the typo does not explain the published value.
    # Pinned to 1e-6 relative.
    out = []
    for m in (UNCONTROLLED, CONTROLLED):
        p = paper_characteristic(m, 1)
        out.append(max(abs(z) for z in printed.characteristic_roots(p.b2, p.b1, p.b0)))
    assert out[0] == pytest.approx(0.5715649232, rel=1e-6)
    assert out[1] == pytest.approx(0.5714640094, rel=1e-6)


def test_the_other_branch_is_not_physical():
    # Branch 2 has the same |gamma| (a complex pair again) but v- < 0: not an impact orbit.
    p = paper_characteristic(UNCONTROLLED, 2)
    assert not p.orbit.admissible and p.orbit.v_minus < 0
    assert p.abs_gamma == pytest.approx(0.6355771986, rel=1e-8)
