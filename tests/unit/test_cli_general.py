"""General models from the shell: ``vibroimpact simulate --config MODEL.toml --set NAME=VALUE``.

Errors in the file or the options are one line naming the file, the field and the problem
(exit 2). The run's JSON lists every event that fired and the terminal event that ended it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.cli import main
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

#: A ball dropped from h = 2 m under g = 9.81 m/s^2; the run ends when it reaches the ground.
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
terminal = true

[initial]
state = { x = 2.0, v = 0.0 }
"""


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


def write(tmp_path, text, name="m.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


# --- errors: one line naming the file, the field and the problem -------------------------------
@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (('v = "-g"', 'v = "-g*k"'), "model.rhs.v"),  # a name never declared
        (('v = "-g"', 'v = "-g +* 1"'), "model.rhs.v"),  # a parse error
        (('surface = "x"', 'surface = "y"'), "surface"),  # an unknown state in an event
        (("terminal = true", 'terminal = true\njump = { w = "0" }'), "jump"),  # unknown state
        (('type = "general"', 'type = "general"\ncolor = "red"'), "color"),  # unknown key
    ],
)
def test_definition_errors_are_one_line_naming_file_and_field(capsys, tmp_path, edit, field):
    """The CLI reports the model's ModelDefinitionError as it is: FILE: field: problem."""
    path = write(tmp_path, DROP.replace(*edit))
    with pytest.raises(vi.VibroimpactError):
        load_general_model(path)  # the API rejects it too
    rc, out, err = run(capsys, "simulate", "--config", str(path), "--t-end", "1")
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert str(path) in line and field in line


def test_toml_syntax_error_is_one_line(capsys, tmp_path):
    path = write(tmp_path, DROP.replace('v = "-g"', 'v = "-g'))
    rc, _, err = run(capsys, "simulate", "--config", str(path), "--t-end", "1")
    assert rc == 2
    line = one_error_line(err)
    assert "TOML" in line and str(path) in line


def test_set_takes_the_models_own_names(capsys, tmp_path):
    """``--set`` reaches the model's declared parameters; an unknown one lists them."""
    path = write(tmp_path, DROP)
    rc, _, err = run(capsys, "simulate", "--config", str(path), "--set", "G=1", "--t-end", "1")
    assert rc == 2
    line = one_error_line(err)
    assert "'G'" in line and "g" in line.split("parameters are:")[-1] and str(path) in line


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        ([], ("--t-end", "general model")),  # a general model has no default end time
        (["--t-end", "1", "--kick", "0.5:0:1"], ("--kick", "general model")),
        (["--t-end", "1", "--loop", "off"], ("--loop", "general model")),
        (["--t-end", "1", "--x0", "1"], ("--state", "general model")),
        (["--t-end", "1", "--state", "y=1"], ("'y'", "states are: x, v")),
        (["--t-end", "1", "--state", "x=abc"], ("'state x'", "real number")),
    ],
)
def test_built_in_options_are_refused_in_one_line(capsys, tmp_path, argv, words):
    """Options of the built-in models are refused with the general model's way to say it."""
    rc, out, err = run(capsys, "simulate", "--config", str(write(tmp_path, DROP)), *argv)
    assert rc == 2 and out == ""
    line = one_error_line(err)
    assert all(w in line for w in words)


@pytest.mark.parametrize(
    ("table", "key"),
    [("[run]\nx0 = [1.0]\n", "run.x0"), ("[run]\nt_ned = 1.0\n", "run.t_ned")],
)
def test_run_table_errors_name_the_file_and_key(capsys, tmp_path, table, key):
    path = write(tmp_path, DROP + table)
    rc, _, err = run(capsys, "simulate", "--config", str(path))
    assert rc == 2
    line = one_error_line(err)
    assert key in line and str(path) in line


@pytest.mark.parametrize("command", [["orbit"], ["continue", "--param", "g", "--to", "1"]])
def test_analyses_refuse_a_general_model_in_one_line(capsys, tmp_path, command):
    rc, out, err = run(capsys, *command, "--config", str(write(tmp_path, DROP)))
    assert rc == 2 and out == ""
    assert "general model" in one_error_line(err)


# --- the run path (needs the general engine) ---------------------------------------------------
def test_terminal_event_ends_the_run_at_the_closed_form_time(capsys, tmp_path):
    """The drop ends at the ground at t = sqrt(2 h / g) (closed form; to 1e-9 s, the event
    location's tolerance); the JSON names the terminal event, and its row carries the mode and
    the state before and after (no jump map: the same state, x = 0 and v = -sqrt(2 g h))."""
    path = write(tmp_path, DROP)
    rc, out, err = run(
        capsys, "simulate", "--config", str(path), "--set", "g=4.0", "--t-end", "10", "--json"
    )
    got = json.loads(out)
    t_hit = math.sqrt(2 * 2.0 / 4.0)
    assert got["terminal"] == "ground"
    assert got["parameters"] == {"g": 4.0}
    assert abs(got["t_end"] - t_hit) < 1e-9
    last = [e for e in got["events"] if e["kind"] == "event"][-1]
    assert last["name"] == "ground" and abs(last["t"] - t_hit) < 1e-9
    assert last["mode_before"] == last["mode_after"]
    assert abs(last["y_before"]["x"]) < 1e-9 and abs(last["y_after"]["v"] + 4.0) < 1e-8
    assert got["states"] == ["x", "v"] and got["start"]["state"] == {"x": 2.0, "v": 0.0}


def test_every_event_is_the_apis_and_the_jump_map_holds(capsys):
    """The paper's 1-DOF system written as a general model: the JSON's events are the API's
    for the same run, each impact's state after is the jump map v -> -R v of the state before
    (to 1e-15 relative: one multiplication), and the impacts are the built-in model's (to
    1e-10 s, the contract's tolerance)."""
    path = EXAMPLES / "paper_1dof.toml"
    rc, out, _ = run(
        capsys, "simulate", "--config", str(path), "--set", "Q=0.0", "--t-end", "30", "--json"
    )
    got = json.loads(out)
    model = load_general_model(path).replace(Q=0.0)
    tr = vi.simulate(model, 30.0)
    assert len(got["events"]) == len(tr.events)
    for row, ev in zip(got["events"], tr.events, strict=True):
        assert row["t"] == ev.t and row["kind"] == ev.kind.value
    user = [e for e in got["events"] if e["kind"] == "event"]
    R = model.parameters()["R"]
    for e in user:
        assert e["name"] == "impact"
        assert abs(e["y_after"]["v"] + R * e["y_before"]["v"]) <= 1e-15 * abs(e["y_before"]["v"])
    built_in = vi.simulate(vi.preset("paper-1dof", q=0.0), 30.0)
    assert got["impacts"]["count"] == len(built_in.impacts)
    t_cli = np.array([r["t"] for r in got["impacts"]["last"]])
    np.testing.assert_allclose(t_cli, built_in.impacts.t[-len(t_cli) :], rtol=0, atol=1e-10)


#: x'' = -x from x = 0, v = 1 (x = sin t): the mode flips at each turning point of x.
SWING = """
[model]
type = "general"
states = ["x", "v"]
parameters = { w = 1.0 }

[model.modes]
up = {}
down = {}

[model.rhs]
x = "v"
v = "-w*w*x"

[[model.events]]
name = "top"
surface = "v"
direction = -1
modes = ["up"]
mode = "down"

[[model.events]]
name = "bottom"
surface = "v"
direction = 1
modes = ["down"]
mode = "up"

[initial]
state = { x = 0.0, v = 1.0 }
"""


def test_mode_switches_are_listed_with_modes_and_states(capsys, tmp_path):
    """x = sin t: 'top' at t = pi/2 + 2 pi n with x = 1 (up -> down), 'bottom' at
    3 pi/2 + 2 pi n with x = -1 (down -> up), to 1e-8 (event location and rtol 1e-10 over a few
    periods); no terminal event."""
    path = write(tmp_path, SWING)
    rc, out, _ = run(capsys, "simulate", "--config", str(path), "--t-end", "14", "--json")
    assert rc == 0
    got = json.loads(out)
    user = [e for e in got["events"] if e["kind"] == "event"]
    assert [e["name"] for e in user] == ["top", "bottom", "top", "bottom"]
    for k, e in enumerate(user):
        t_want = math.pi / 2 + k * math.pi
        x_want = 1.0 if e["name"] == "top" else -1.0
        assert abs(e["t"] - t_want) < 1e-8
        assert abs(e["y_before"]["x"] - x_want) < 1e-8 and e["y_after"] == e["y_before"]
        modes = ("up", "down") if e["name"] == "top" else ("down", "up")
        assert (e["mode_before"], e["mode_after"]) == modes
    assert got["terminal"] is None and got["status"] == "success"


def test_a_general_run_is_written_and_drawn_from_the_shell(capsys, tmp_path):
    """--out NetCDF rebuilds the model and the run; --plot writes the overview figure.

    The loaded run evaluates the states the API's own run of the same model gives (bitwise:
    the same compiled engine, the same arguments) and its model has the file's definition.
    """
    path = EXAMPLES / "soft_stop.toml"
    nc, png = tmp_path / "run.nc", tmp_path / "run.png"
    rc, out, err = run(
        capsys, "simulate", "--config", str(path), "--t-end", "10", "--out", str(nc),
        "--plot", str(png),
    )  # fmt: skip
    assert rc == 0, err
    assert f"wrote {nc}" in out and f"wrote {png}" in out and png.stat().st_size > 0
    back = vi.load(nc)
    model = load_general_model(path)
    assert back.model.definition() == model.definition()
    ref = vi.simulate(model, 10.0)
    t = np.linspace(0.0, 10.0, 101)
    np.testing.assert_array_equal(back.state(t), ref.state(t))
