"""Continuation of a Duffing impact oscillator's orbits in the forcing amplitude, to a grazing.

The grazing is located twice, by two formulations that share only the flow: on the
non-impacting orbit (one shooting node at t = 0) where the interior minimum of the gap
s - x reaches 0, and on the impacting orbit (a node at the impact) where the impact velocity
reaches 0. At the located amplitude the oracle reference_simulate_general, started on the
orbit, confirms that the orbit touches the stop. And the paper's 1-DOF orbit, written as a
general model, is followed to the same period doubling and grazing as the built-in
continuation finds.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.engine.reference_general import reference_simulate_general
from vibroimpact.models.general import GeneralModel, load_general_model

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_general_orbits import ROOT, duffing, paper_general  # noqa: E402

S = 0.4  # the stop of the Duffing model


def max_x_one_period(model: GeneralModel, y0: np.ndarray, P: float) -> tuple[float, int]:
    """max x(t) over [0, P] of the oracle run started at t = 0 from y0 (dense output, refined),
    and the number of impacts in the run."""
    d = model.definition()
    d["initial"] = {"state": {"x": float(y0[0]), "v": float(y0[1])}}
    run = reference_simulate_general(GeneralModel.from_dict(d), P, rtol=1e-12, atol=1e-14)
    best = -np.inf
    for t0, t1, _, fun in run.pieces:
        ts = np.linspace(t0, t1, 400)
        xs = fun(ts)[0]
        i = int(np.argmax(xs))
        lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, ts.size - 1)]
        res = minimize_scalar(
            lambda t, fun=fun: -fun(t)[0], bounds=(lo, hi), method="bounded",
            options={"xatol": 1e-13},
        )  # fmt: skip
        best = max(best, -float(res.fun), float(xs[i]))
    return best, len(run.events)


def non_impacting_branch():
    start = an.find_general_orbit(duffing(A=0.1))
    assert start.events == () and start.margin > 0
    return an.continue_general_orbit(start, "A", 0.2, step=0.05)


@pytest.fixture(scope="module")
def non_impacting():
    return non_impacting_branch()


def test_non_impacting_orbit_grazes_where_the_simulation_touches_the_stop(non_impacting):
    """The grazing amplitude A_g by the interior gap minimum, checked by the oracle.

    At A_g the orbit's maximum of x equals the stop: the oracle started on the orbit (rtol
    1e-12) gives max x - s to ~1e-12; 1e-9 is asserted. The gap's slope in A, measured with
    the oracle on the orbits at A_g - 1e-4 and A_g - 2e-4, is ~3.5 (asserted > 1), so
    |gap| < 1e-9 at A_g puts A_g within 1e-9 of the amplitude where the simulated orbit
    touches the stop: inside the required 1e-8. Just beyond A_g the continued orbit would
    cross the stop: the simulation started on it impacts.
    """
    br = non_impacting
    assert br.status == "grazing"
    graze = br.special[-1]
    assert graze.kind == "grazing" and graze.info["type"] == "interior"
    Ag = graze.value
    orbit = graze.orbit
    assert abs(orbit.margin) < 1e-11
    xmax, _ = max_x_one_period(duffing(A=Ag), orbit.state(0.0), orbit.period)
    gap = S - xmax
    assert abs(gap) < 1e-9
    gaps = []
    for dA in (-2e-4, -1e-4, 1e-4):
        model = duffing(A=Ag + dA)
        o = an.find_general_orbit(model, guess={"y": orbit.state(0.0)})
        xmax, impacts = max_x_one_period(model, o.state(0.0), o.period)
        gaps.append((S - xmax, impacts))
    slope = (gaps[1][0] - gaps[0][0]) / 1e-4
    assert gaps[0][0] > gaps[1][0] > 0 and gaps[0][1] == gaps[1][1] == 0
    assert gaps[2][1] > 0
    assert abs(slope) > 1.0
    assert abs(gap / slope) < 1e-8


def test_impacting_orbit_grazes_at_the_same_amplitude(non_impacting):
    """The unstable impacting orbit just below the grazing, followed up in A until its impact
    velocity vanishes: the grazing amplitude by the event-speed test function, on the
    impacting orbit's shooting system, equals the non-impacting branch's (interior gap test,
    the other shooting system) to 1e-10 (measured: 1.3e-13), and the oracle started on this
    grazing orbit touches the stop (max x - s below 1e-9).

    The start is a guess at A = 0.157 (an impact at t = 2.36 with v = 0.05); the orbit there
    has a multiplier ~190: no simulation would find it.
    """
    guess = {"t": [2.36], "y_minus": [[S, 0.05]], "events": ["impact"]}
    start = an.find_general_orbit(duffing(A=0.157), guess=guess)
    assert start.events == ("impact",) and start.speeds[0] > 0
    assert np.max(np.abs(start.multipliers)) > 1
    br = an.continue_general_orbit(start, "A", 0.17, step=0.1)
    assert br.status == "grazing" and [sp.kind for sp in br.special] == ["grazing"]
    graze = br.special[0]
    assert graze.info["type"] == "event" and abs(graze.orbit.speeds[0]) < 1e-10
    assert graze.value == pytest.approx(non_impacting.special[-1].value, abs=1e-10)
    xmax, _ = max_x_one_period(duffing(A=graze.value), graze.orbit.state(0.0), graze.orbit.period)
    assert abs(S - xmax) < 1e-9


@pytest.mark.slow
def test_impacting_branch_through_a_fold_grazes_at_the_same_amplitude():
    """The impacting orbit followed down in A turns at a fold and grazes (v_minus -> 0).

    Its grazing amplitude, located by a different test function (the impact speed) on a
    different shooting system, equals the non-impacting branch's to 1e-10 (both are located
    to ~1e-13 of the parameter; the measured difference is ~1e-13). The fold is a turning
    point: no point of the branch lies below its amplitude, and a multiplier is 1 there. The
    oracle started on the grazing orbit touches the stop: max x - s below 1e-9, as in the
    test above.
    """
    start = an.find_general_orbit(duffing(A=0.2))
    assert start.events == ("impact",)
    br = an.continue_general_orbit(start, "A", 0.0, step=0.05)
    assert br.status == "grazing"
    kinds = [sp.kind for sp in br.special]
    assert kinds == ["fold", "grazing"]
    fold, graze = br.special
    assert np.min(np.abs(fold.orbit.multipliers - 1.0)) < 1e-6
    assert np.min(br.values) >= fold.value - 1e-9
    assert graze.info["type"] == "event" and abs(graze.orbit.speeds[0]) < 1e-10
    xmax, _ = max_x_one_period(duffing(A=graze.value), graze.orbit.state(0.0), graze.orbit.period)
    assert abs(S - xmax) < 1e-9
    other = non_impacting_branch().special[-1]
    assert graze.value == pytest.approx(other.value, abs=1e-10)


@pytest.mark.slow
def test_paper_1dof_branch_matches_the_builtin_continuation():
    """The paper's 1-DOF orbit followed down in the forcing amplitude, both ways.

    The built-in continue_orbit (exact linear flow, analytic Jacobian) in y0 and the general
    one in P0 (= k2 y0 / m = y0 here) find the same period doubling and the same grazing
    (zero impact velocity). Both locate their special points to ~1e-13 of the parameter; the
    orbits differ by ~1e-12 relative: 1e-9 relative is asserted (measured: 6e-12 and 7e-12).
    """
    builtin = vi.preset("paper-1dof")
    ref = an.continue_orbit(builtin, "y0", 0.0, delayed=False)
    ref_points = [(sp.kind, sp.parameter) for sp in ref.special_points()]
    orbit = an.find_general_orbit(paper_general(builtin), period="T")
    br = an.continue_general_orbit(orbit, "P0", 0.0)
    assert br.status == "grazing" and [sp.kind for sp in br.special] == [k for k, _ in ref_points]
    for sp, (_, value) in zip(br.special, ref_points, strict=True):
        assert sp.value == pytest.approx(value, rel=1e-9)


@pytest.mark.slow
def test_paper_2dof_neimark_sacker_points_match_the_builtin_continuation():
    """The 2-DOF system (s = 0.2) followed in w: a complex pair leaves and re-enters the unit
    circle. The general continuation (the delay T = 2 pi / w follows w) finds the built-in
    continue_orbit's two Neimark-Sacker points; both are located to ~1e-12, the orbits agree
    to ~1e-12: 1e-8 is asserted, and |mu| = 1 for the pair there."""
    builtin = vi.preset("paper-2dof", s=0.2)
    ref = an.continue_orbit(builtin, "omega", 1.25, delayed=False)
    model = load_general_model(ROOT / "examples" / "paper_2dof.toml").replace(s=0.2)
    br = an.continue_general_orbit(an.find_general_orbit(model, period="T"), "w", 1.25)
    assert br.status == "reached"
    assert [sp.kind for sp in br.special] == [sp.kind for sp in ref.special_points()]
    assert [sp.kind for sp in br.special] == ["neimark_sacker", "neimark_sacker"]
    for sp, rp in zip(br.special, ref.special_points(), strict=True):
        assert sp.value == pytest.approx(rp.parameter, abs=1e-8)
        pair = sp.orbit.multipliers[np.abs(sp.orbit.multipliers.imag) > 1e-6]
        assert np.min(np.abs(np.abs(pair) - 1.0)) < 1e-9


@pytest.mark.slow
def test_delayed_stability_changes_along_a_branch_are_where_the_builtin_rate_is_one():
    """A destabilising loop (q = 0.04) on the paper's 1-DOF system, followed in w.

    The delayed rate crosses 1 twice near resonance while the frozen-delay multipliers stay
    inside the unit circle. At each located w the built-in delayed_spectrum (same N = 16, same
    start vector) gives a rate of 1 to ~1e-10 (measured); the location's own tolerance
    (Brent to 1e-6 of the step, rate slope ~0.4 per unit of w) bounds it by ~1e-7: 1e-6 is
    asserted. Between the two points the branch is unstable, outside stable.
    """
    builtin = vi.preset("paper-1dof", q=0.04)
    orbit = an.find_general_orbit(paper_general(builtin), period="T")
    br = an.continue_general_orbit(orbit, "w", 1.2 * builtin.alpha, delayed=True, N=16)
    assert br.status == "reached"
    pts = [sp for sp in br.special if sp.kind == "delayed_stability"]
    assert len(pts) == 2 and len(br.special) == 2
    assert all(np.max(np.abs(o.multipliers)) < 1 for o in br.orbits)
    for sp in pts:
        at = vi.preset("paper-1dof", q=0.04, omega_ratio=sp.value / builtin.alpha)
        rate = an.delayed_spectrum(an.find_periodic_orbit(at), N=16).rate
        assert rate == pytest.approx(1.0, abs=1e-6)
    inside = (br.values > pts[0].value) & (br.values < pts[1].value)
    assert np.any(inside) and not np.any(br.stable[inside]) and np.all(br.stable[~inside])
