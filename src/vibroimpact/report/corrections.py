"""Section 5: the paper's formulas as printed against the corrected ones, with check values."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .base import Correction, Entry, Section, published
from .verdicts import CORRECTION_CHECKS, correction_verdict

__all__ = ["compute"]


def _eq3_to_6(m1: Any, o: Any, orbit_1dof: Any) -> list[Entry]:
    """Eqs. (3)-(6): F1 printed and corrected, D, the boundary conditions, L, M and v-.

    ``o`` is the closed-form orbit, ``orbit_1dof`` the one found by Newton shooting.
    """
    from ..analysis import LinearFlow, OscillatorCoefficients
    from ..paper import printed

    p0 = {"preset": "paper-1dof", "q": 0.0}
    co = OscillatorCoefficients.from_model(m1)
    z = abs(complex(co.alpha**2 - co.omega**2, co.c * co.omega))
    Fp = printed.F1(co)
    # the printed F1 in the (correct) eqs. (5)-(6): the resulting "orbit" misses the stop
    Lp, Mp = printed.LM(co, m1.k, Fp)
    vp = printed.v_minus(co.s, Fp, Lp, Mp)[0]
    theta_p = math.atan2(Lp * vp, co.s / Fp - Mp * vp)
    t0 = (theta_p + math.atan2(co.c * co.omega, co.alpha**2 - co.omega**2)) / co.omega
    y1 = LinearFlow(m1.system()).propagate(t0, np.array([co.s, -co.R * vp]), t0 + o.period)
    miss = math.hypot(y1[0] - co.s, (y1[1] - vp) / co.omega)
    beta = o.period / 2
    phi = 2 * beta * o.lambda1
    D_printed_c = o.C * (math.exp(beta * co.c) - math.cos(phi)) / math.sin(phi)
    bc = max(
        abs(o.x(0.0) - co.s),
        abs(o.x(o.period, left=True) - co.s),
        abs(o.v(0.0) - o.v_plus),
        abs(o.v(o.period, left=True) - o.v_minus),
    )
    L, M = printed.LM(co, m1.k, o.F1)
    v_printed = printed.v_minus(co.s, o.F1, L, M)[0]
    v_shoot = float(orbit_1dof.v_minus[0])
    E = Entry
    return [
        E(
            "correction.eq3.F1.printed",
            "F1 as printed in eq. (3)",
            None,
            Fp,
            "P0 / sqrt((alpha^2 - omega^2) + c^2 omega^2)",
            p0,
            "m",
        ),
        E(
            "correction.eq3.F1.corrected",
            "F1 corrected",
            None,
            o.F1,
            "P0 / sqrt((alpha^2 - omega^2)^2 + c^2 omega^2)",
            p0,
            "m",
        ),
        E(
            "correction.eq3.F1.residual",
            "|F1 |alpha^2 - omega^2 + i c omega| / P0 - 1|, corrected",
            None,
            abs(o.F1 * z / co.P0 - 1.0),
            "forced-response identity",
            p0,
        ),
        E(
            "correction.eq3.F1.printed_ratio",
            "printed F1 |alpha^2 - omega^2 + i c omega| / P0",
            None,
            Fp * z / co.P0,
            "forced-response identity (1 for the true amplitude)",
            p0,
        ),
        E(
            "correction.eq3.F1.printed_orbit_miss",
            "miss of the stop after one period, orbit built with the printed F1",
            None,
            miss,
            "exact flow (LinearFlow) from (s, -R v-) over one period; hypot(x - s, (v - v-)/omega)",
            p0,
            "m",
        ),
        E(
            "correction.eq5.D.difference",
            "D (code) - C (e^{beta c} - cos phi) / sin phi",
            None,
            o.D - D_printed_c,
            "closed-form orbit (3)-(6)",
            p0,
        ),
        E("correction.eq5.D.value", "D of the orbit", None, o.D, "closed-form orbit", p0),
        E(
            "correction.eq4.residual",
            "max residual of the boundary conditions (4)",
            None,
            bc,
            "closed-form orbit evaluated at t = 0 and t = 2 beta",
            p0,
        ),
        E("correction.eq6.L", "L of eq. (6)", None, L, "as printed, with the corrected F1", p0),
        E("correction.eq6.M", "M of eq. (6)", None, M, "as printed, with the corrected F1", p0),
        E(
            "correction.eq5.v_minus.printed",
            "v- from eq. (5) as printed (corrected F1)",
            None,
            v_printed,
            "the '+' root of eq. (5)",
            p0,
            "m/s",
        ),
        E(
            "correction.eq5.v_minus.shooting",
            "v- from Newton shooting on the exact flow",
            None,
            v_shoot,
            "find_periodic_orbit (independent of eqs. 3-6)",
            p0,
            "m/s",
        ),
        E(
            "correction.eq5.v_minus.rel_diff",
            "relative difference of the two v-",
            None,
            abs(v_printed - v_shoot) / abs(v_shoot),
            "|printed - shooting| / |shooting|",
            p0,
        ),
    ]


def _eq8_9(m1: Any) -> list[Entry]:
    """Eqs. (8)-(9): the equivalent linearisation against the exact DDE root, and F."""
    from ..analysis import dde_root_near_resonance, equivalent_linearisation

    q1 = published("1dof.q_loop")
    m1q = m1.replace(q=q1)
    p0 = {"preset": "paper-1dof", "q": 0.0}
    pq = {"preset": "paper-1dof", "q": q1}
    lin = equivalent_linearisation(m1q)
    root = dde_root_near_resonance(m1q)
    F9p = m1.P0 / math.sqrt((lin.alpha_e**2 - m1.omega**2) + 4 * lin.h_e**2 * m1.omega**2)
    E = Entry
    return [
        E(
            "correction.eq8.h_e",
            "h_e of eq. (8), q = paper's",
            None,
            lin.h_e,
            "equivalent_linearisation",
            pq,
        ),
        E(
            "correction.eq8.alpha_e",
            "alpha_e of eq. (8), q = paper's",
            None,
            lin.alpha_e,
            "equivalent_linearisation",
            pq,
            "rad/s",
        ),
        E(
            "correction.eq8.h_exact",
            "-Re of the exact DDE root near i alpha",
            None,
            -root.real,
            "dde_root_near_resonance",
            pq,
        ),
        E(
            "correction.eq8.alpha_exact",
            "|exact DDE root|",
            None,
            abs(root),
            "dde_root_near_resonance",
            pq,
            "rad/s",
        ),
        E("correction.eq8.half_c", "c / 2 (no loop)", None, m1.c / 2, "model.c / 2", p0),
        E(
            "correction.eq9.F.printed",
            "F of eq. (9) as printed, q = paper's",
            None,
            F9p,
            "P0 / sqrt((alpha_e^2 - omega^2) + 4 h_e^2 omega^2)",
            pq,
            "m",
        ),
        E(
            "correction.eq9.F.corrected",
            "F of eq. (9) corrected",
            None,
            lin.F,
            "P0 / sqrt((alpha_e^2 - omega^2)^2 + 4 h_e^2 omega^2)",
            pq,
            "m",
        ),
    ]


def _eq15_16(m1: Any, beta: float, pc0: Any) -> list[Entry]:
    """Eqs. (15)-(16): the characteristic equation's roots and the identities of (16).

    ``beta`` is half the closed-form orbit's period.
    """
    from ..analysis import impact_map_multipliers_closed_form
    from ..paper import printed

    p0 = {"preset": "paper-1dof", "q": 0.0}
    exact = impact_map_multipliers_closed_form(m1)
    g_sorted = sorted(pc0.gamma, key=lambda g: (g.real, g.imag))
    e_sorted = sorted(exact.multipliers, key=lambda g: (g.real, g.imag))
    root_diff = max(abs(a - b) for a, b in zip(g_sorted, e_sorted, strict=True))
    prod = pc0.gamma[0] * pc0.gamma[1]
    prod_id = m1.R**2 * math.exp(-4 * beta * m1.c / 2)
    ob = pc0.orbit
    decay = math.exp(-4 * beta * ob.coefficients.c / 2)
    b2_id = -ob.lambda1 * ob.v_minus / ob.coefficients.omega
    b0_id = m1.R * ob.lambda1 * decay * ob.v_plus / ob.coefficients.omega
    lit = max(abs(g) for g in printed.characteristic_roots(pc0.b2, pc0.b1, pc0.b0))
    E = Entry
    return [
        E(
            "correction.eq15.corrected",
            "|gamma| from b2 g^2 + b1 g + b0 = 0",
            None,
            pc0.abs_gamma,
            "paper_characteristic",
            p0,
        ),
        E(
            "correction.eq15.printed",
            "|gamma| from b1 g^2 + b1 g + b0 = 0 (as printed)",
            None,
            lit,
            "roots of the printed equation",
            p0,
        ),
        E(
            "correction.eq15.vs_impact_map",
            "max |root - eigenvalue of the exact impact map|",
            None,
            root_diff,
            "impact_map_multipliers_closed_form",
            p0,
        ),
        E(
            "correction.eq16.product_identity",
            "|g1 g2 - R^2 exp(-4 beta h_e)|",
            None,
            abs(prod - prod_id),
            "roots of eq. (15) corrected",
            p0,
        ),
        E(
            "correction.eq16.b2_identity",
            "|b2 + lambda v- / omega| / |b2|",
            None,
            abs(pc0.b2 - b2_id) / abs(pc0.b2),
            "coefficients (16) as printed",
            p0,
        ),
        E(
            "correction.eq16.b0_identity",
            "|b0 - R lambda exp(-4 beta h) v+ / omega| / |b0|",
            None,
            abs(pc0.b0 - b0_id) / abs(pc0.b0),
            "coefficients (16) as printed",
            p0,
        ),
    ]


#: (key, equation, printed, corrected) of each correction; the verdict is derived.
_FORMULAS: tuple[tuple[str, str, str, str], ...] = (
    (
        "eq3",
        "(3) forced amplitude F1",
        "F1 = P0 / sqrt((alpha^2 - omega^2) + c^2 omega^2)",
        "F1 = P0 / sqrt((alpha^2 - omega^2)^2 + c^2 omega^2)",
    ),
    (
        "eq5",
        "(5) coefficient D",
        "D = C (exp(beta x) - cos 2 beta lambda1) / sin 2 beta lambda1",
        "D = C (exp(beta c) - cos 2 beta lambda1) / sin 2 beta lambda1 "
        "(evaluated as (1+R)(exp(beta c) - cos phi) v- / (lambda1 Delta), "
        "finite at sin phi = 0)",
    ),
    (
        "eq56",
        "(5)-(6) L, M and v-",
        "sin theta = L v-, cos theta = s/F1 - M v-, v- = [(s/F1) M +- sqrt(L^2 (1 - s^2/F1^2)"
        " + M^2)] / (L^2 + M^2)",
        "unchanged",
    ),
    (
        "eq8",
        "(7)-(8) equivalent linearisation",
        "h_e = -(1/2)[S/alpha sin aT - c + Q(1 - cos aT)], "
        "alpha_e = alpha + (1/2)[S/alpha (cos aT - 1) + Q sin aT]",
        "unchanged as a first-order formula; the exact root of l^2 + c l + alpha^2 = "
        "(S + Q l)(1 - e^{-lT}) near i alpha gives h = -Re l",
    ),
    (
        "eq9",
        "(9) forced amplitude F",
        "F = P0 / sqrt((alpha_e^2 - omega^2) + 4 h_e^2 omega^2)",
        "F = P0 / sqrt((alpha_e^2 - omega^2)^2 + 4 h_e^2 omega^2)",
    ),
    (
        "eq15",
        "(15) characteristic equation",
        "b1 gamma^2 + b1 gamma + b0 = 0",
        "b2 gamma^2 + b1 gamma + b0 = 0",
    ),
    (
        "eq16",
        "(16) coefficients b2, b1, b0",
        "b2, b1, b0 of (16), e.g. b0 = R lambda e^{-4 beta h_e} [(lambda D - h_e C)/omega - "
        "F sin theta]",
        "unchanged",
    ),
)


def compute(models: dict[str, Any], stability: Any) -> Section:
    """Return section 5: the check values of each correction and the corrections.

    ``stability`` is the :class:`~vibroimpact.report.base.Section` of section 4 (its
    1-DOF orbit and characteristic equation). ``data['corrections']`` is the tuple of
    :class:`Correction`, each verdict derived from its check values.
    """
    from ..analysis import periodic_orbit_closed_form

    m1 = models["1dof"]
    o = periodic_orbit_closed_form(m1)[0]
    entries = (
        _eq3_to_6(m1, o, stability.data["orbit_1dof"])
        + _eq8_9(m1)
        + _eq15_16(m1, o.period / 2, stability.data["pc0"])
    )
    # the stop's position (an entry of section 1) scales the residual of (4)
    values = {e.key: e.ours for e in entries} | {"1dof.parameter.s": m1.s}
    corrections = tuple(
        Correction(
            key,
            equation,
            correction_verdict(key, values).text,
            printed_form,
            corrected,
            CORRECTION_CHECKS[key],
        )
        for key, equation, printed_form, corrected in _FORMULAS
    )
    return Section(entries=tuple(entries), data={"corrections": corrections})
