"""``vibroimpact simulate --keep events``: a long run in bounded memory from the shell.

The kept run's numbers are checked against the API's full-record run of the same model (an
independent path: one continuous run, its settling time computed afterwards from the dense
record), not against the kept run itself.
"""

from __future__ import annotations

import json

import pytest

import vibroimpact as vi
from vibroimpact.cli import main

EXAMPLES = __import__("pathlib").Path(__file__).resolve().parents[2] / "examples"


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_keep_events_gives_the_full_runs_impacts_and_settling_time(capsys, tmp_path):
    """The JSON's impacts and settling time are the full run's to the bit (the segments restart
    exactly, see tests/unit/test_long_runs.py); the trace's count is t_end / sample_dt + 1; the
    grazing list is null (no dense record to search), and the figure is written."""
    model = vi.preset("paper-1dof", q=-0.01)
    full = vi.simulate(model, 300.0)
    png = tmp_path / "kept.png"
    rc, out, err = run(
        capsys,
        "simulate", "--preset", "paper-1dof", "--set", "q=-0.01", "--t-end", "300",
        "--keep", "events", "--sample-dt", "0.5", "--json", "--plot", str(png),
    )  # fmt: skip
    assert rc == 0, err
    d = json.loads(out)
    assert d["impacts"]["count"] == len(full.impacts)
    last = full.impacts.rows(last=5)
    assert [r["t"] for r in d["impacts"]["last"]] == [r["t"] for r in last]
    assert d["settling_time"]["per_dof"] == list(vi.settling_time(full).per_dof)
    assert d["kept"]["what"] == "events"
    assert d["kept"]["sample_dt"] == 0.5
    assert d["kept"]["samples"] == 601
    assert d["grazing"] is None
    assert png.stat().st_size > 0


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--preset", "paper-1dof", "--sample-dt", "0.1"], "'sample-dt' = 0.1"),
        (["--preset", "paper-1dof", "--keep", "events", "--sample-dt", "-1"], "sample_dt"),
        (
            ["--config", str(EXAMPLES / "soft_stop.toml"), "--t-end", "10", "--keep", "events"],
            "general",
        ),
    ],
)
def test_bad_keep_requests_are_one_line(capsys, argv, needle):
    """A trace interval without --keep events, a negative interval, and a general model (the
    segmented run is for the built-in models): exit 2 and one line naming the problem."""
    rc, out, err = run(capsys, "simulate", *argv)
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vibroimpact: error: "), err
    assert needle in lines[0]


def test_a_run_config_keeps_events(capsys, tmp_path):
    """``keep`` and ``sample_dt`` in a config's [run] table act as the options do; a bad value
    of ``keep`` names the file, the key and the valid values."""
    cfg = tmp_path / "run.toml"
    cfg.write_text(
        'preset = "paper-1dof"\n[parameters]\nq = -0.01\n'
        '[run]\nt_end = 100.0\nkeep = "events"\nsample_dt = 1.0\n'
    )
    rc, out, err = run(capsys, "simulate", "--config", str(cfg), "--json")
    assert rc == 0, err
    assert json.loads(out)["kept"]["samples"] == 101
    cfg.write_text('preset = "paper-1dof"\n[run]\nkeep = "some"\n')
    rc, out, err = run(capsys, "simulate", "--config", str(cfg))
    assert rc == 2
    assert "run.keep" in err and str(cfg) in err and "all, events" in err


def test_a_kept_run_is_saved_and_loaded_through_vi_save_and_vi_load(capsys, tmp_path):
    """``--out FILE.nc`` with --keep events writes the kept run; ``vi.load`` dispatches on its
    format and gives back the full run's impacts and settling time (the file stores what was
    kept, exactly); a .csv is refused before the run."""
    model = vi.preset("paper-1dof", q=-0.01)
    full = vi.simulate(model, 200.0)
    nc = tmp_path / "kept.nc"
    rc, out, err = run(
        capsys,
        "simulate", "--preset", "paper-1dof", "--set", "q=-0.01", "--t-end", "200",
        "--keep", "events", "--out", str(nc),
    )  # fmt: skip
    assert rc == 0, err
    back = vi.load(nc)
    assert type(back).__name__ == "DecimatedTrajectory"
    assert list(back.impacts.t) == list(full.impacts.t)
    assert back.settling_time().per_dof == vi.settling_time(full).per_dof
    rc, out, err = run(
        capsys, "simulate", "--preset", "paper-1dof", "--keep", "events", "--out",
        str(tmp_path / "kept.csv"),
    )  # fmt: skip
    assert rc == 2 and "--keep events is written to .nc" in err
    assert not (tmp_path / "kept.csv").exists()
