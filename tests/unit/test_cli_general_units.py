"""The human summary of ``vibroimpact simulate`` prints a general model's units, or none.

A general model's equations carry no units: its times need not be seconds, nor its velocities
m/s. The summary prints what the model declares (``[model] units = { t = "...", v = "..." }``)
and nothing where it declares nothing; the built-in models stay in s and m/s. Checked on the
printed lines: the numbers followed by their unit (or by the next separator).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from vibroimpact.cli import main
from vibroimpact.models.general import GeneralModel, load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NUMBER = r"-?[0-9.]+(?:e[-+]?[0-9]+)?"


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _paper(tmp_path, units: str = "") -> Path:
    """paper_1dof.toml with a parameter mu (so the summary has a settling line) and units."""
    text = (EXAMPLES / "paper_1dof.toml").read_text()
    text = text.replace("R = 0.65 }", "R = 0.65, mu = 1e-3 }")
    if units:
        text = text.replace('delays = { T = "2*pi/w" }', f'delays = {{ T = "2*pi/w" }}\n{units}')
    path = tmp_path / "paper.toml"
    path.write_text(text)
    return path


def test_a_general_model_without_units_prints_none(capsys, tmp_path):
    """Times, impact velocities, the settling time: numbers without 's' or 'm/s'. (The
    settling line is the stop's position state's: it failed on a state count mismatch.)"""
    rc, out, err = run(capsys, "simulate", "--config", _paper(tmp_path), "--t-end", "40")
    assert rc == 0, err
    lines = out.splitlines()
    assert re.search(rf"t = 0 \.\. 40, {NUMBER} steps", lines[0]), lines[0]
    assert re.search(rf"last at t = {NUMBER} on x \(v- = {NUMBER}, v\+ = {NUMBER}\)$", lines[1])
    settle = next(ln for ln in lines if ln.startswith("settling time"))
    assert re.fullmatch(rf"settling time \(mu = 0.001\): x {NUMBER}", settle), settle
    assert not re.search(rf"{NUMBER} (s|m/s)\b", out), out


def test_a_general_model_prints_its_declared_units(capsys, tmp_path):
    """units = { t = "ms", v = "mm/ms" }: the times in ms, the impact velocities in mm/ms."""
    path = _paper(tmp_path, 'units = { t = "ms", x = "mm", v = "mm/ms" }')
    assert load_general_model(path).unit("t") == "ms"
    rc, out, err = run(capsys, "simulate", "--config", path, "--t-end", "40")
    assert rc == 0, err
    lines = out.splitlines()
    assert re.search(rf"t = 0 \.\. 40 ms, {NUMBER} steps", lines[0]), lines[0]
    assert re.search(rf"last at t = {NUMBER} ms on x .* v\+ = {NUMBER} mm/ms\)$", lines[1])
    settle = next(ln for ln in lines if ln.startswith("settling time"))
    assert re.fullmatch(rf"settling time \(mu = 0.001\): x {NUMBER} ms", settle), settle
    assert not re.search(rf"{NUMBER} (s|m/s)\b", out), out


def test_the_built_in_models_stay_in_seconds(capsys):
    rc, out, _ = run(capsys, "simulate", "--preset", "paper-1dof", "--t-end", "30")
    assert rc == 0
    assert re.search(rf"t = 0 \.\. 30 s, .*last at t = {NUMBER} s on x .* m/s\)", out, re.S)


@pytest.mark.parametrize(
    "units, words",
    [
        ('units = { y = "m" }', ["model.units.y", "not t or a state", "x, v"]),
        ("units = { t = 1 }", ["model.units.t", "short text", "1"]),
        ('units = "s"', ["model.units"]),
    ],
)
def test_bad_units_are_one_line_naming_the_field(capsys, tmp_path, units, words):
    rc, out, err = run(capsys, "simulate", "--config", _paper(tmp_path, units), "--t-end", "1")
    assert rc == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and "paper.toml" in err
    for w in words:
        assert w in err, (w, err)


def test_units_go_with_the_definition_and_from_functions(tmp_path):
    """The definition (what files store) keeps the units; from_functions takes them."""
    m = load_general_model(_paper(tmp_path, 'units = { t = "ms" }'))
    again = GeneralModel.from_dict(m.definition(), source=m.source)
    assert again == m and again.unit("t") == "ms" and again.unit("x") == ""
    f = GeneralModel.from_functions(
        lambda t, y, yd, p: (y.v, -p.k * y.x), states=["x", "v"], parameters={"k": 1.0},
        initial=[1.0, 0.0], units={"t": "min"},
    )  # fmt: skip
    assert f.unit("t") == "min" and f.definition()["model"]["units"] == {"t": "min"}
