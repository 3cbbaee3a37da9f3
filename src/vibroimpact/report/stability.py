"""Section 4: the stability table (|gamma| by the paper's formula, exact, measured)."""

from __future__ import annotations

import math
from typing import Any

from .base import Clock, Entry, ReportSettings, Section, published
from .verdicts import gamma_note

__all__ = ["near_orbit_run", "compute"]


def near_orbit_run(model: Any, orbit: Any, n_periods: int, dv: float) -> Any:
    """Return a run started on ``orbit``'s past with a velocity kick ``dv`` after an impact.

    The impacting mass's velocity is kicked by ``dv`` just after the orbit's first impact
    (as in tests/analytic/test_delayed_spectrum.py); the run lasts ``n_periods`` periods.
    """
    from .. import simulate

    system = model.system()
    n = system.n_dof
    st = system.stops[orbit.stops[0]]
    t0 = float(orbit.t[0] + 5 * orbit.period)
    x0 = orbit.y_plus[0][:n].copy()
    v0 = orbit.y_plus[0][n:].copy()
    v0[st.dof] += dv
    return simulate(
        model,
        t0 + n_periods * orbit.period,
        t_start=t0,
        history=orbit,
        x0=x0,
        v0=v0,
        rtol=1e-13,
        atol=1e-16,
    )


def _one_dof(models: dict[str, Any], s: ReportSettings, clock: Clock) -> dict[str, Any]:
    """Compute the 1-DOF orbits, multipliers, characteristic roots and measurements."""
    from ..analysis import (
        delayed_spectrum,
        equivalent_linearisation,
        find_periodic_orbit,
        floquet_multipliers,
        measured_contraction,
        paper_characteristic,
    )
    from ..paper import printed

    m1 = models["1dof"]
    m1q = m1.replace(q=published("1dof.q_loop"))
    clock.tell("1-DOF orbit and multipliers", 0, 4)
    orb = find_periodic_orbit(m1)
    orb_q = find_periodic_orbit(m1q, guess=orb)
    pc0, pcq = paper_characteristic(m1), paper_characteristic(m1q)
    r = {"orb": orb, "orb_q": orb_q, "fl": floquet_multipliers(orb), "pc0": pc0, "pcq": pcq}
    r["pcq_dde"] = paper_characteristic(m1q, method="dde")
    r["lit0"] = max(abs(z) for z in printed.characteristic_roots(pc0.b2, pc0.b1, pc0.b0))
    r["litq"] = max(abs(z) for z in printed.characteristic_roots(pcq.b2, pcq.b1, pcq.b0))
    r["dsq"] = delayed_spectrum(orb_q, N=s.spectrum_N)
    clock.tell("1-DOF contraction measured near the orbit", 1, 4)
    r["tr0"] = near_orbit_run(m1, orb, s.measure_periods, s.measure_dv)
    r["trq"] = near_orbit_run(m1q, orb_q, s.measure_periods, s.measure_dv)
    r["meas0"] = measured_contraction(r["tr0"], orb, stride=2)
    r["measq"] = measured_contraction(r["trq"], orb_q, stride=2)
    r["lin_q"] = equivalent_linearisation(m1q)
    return r


def _gamma_values(r: dict[str, Any]) -> dict[str, float]:
    """The paper's formula's |gamma| without and with the loop, by entry key."""
    return {
        "1dof.abs_gamma.no_loop.paper_formula": r["pc0"].abs_gamma,
        "1dof.abs_gamma.loop.paper_formula": r["pcq"].abs_gamma,
    }


def _no_loop_entries(m1: Any, s: ReportSettings, r: dict[str, Any]) -> list[Entry]:
    """The 1-DOF entries without the loop: |gamma| by the paper's formula, exact, measured."""
    beta = math.pi * m1.k / m1.omega
    p0 = {"preset": "paper-1dof", "p": m1.p, "q": 0.0}
    g0 = published("1dof.abs_gamma.no_loop")
    pc0, fl = r["pc0"], r["fl"]
    note = gamma_note("1dof.abs_gamma.no_loop.paper_formula", _gamma_values(r)).text
    measured = "measured_contraction (stride-2 Prony on v- of the impacts) of a run started on "
    E = Entry
    return [
        E(
            "1dof.abs_gamma.no_loop.paper_formula",
            "|gamma| without the loop, eq. (15)-(16) corrected",
            g0,
            pc0.abs_gamma,
            "paper_characteristic: eq. (15) with b1 gamma^2 -> b2 gamma^2, (16) on the orbit "
            "(9) (= orbit (3) for p = q = 0)",
            p0,
            "",
            note,
        ),
        E(
            "1dof.gamma.no_loop.paper_formula",
            "roots of eq. (15) corrected, no loop",
            None,
            list(pc0.gamma),
            "paper_characteristic(...).gamma",
            p0,
        ),
        E(
            "1dof.abs_gamma.no_loop.floquet",
            "|gamma| without the loop, exact",
            g0,
            float(abs(fl[0])),
            "floquet_multipliers of find_periodic_orbit (Newton shooting on "
            "the exact flow; saltation monodromy)",
            p0,
        ),
        E(
            "1dof.multipliers.no_loop.floquet",
            "Floquet multipliers, 1-DOF no loop",
            None,
            list(fl),
            "floquet_multipliers",
            p0,
        ),
        E(
            "1dof.abs_gamma.no_loop.measured",
            "|gamma| without the loop, measured",
            g0,
            r["meas0"],
            f"{measured}the orbit with dv = {s.measure_dv:g} m/s, "
            f"{s.measure_periods} periods, rtol 1e-13",
            {**p0, "dv": s.measure_dv, "periods": s.measure_periods},
        ),
        E(
            "1dof.abs_gamma.no_loop.closed_form",
            "R exp(-beta c)",
            None,
            m1.R * math.exp(-beta * m1.c),
            "|gamma| of a complex pair is R exp(-2 beta h_e), h_e = c/2 without the loop",
            p0,
        ),
    ]


def _loop_entries(m1: Any, s: ReportSettings, r: dict[str, Any]) -> list[Entry]:
    """The 1-DOF entries with the loop: |gamma| four ways, and h_e against eq. (8)."""
    q1 = published("1dof.q_loop")
    m1q = m1.replace(q=q1)
    beta = math.pi * m1.k / m1.omega
    paper_q = published("1dof.abs_gamma.loop")
    p0 = {"preset": "paper-1dof", "p": m1.p, "q": 0.0}
    pq = {"preset": "paper-1dof", "p": m1.p, "q": q1}
    g0, gq = published("1dof.abs_gamma.no_loop"), paper_q
    pcq, dsq = r["pcq"], r["dsq"]
    note = gamma_note("1dof.abs_gamma.loop.paper_formula", _gamma_values(r)).text
    lit = "roots of b1 g^2 + b1 g + b0"
    dsp = {**pq, "N": s.spectrum_N}
    E = Entry
    return [
        E(
            "1dof.abs_gamma.loop.paper_formula",
            "|gamma| with the loop, eq. (15)-(16) corrected on the orbit (9) of eq. (8)",
            gq,
            pcq.abs_gamma,
            "paper_characteristic (h_e, alpha_e of eq. 8)",
            pq,
            "",
            note,
        ),
        E(
            "1dof.abs_gamma.loop.paper_formula_dde",
            "|gamma| with the loop, eq. (15) with the exact DDE root for h_e, alpha_e",
            gq,
            r["pcq_dde"].abs_gamma,
            "paper_characteristic(method='dde')",
            pq,
        ),
        E(
            "1dof.abs_gamma.no_loop.printed_eq15",
            "|gamma| from eq. (15) read literally (b1 gamma^2 + b1 gamma + b0)",
            g0,
            r["lit0"],
            lit,
            p0,
        ),
        E(
            "1dof.abs_gamma.loop.printed_eq15",
            "|gamma| with the loop from eq. (15) read literally",
            gq,
            r["litq"],
            lit,
            pq,
        ),
        E(
            "1dof.abs_gamma.loop.delayed_spectrum",
            "|gamma| with the loop, exact (rate)",
            gq,
            dsq.rate,
            f"delayed_spectrum(N={s.spectrum_N}).rate: asymptotic contraction per "
            "period of the piecewise-linear delayed monodromy",
            dsp,
        ),
        E(
            "1dof.abs_gamma.loop.radius_A",
            "spectral radius of piece A (impact first)",
            None,
            dsq.radius["A"],
            "delayed_spectrum .radius['A']",
            dsp,
        ),
        E(
            "1dof.abs_gamma.loop.radius_B",
            "spectral radius of piece B (delayed jump first)",
            None,
            dsq.radius["B"],
            "delayed_spectrum .radius['B']",
            dsp,
        ),
        E(
            "1dof.abs_gamma.loop.measured",
            "|gamma| with the loop, measured",
            gq,
            r["measq"],
            "measured_contraction as without the loop",
            {**pq, "dv": s.measure_dv, "periods": s.measure_periods},
        ),
        E(
            "1dof.h_e.loop.eq8",
            "h_e of eq. (8) with the loop",
            None,
            r["lin_q"].h_e,
            "equivalent_linearisation (eq. 8)",
            pq,
        ),
        E(
            "1dof.h_e.needed_for_paper",
            f"h_e that the paper's |gamma| = {paper_q:g} would need",
            None,
            math.log(m1.R / paper_q) / (2 * beta),
            "ln(R / |gamma|_paper) / (2 beta), from |gamma| = R exp(-2 beta h_e)",
            pq,
        ),
        E(
            "1dof.h_e.max_with_loop",
            "largest h_e eq. (8) allows with p = 0, any T",
            None,
            m1.c / 2 + abs(m1q.Q),
            "c/2 + |Q| (|Q (1 - cos alpha T)| / 2 <= |Q|)",
            pq,
        ),
    ]


def _two_dof(m2: Any, s: ReportSettings) -> tuple[list[Entry], Any]:
    """Return the 2-DOF entries and the orbit without the loop."""
    from ..analysis import delayed_spectrum, find_periodic_orbit, floquet_multipliers

    q2 = published("2dof.q_loop")
    orb2 = find_periodic_orbit(m2)
    orb2q = find_periodic_orbit(m2.replace(q=q2), guess=orb2)
    fl2 = floquet_multipliers(orb2)
    ds2 = delayed_spectrum(orb2q, N=s.spectrum_N)
    p20 = {"preset": "paper-2dof", "q": 0.0}
    p2q = {"preset": "paper-2dof", "q": q2, "N": s.spectrum_N}
    E = Entry
    entries = [
        E(
            "2dof.multipliers.no_loop.floquet",
            "Floquet multipliers, 2-DOF no loop",
            None,
            list(fl2),
            "floquet_multipliers of find_periodic_orbit",
            p20,
        ),
        E(
            "2dof.abs_gamma.no_loop.floquet",
            "largest |multiplier|, 2-DOF no loop",
            None,
            float(abs(fl2[0])),
            "max |floquet_multipliers|",
            p20,
        ),
        E(
            "2dof.abs_gamma.loop.delayed_spectrum",
            "contraction per period, 2-DOF with loop",
            None,
            ds2.rate,
            "delayed_spectrum(...).rate",
            p2q,
        ),
        E(
            "2dof.abs_gamma.loop.radius_A",
            "spectral radius of piece A, 2-DOF with loop",
            None,
            ds2.radius["A"],
            "delayed_spectrum .radius['A']",
            p2q,
        ),
        E(
            "2dof.abs_gamma.loop.radius_B",
            "spectral radius of piece B, 2-DOF with loop",
            None,
            ds2.radius["B"],
            "delayed_spectrum .radius['B']",
            p2q,
        ),
        E(
            "2dof.multipliers.loop.A",
            "dominant multipliers of piece A, 2-DOF with loop",
            None,
            list(ds2.multipliers["A"][:4]),
            "delayed_spectrum .multipliers['A']",
            p2q,
        ),
        E(
            "2dof.multipliers.loop.B",
            "dominant multipliers of piece B, 2-DOF with loop",
            None,
            list(ds2.multipliers["B"][:4]),
            "delayed_spectrum .multipliers['B']",
            p2q,
        ),
        E(
            "2dof.orbit.v_minus",
            "v- of the 2-DOF periodic orbit (mass 2)",
            None,
            float(orb2.v_minus[0]),
            "find_periodic_orbit",
            p20,
            "m/s",
        ),
    ]
    return entries, orb2


def compute(models: dict[str, Any], s: ReportSettings, clock: Clock) -> Section:
    """Return section 4: |gamma| of the 1-DOF system four ways, and the 2-DOF multipliers.

    ``runs`` holds the near-orbit runs (``measure.no_loop``, ``measure.loop``); ``data`` the
    orbits (``orbit_1dof``, ``orbit_1dof_loop``, ``orbit_2dof``) and the paper's
    characteristic equations (``pc0``, ``pcq``) for section 5.
    """
    r = _one_dof(models, s, clock)
    entries = _no_loop_entries(models["1dof"], s, r) + _loop_entries(models["1dof"], s, r)
    clock.tell("2-DOF orbit and multipliers", 2, 4)
    entries2, orb2 = _two_dof(models["2dof"], s)
    clock.tell("done", 4, 4)
    data = {
        "orbit_1dof": r["orb"],
        "orbit_1dof_loop": r["orb_q"],
        "orbit_2dof": orb2,
        "pc0": r["pc0"],
        "pcq": r["pcq"],
    }
    return Section(
        entries=tuple(entries + entries2),
        runs={"measure.no_loop": r["tr0"], "measure.loop": r["trq"]},
        data=data,
    )
