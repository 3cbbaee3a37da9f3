"""Section 4 of the document: settling times and stability, and the note on |gamma|."""

from __future__ import annotations

from ..base import Reproduction, published
from ..verdicts import SETTLING_KEYS, Verdict
from .text import Block, fmt, pairs

__all__ = ["blocks"]


def _settling_note(rep: Reproduction, verdicts: dict[str, Verdict], key: str) -> str:
    """The verdict on a settling time, why the run stopped early, and why it misses."""
    note = verdicts[key].text
    run = rep.entry(f"{key.split('.')[0]}.run.{key.split('.')[2]}.t_end").note
    if run:
        note += f"; {run}"
    miss = verdicts.get(f"{key}.start_not_the_cause")
    if miss is not None:
        note += f": {miss.text}"
    return note


def _table(rep: Reproduction, verdicts: dict[str, Verdict]) -> Block:
    v = rep.value
    rows = []
    for k, _, _, label in SETTLING_KEYS:
        rows.append(
            [
                f"settling time, {label} [s]",
                fmt(published(k), 4),
                "—",
                fmt(v(k), 4) + " (simulation)",
                "—",
                _settling_note(rep, verdicts, k),
            ]
        )
    rows.append(
        [
            "|gamma|, 1-DOF, p = q = 0",
            fmt(published("1dof.abs_gamma.no_loop")),
            fmt(v("1dof.abs_gamma.no_loop.paper_formula"), 6) + " (eq. 15 corrected)",
            fmt(v("1dof.abs_gamma.no_loop.floquet"), 6)
            + " (Floquet: "
            + pairs(v("1dof.multipliers.no_loop.floquet"))
            + ")",
            fmt(v("1dof.abs_gamma.no_loop.measured"), 6),
            f"{verdicts['1dof.abs_gamma.no_loop.row'].text}; = R e^(-beta c) = "
            f"{fmt(v('1dof.abs_gamma.no_loop.closed_form'), 6)}; eq. (15) read literally gives "
            f"{fmt(v('1dof.abs_gamma.no_loop.printed_eq15'), 4)}",
        ]
    )
    rows.append(
        [
            f"|gamma|, 1-DOF, p = 0, q = {rep.runs['fig3.loop'].model.q:g}",
            fmt(published("1dof.abs_gamma.loop")),
            fmt(v("1dof.abs_gamma.loop.paper_formula"), 6) + " (eq. 15 corrected, h_e of eq. 8)",
            fmt(v("1dof.abs_gamma.loop.delayed_spectrum"), 6) + " (delayed spectrum rate; pieces A "
            f"{fmt(v('1dof.abs_gamma.loop.radius_A'), 5)}, B "
            f"{fmt(v('1dof.abs_gamma.loop.radius_B'), 5)})",
            fmt(v("1dof.abs_gamma.loop.measured"), 6),
            verdicts["1dof.abs_gamma.loop.row"].text,
        ]
    )
    header = [
        "quantity",
        "paper",
        "paper's formula (ours)",
        "exact / simulated (ours)",
        "measured (ours)",
        "note",
    ]
    return ("table", header, rows)


def _methods(rep: Reproduction) -> str:
    s = rep.settings
    return (
        "Methods. *Paper's formula*: `analysis.paper_characteristic`, eqs. (15)-(16) "
        "with the b1 -> b2 typo corrected, evaluated on the orbit (9) of the "
        "equivalent linear system (8). *Exact* without the loop: the Floquet "
        "multipliers of the periodic orbit found by Newton shooting on the exact "
        "flow (`find_periodic_orbit`, `floquet_multipliers`). *Exact* with the loop: "
        "the asymptotic contraction per period of the linearised delayed hybrid "
        f"system (`delayed_spectrum`, Chebyshev degree {s.spectrum_N}); its map is "
        "piecewise linear (piece A: the impact comes before the delayed velocity "
        "jump, B: after). *Measured*: `measured_contraction`, a stride-2 Prony fit "
        "to the v- of the impacts of a run started on the orbit with a velocity kick "
        f"of {fmt(s.measure_dv)} m/s ({s.measure_periods} periods, rtol 1e-13)."
    )


def _why_note(rep: Reproduction, verdicts: dict[str, Verdict]) -> str:
    """The note on the paper's |gamma| with the loop, each claim as its verdict says."""
    v = rep.value
    gq = published("1dof.abs_gamma.loop")

    def holds(name: str) -> bool:
        return verdicts[f"1dof.abs_gamma.loop.{name}"].holds

    if holds("unreachable"):
        text = f"**Why {fmt(gq)} cannot come from the paper's own formula.** "
    else:
        text = f"**Whether {fmt(gq)} can come from the paper's own formula.** "
    text += (
        "The coefficients (16) satisfy b2 = -lambda v-/omega and b0 = R lambda "
        "e^(-4 beta h_e) v+/omega, so gamma1 gamma2 = R^2 e^(-4 beta h_e) and a complex pair "
        "has |gamma| = R e^(-2 beta h_e): the loop enters eq. (15) only through h_e (and "
        f"alpha_e). |gamma| = {fmt(gq)} would need h_e = "
        f"{fmt(v('1dof.h_e.needed_for_paper'), 4)}"
    )
    eq8 = fmt(v("1dof.h_e.loop.eq8"), 6)
    h_max = fmt(v("1dof.h_e.max_with_loop"), 4)
    if holds("unreachable"):
        text += (
            f", but eq. (8) with p = 0 gives h_e = {eq8}, and no delay T can push it past "
            f"c/2 + |Q| = {h_max}"
        )
    else:
        text += f"; eq. (8) with p = 0 gives h_e = {eq8}, and a delay T allows up to {h_max}"
    text += (
        ". With the exact DDE root instead of eq. (8) the formula gives "
        f"{fmt(v('1dof.abs_gamma.loop.paper_formula_dde'), 6)}; eq. (15) read "
        f"literally gives {fmt(v('1dof.abs_gamma.loop.printed_eq15'), 4)} (and "
        f"{fmt(v('1dof.abs_gamma.no_loop.printed_eq15'), 4)} without the loop, "
        + (
            "so the typo does not explain the pair either)."
            if holds("typo_not_the_cause")
            else "so the typo would explain the pair)."
        )
    )
    rate = fmt(v("1dof.abs_gamma.loop.delayed_spectrum"), 4)
    rate0 = fmt(v("1dof.abs_gamma.no_loop.floquet"), 4)
    if not holds("loop_helps"):
        return text + (
            f" The loop does not speed up the convergence: the exact rate is {rate} against "
            f"{rate0} without it."
        )
    text += (
        f" The loop does speed up the convergence: the exact rate is {rate} against {rate0} "
        "without it, "
        + (
            "confirmed by the simulation"
            if holds("measured_helps")
            else "which the simulation does not confirm"
        )
        + (
            f", but by less than the paper's {fmt(gq)}"
            if holds("less_than_paper")
            else f", by at least as much as the paper's {fmt(gq)}"
        )
    )
    if holds("more_than_eq8"):
        text += (
            " and by more than eq. (8) predicts (the equivalent linearisation averages over "
            "a slowly varying oscillation; an impact perturbation changes sign every "
            "period)."
        )
    else:
        text += " and by no more than eq. (8) predicts."
    return text


def _two_dof_table(rep: Reproduction) -> Block:
    v = rep.value
    q = rep.runs["fig8.loop"].model.q
    rows = [
        [
            "p = q = 0",
            pairs(v("2dof.multipliers.no_loop.floquet")),
            fmt(v("2dof.abs_gamma.no_loop.floquet"), 6),
            "Floquet multipliers (exact)",
        ],
    ]
    for piece in ("A", "B"):
        rows.append(
            [
                f"p = 0, q = {q:g}, piece {piece}",
                pairs(v(f"2dof.multipliers.loop.{piece}")),
                fmt(v(f"2dof.abs_gamma.loop.radius_{piece}"), 6),
                "delayed spectrum, dominant multipliers",
            ]
        )
    rows.append(
        [
            f"p = 0, q = {q:g}, piecewise map",
            "—",
            fmt(v("2dof.abs_gamma.loop.delayed_spectrum"), 6),
            "asymptotic contraction per period (rate)",
        ]
    )
    return ("table", ["case", "multipliers", "max modulus / rate", "method"], rows)


def blocks(rep: Reproduction, verdicts: dict[str, Verdict]) -> list[Block]:
    """Return section 4: the table, its methods, the note on |gamma| and the 2-DOF table."""
    return [
        ("h2", "4. Settling times and stability"),
        _table(rep, verdicts),
        ("p", _methods(rep)),
        ("p", _why_note(rep, verdicts)),
        ("h3", "2-DOF multipliers (the paper gives none)"),
        _two_dof_table(rep),
    ]
