"""``vibroimpact reproduce --quick``: the report's structure, and its key numbers against
independent computations.

One run of the command (in a subprocess, as a user runs it; ~30 s with a warm numba cache) is
shared by the module. The structure checks are exact; the number checks compare the report's
results.json with computations that do not go through :mod:`vibroimpact.report`:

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
"""

from __future__ import annotations

import base64
import json
import math
import re
import subprocess
import sys
import time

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
from vibroimpact.report import FILES, FORMAT_NAME, check_output_dir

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


def test_output_directory_is_protected(tmp_path):
    other = tmp_path / "other"
    other.mkdir()
    (other / "thesis.tex").write_text("precious")
    with pytest.raises(vi.ParameterError, match="not a vibroimpact report"):
        check_output_dir(other)
    proc = subprocess.run(
        [sys.executable, "-m", "vibroimpact", "reproduce", "--out", str(other), "--quick"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and proc.stderr.startswith("vibroimpact: error:")
    assert (other / "thesis.tex").read_text() == "precious"
    (tmp_path / "empty").mkdir()
    assert check_output_dir(tmp_path / "empty") == tmp_path / "empty"
    old = tmp_path / "old"
    old.mkdir()
    (old / "results.json").write_text(json.dumps({"format": FORMAT_NAME}))
    assert check_output_dir(old) == old  # an earlier report may be replaced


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
    beta = math.pi / m.w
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
    a2w2 = m.alpha**2 - m.w**2
    assert ours(report, "correction.eq3.F1.printed") == pytest.approx(
        m.P0 / math.sqrt(a2w2 + m.c**2 * m.w**2), rel=1e-14
    )
    assert ours(report, "correction.eq3.F1.corrected") == pytest.approx(
        m.P0 / math.hypot(a2w2, m.c * m.w), rel=1e-14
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
