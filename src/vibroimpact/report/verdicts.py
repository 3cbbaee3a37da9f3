"""The report's judgements, each derived from the computed numbers by one stated rule.

Every verdict the report prints ("reproduces", "does not reproduce", the explanation of a
settling time that does not reproduce, the claims about the loop's |gamma|, the verdict on
each printed formula) is a :class:`Verdict` built here from the entries' values; the
renderers print :attr:`Verdict.text` (or :attr:`Verdict.short`) and never a fixed judgement.
:func:`judge` returns all of them for a list of entries, and ``results.json`` carries them.

Tolerances (the only ones the verdicts use):

* :data:`PLOT_READING` = 0.5 s for settling times: the paper's times are read off its plots
  and printed to 0.1-0.5 s;
* :data:`GAMMA_DIGITS` = 1e-3 for |gamma|: the paper prints three decimals;
* :data:`IDENTITY` = 1e-9 (relative) for the identities that check a formula: both sides are
  closed forms evaluated in double precision (observed <= 1e-14), while a wrong formula
  misses by 1e-3 or more.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "PLOT_READING",
    "GAMMA_DIGITS",
    "IDENTITY",
    "SETTLING_KEYS",
    "GAMMA_KEYS",
    "CORRECTION_CHECKS",
    "Verdict",
    "sci",
    "within",
    "settling_verdict",
    "gamma_verdict",
    "gamma_note",
    "settling_miss",
    "start_summary",
    "gamma_row",
    "loop_claims",
    "correction_verdict",
    "start_labels",
    "supervisor_claims",
    "judge",
]

#: [s] A settling time reproduces when it is within this of the paper's.
PLOT_READING: float = 0.5
#: A |gamma| reproduces when it is within this of the paper's (printed to 3 decimals).
GAMMA_DIGITS: float = 1e-3
#: Relative tolerance of the identities that check the corrected formulas.
IDENTITY: float = 1e-9

#: The settling times the paper publishes: (entry key, case, DOF index, column label).
SETTLING_KEYS: tuple[tuple[str, str, int, str], ...] = (
    ("1dof.settling_time.no_loop", "1dof.no_loop", 0, "1-DOF, no loop"),
    ("1dof.settling_time.loop", "1dof.loop", 0, "1-DOF, loop"),
    ("2dof.settling_time.no_loop.m1", "2dof.no_loop", 0, "m1, no loop"),
    ("2dof.settling_time.no_loop.m2", "2dof.no_loop", 1, "m2, no loop"),
    ("2dof.settling_time.loop.m1", "2dof.loop", 0, "m1, loop"),
    ("2dof.settling_time.loop.m2", "2dof.loop", 1, "m2, loop"),
)
#: The |gamma| entries judged against the paper: entry key -> published key.
GAMMA_KEYS: dict[str, str] = {
    "1dof.abs_gamma.no_loop.paper_formula": "1dof.abs_gamma.no_loop",
    "1dof.abs_gamma.no_loop.floquet": "1dof.abs_gamma.no_loop",
    "1dof.abs_gamma.loop.paper_formula": "1dof.abs_gamma.loop",
    "1dof.abs_gamma.loop.delayed_spectrum": "1dof.abs_gamma.loop",
}


@dataclass(frozen=True)
class Verdict:
    """One judgement of the report and the numbers it was derived from.

    Attributes
    ----------
    key : str
        What is judged: an entry key for a comparison with the paper, else a claim's name.
    holds : bool
        Whether the judgement is positive ("reproduces", "the claim holds").
    text : str
        The judgement as the report prints it (Markdown).
    short : str
        A short form for tables.
    rule : str
        The rule, with its tolerance.
    values : dict
        The numbers the rule was applied to.
    """

    key: str
    holds: bool
    text: str
    short: str
    rule: str
    values: dict[str, Any] = field(default_factory=dict)


def sci(x: float) -> str:
    """Return a tolerance as the report writes it.

    Examples
    --------
    >>> sci(GAMMA_DIGITS), sci(IDENTITY), sci(PLOT_READING)
    ('1e-3', '1e-9', '0.5')
    """
    if x >= 0.01:
        return f"{x:g}"
    mant, exp = f"{x:.0e}".split("e")
    return f"{mant}e{int(exp)}"


def within(paper: float | None, ours: float | None, tol: float) -> bool:
    """Return whether ``|ours - paper| <= tol`` (False when either is None).

    Examples
    --------
    >>> within(42.5, 42.38, PLOT_READING), within(68.5, 62.67, PLOT_READING)
    (True, False)
    """
    if paper is None or ours is None:
        return False
    return abs(float(ours) - float(paper)) <= tol


def _pub(key: str) -> float:
    from ..paper import PUBLISHED

    return PUBLISHED[key]["value"]


def settling_verdict(key: str, paper: float, ours: float | None) -> Verdict:
    """Return the verdict on the settling time ``key``: within :data:`PLOT_READING`.

    Examples
    --------
    >>> settling_verdict("x", 42.5, 42.38).text
    'reproduces (|ours - paper| = 0.12 s <= 0.5 s)'
    >>> settling_verdict("x", 68.5, 62.67).short
    'does **not** reproduce'
    """
    rule = f"|ours - paper| <= {PLOT_READING} s"
    values = {"paper": paper, "ours": ours, "tolerance": PLOT_READING}
    if ours is None:
        return Verdict(key, False, "not settled", "not settled", rule, values)
    diff = abs(ours - paper)
    if within(paper, ours, PLOT_READING):
        text = f"reproduces (|ours - paper| = {diff:.2f} s <= {PLOT_READING} s)"
        return Verdict(key, True, text, "reproduces", rule, values)
    text = f"does NOT reproduce (|ours - paper| = {diff:.2f} s > {PLOT_READING} s)"
    return Verdict(key, False, text, "does **not** reproduce", rule, values)


def _printed_as(paper: float, ours: float) -> str:
    """How the paper's 3 decimals relate to ``ours``: 'truncated', 'rounded' or ''."""
    if math.isclose(round(ours, 3), paper, abs_tol=1e-12):
        return "rounded"
    if math.isclose(math.floor(ours * 1000) / 1000, paper, abs_tol=1e-12):
        return "truncated"
    return ""


def gamma_verdict(key: str, paper: float, ours: float | None, explained: str = "") -> Verdict:
    """Return the verdict on the |gamma| entry ``key``: within :data:`GAMMA_DIGITS`.

    ``explained`` is appended to a negative verdict (where the report explains it).

    Examples
    --------
    >>> gamma_verdict("g", 0.635, 0.63558).text
    'reproduces: the paper prints it truncated to 3 digits'
    >>> gamma_verdict("g", 0.574, 0.6356, ": see below").text
    'does NOT reproduce: see below'
    """
    rule = f"|ours - paper| <= {sci(GAMMA_DIGITS)}"
    values = {"paper": paper, "ours": ours, "tolerance": GAMMA_DIGITS}
    if within(paper, ours, GAMMA_DIGITS):
        how = _printed_as(paper, float(ours))
        if how:
            text = f"reproduces: the paper prints it {how} to 3 digits"
        else:
            text = f"reproduces (|ours - paper| = {abs(ours - paper):.2g} <= {sci(GAMMA_DIGITS)})"
        return Verdict(key, True, text, "reproduces", rule, values)
    return Verdict(
        key, False, "does NOT reproduce" + explained, "does **not** reproduce", rule, values
    )


def gamma_note(key: str, v: Mapping[str, Any]) -> Verdict:
    """Return :func:`gamma_verdict` for the |gamma| entry ``key`` of :data:`GAMMA_KEYS`.

    A negative verdict on a value with the loop points to the report's note on it.
    """
    explained = ": see the note below the table" if ".loop." in key else ""
    return gamma_verdict(key, _pub(GAMMA_KEYS[key]), v[key], explained)


def start_labels(entries: Iterable[Any]) -> list[tuple[str, str]]:
    """Return the (key, label) of the start states of section 1, from its entries."""
    out = []
    for e in entries:
        if e.key.startswith("start.") and e.key.endswith(".n_reproduced"):
            out.append((e.key.split(".")[1], e.label.split("start: ", 1)[1]))
    return out


def _start_value(v: Mapping[str, Any], start: str, case: str, i: int) -> float | None:
    mass = "" if case.startswith("1dof") else f".m{i + 1}"
    return v[f"start.{start}.{case}{mass}"]


def settling_miss(
    key: str, v: Mapping[str, Any], starts: Sequence[tuple[str, str]]
) -> Verdict | None:
    """Return why the settling time ``key`` does not reproduce (None if it does).

    The claim: every other time of the same system reproduces from the same start and no
    start tried in section 1 reproduces this one, so the start is not the cause.
    """
    row = next(r for r in SETTLING_KEYS if r[0] == key)
    if within(_pub(key), v[key], PLOT_READING):
        return None
    sysname = key.split(".")[0]
    others = [r[0] for r in SETTLING_KEYS if r[0].startswith(sysname + ".") and r[0] != key]
    n_ok = sum(within(_pub(k), v[k], PLOT_READING) for k in others)
    fixes = [
        label
        for s, label in starts
        if within(_pub(key), _start_value(v, s, row[1], row[2]), PLOT_READING)
    ]
    name = "1-DOF" if sysname == "1dof" else "2-DOF"
    if n_ok == len(others):
        text = f"every other {name} time reproduces from the same start"
    else:
        text = f"{n_ok} of the other {len(others)} {name} times reproduce from the same start"
    if fixes:
        text += f", and the start {', '.join(fixes)} gives it, so the start may be the cause"
    else:
        text += ", and no start tried in section 1 gives it"
        if n_ok == len(others):
            where = _where(key)
            text += (
                f", so the start is not the cause; the paper's value may be a misreading of "
                f"its {where}"
            )
    holds = n_ok == len(others) and not fixes
    rule = (
        f"the other {name} times within {PLOT_READING} s of the paper's, and no start of "
        f"section 1 within {PLOT_READING} s of this one"
    )
    values = {"others_reproduced": n_ok, "others": len(others), "starts_reproducing": fixes}
    return Verdict(f"{key}.start_not_the_cause", holds, text, text, rule, values)


def _where(key: str) -> str:
    from ..paper import PUBLISHED

    where = PUBLISHED[key]["where"]
    return where.split(", ")[-1]


def start_summary(v: Mapping[str, Any], starts: Sequence[tuple[str, str]]) -> Verdict:
    """Return the summary of the start-state study of section 1 (which start matches best)."""
    ok = {
        s: [
            within(_pub(k), _start_value(v, s, case, i), PLOT_READING)
            for k, case, i, _ in SETTLING_KEYS
        ]
        for s, _ in starts
    }
    labels = dict(starts)
    best = max((s for s, _ in starts), key=lambda s: sum(ok[s]))
    n_best = sum(ok[best])
    text = (
        f"The start **{labels[best]}** reproduces {n_best} of the {len(SETTLING_KEYS)} "
        "published settling times"
    )
    misses = [j for j, good in enumerate(ok[best]) if not good]
    if misses:
        bad = []
        for j in misses:
            k, case, i, label = SETTLING_KEYS[j]
            val = _start_value(v, best, case, i)
            ours = "n/a" if val is None else f"{val:.4g}"
            bad.append(f"{label}: {ours} s against {_pub(k):.4g} s")
        text += "; it does **not** reproduce " + "; ".join(bad)
        fixes = sorted({labels[s] for s, _ in starts if s != best for j in misses if ok[s][j]})
        text += (
            ", and neither does any other start tried here"
            if not fixes
            else f" (reproduced from: {', '.join(fixes)})"
        )
    spread, widest = [], 0.0
    for _, case, i, label in SETTLING_KEYS:
        vals = [x for s, _ in starts if (x := _start_value(v, s, case, i)) is not None]
        if vals:
            spread.append(f"{label} {min(vals):.1f}-{max(vals):.1f} s")
            widest = max(widest, max(vals) - min(vals))
    text += (
        ". Over the starts tried the times range over: " + "; ".join(spread) + f". So the "
        f"times move by up to {widest:.1f} s with the start"
    )
    text += (
        ", and the default start (rest) is the one that matches the paper best."
        if best == "rest"
        else f"; the start that matches the paper best is {labels[best]}, not the default."
    )
    rule = f"count of the published settling times within {PLOT_READING} s, per start"
    values = {s: sum(ok[s]) for s, _ in starts}
    return Verdict("starts.default_matches_best", best == "rest", text, text, rule, values)


def gamma_row(v: Mapping[str, Any], loop: bool) -> Verdict:
    """Return the verdict of the stability table's |gamma| row (no loop or loop).

    The row reproduces when the paper's formula (corrected) or the exact value is within
    :data:`GAMMA_DIGITS` of the paper's.
    """
    case = "loop" if loop else "no_loop"
    paper = _pub(f"1dof.abs_gamma.{case}")
    exact_key = "delayed_spectrum" if loop else "floquet"
    formula, exact = (
        v[f"1dof.abs_gamma.{case}.paper_formula"],
        v[f"1dof.abs_gamma.{case}.{exact_key}"],
    )
    f_ok, e_ok = within(paper, formula, GAMMA_DIGITS), within(paper, exact, GAMMA_DIGITS)
    values = {"paper": paper, "paper_formula": formula, "exact": exact}
    rule = f"the paper's formula or the exact value within {sci(GAMMA_DIGITS)} of the paper's"
    if f_ok and e_ok:
        how = _printed_as(paper, float(exact))
        text = "reproduces" + {"truncated": " (the paper truncates)", "rounded": ""}.get(how, "")
    elif f_ok:
        text = "reproduced by the paper's formula, not by the exact value"
    elif e_ok:
        text = "reproduced by the exact value, not by the paper's formula"
    else:
        text = "does **not** reproduce" + (", see below" if loop else "")
    return Verdict(f"1dof.abs_gamma.{case}.row", f_ok or e_ok, text, text, rule, values)


def loop_claims(v: Mapping[str, Any]) -> dict[str, Verdict]:
    """Return the claims of the note on the paper's |gamma| with the loop, by name.

    * ``unreachable``: the |gamma| the paper prints needs an h_e beyond what eq. (8) allows
      for any T (``h_needed > h_max``);
    * ``typo_not_the_cause``: eq. (15) read literally reproduces neither published |gamma|;
    * ``loop_helps``: the exact rate with the loop is below the Floquet modulus without it;
    * ``measured_helps``: so is the measured contraction;
    * ``less_than_paper``: the exact rate is above the paper's |gamma| (less improvement);
    * ``more_than_eq8``: the exact rate is below the paper's formula on eq. (8).
    """
    g0, gq = _pub("1dof.abs_gamma.no_loop"), _pub("1dof.abs_gamma.loop")
    h_needed, h_max = v["1dof.h_e.needed_for_paper"], v["1dof.h_e.max_with_loop"]
    lit0, litq = v["1dof.abs_gamma.no_loop.printed_eq15"], v["1dof.abs_gamma.loop.printed_eq15"]
    rate, rate0 = v["1dof.abs_gamma.loop.delayed_spectrum"], v["1dof.abs_gamma.no_loop.floquet"]
    meas, meas0 = v["1dof.abs_gamma.loop.measured"], v["1dof.abs_gamma.no_loop.measured"]
    formula = v["1dof.abs_gamma.loop.paper_formula"]
    typo = not (within(g0, lit0, GAMMA_DIGITS) and within(gq, litq, GAMMA_DIGITS))
    claims = {
        "unreachable": (
            h_needed > h_max,
            "h_needed > h_max",
            {"h_needed": h_needed, "h_max": h_max},
        ),
        "typo_not_the_cause": (
            typo,
            f"the literal eq. (15) not within {sci(GAMMA_DIGITS)} of both published |gamma|",
            {"literal_no_loop": lit0, "literal_loop": litq, "paper": [g0, gq]},
        ),
        "loop_helps": (
            rate < rate0,
            "rate(loop) < rate(no loop)",
            {"loop": rate, "no_loop": rate0},
        ),
        "measured_helps": (
            meas < meas0,
            "measured(loop) < measured(no loop)",
            {"loop": meas, "no_loop": meas0},
        ),
        "less_than_paper": (rate > gq, "rate(loop) > paper", {"rate": rate, "paper": gq}),
        "more_than_eq8": (
            rate < formula,
            "rate(loop) < paper's formula with eq. (8)",
            {"rate": rate, "formula": formula},
        ),
    }
    texts = {
        "unreachable": ("eq. (8) cannot give the paper's |gamma|", "eq. (8) can give it"),
        "typo_not_the_cause": (
            "the typo does not explain the pair",
            "eq. (15) read literally gives both published values",
        ),
        "loop_helps": ("the loop speeds up the convergence", "the loop does not speed it up"),
        "measured_helps": ("confirmed by the simulation", "not confirmed by the simulation"),
        "less_than_paper": ("by less than the paper's", "by at least as much as the paper's"),
        "more_than_eq8": ("by more than eq. (8) predicts", "by no more than eq. (8) predicts"),
    }
    out = {}
    for name, (holds, rule, values) in claims.items():
        text = texts[name][0 if holds else 1]
        out[name] = Verdict(f"1dof.abs_gamma.loop.{name}", holds, text, text, rule, values)
    return out


#: The entries each correction's verdict is derived from.
CORRECTION_CHECKS: dict[str, tuple[str, ...]] = {
    "eq3": (
        "correction.eq3.F1.printed",
        "correction.eq3.F1.corrected",
        "correction.eq3.F1.printed_ratio",
        "correction.eq3.F1.residual",
        "correction.eq3.F1.printed_orbit_miss",
    ),
    "eq5": ("correction.eq5.D.value", "correction.eq5.D.difference", "correction.eq4.residual"),
    "eq56": (
        "correction.eq6.L",
        "correction.eq6.M",
        "correction.eq5.v_minus.printed",
        "correction.eq5.v_minus.shooting",
        "correction.eq5.v_minus.rel_diff",
    ),
    "eq8": (
        "correction.eq8.half_c",
        "correction.eq8.h_e",
        "correction.eq8.h_exact",
        "correction.eq8.alpha_e",
        "correction.eq8.alpha_exact",
    ),
    "eq9": ("correction.eq9.F.printed", "correction.eq9.F.corrected"),
    "eq15": (
        "correction.eq15.corrected",
        "correction.eq15.printed",
        "correction.eq15.vs_impact_map",
    ),
    "eq16": (
        "correction.eq16.b2_identity",
        "correction.eq16.b0_identity",
        "correction.eq16.product_identity",
    ),
}


def _rel(a: float, b: float) -> float:
    return abs(a - b) / max(abs(b), 1e-300)


def _correction_rule(key: str, v: Mapping[str, Any]) -> tuple[bool, str]:
    """Return whether the check values show what the verdict says, and the rule."""
    tol = sci(IDENTITY)
    if key == "eq3":
        holds = abs(v["correction.eq3.F1.printed_ratio"] - 1) > IDENTITY and (
            v["correction.eq3.F1.residual"] <= IDENTITY
        )
        return holds, f"|printed ratio - 1| > {tol} and corrected residual <= {tol}"
    if key == "eq5":
        scale = max(abs(v["1dof.parameter.s"]), abs(v["correction.eq5.v_minus.shooting"]))
        holds = (
            abs(v["correction.eq5.D.difference"]) <= IDENTITY * abs(v["correction.eq5.D.value"])
            and v["correction.eq4.residual"] <= IDENTITY * scale
        )
        return holds, f"|D - D(corrected form)| <= {tol} |D|, residual of (4) <= {tol} max(s, v-)"
    if key == "eq56":
        holds = v["correction.eq5.v_minus.rel_diff"] <= IDENTITY
        return holds, f"|v-(printed) - v-(shooting)| <= {tol} |v-(shooting)|"
    if key == "eq8":
        half_c = v["correction.eq8.half_c"]
        sign_eq8 = math.copysign(1.0, v["correction.eq8.h_e"] - half_c)
        sign_exact = math.copysign(1.0, v["correction.eq8.h_exact"] - half_c)
        return sign_eq8 != sign_exact, "sign(h_e(eq. 8) - c/2) != sign(h_exact - c/2)"
    if key == "eq9":
        holds = _rel(v["correction.eq9.F.printed"], v["correction.eq9.F.corrected"]) > IDENTITY
        return holds, f"|F(printed) - F(corrected)| > {tol} |F(corrected)|"
    if key == "eq15":
        holds = (
            abs(v["correction.eq15.printed"] - v["correction.eq15.corrected"]) > GAMMA_DIGITS
            and v["correction.eq15.vs_impact_map"] <= IDENTITY
        )
        return (
            holds,
            f"printed |gamma| differs by > {sci(GAMMA_DIGITS)}; corrected roots = exact impact map "
            f"to {tol}",
        )
    if key == "eq16":
        holds = all(v[k] <= IDENTITY for k in CORRECTION_CHECKS["eq16"])
        return holds, f"the three identities of (16) <= {tol}"
    raise KeyError(key)


_CORRECTION_TEXT: dict[str, str] = {
    "eq3": "wrong: the square is missing",
    "eq5": "wrong: exp(beta x) for exp(beta c)",
    "eq56": "correct as printed (given the corrected F1)",
    "eq9": "wrong: the same missing square as (3); e^{-h_s t} means e^{-h_e t}",
    "eq15": "typo: b1 for b2",
    "eq16": "correct as printed (reading e^{-2 beta t_i} in (13) as e^{-2 beta h_e}); they imply "
    "b2 = -lambda v-/omega, b0 = R lambda e^{-4 beta h_e} v+/omega, so gamma1 gamma2 = "
    "R^2 e^{-4 beta h_e}",
}


def _correction_failure(key: str, v: Mapping[str, Any]) -> str:
    """The verdict on ``key`` when its check values do not show what the paper's print is."""
    c = {k[len("correction.") :]: x for k, x in v.items() if k.startswith("correction.")}
    if key == "eq3":
        return (
            "the check does not show the missing square (printed ratio "
            f"{c['eq3.F1.printed_ratio']:.6g}, residual {c['eq3.F1.residual']:.2g})"
        )
    if key == "eq5":
        return (
            f"the corrected D fails its check (difference {c['eq5.D.difference']:.2g}, "
            f"residual of (4) {c['eq4.residual']:.2g})"
        )
    if key == "eq56":
        return (
            "v- of eq. (5) differs from Newton shooting (relative difference "
            f"{c['eq5.v_minus.rel_diff']:.2g})"
        )
    if key == "eq9":
        return "the printed and corrected F agree at these parameters"
    if key == "eq15":
        return (
            f"the check does not show the typo (printed {c['eq15.printed']:.4g}, corrected "
            f"{c['eq15.corrected']:.4g}, against the impact map {c['eq15.vs_impact_map']:.2g})"
        )
    return (
        f"the identities of (16) fail (b2 {c['eq16.b2_identity']:.2g}, b0 "
        f"{c['eq16.b0_identity']:.2g}, product {c['eq16.product_identity']:.2g})"
    )


_EQ8_TEXT = (
    "correct to first order; (7) is undefined for Q = 0 (the intended equation is (1)); "
    "at the paper's parameters the neglected O(c Q T) term exceeds the loop's first-order "
    "term, so (8) gets the sign of the loop's effect on the damping {how}"
)


def correction_verdict(key: str, v: Mapping[str, Any]) -> Verdict:
    """Return the verdict on the printed formula ``key`` ('eq3', ..., 'eq16').

    The verdict is derived from the check values of :data:`CORRECTION_CHECKS` (the rules in
    ``Verdict.rule``; tolerance :data:`IDENTITY`).
    """
    holds, rule = _correction_rule(key, v)
    values = {k: v[k] for k in CORRECTION_CHECKS[key]}
    if key == "eq8":
        if holds:
            text = _EQ8_TEXT.format(how="wrong")
        else:
            text = (
                "correct to first order; (7) is undefined for Q = 0 (the intended equation is "
                "(1)); at the paper's parameters (8) gets the sign of the loop's effect on the "
                "damping right"
            )
        return Verdict(f"correction.{key}", holds, text, text, rule, values)
    text = _CORRECTION_TEXT[key] if holds else _correction_failure(key, v)
    return Verdict(f"correction.{key}", holds, text, text, rule, values)


def judge(entries: Iterable[Any]) -> tuple[Verdict, ...]:
    """Return every verdict of the report, derived from ``entries`` (:class:`Entry` objects).

    Parameters
    ----------
    entries : iterable of Entry
        The report's entries (their ``key``, ``label``, ``ours`` and, for the supervisor's
        run, ``parameters``).

    Returns
    -------
    tuple of Verdict
        In the order: settling times, their explanations, |gamma|, the stability rows, the
        start-state summary, the claims on the loop's |gamma|, the corrections, the
        supervisor's switching.
    """
    entries = list(entries)
    v = {e.key: e.ours for e in entries}
    starts = start_labels(entries)
    out = [settling_verdict(k, _pub(k), v[k]) for k, *_ in SETTLING_KEYS]
    out += [m for k, *_ in SETTLING_KEYS if (m := settling_miss(k, v, starts)) is not None]
    out += [gamma_note(k, v) for k in GAMMA_KEYS]
    out += [gamma_row(v, loop=False), gamma_row(v, loop=True)]
    out.append(start_summary(v, starts))
    out += list(loop_claims(v).values())
    out += [correction_verdict(k, v) for k in CORRECTION_CHECKS]
    sup = next(e for e in entries if e.key == "supervisor.loop_intervals")
    out.append(supervisor_claims(v, sup.parameters["kick_t"], sup.parameters["t_end"]))
    return tuple(out)


def supervisor_claims(v: Mapping[str, Any], kick_t: float, t_end: float) -> Verdict:
    """Return what the supervised run's loop intervals show.

    The claim: the loop is on at the start (within the first delay T: the transient from
    rest is a disturbance), off before the kick, on again at the kick and off again before
    the run ends.
    """
    iv = [tuple(map(float, ab)) for ab in v["supervisor.loop_intervals"]]
    T = v["1dof.coefficient.T"]
    on_at_start = bool(iv) and iv[0][0] < T
    off_before_kick = bool(iv) and iv[0][1] < kick_t
    after = [(a, b) for a, b in iv if a >= kick_t]
    on_at_kick = bool(after)
    off_at_end = on_at_kick and after[0][1] < t_end
    parts = []
    if on_at_start:
        parts.append("on at the start (the transient from rest is a disturbance)")
        parts.append("off once settled" if off_before_kick else "still on at the kick")
    else:
        parts.append("off at the start")
    if on_at_kick:
        parts.append(
            f"on again at the kick and off at {after[0][1]:.5g} s"
            if off_at_end
            else "on again at the kick and still on at the end"
        )
    else:
        parts.append("not switched on by the kick")
    text = ", ".join(parts)
    holds = on_at_start and off_before_kick and on_at_kick and off_at_end
    rule = "loop on before t = T, off before the kick, on at the kick, off before the end"
    values = {"loop_intervals": iv, "kick_t": kick_t, "t_end": t_end, "T": T}
    return Verdict("supervisor.switches", holds, text, text, rule, values)
