"""The user guide page "Your own model" (docs/user-models.md) against the code and the files.

The page quotes the three example files in full, documents every key the parser reads, shows
error lines and a Python session: each is checked here against what the package does, so the
page cannot drift from it.
"""

from __future__ import annotations

import copy
import re
import tomllib
from pathlib import Path

import pytest

from vibroimpact.models import general
from vibroimpact.models.expressions import ModelDefinitionError
from vibroimpact.models.general import GeneralModel, load_general_model

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "user-models.md"
EXAMPLES = ("duffing_impact_delay", "soft_stop", "rocking_block")


def _page() -> str:
    return PAGE.read_text(encoding="utf-8")


def _quoted_files() -> dict[str, str]:
    found = re.findall(r"<!-- file: (\S+) -->\n```toml\n(.*?)^```", _page(), flags=re.S | re.M)
    return dict(found)


def test_the_page_quotes_each_example_file_exactly():
    """Each example is quoted once, marked by its path, and the quote is the file itself."""
    quoted = _quoted_files()
    assert sorted(quoted) == sorted(f"examples/{name}.toml" for name in EXAMPLES)
    for path, text in quoted.items():
        assert text == (ROOT / path).read_text(encoding="utf-8"), f"{path} differs from the page"


@pytest.mark.parametrize("name", EXAMPLES)
def test_each_example_file_is_a_valid_general_model(name):
    """Every shipped example parses (and every paper example too, by test_reference_general)."""
    model = load_general_model(ROOT / "examples" / f"{name}.toml")
    assert model.n_states == 2 and model.events


def test_the_reference_documents_every_key_the_parser_reads():
    """Each key of [model], of an event, of an impact and of [initial] appears in the TOML
    reference as `key` (the parser's own lists, so a new key fails here until documented)."""
    reference = _page().split("## The TOML reference", 1)[1]
    keys = (*general._MODEL_KEYS, *general._EVENT_KEYS, *general._INITIAL_KEYS)
    keys += ("position", "velocity", "stop")
    missing = [k for k in keys if f"`{k}`" not in reference]
    assert not missing, f"undocumented keys: {missing}"
    for table in ("[model]", "[model.modes]", "[model.rhs]", "[model.rhs.MODE]"):
        assert f"`{table}`" in reference
    assert "`[[model.events]]`" in reference and "`[initial]`" in reference


# Each error line the page shows, with the change of the Duffing example that gives it.
_BASE = ROOT / "examples" / "duffing_impact_delay.toml"
_ERRORS = [
    (lambda d: d["model"]["rhs"].update(v="-k*x - z"), "model.rhs.v: unknown name 'z'"),
    (lambda d: d["model"]["rhs"].update(v="-k*x +"), "model.rhs.v: cannot parse '-k*x +'"),
    (lambda d: d["model"]["rhs"].pop("v"), "model.rhs.v: missing: every state needs"),
    (lambda d: d["model"]["rhs"].update(v="log(x)"), "model.rhs.v (at the start state): is not"),
    (
        lambda d: d["model"]["rhs"].update(v="__import__('os')"),
        "model.rhs.v: unknown function '__import__'",
    ),
    (lambda d: d["model"]["parameters"].update(td=-1.0), "model.delays.tau: must be > 0"),
    (
        lambda d: d["model"]["events"][0].update(surface="x(t - tau) - s"),
        "model.events.impact.surface: a delayed state x(t - tau) is not allowed here",
    ),
    (
        lambda d: d["model"]["events"][0].update(jump={"y": "0"}),
        "model.events.impact.jump.y: 'y' is not a state (states: x, v)",
    ),
    (
        lambda d: d["model"]["events"][0].update(direction=2),
        "model.events.impact.direction: must be +1, -1 or 0, got 2",
    ),
    (
        lambda d: d["model"]["events"][0].update(mode="contact"),
        "model.events.impact.mode: 'contact' is not a mode (default)",
    ),
    (lambda d: d["model"]["parameters"].update(k="1"), "model.parameters.k: must be a number"),
    (lambda d: d["initial"].update(mode="free"), "initial.mode: unknown key"),
]


@pytest.mark.parametrize(("change", "line"), _ERRORS, ids=[e[1][:40] for e in _ERRORS])
def test_the_error_lines_the_page_shows_are_the_ones_raised(change, line):
    """The page's error line is the model's message (file name my_model.toml, as shown)."""
    config = copy.deepcopy(tomllib.loads(_BASE.read_text()))
    change(config)
    with pytest.raises(ModelDefinitionError) as info:
        GeneralModel.from_dict(config, source="my_model.toml")
    message = str(info.value)
    assert message.startswith("my_model.toml: " + line)
    shown = [ln.strip() for ln in _page().splitlines() if ln.strip().startswith("my_model.toml")]
    assert any(
        message == s or (s.endswith("...)") and message.startswith(s[:-4])) for s in shown
    ), f"the page does not show {message!r}"


@pytest.mark.parametrize("jump", ["-R*v", "0.5*v"])
def test_a_rigid_stop_impact_runs_only_with_a_restitution_between_0_and_1(jump):
    """What the page says of an impact's jump: vi.simulate refuses R outside [0, 1] (here
    R = 1.5, and the non-reversing 0.5*v, R = -0.5) with a ParameterError naming it; the
    stop's treatment (chatter, resting) assumes Newton's law with such an R."""
    import vibroimpact as vi

    config = copy.deepcopy(tomllib.loads(_BASE.read_text()))
    config["model"]["events"][0]["jump"] = {"v": jump}
    model = GeneralModel.from_dict(config, source="my_model.toml").replace(R=1.5)
    with pytest.raises(vi.ParameterError, match="restitution"):
        vi.simulate(model, 1.0)
    if jump == "-R*v":
        assert vi.simulate(model.replace(R=1.0), 1.0).status.ok
    else:  # 0.5*v never gives a valid R
        with pytest.raises(vi.ParameterError, match="restitution"):
            vi.simulate(model.replace(R=1.0), 1.0)


def _python_block() -> str:
    blocks = re.findall(r"^```python\n(.*?)^```", _page(), flags=re.S | re.M)
    assert len(blocks) == 1
    return blocks[0]


def test_the_pages_python_session_runs(monkeypatch, capsys):
    """The page's session runs from the repository root and prints the rocking block's events."""
    monkeypatch.chdir(ROOT)
    exec(compile(_python_block(), str(PAGE), "exec"), {})
    lines = capsys.readouterr().out.splitlines()
    assert lines and " lift_left rest -> left " in lines[0]
