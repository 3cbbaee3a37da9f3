"""``vibroimpact orbit`` and ``vibroimpact continue`` on a general model (``--config MODEL.toml``).

Each command's JSON is checked twice: against the API's own objects for the same model (the
same calls, so equal to the last bit), and against something the command did not compute: the
forcing period, the jump map, the built-in analysis of the same linear system (the paper's
1-DOF system written as ``examples/paper_1dof.toml``), a multiplier at -1 at a period doubling
and a zero crossing speed at a grazing. What cannot be analysed is one error line (exit 2)
naming the file, the field and the problem.
"""

from __future__ import annotations

import contextlib
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.analysis.general import (
    continue_general_orbit,
    general_delayed_spectrum,
)
from vibroimpact.cli import main
from vibroimpact.models.general import load_general_model
from vibroimpact.serialize import to_json

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER = EXAMPLES / "paper_1dof.toml"


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def one_error_line(err: str) -> str:
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("vibroimpact: error: ") and "Traceback" not in err
    return lines[0]


def pairs(values) -> list:
    """[re, im] pairs as the JSON holds them (NaN as null: the package's JSON policy)."""
    return to_json([[float(np.real(v)), float(np.imag(v))] for v in values])


def as_complex(rows) -> np.ndarray:
    return np.array([complex(re, im) for re, im in rows])


# --- orbit -------------------------------------------------------------------------------------
def test_orbit_json_is_the_apis_orbit_and_the_builtin_analysis(capsys):
    """paper_1dof.toml: the shooting orbit, its Floquet multipliers and its delayed spectrum.

    Against the API (find_general_orbit, general_delayed_spectrum at N = 24, the CLI's
    default): equal. Independently: the period is the forcing's 2 pi / w (to 1e-15, the
    same expression evaluated); the built-in analysis of the same linear system
    (vi.preset('paper-1dof', q=-0.01), whose coefficients the file's parameters equal to
    rounding) gives the impact time, v_minus and multipliers within the tolerances of
    tests/analytic/test_general_orbits.py (orbit 1e-10 relative, multipliers 1e-9: DOP853 at
    rtol 1e-12 over one period against the exact flow) and the delayed rate within those of
    test_general_delayed.py (1e-10: the same collocation of orbits equal to ~1e-12).
    """
    rc, out, err = run(capsys, "orbit", "--config", PAPER, "--json")
    assert rc == 0, err
    d = json.loads(out)
    model = load_general_model(PAPER)
    orbit = an.find_general_orbit(model)
    spec = general_delayed_spectrum(orbit, N=24)
    assert d["method"] == "shooting" and d["source"] == str(PAPER)
    assert d["parameters"] == model.parameters() and d["states"] == ["x", "v"]
    assert d["period"] == orbit.period and d["orbit"]["t"] == orbit.t.tolist()
    (ev,) = d["orbit"]["events"]
    assert ev["name"] == "impact" and ev["y_before"] == {"x": orbit.y_minus[0, 0],
                                                         "v": orbit.y_minus[0, 1]}  # fmt: skip
    assert ev["speed"] == orbit.speeds[0] and ev["duration"] == orbit.durations[0]
    assert d["multipliers"]["impact_map"] == pairs(orbit.multipliers)
    assert d["stable_without_loop"] == orbit.stable and d["delay_multiples"] == [1, 1]
    assert d["delayed"]["rate"] == spec.rate and d["delayed"]["N"] == 24
    assert d["delayed"]["multipliers_A"] == pairs(spec.multipliers["A"][:4])
    assert d["stable"] == spec.stable is True
    assert d["out"] is None and d["version"] == vi.__version__

    # independent checks
    w = model.parameters()["w"]
    assert d["period"] == pytest.approx(2 * math.pi / w, rel=1e-15)
    builtin = vi.preset("paper-1dof", q=-0.01)
    coeffs = {"c": builtin.c, "a2": builtin.alpha**2, "P0": builtin.P0, "w": builtin.omega,
              "S": builtin.S, "Q": builtin.Q, "s": builtin.s, "R": builtin.R}  # fmt: skip
    for name, value in coeffs.items():
        assert d["parameters"][name] == pytest.approx(value, rel=1e-14, abs=1e-300)
    ref = an.find_periodic_orbit(builtin)
    assert d["orbit"]["t"][0] == pytest.approx(ref.t[0], rel=1e-10)
    assert ev["speed"] == pytest.approx(ref.v_minus[0], rel=1e-10)
    np.testing.assert_allclose(
        np.sort_complex(as_complex(d["multipliers"]["impact_map"])),
        np.sort_complex(an.floquet_multipliers(ref)),
        atol=1e-9,
    )
    assert d["delayed"]["rate"] == pytest.approx(an.delayed_spectrum(ref).rate, abs=1e-10)


def test_orbit_of_a_delay_not_a_multiple_of_the_period_is_collocated(capsys, tmp_path):
    """duffing_impact_delay.toml (tau = 0.4, P = 2 pi / 1.2): the collocated delay orbit and
    its multipliers under the delay: the JSON is the orbit it writes (find_dde_orbit's) and
    general_delayed_spectrum of it.
    Independently: the period is 2 pi / w; the event is on the stop (x = s) with the
    restitution v+ = -R v- (collocation solves these joins to its residual, < 1e-11)."""
    path = EXAMPLES / "duffing_impact_delay.toml"
    nc = tmp_path / "dde.nc"
    rc, out, err = run(
        capsys, "orbit", "--config", path, "--json", "--out", nc, "--transient-periods", "80"
    )
    assert rc == 0, err
    d = json.loads(out)
    model = load_general_model(path)
    orbit = vi.load(nc)  # the DDEOrbit the command found (find_dde_orbit's), bit for bit
    spec = general_delayed_spectrum(orbit, estimate_error=False)  # rate_error aside: the same
    assert orbit.model == model and type(orbit).__name__ == "DDEOrbit"
    assert d["method"] == "collocation" and d["multipliers"]["impact_map"] is None
    assert d["orbit"]["t"] == orbit.t.tolist()
    assert d["collocation"]["N"] == orbit.N and d["collocation"]["pieces"] == orbit.values.shape[0]
    assert d["delayed"]["rate"] == spec.rate and d["stable"] == spec.stable
    assert d["delayed"]["multipliers_A"] == pairs(spec.multipliers["A"][:4])
    p = model.parameters()
    assert d["period"] == pytest.approx(2 * math.pi / p["w"], rel=1e-15)
    (ev,) = d["orbit"]["events"]
    assert ev["name"] == "impact" and ev["y_before"]["x"] == pytest.approx(p["s"], abs=1e-11)
    assert ev["y_after"]["v"] == pytest.approx(-p["R"] * ev["y_before"]["v"], rel=1e-11)
    assert ev["y_before"]["v"] > 0 and d["stable"] == (d["delayed"]["rate"] < 1.0)
    assert 0 <= ev["t_in_period"] < d["period"]


def test_orbit_out_and_plot_write_the_orbit_and_its_figure(capsys, tmp_path):
    """soft_stop.toml --out --plot: vi.load gives the API's orbit with the model's definition;
    the figure is written; an existing --out is refused without --force."""
    path = EXAMPLES / "soft_stop.toml"
    nc, png = tmp_path / "orbit.nc", tmp_path / "orbit.png"
    rc, out, err = run(capsys, "orbit", "--config", path, "--out", nc, "--plot", png)
    assert rc == 0, err
    assert f"wrote {nc}" in out and f"wrote {png}" in out and png.stat().st_size > 10_000
    back = vi.load(nc)
    ref = an.find_general_orbit(load_general_model(path))
    assert back.model == ref.model and back.events == ("leave", "touch")
    for name in ("t", "y_minus", "y_plus", "monodromy", "multipliers"):
        np.testing.assert_array_equal(getattr(back, name), getattr(ref, name))
    rc, _, err = run(capsys, "orbit", "--config", path, "--out", nc)
    assert rc == 2 and "--force" in one_error_line(err)


# --- continue ----------------------------------------------------------------------------------
#: paper_1dof.toml from P0 = 0.002 down to its grazing, steps of 0.1 of the span
CONTINUE = ["continue", "--config", PAPER, "--set", "P0=0.002", "--param", "P0", "--to", "0",
            "--ds", "0.0002", "--no-delayed", "--json"]  # fmt: skip


@pytest.fixture(scope="module")
def continued(tmp_path_factory):
    """The JSON of CONTINUE run with --out FILE.nc and --plot FILE.png, and the two files."""
    d = tmp_path_factory.mktemp("branch")
    nc, png = d / "b.nc", d / "b.png"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main([str(a) for a in [*CONTINUE, "--out", nc, "--plot", png]])
    assert rc == 0
    return json.loads(buf.getvalue()), nc, png


def test_continue_json_is_its_branch_and_its_detections_hold(continued):
    """The branch's JSON is the branch the command writes (vi.load of --out: the API's
    GeneralBranch); the period doubling has a multiplier at -1 (to 1e-6, the detections'
    verification tolerance) and the grazing that ends the branch a zero impact speed (to
    1e-10 of the start's); both are where the built-in continue_orbit of the same linear
    system puts them (in y0 = P0 here: k2 = m = 1), to 1e-9 relative (the tolerance of
    test_general_continuation.py: orbits equal to ~1e-12)."""
    j, nc, _ = continued
    br = vi.load(nc)
    assert (
        j["out"] == str(nc)
        and j["status"] == br.status == "grazing"
        and j["points"] == len(br.values)
    )
    assert j["start"] == 0.002 and j["to"] == 0.0 and j["period"] == br.orbits[0].period
    b = j["branch"]
    assert b["values"] == br.values.tolist() and b["events"] == ["impact"]
    assert b["speed"] == [o.speeds.tolist() for o in br.orbits]
    assert b["multipliers"] == [pairs(o.multipliers) for o in br.orbits]
    assert b["stable"] == br.stable.tolist() and all(r is None for r in b["rate"])
    assert [(s["kind"], s["parameter"]) for s in j["special"]] == [
        (sp.kind, sp.value) for sp in br.special
    ]
    pd, graze = j["special"]
    assert pd["kind"] == "period_doubling" and pd["index"] is None
    assert np.min(np.abs(as_complex(pd["multipliers"]) + 1.0)) < 1e-6
    assert graze["kind"] == "grazing" and graze["index"] == j["points"] - 1
    assert abs(graze["speed"][0]) < 1e-10 * b["speed"][0][0]
    assert graze["info"]["type"] == "event" and graze["info"]["event"] == "impact"
    ref = an.continue_orbit(vi.preset("paper-1dof", q=-0.01, y0=0.002), "y0", 0.0, delayed=False)
    ref_points = [(sp.kind, sp.parameter) for sp in ref.special_points()]
    assert [k for k, _ in ref_points] == ["period_doubling", "grazing"]
    for s, (_, value) in zip(j["special"], ref_points, strict=True):
        assert s["parameter"] == pytest.approx(value, rel=1e-9)


@pytest.mark.slow
def test_continue_json_is_the_apis_continuation(capsys):
    """The same branch recomputed by continue_general_orbit with the same arguments (the
    orbit from find_general_orbit, step = ds / span = 0.1): equal to the last bit."""
    rc, out, err = run(capsys, *CONTINUE)
    assert rc == 0, err
    j = json.loads(out)
    model = load_general_model(PAPER).replace(P0=0.002)
    br = continue_general_orbit(an.find_general_orbit(model), "P0", 0.0, step=0.1)
    assert j["branch"]["values"] == br.values.tolist()
    assert j["branch"]["t_event"] == [o.t.tolist() for o in br.orbits]
    assert j["branch"]["multipliers"] == [pairs(o.multipliers) for o in br.orbits]
    assert [(s["kind"], s["parameter"]) for s in j["special"]] == [
        (sp.kind, sp.value) for sp in br.special
    ]


def test_continue_out_and_plot_write_the_branch(continued, tmp_path):
    """--out FILE.nc is read back by vi.load as a GeneralBranch with its special points;
    FILE.csv has one row per point with the parameter first; --plot writes the figure."""
    _, nc, png = continued
    back = vi.load(nc)
    assert type(back).__name__ == "GeneralBranch" and back.status == "grazing"
    assert [sp.kind for sp in back.special] == ["period_doubling", "grazing"]
    assert png.stat().st_size > 10_000
    import pandas as pd

    csv = back.save(tmp_path / "b.csv")
    df = pd.read_csv(csv, comment="#")
    assert df.columns[0] == "P0"
    np.testing.assert_array_equal(df["P0"].to_numpy(), back.values)


@pytest.mark.slow
def test_continue_with_the_delay_reports_the_delayed_stability(capsys, tmp_path):
    """With its delay (T = P) the branch carries the delayed rate at every point, its
    stable points are those with a rate below 1, and the rate of the orbit saved at the
    located 'delayed_stability' point, recomputed, is 1 to 1e-4 (the iterated rate's
    accuracy; the orbit there is unstable, so no simulation reaches it)."""
    nc = tmp_path / "d.nc"
    rc, out, err = run(capsys, "continue", "--config", PAPER, "--set", "P0=0.002", "--param",
                       "P0", "--to", "0.0008", "--json", "--out", nc)  # fmt: skip
    assert rc == 0, err
    j = json.loads(out)
    rates = np.array(j["branch"]["rate"], dtype=float)
    assert np.all(np.isfinite(rates)) and rates[0] < 1.0 < rates[-1]
    assert j["branch"]["stable"] == (rates < 1.0).tolist()
    kinds = [s["kind"] for s in j["special"]]
    k = kinds.index("delayed_stability")
    orbit = vi.load(nc).special[k].orbit
    assert orbit.model.parameters()["P0"] == j["special"][k]["parameter"]
    assert general_delayed_spectrum(orbit, N=16).rate == pytest.approx(1.0, abs=1e-4)


# --- errors ------------------------------------------------------------------------------------
DROP = """
[model]
type = "general"
states = ["x", "v"]
parameters = { g = 9.81 }

[model.rhs]
x = "v"
v = "-g"

[[model.events]]
name = "ground"
surface = "x"
direction = -1
jump = { v = "-0.5*v" }

[initial]
state = { x = 2.0, v = 0.0 }
"""

FAILS = """
[model]
type = "general"
states = ["x", "v"]
parameters = { c = 0.1, A = 0.5, w = 1.3 }

[model.rhs]
x = "v"
v = "-c*v - x + A*cos(w*t)"

[[model.events]]
name = "turn"
surface = "v*abs(v)"
direction = -1

[initial]
state = { x = 0.0, v = 0.0 }
"""


def write(tmp_path, text, name="m.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "argv, words",
    [
        (["continue", "--config", EXAMPLES / "duffing_impact_delay.toml", "--param", "F", "--to",
          "0.5"], ["duffing_impact_delay.toml", "tau = 0.4", "not all multiples"]),
        (["orbit", "--config", EXAMPLES / "duffing_impact_delay.toml", "--set", "F=0.01"],
         ["duffing_impact_delay.toml", "no isolated events"]),
        (["continue", "--config", EXAMPLES / "soft_stop.toml", "--param", "Q", "--to", "1"],
         ["soft_stop.toml", "'Q'", "c, k, kc, s, F, w"]),
        (["orbit", "--config", EXAMPLES / "soft_stop.toml", "--out", "o.csv"], ["o.csv", ".nc"]),
        (["orbit", "--config", EXAMPLES / "soft_stop.toml", "--guess", "1:0.1"], ["--guess"]),
        (["orbit", "--preset", "paper-1dof", "--out", "o.nc"], ["--out", "general models"]),
        (["continue", "--preset", "paper-1dof", "--param", "q", "--to", "0", "--period", "2"],
         ["--period", "general models"]),
    ],
)  # fmt: skip
def test_what_cannot_be_analysed_is_one_line(capsys, argv, words):
    """A delay the continuation cannot follow, an orbit without events for the collocation,
    an unknown parameter, an output type, and options of the other kind of model: exit 2,
    one line naming the file and the field."""
    rc, out, err = run(capsys, *argv)
    assert rc == 2 and out == ""
    line = one_error_line(err)
    for w in words:
        assert w in line, line


@pytest.mark.parametrize(
    "text, words",
    [
        (DROP, ["autonomous orbit's period", "period"]),
        (FAILS, ["the numerical analysis failed"]),
    ],
)
def test_a_model_the_analysis_refuses_is_one_line_naming_the_file(capsys, tmp_path, text, words):
    """An autonomous model without a period estimate (--period), and a surface whose crossing
    the root finder cannot locate (v |v| is flat at its zero): one line, the file named."""
    path = write(tmp_path, text)
    rc, out, err = run(capsys, "orbit", "--config", path)
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert str(path) in line and "orbit of the general model" in line
    for w in words:
        assert w in line, line
