"""``vibroimpact reproduce --quick``: the report's structure, and its key numbers against
independent computations.

One run of the command (in a subprocess, as a user runs it; 20-35 s with a warm numba cache) is
shared by the module, which is therefore marked ``slow`` (``python -m pytest -m slow``). The
structure checks are exact; the number checks compare the report's results.json with
computations that do not go through :mod:`vibroimpact.report`:

* settling times: a direct scan of |x(t) - x(t-T)| on a uniform grid of a run of the pure-Python
  reference twin (``engine='python'``); tolerance two grid spacings (the scan can only place the
  last crossing to its grid; the engines agree to ~1e-9 s);
* |gamma| without the loop: the exact impact map of the closed-form orbit (rel. 1e-9: both are
  exact, observed ~1e-15); the 2-DOF multipliers: finite differences of the exact section map
  (abs. 1e-5, the differences' error);
* the paper's formula with the loop: R exp(-2 beta h_e) with h_e of eq. (8) written out here
  (rel. 1e-12: an identity of eqs. 15-16);
* the loop's exact rate: the measured contraction of the report's own near-orbit run agrees
  with the delayed spectrum to 2e-3 (the tolerance of tests/analytic/test_delayed_spectrum.py),
  and both lie clearly below the rate without the loop;
* the bifurcation diagram's v- near the operating point: the closed-form orbit (eqs. 3-6) at that
  omega/alpha (rel. 1e-6; 200 periods of transient leave ~1e-40 of the start).

The verdicts ("reproduces", "does NOT reproduce", the explanation of the 2-DOF time that does
not, the claims of the note on the loop's |gamma|, the verdict on each printed formula, the
supervisor's switching) are checked against the numbers: each rule is restated here and applied
to results.json's entries, and the document is rebuilt from results.json with altered numbers
to see each verdict follow them.
"""

from __future__ import annotations

import base64
import json
import math
import re
import subprocess
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import (
    find_periodic_orbit,
    floquet_multipliers,
    impact_map_multipliers_closed_form,
    periodic_orbit_closed_form,
    section_map_jacobian,
)
from vibroimpact.report import (
    FILES,
    FORMAT_NAME,
    GAMMA_DIGITS,
    IDENTITY,
    PLOT_READING,
    Correction,
    Entry,
    ReportSettings,
    Reproduction,
    StartCase,
    build_document,
    judge,
    to_markdown,
)
from vibroimpact.report.verdicts import CORRECTION_CHECKS, GAMMA_KEYS, SETTLING_KEYS

# every test here runs (or shares the module fixture that runs) the reproduction: out of the gate
pytestmark = pytest.mark.slow

PNG = b"\x89PNG\r\n\x1a\n"
ENTRY_FIELDS = {"key", "label", "paper", "ours", "method", "parameters"}
KEYS = {
    "1dof.settling_time.no_loop",
    "1dof.settling_time.loop",
    "2dof.settling_time.no_loop.m1",
    "2dof.settling_time.no_loop.m2",
    "2dof.settling_time.loop.m1",
    "2dof.settling_time.loop.m2",
    "1dof.abs_gamma.no_loop.paper_formula",
    "1dof.abs_gamma.no_loop.floquet",
    "1dof.abs_gamma.no_loop.measured",
    "1dof.abs_gamma.loop.paper_formula",
    "1dof.abs_gamma.loop.delayed_spectrum",
    "1dof.abs_gamma.loop.measured",
    "2dof.multipliers.no_loop.floquet",
    "2dof.abs_gamma.loop.delayed_spectrum",
    "correction.eq3.F1.printed",
    "correction.eq3.F1.corrected",
    "correction.eq15.printed",
    "design.optimum.p",
    "design.optimum.q",
    "design.optimum.rate",
    "design.optimum.settling_time",
    "design.paper_choice.settling_time",
    "supervisor.loop_intervals",
    "bifurcation.classification",
    "start.rest.1dof.no_loop",
    "start.small_x.1dof.no_loop",
    "start.linear.2dof.loop.m2",
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "report"
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "vibroimpact", "reproduce", "--out", str(out), "--quick"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    elapsed = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    results = json.loads((out / "results.json").read_text(encoding="utf-8"))
    entries = {e["key"]: e for e in results["entries"]}
    return {"out": out, "proc": proc, "results": results, "entries": entries, "elapsed": elapsed}


def ours(report, key):
    return report["entries"][key]["ours"]


# --- structure ---------------------------------------------------------------------------------
def test_files_exist_and_nothing_is_left_over(report):
    out = report["out"]
    names = {p.name for p in out.iterdir()}
    assert names == {"report.html", "report.md", "results.json", *FILES}
    for name in FILES:
        assert (out / name).read_bytes()[:8] == PNG
    # written into a sibling directory and renamed: no temporary left next to it
    assert [p.name for p in out.parent.iterdir()] == ["report"]


def test_progress_goes_to_stderr_by_section(report):
    proc = report["proc"]
    for k in range(1, 8):
        assert f"[{k}/7]" in proc.stderr
    assert "[3/7] figure 8" in proc.stderr
    assert proc.stdout.startswith("wrote ")


def test_results_json_entries(report):
    res = report["results"]
    assert res["format"] == FORMAT_NAME and res["mode"] == "quick"
    assert KEYS <= set(report["entries"])
    assert len(report["entries"]) == len(res["entries"])  # keys are unique
    for e in res["entries"]:
        assert ENTRY_FIELDS <= set(e), e
        assert isinstance(e["method"], str) and e["method"]
        assert isinstance(e["parameters"], dict)
    # the paper's column holds only the paper's numbers: PUBLISHED, or a preset's parameters
    allowed = {d["value"] for d in vi.PUBLISHED.values()}
    for m in vi.PRESETS.values():
        allowed |= {v for v in m.parameters().values() if isinstance(v, (int, float))}
    for key, d in vi.PUBLISHED.items():
        if key in report["entries"]:
            assert report["entries"][key]["paper"] == d["value"]
    for e in res["entries"]:
        if e["paper"] is not None:
            assert e["paper"] in allowed, e


def test_html_is_self_contained(report):
    text = (report["out"] / "report.html").read_text(encoding="utf-8")
    uris = re.findall(r'src="data:image/png;base64,([A-Za-z0-9+/=]+)"', text)
    assert len(uris) == len(FILES)
    for uri in uris:
        assert base64.b64decode(uri)[:8] == PNG
    # no image or stylesheet fetched from anywhere else
    assert not re.search(r'(src|href)="(?!data:)', text)


def test_markdown_references_the_pngs(report):
    text = (report["out"] / "report.md").read_text(encoding="utf-8")
    for name in FILES:
        assert f"]({name})" in text
    # the same content as the html: every section heading in both
    html_text = (report["out"] / "report.html").read_text(encoding="utf-8")
    for k in range(1, 8):
        heading = re.search(rf"^## ({k}\. .+)$", text, re.M).group(1)
        assert f"<h2>{heading.replace('&', '&amp;')}</h2>" in html_text


# --- key numbers against independent computations ---------------------------------------------
def scan_settling(traj, T, mu, n=60001):
    """Last grid time with |x(t) - x(t-T)| >= mu, per DOF, and the grid spacing."""
    t = np.linspace(T, traj.t_end, n)
    e = np.abs(traj.x(t) - traj.x(t - T))
    out = []
    for i in range(e.shape[1]):
        above = np.nonzero(e[:, i] >= mu)[0]
        out.append(float(t[above[-1]]) if above.size else 0.0)
    return out, float(t[1] - t[0])


@pytest.mark.parametrize(
    ("q", "key"), [(0.0, "1dof.settling_time.no_loop"), (-0.01, "1dof.settling_time.loop")]
)
def test_1dof_settling_times_against_a_direct_scan(report, q, key):
    model = vi.preset("paper-1dof", q=q)
    traj = vi.simulate(model, 150.0, engine="python")
    (scan,), dt = scan_settling(traj, model.T, model.mu)
    assert ours(report, key) == pytest.approx(scan, abs=2 * dt)
    assert report["entries"][key]["paper"] == vi.PUBLISHED[key]["value"]


def test_2dof_settling_times_against_a_direct_scan(report):
    model = vi.preset("paper-2dof")
    traj = vi.simulate(model, 200.0, engine="python")
    scan, dt = scan_settling(traj, model.T, model.mu)
    for i, mass in enumerate(("m1", "m2")):
        assert ours(report, f"2dof.settling_time.no_loop.{mass}") == pytest.approx(
            scan[i], abs=2 * dt
        )
    # the default start is the one of figures 3 and 8
    assert ours(report, "start.rest.2dof.no_loop.m2") == ours(
        report, "2dof.settling_time.no_loop.m2"
    )


def test_gamma_without_loop_against_the_impact_map(report):
    exact = impact_map_multipliers_closed_form(vi.preset("paper-1dof")).abs_gamma
    for method in ("paper_formula", "floquet"):
        assert ours(report, f"1dof.abs_gamma.no_loop.{method}") == pytest.approx(exact, rel=1e-9)
    # a simulation started near the orbit shows the same contraction (Prony fit: ~1e-6)
    assert ours(report, "1dof.abs_gamma.no_loop.measured") == pytest.approx(exact, abs=1e-4)


def test_paper_formula_with_loop_is_R_exp_minus_2_beta_h_e(report):
    m = vi.preset("paper-1dof", q=-0.01)
    aT = m.alpha * m.T
    h_e = -0.5 * (m.S / m.alpha * math.sin(aT) - m.c + m.Q * (1 - math.cos(aT)))  # eq. (8)
    beta = math.pi / m.omega
    assert ours(report, "1dof.abs_gamma.loop.paper_formula") == pytest.approx(
        m.R * math.exp(-2 * beta * h_e), rel=1e-12
    )


def test_loop_rate_delayed_spectrum_against_the_measured_contraction(report):
    rate = ours(report, "1dof.abs_gamma.loop.delayed_spectrum")
    assert ours(report, "1dof.abs_gamma.loop.measured") == pytest.approx(rate, abs=2e-3)
    assert rate < ours(report, "1dof.abs_gamma.no_loop.floquet") - 0.01


def test_2dof_multipliers_against_finite_differences(report):
    orbit = find_periodic_orbit(vi.preset("paper-2dof"))
    fd = np.sort_complex(np.linalg.eigvals(section_map_jacobian(orbit)))
    got = np.sort_complex([complex(*z) for z in ours(report, "2dof.multipliers.no_loop.floquet")])
    np.testing.assert_allclose(got, fd, atol=1e-5)
    np.testing.assert_allclose(got, np.sort_complex(floquet_multipliers(orbit)), atol=1e-12)


def test_printed_F1_as_printed(report):
    m = vi.preset("paper-1dof")
    a2w2 = m.alpha**2 - m.omega**2
    assert ours(report, "correction.eq3.F1.printed") == pytest.approx(
        m.P0 / math.sqrt(a2w2 + m.c**2 * m.omega**2), rel=1e-14
    )
    assert ours(report, "correction.eq3.F1.corrected") == pytest.approx(
        m.P0 / math.hypot(a2w2, m.c * m.omega), rel=1e-14
    )


def test_bifurcation_near_the_operating_point_against_the_closed_form(report):
    lo, hi, n = report["results"]["settings"]["bifurcation"]
    values = np.linspace(lo, hi, n)
    assert sum(ours(report, "bifurcation.classification").values()) == n
    mark = ours(report, "bifurcation.mark")
    assert mark == vi.preset("paper-1dof").omega_ratio
    w = values[np.argmin(np.abs(values - mark))]
    orbit = periodic_orbit_closed_form(vi.preset("paper-1dof", omega_ratio=float(w)))[0]
    assert orbit.admissible
    assert ours(report, "bifurcation.v_minus_near_mark") == pytest.approx(orbit.v_minus, rel=1e-6)


def test_the_chart_without_loop_matches_floquet(report):
    # the grid of the quick chart contains p = q = 0; its rate is the Floquet modulus (the
    # iteration's error ~1e-4 at 800 periods)
    assert ours(report, "design.no_loop.rate") == pytest.approx(
        ours(report, "1dof.abs_gamma.no_loop.floquet"), abs=1e-3
    )
    assert ours(report, "design.optimum.rate") <= ours(report, "design.paper_choice.rate")
    intervals = ours(report, "supervisor.loop_intervals")
    kick_t = report["results"]["settings"]["kick_t"]
    assert any(a >= kick_t for a, _ in intervals)  # on again after the kick ...
    assert intervals[-1][1] < report["results"]["settings"]["t_end_supervised"]  # ... then off


# --- the verdicts against the numbers ----------------------------------------------------------
def close_to_paper(entry, tol):
    return entry["ours"] is not None and abs(entry["ours"] - entry["paper"]) <= tol


def key_numbers_row(markdown, label):
    """The last cell of the key-numbers row whose first cell is ``label``."""
    table = markdown.split("## Key numbers", 1)[1].split("\n\n")[1]
    for line in table.splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if cells and cells[0].replace("\\|", "|") == label:
            return cells[-1]
    raise KeyError(label)


def test_comparison_verdicts_agree_with_the_numbers(report):
    """Each verdict on a published value holds exactly when |ours - paper| <= its tolerance.

    The tolerances are the report's own (0.5 s: settling times read off the paper's plots;
    1e-3: |gamma| printed to 3 decimals), stated once in vibroimpact.report.verdicts; the
    rule is restated here. The entry's note, results.json's verdict and the key-numbers row
    of report.md must all say the same.
    """
    entries = report["entries"]
    verdicts = {v["key"]: v for v in report["results"]["verdicts"]}
    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    for key, _, _, label in SETTLING_KEYS:
        ok = close_to_paper(entries[key], PLOT_READING)
        assert verdicts[key]["holds"] is ok, key
        assert entries[key]["note"].startswith("reproduces" if ok else "does NOT reproduce")
        row = key_numbers_row(md, f"settling time, {label} [s]")
        assert row == ("reproduces" if ok else "does **not** reproduce"), (key, row)
    for key in GAMMA_KEYS:
        ok = close_to_paper(entries[key], GAMMA_DIGITS)
        assert verdicts[key]["holds"] is ok, key
        if entries[key]["note"]:
            assert entries[key]["note"].startswith("reproduces" if ok else "does NOT reproduce")
    for label, key in (
        ("|gamma|, 1-DOF, no loop (exact)", "1dof.abs_gamma.no_loop.floquet"),
        ("|gamma|, 1-DOF, loop: paper's formula (corrected)", "1dof.abs_gamma.loop.paper_formula"),
        ("|gamma|, 1-DOF, loop: exact (delayed spectrum)", "1dof.abs_gamma.loop.delayed_spectrum"),
    ):
        ok = close_to_paper(entries[key], GAMMA_DIGITS)
        assert key_numbers_row(md, label) == ("reproduces" if ok else "does **not** reproduce")
    # the file's verdicts are those derived from its own entries
    rebuilt = [Entry(**e) for e in report["results"]["entries"]]
    assert vi.serialize.to_json(list(judge(rebuilt))) == report["results"]["verdicts"]


def test_claims_agree_with_the_numbers(report):
    """The claims of the prose, each rule restated on results.json's numbers.

    The 2-DOF start sentence (the other 2-DOF times within 0.5 s, no start of section 1
    within 0.5 s of the missed one), the note on the loop's |gamma| (strict inequalities
    between the entries it names), the corrections (identities to 1e-9 relative: closed forms
    in double precision agree to ~1e-14, a wrong formula misses by > 1e-3), the supervisor
    (the loop intervals against the kick time and the delay T).
    """
    e = {k: d["ours"] for k, d in report["entries"].items()}
    pub = {k: d["value"] for k, d in vi.PUBLISHED.items()}
    verdicts = {v["key"]: v for v in report["results"]["verdicts"]}
    starts = [k.split(".")[1] for k in e if k.startswith("start.") and k.endswith("n_reproduced")]
    for key, case, i, _ in SETTLING_KEYS:
        miss = verdicts.get(f"{key}.start_not_the_cause")
        if close_to_paper(report["entries"][key], PLOT_READING):
            assert miss is None
            continue
        system = key.split(".")[0]
        others = [k for k, *_ in SETTLING_KEYS if k.startswith(system) and k != key]
        mass = "" if system == "1dof" else f".m{i + 1}"
        from_starts = [abs(e[f"start.{s}.{case}{mass}"] - pub[key]) <= PLOT_READING for s in starts]
        expected = all(abs(e[k] - pub[k]) <= PLOT_READING for k in others) and not any(from_starts)
        assert miss["holds"] is expected
    g0, gq = pub["1dof.abs_gamma.no_loop"], pub["1dof.abs_gamma.loop"]
    rate = e["1dof.abs_gamma.loop.delayed_spectrum"]
    claims = {
        "unreachable": e["1dof.h_e.needed_for_paper"] > e["1dof.h_e.max_with_loop"],
        "typo_not_the_cause": not (
            abs(e["1dof.abs_gamma.no_loop.printed_eq15"] - g0) <= GAMMA_DIGITS
            and abs(e["1dof.abs_gamma.loop.printed_eq15"] - gq) <= GAMMA_DIGITS
        ),
        "loop_helps": rate < e["1dof.abs_gamma.no_loop.floquet"],
        "measured_helps": e["1dof.abs_gamma.loop.measured"] < e["1dof.abs_gamma.no_loop.measured"],
        "less_than_paper": rate > gq,
        "more_than_eq8": rate < e["1dof.abs_gamma.loop.paper_formula"],
    }
    for name, expected in claims.items():
        assert verdicts[f"1dof.abs_gamma.loop.{name}"]["holds"] is expected, name
    c = {k[len("correction.") :]: v for k, v in e.items() if k.startswith("correction.")}
    half_c = c["eq8.half_c"]
    corrections = {
        "eq3": abs(c["eq3.F1.printed_ratio"] - 1) > IDENTITY and c["eq3.F1.residual"] <= IDENTITY,
        "eq5": abs(c["eq5.D.difference"]) <= IDENTITY * abs(c["eq5.D.value"])
        and c["eq4.residual"]
        <= IDENTITY * max(e["1dof.parameter.s"], abs(c["eq5.v_minus.shooting"])),
        "eq56": abs(c["eq5.v_minus.printed"] - c["eq5.v_minus.shooting"])
        <= IDENTITY * abs(c["eq5.v_minus.shooting"]),
        "eq8": (c["eq8.h_e"] > half_c) != (c["eq8.h_exact"] > half_c),
        "eq9": abs(c["eq9.F.printed"] - c["eq9.F.corrected"]) > IDENTITY * c["eq9.F.corrected"],
        "eq15": abs(c["eq15.printed"] - c["eq15.corrected"]) > GAMMA_DIGITS
        and c["eq15.vs_impact_map"] <= IDENTITY,
        "eq16": max(c["eq16.b2_identity"], c["eq16.b0_identity"], c["eq16.product_identity"])
        <= IDENTITY,
    }
    for key, expected in corrections.items():
        assert verdicts[f"correction.{key}"]["holds"] is expected, key
    settings = report["results"]["settings"]
    iv = e["supervisor.loop_intervals"]
    after = [b for a, b in iv if a >= settings["kick_t"]]
    switches = (
        iv[0][0] < e["1dof.coefficient.T"]
        and iv[0][1] < settings["kick_t"]
        and bool(after)
        and after[0] < settings["t_end_supervised"]
    )
    assert verdicts["supervisor.switches"]["holds"] is switches


def rebuilt_reproduction(results, **altered):
    """A Reproduction rebuilt from results.json, with the entries in ``altered`` changed.

    The runs, the chart and the design are stand-ins holding what the document reads of them
    (the models, the engine, the optimum): the document's text depends on nothing else.
    """

    def value(d):
        if ".multipliers." in d["key"] or ".gamma." in d["key"]:  # complex as [re, im]
            return [complex(*z) for z in d["ours"]]
        return altered.get(d["key"].replace(".", "__"), d["ours"])

    entries = tuple(Entry(**{**d, "ours": value(d)}) for d in results["entries"])
    v = {x.key: x for x in entries}
    starts = []
    for x in entries:
        if x.key.startswith("start.") and x.key.endswith(".n_reproduced"):
            k = x.key.split(".")[1]
            label = x.label.split("start: ", 1)[1]
            desc = {
                s: v[f"start.{k}.{s}.no_loop" + ("" if s == "1dof" else ".m1")]
                for s in ("1dof", "2dof")
            }
            settling = {
                case: tuple(
                    v[f"start.{k}.{case}{m}"].ours
                    for m in (("",) if case[0] == "1" else (".m1", ".m2"))
                )
                for case in ("1dof.no_loop", "1dof.loop", "2dof.no_loop", "2dof.loop")
            }
            starts.append(
                StartCase(
                    k, label, {s: d.parameters["start"] for s, d in desc.items()}, {}, settling
                )
            )
    m1, m2 = vi.preset("paper-1dof"), vi.preset("paper-2dof")
    engine = {"engine": "compiled"}
    run1 = SimpleNamespace(model=m1.replace(q=vi.PUBLISHED["1dof.q_loop"]["value"]), info=engine)
    run2 = SimpleNamespace(model=m2.replace(q=vi.PUBLISHED["2dof.q_loop"]["value"]), info=engine)
    design = SimpleNamespace(
        p=v["design.optimum.p"].ours,
        q=v["design.optimum.q"].ours,
        rate=v["design.optimum.rate"].ours,
        rate_without_loop=v["design.no_loop.rate"].ours,
    )
    return Reproduction(
        settings=ReportSettings(**results["settings"]),
        models={"1dof": m1, "2dof": m2},
        starts=tuple(starts),
        runs={"fig3.loop": run1, "fig8.loop": run2, "supervisor": run1},
        corrections=tuple(
            Correction(k, f"({k[2:]})", "", k, "unchanged", checks)
            for k, checks in CORRECTION_CHECKS.items()
        ),
        chart=None,
        design=design,
        bifurcation=None,
        entries=entries,
        timings={},
        version=results["vibroimpact_version"],
    )


def document(results, **altered):
    return to_markdown(build_document(rebuilt_reproduction(results, **altered)))


def test_the_rebuilt_document_is_the_report(report):
    # the stand-ins of rebuilt_reproduction are faithful: the same text up to the run information
    md = (report["out"] / "report.md").read_text(encoding="utf-8")
    ours = document(report["results"])
    cut = "## 5. The corrected formulas"
    assert ours.split(cut)[0] == md.split(cut)[0]
    cut2 = "## 6. Beyond the paper"
    assert (
        ours.split(cut2)[1].split("## Run information")[0]
        == md.split(cut2)[1].split("## Run information")[0]
    )


def test_settling_verdicts_follow_the_numbers(report):
    """A settling time moved to 0.4 s from the paper's reproduces, to 0.6 s does not (tol 0.5 s)."""
    res = report["results"]
    paper = vi.PUBLISHED["1dof.settling_time.loop"]["value"]
    near = document(res, **{"1dof__settling_time__loop": paper + 0.4})
    far = document(res, **{"1dof__settling_time__loop": paper + 0.6})
    assert key_numbers_row(near, "settling time, 1-DOF, loop [s]") == "reproduces"
    assert key_numbers_row(far, "settling time, 1-DOF, loop [s]") == "does **not** reproduce"
    assert "does NOT reproduce (\\|ours - paper\\| = 0.60 s > 0.5 s)" in far
    assert "reproduces (\\|ours - paper\\| = 0.40 s <= 0.5 s)" in near


def test_the_2dof_start_sentence_follows_the_numbers(report):
    res = report["results"]
    base = document(res)
    m1 = "2dof.settling_time.loop.m1"
    if not close_to_paper(report["entries"][m1], PLOT_READING):
        assert "every other 2-DOF time reproduces from the same start" in base
        assert "so the start is not the cause" in base
    paper = vi.PUBLISHED[m1]["value"]
    # the m1 time reproduced: no explanation of a miss
    fixed = document(res, **{"2dof__settling_time__loop__m1": paper + 0.1})
    assert "so the start is not the cause" not in fixed
    # another 2-DOF time missed too, and a start that gives the m1 time: the sentence changes
    other = document(
        res,
        **{
            "2dof__settling_time__loop__m1": paper + 5.0,
            "2dof__settling_time__loop__m2": 99.0,
            "start__small_x__2dof__loop__m1": paper,
        },
    )
    assert "2 of the other 3 2-DOF times reproduce from the same start" in other
    assert "the start small displacement gives it, so the start may be the cause" in other
    assert "every other 2-DOF time" not in other


def test_gamma_verdicts_follow_the_numbers(report):
    res = report["results"]
    gq = vi.PUBLISHED["1dof.abs_gamma.loop"]["value"]
    label = "|gamma|, 1-DOF, loop: exact (delayed spectrum)"
    near = document(res, **{"1dof__abs_gamma__loop__delayed_spectrum": gq + 0.0009})
    far = document(res, **{"1dof__abs_gamma__loop__delayed_spectrum": gq + 0.0011})
    assert key_numbers_row(near, label) == "reproduces"
    assert key_numbers_row(far, label) == "does **not** reproduce"
    assert "reproduced by the exact value, not by the paper's formula" in near
    g0 = vi.PUBLISHED["1dof.abs_gamma.no_loop"]["value"]
    off = document(
        res,
        **{
            "1dof__abs_gamma__no_loop__floquet": g0 + 0.01,
            "1dof__abs_gamma__no_loop__paper_formula": g0 + 0.01,
        },
    )
    assert key_numbers_row(off, "|gamma|, 1-DOF, no loop (exact)") == "does **not** reproduce"
    assert "reproduces (the paper truncates)" not in off


def test_the_note_on_the_loop_follows_the_numbers(report):
    res = report["results"]
    base = document(res)
    needed = report["entries"]["1dof.h_e.needed_for_paper"]["ours"]
    reachable = document(res, **{"1dof__h_e__max_with_loop": 2 * needed})
    assert ("cannot come from the paper's own formula" in base) is (
        needed > report["entries"]["1dof.h_e.max_with_loop"]["ours"]
    )
    assert "cannot come from the paper's own formula" not in reachable
    assert "no delay T can push it past" not in reachable
    worse = document(res, **{"1dof__abs_gamma__loop__delayed_spectrum": 0.9})
    assert "The loop does not speed up the convergence" in worse
    assert "by more than eq. (8) predicts" not in worse


def test_correction_and_supervisor_verdicts_follow_the_numbers(report):
    res = report["results"]
    base = document(res)
    assert "**Eq. (56)**: correct as printed" in base
    off = document(res, **{"correction__eq5__v_minus__rel_diff": 1e-6})
    assert "**Eq. (56)**: correct as printed" not in off
    assert "differs from Newton shooting" in off
    half_c = report["entries"]["correction.eq8.half_c"]["ours"]
    h_e = report["entries"]["correction.eq8.h_e"]["ours"]
    same_sign = document(res, **{"correction__eq8__h_exact": half_c + 2 * (h_e - half_c)})
    assert "damping right" in same_sign and "damping wrong" not in same_sign
    iv = report["entries"]["supervisor.loop_intervals"]["ours"]
    no_kick = document(res, **{"supervisor__loop_intervals": iv[:1]})
    assert "not switched on by the kick" in no_kick
    assert "on again at the kick" in base


def test_full_reproduction_verdicts_agree_with_the_numbers():
    """The full reproduction (15 x 15 chart, 200-point sweep; ~40 s): every comparison verdict
    holds exactly when |ours - paper| <= its tolerance (restated here as in the quick test),
    and the optimum is no worse than the paper's loop on the finer chart."""
    from vibroimpact.report import reproduce, results_json

    rep = reproduce()
    res = results_json(rep)
    entries = {e["key"]: e for e in res["entries"]}
    verdicts = {v["key"]: v for v in res["verdicts"]}
    for key, *_ in SETTLING_KEYS:
        assert verdicts[key]["holds"] is close_to_paper(entries[key], PLOT_READING), key
    for key in GAMMA_KEYS:
        assert verdicts[key]["holds"] is close_to_paper(entries[key], GAMMA_DIGITS), key
    assert entries["design.optimum.rate"]["ours"] <= entries["design.paper_choice.rate"]["ours"]
