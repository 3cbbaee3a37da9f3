"""General models (issue 12): the definition is validated and every error names file and field."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import pytest

import vibroimpact as vi
from vibroimpact.models.expressions import ModelDefinitionError
from vibroimpact.models.general import GeneralModel, load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

# The shape the issue fixes (other tools write such files): every key of it must keep working.
ISSUE_TOML = """
[model]
type = "general"
states = ["x", "v"]
parameters = { c = 0.02, a2 = 8.0, P0 = 0.01, w = 2.8, Q = -0.01, s = 0.0005, R = 0.65 }
delays = { T = "2*pi/w" }

[model.modes]
free = {}

[model.rhs]
x = "v"
v = "-c*v - a2*x + P0*cos(w*t) + Q*(v - v(t - T))"

[[model.events]]
name = "impact"
surface = "x - s"
direction = 1
modes = ["free"]
jump = { v = "-R*v" }
mode = "free"
terminal = false
impact = { position = "x", velocity = "v", stop = "s" }

[initial]
state = { x = 0.0, v = 0.0 }
history = "constant"
"""

BASE = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"k": 4.0, "c": 0.1, "s": 0.5, "R": 0.8, "tau": 1.5},
        "delays": {"T": "tau"},
        "modes": {"free": {}, "contact": {"k": 40.0}},
        "rhs": {"x": "v", "v": "-c*v - k*x + 0.1*x(t - T)", "contact": {"v": "-k*(x - s)"}},
        "events": [
            {
                "name": "impact",
                "surface": "x - s",
                "direction": 1,
                "jump": {"v": "-R*v"},
                "impact": {"position": "x", "velocity": "v", "stop": "s"},
            },
            {"name": "enter", "surface": "v", "direction": -1, "mode": "contact"},
        ],
    },
    "initial": {"state": {"x": 0.1, "v": 0.0}},
}


def _with(path: str, value):
    """BASE with one entry (a dotted path; None deletes it) changed."""
    d = copy.deepcopy(BASE)
    keys = path.split(".")
    node = d
    for k in keys[:-1]:
        node = node[int(k)] if isinstance(node, list) else node[k]
    if value is None:
        del node[keys[-1]]
    elif isinstance(node, list):
        node[int(keys[-1])] = value
    else:
        node[keys[-1]] = value
    return d


def test_the_issue_toml_shape_loads_with_every_key(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text(ISSUE_TOML)
    m = load_general_model(f)
    assert m.states == ("x", "v") and m.mode_names == ("free",)
    assert m.delay_values()["T"] == pytest.approx(2 * math.pi / 2.8, rel=1e-15)
    (ev,) = m.events
    assert (ev.direction, ev.modes, ev.mode, ev.terminal) == (1, ("free",), "free", False)
    assert ev.impact is not None and ev.impact.side == 1
    assert str(ev.impact.restitution.expr) == "R"


def test_paper_example_has_the_built_in_models_coefficients():
    """examples/paper_1dof.toml against vi.preset('paper-1dof', q=-0.01).system(): exact."""
    m = load_general_model(EXAMPLES / "paper_1dof.toml")
    s = vi.preset("paper-1dof", q=-0.01).system()
    p = m.parameters()
    assert p["w"] == s.omega and m.delay_values()["T"] == pytest.approx(s.delay, rel=1e-15)
    assert (p["c"], p["a2"], p["P0"]) == (s.C[0, 0], pytest.approx(s.K[0, 0]), s.f_cos[0])
    assert p["Q"] == s.G_v[0, 0] and p["S"] == s.G_x[0, 0]
    assert (p["s"], p["R"]) == (s.stops[0].position, s.stops[0].R)


def test_modes_events_and_the_impact_are_read():
    m = GeneralModel.from_dict(BASE, source="base.toml")
    assert m.mode_names == ("free", "contact")
    assert dict(m.modes[1].parameters) == {"k": 40.0}
    assert [m.states[i] for i, _ in m.modes[1].rhs] == ["v"]
    assert [d.state for d in m.rhs[1].delayed] == ["x"]
    assert m.events[1].mode == "contact" and m.events[1].impact is None
    side_below = _with("model.events.0.surface", "s - x")
    assert GeneralModel.from_dict(side_below).events[0].impact.side == -1


def test_replace_changes_parameters_and_rejects_unknown_names():
    m = GeneralModel.from_dict(BASE, source="base.toml")
    m2 = m.replace(tau=2.0)
    assert m2.delay_values()["T"] == 2.0 and m.delay_values()["T"] == 1.5
    assert GeneralModel.from_dict(m2.definition()).parameters() == m2.parameters()
    with pytest.raises(ModelDefinitionError, match="base.toml: parameter 'kk': unknown"):
        m.replace(kk=1.0)
    with pytest.raises(ModelDefinitionError, match="must be > 0"):
        m.replace(tau=-1.0)


@pytest.mark.parametrize(
    "path, value, field, problem",
    [
        ("model.type", "linear", "model.type", 'must be "general"'),
        ("model.colour", "red", "model.colour", "unknown key"),
        ("model.states", [], "model.states", "non-empty list"),
        ("model.rhs.v", "-k*x - b*v", "model.rhs.v", "unknown name 'b'"),
        ("model.rhs.v", "-k*x +", "model.rhs.v", "cannot parse"),
        ("model.rhs.y", "v", "model.rhs.y", "'y' is not a state"),
        ("model.rhs.v", None, "model.rhs.v", "missing"),
        ("model.rhs.contact", {"w": "1"}, "model.rhs.contact.w", "'w' is not a state"),
        ("model.parameters.k", "four", "model.parameters.k", "must be a number"),
        ("model.parameters.x", 1.0, "model.parameters", "'x' is also a state"),
        ("model.delays.T", "-tau", "model.delays.T", "must be > 0"),
        ("model.delays.T", "tau*t", "model.delays.T", "'t' is not allowed"),
        ("model.modes.contact", {"kk": 1.0}, "model.modes.contact.kk", "unknown parameter"),
        ("model.events.1.surface", "v(t - T)", "model.events.enter.surface", "delayed state"),
        ("model.events.1.direction", 2, "model.events.enter.direction", "+1, -1 or 0"),
        ("model.events.1.mode", "flying", "model.events.enter.mode", "is not a mode"),
        ("model.events.1.jump", {"y": "0"}, "model.events.enter.jump.y", "'y' is not a state"),
        ("model.events.0.jump", {"v": "-R*v", "x": "s"}, "model.events.impact.jump", "only"),
        ("model.events.0.jump", {"v": "-R*v + x"}, "model.events.impact.jump.v", "-R*v"),
        ("model.events.0.direction", 0, "model.events.impact.impact", "direction +1 or -1"),
        (
            "model.events.0.impact",
            {"position": "x"},
            "model.events.impact.impact.velocity",
            "missing",
        ),
        ("model.rhs.v", "log(x - 0.1)", "model.rhs.v (at the start state)", "not a finite"),
        ("initial.state", {"z": 1.0}, "initial.state.z", "'z' is not a state"),
    ],
)
def test_each_bad_definition_is_one_line_naming_the_file_and_the_field(path, value, field, problem):
    with pytest.raises(ModelDefinitionError) as info:
        GeneralModel.from_dict(_with(path, value), source="my_model.toml")
    msg = str(info.value)
    assert msg.startswith(f"my_model.toml: {field}: "), msg
    assert problem in msg and "\n" not in msg


def test_a_file_that_is_not_toml_is_named(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("[model\nstates = 1")
    with pytest.raises(ModelDefinitionError, match=r"broken.toml: \(file\): is not valid TOML"):
        load_general_model(f)
