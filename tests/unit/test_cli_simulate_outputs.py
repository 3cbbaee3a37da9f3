"""``vibroimpact simulate``: the JSON carries the run (events, regimes, grazing, engine, steps,
tolerances, start, kicks), kicks from the shell are the API's Kick, errors point at the fix."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.cli import main
from vibroimpact.errors import ParameterError

#: A 1-DOF case that chatters, rests on the stop and is released again within 60 s.
CHATTER = {"omega_ratio": 0.5, "R": 0.5, "s": 0.0}


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def one_error_line(err: str) -> str:
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("vibroimpact: error: ")
    assert "Traceback" not in err
    return lines[0]


def sets(params):
    out = []
    for k, v in params.items():
        out += ["--set", f"{k}={v!r}"]
    return out


@pytest.fixture(scope="module")
def chatter_run():
    """The API's run of the chattering case."""
    model = vi.preset("paper-1dof", **CHATTER)
    return model, vi.simulate(model, 60.0), None


def _chatter_json(capsys):
    rc, out, _ = run(
        capsys, "simulate", "--preset", "paper-1dof", *sets(CHATTER), "--t-end", "60", "--json"
    )
    assert rc == 0
    return json.loads(out)


def test_simulate_json_events_are_the_runs(chatter_run, capsys):
    """Every event of the run, in order, with its kind, stop and the DOF of that stop."""
    model, tr, _ = chatter_run
    got = _chatter_json(capsys)
    kinds = {e["kind"] for e in got["events"]}
    assert {"chatter", "release"} <= kinds  # the case does what it is chosen for
    assert len(got["events"]) == len(tr.events)
    for row, ev in zip(got["events"], tr.events, strict=True):
        assert row["t"] == ev.t and row["kind"] == ev.kind.value and row["detail"] == ev.detail
        j = int(ev.detail.split()[1])
        assert row["stop"] == j and row["dof"] == model.system().stops[j].dof
    assert got["event_counts"] == {k: sum(e.kind.value == k for e in tr.events) for k in kinds}


def test_simulate_json_regimes_rest_on_the_stop(chatter_run, capsys):
    """Regimes are ``Trajectory.regimes()``; independently, in each 'contact' interval the mass
    lies on the stop x = s and does not move (to 1e-12 m and 1e-12 m/s: the contact mode holds
    x = s, v = 0 exactly up to the dense output's rounding)."""
    model, tr, _ = chatter_run
    got = _chatter_json(capsys)
    assert got["regimes"] == [
        {"t_start": a, "t_end": b, "regime": label} for a, b, label in tr.regimes()
    ]
    contact = [r for r in got["regimes"] if r["regime"] == "contact"]
    assert len(contact) >= 5
    for r in contact:
        t = np.linspace(r["t_start"], r["t_end"], 7)[1:-1]
        assert np.all(np.abs(tr.x(t)[:, 0] - model.s) < 1e-12)
        assert np.all(np.abs(tr.v(t)[:, 0]) < 1e-12)
    free = [r for r in got["regimes"] if r["regime"] == "free"]
    mid = np.array([0.5 * (r["t_start"] + r["t_end"]) for r in free if r["t_end"] > r["t_start"]])
    assert np.any(tr.x(mid)[:, 0] < model.s - 1e-6)  # free flight leaves the stop


def test_simulate_json_grazing_engine_steps_tolerances_start(chatter_run, capsys):
    """Grazing events are ``traj.grazing()``, and each is an impact slower than the run's
    grazing velocity (checked on the impact table, not through find_grazing); engine, steps,
    tolerances and start are the run's."""
    model, tr, _ = chatter_run
    got = _chatter_json(capsys)
    graz = tr.grazing()
    assert len(got["grazing"]) == len(graz) > 0
    for row, ev in zip(got["grazing"], graz, strict=True):
        assert (row["t"], row["kind"], row["detail"]) == (ev.t, ev.kind.value, ev.detail)
        if row["kind"] == "grazing":
            i = int(np.argmin(np.abs(tr.impacts.t - row["t"])))
            assert tr.impacts.t[i] == row["t"]
            assert 0 < tr.impacts.v_minus[i] < tr.options.grazing_velocity
    assert got["engine"] == {"name": "compiled", "reason": None}
    assert got["steps"] == {
        "accepted": len(tr.t0),
        "rejected": tr.info["n_rejected"],
        "function_evaluations": tr.info["n_fev"],
    }
    # SolverOptions' documented defaults; a built-in model's breakpoints are adaptive by default
    assert got["tolerances"] == {"rtol": 1e-10, "atol": 1e-12, "breakpoints": "adaptive"}
    assert got["start"] == {"t": 0.0, "x0": [0.0], "v0": [0.0]}
    assert got["loop"] == "on" and got["kicks"] == [] and got["terminal"] is None


def test_simulate_json_python_engine_says_why(capsys, monkeypatch):
    """A run the compiled engine cannot take runs in the Python engine, and the JSON says so and
    why (the reason injected where the compiled engine states what it cannot run: no preset
    falls back any more); the compiled engine asked for explicitly refuses it; the options given
    on the command line reach the run."""
    from vibroimpact.engine import compiled

    monkeypatch.setattr(compiled, "compiled_unsupported_reason", lambda *a: "a test reason")
    rc, out, _ = run(
        capsys,
        "simulate",
        "--preset",
        "paper-2dof",
        "--set",
        "f=0.3",
        "--set",
        "R=0",
        "--t-end",
        "100",
        "--rtol",
        "1e-9",
        "--x0=-0.001,0",
        "--json",
    )
    got = json.loads(out)
    assert rc == 0
    assert got["engine"] == {"name": "python", "reason": "a test reason"}
    assert got["tolerances"]["rtol"] == 1e-9 and got["start"]["x0"] == [-0.001, 0.0]
    with pytest.raises(ParameterError, match="a test reason"):
        vi.simulate(vi.preset("paper-2dof", f=0.3, R=0.0), 100.0, engine="compiled")


def test_cli_position_kick(capsys, tmp_path):
    """``T:DOF:DV:DX`` moves the mass by DX at T (independently: the left and right limits of
    x differ by DX to 1e-15 m), and the run is the API's run with Kick(dx=DX)."""
    path = tmp_path / "dx.nc"
    rc, _, _ = run(
        capsys,
        "simulate",
        "--preset",
        "paper-1dof",
        "--loop",
        "off",
        "--kick",
        "10:0:0:-0.002",
        "--t-end",
        "20",
        "--out",
        str(path),
    )
    assert rc == 0
    back = vi.load(path)
    want = vi.simulate(
        vi.preset("paper-1dof"), 20.0, loop="off", kicks=[vi.Kick(t=10.0, dx=-0.002)]
    )
    assert np.array_equal(back.t0, want.t0)
    jump = back.x(10.0, side="right")[0] - back.x(10.0, side="left")[0]
    assert abs(jump + 0.002) < 1e-15


@pytest.mark.parametrize(
    ("kick", "name"),
    [
        ("1:0", "kick"),
        ("a:0:1", "kick"),
        ("1:0.5:1", "kick"),
        ("1:3:0.1", "kick.dof"),  # a 1-DOF model has DOF 0 only
        ("99:0:1", "kick.t"),  # after t_end
    ],
)
def test_bad_kicks_are_one_line(capsys, kick, name):
    """Each bad --kick is the ParameterError naming the kick's field."""
    rc, out, err = run(capsys, "simulate", "--preset", "paper-1dof", "--t-end", "5", "--kick", kick)
    assert rc == 2 and out == ""
    assert f"parameter '{name}'" in one_error_line(err)


# --- errors that point at the fix ---------------------------------------------------------------
def test_default_start_beyond_the_stop_suggests_x0(capsys):
    """With the stop at s = -0.05 the default start x = 0 is beyond it: the error names --x0
    with an admissible value, and that value runs."""
    rc, out, err = run(capsys, "simulate", "--preset", "paper-1dof", "--set", "s=-0.05")
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert "--x0=-0.05" in line and "stop 0" in line
    rc, _, _ = run(
        capsys, "simulate", "--preset", "paper-1dof", "--set", "s=-0.05", "--x0=-0.05",
        "--t-end", "2",
    )  # fmt: skip
    assert rc == 0


def test_unwritable_out_is_refused_before_the_run(capsys, monkeypatch):
    """/sys refuses new files even to root: the error says so, and no simulation starts."""

    def no_run(*a, **k):
        raise AssertionError("the run started")

    monkeypatch.setattr("vibroimpact.simulation.simulate", no_run)
    for option in ("--out", "--plot"):
        name = "/sys/run.nc" if option == "--out" else "/sys/run.png"
        rc, out, err = run(capsys, "simulate", "--preset", "paper-1dof", option, name)
        assert rc == 2 and out == ""
        assert "cannot be written" in one_error_line(err)


def test_finished_out_is_not_overwritten_without_force(capsys, tmp_path):
    """An existing --out is refused (one line naming --force); with --force it is rewritten."""
    path = tmp_path / "r.csv"
    path.write_text("finished\n")
    t0 = time.perf_counter()
    rc, _, err = run(capsys, "simulate", "--preset", "paper-1dof", "--out", str(path))
    assert rc == 2 and "--force" in one_error_line(err)
    assert time.perf_counter() - t0 < 5 and path.read_text() == "finished\n"
    rc, _, _ = run(
        capsys, "simulate", "--preset", "paper-1dof", "--t-end", "3", "--out", str(path), "--force"
    )
    assert rc == 0 and path.read_text() != "finished\n"


@pytest.mark.parametrize(
    "argv",
    [
        ["orbit"],
        ["design", "--no-settling", "--p-range=0:0:1", "--q-range=0:0:1"],
        ["continue", "--param", "q", "--to", "-0.02", "--max-steps", "3"],
    ],
)
def test_analyses_refuse_friction_in_one_line(capsys, argv):
    """The orbit analyses do not cover friction: one line naming it and the fix, exit 2."""
    rc, out, err = run(capsys, *argv, "--preset", "paper-2dof", "--set", "f=0.1")
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert "friction" in line and "--set f=0" in line


def test_friction_run_stick_regimes_and_engine_reason(capsys):
    """A friction run says the compiled engine ran it (issue 15; the Python engine before); its
    'stick' regimes are ``Trajectory.regimes()`` and, independently, in each the two masses move
    together (|v1 - v2| < 1e-9 m/s at interior points: the stuck pair's relative velocity is
    held at zero, up to the dense output's error at rtol 1e-10)."""
    rc, out, _ = run(
        capsys, "simulate", "--preset", "paper-2dof", "--set", "f=0.1", "--t-end", "40", "--json"
    )
    assert rc == 0
    got = json.loads(out)
    tr = vi.simulate(vi.preset("paper-2dof", f=0.1), 40.0)
    assert got["engine"] == {"name": "compiled", "reason": None}
    assert tr.info["engine"] == "compiled"
    assert got["regimes"] == [
        {"t_start": a, "t_end": b, "regime": label} for a, b, label in tr.regimes()
    ]
    stick = [r for r in got["regimes"] if r["regime"] == "stick"]
    assert stick
    for r in stick:
        t = np.linspace(r["t_start"], r["t_end"], 6)[1:-1]
        v = tr.v(t)
        assert np.all(np.abs(v[:, 0] - v[:, 1]) < 1e-9)
    rows = [e for e in got["events"] if e["kind"] in ("stick", "slip")]
    assert rows and all(e["friction"] == 0 and e["dof"] is None for e in rows)
