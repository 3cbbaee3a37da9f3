"""``--guess`` for general models in ``vibroimpact orbit`` and ``vibroimpact continue``.

The general form of the built-in ``--guess T:X1,..,V1,..[:STOP]``: ``T:Y1,..,Yn[:EVENT[:MODE]]``
once per event of the period (the event's time, the whole state just before it, which event,
the mode after it). The orbit found from a guess through the CLI is the orbit the API finds from
the same guess (``find_general_orbit(model, guess={...})``, the same computation: the JSON holds
the floats exactly, so the comparison is exact), and for the paper's 1-DOF model, started from
the built-in closed form's impact, it is that closed-form orbit (eq. (5); the shooting converges
to 1e-11 scaled: 1e-9 s and m/s allowed, as in tests/unit/test_cli_general_analysis.py). A bad
guess is one line naming ``guess``, the item and the valid form or range, exit code 2.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.analysis.general import find_general_orbit
from vibroimpact.cli import main
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PAPER, SOFT = EXAMPLES / "paper_1dof.toml", EXAMPLES / "soft_stop.toml"


def run(capsys, *argv):
    rc = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return rc, out, err


def _closed_form_guess():
    """The built-in paper model's admissible closed-form impact: (t, v_minus, stop s)."""
    model = vi.preset("paper-1dof")
    b = next(b for b in an.periodic_orbit_closed_form(model) if b.admissible)
    return float(b.t_impact), float(b.v_minus), float(model.s)


def _rows(out: dict):
    ev = out["orbit"]["events"]
    return [e["t"] for e in ev], [list(e["y_before"].values()) for e in ev]


def test_an_orbit_from_a_guess_is_the_apis_orbit_from_it_and_the_closed_form(capsys):
    """paper_1dof.toml from the closed form's impact, moved by 1e-3 s and 1e-4 m/s."""
    t, v, s = _closed_form_guess()
    tg, vg = t + 1e-3, v + 1e-4
    rc, out, err = run(capsys, "orbit", "--config", PAPER, "--guess", f"{tg!r}:{s!r},{vg!r}",
                       "--json")  # fmt: skip
    assert rc == 0, err
    got = json.loads(out)
    api = find_general_orbit(
        load_general_model(PAPER),
        guess={"t": [tg], "y_minus": [[s, vg]], "events": ["impact"], "modes": ["default"]},
    )
    times, states = _rows(got)
    assert times == api.t.tolist() and states == api.y_minus.tolist()
    assert got["orbit"]["iterations"] == api.info["iterations"]
    assert abs(times[0] - t) < 1e-9 and abs(states[0][1] - v) < 1e-9 and states[0][0] == s


def test_a_guess_of_two_events_with_their_modes_gives_the_apis_orbit(capsys):
    """soft_stop.toml (touch -> contact, leave -> free): the modes default to the events'
    switches, and the same orbit when given; the guess is the API orbit's events moved."""
    model = load_general_model(SOFT)
    want = find_general_orbit(model)
    moved = [
        (float(t) + 0.01, [float(y[0]), float(y[1]) + 0.01])
        for t, y in zip(want.t, want.y_minus, strict=True)
    ]
    items = [f"{t!r}:{y[0]!r},{y[1]!r}:{e}" for (t, y), e in zip(moved, want.events, strict=True)]
    rc, out, err = run(capsys, "orbit", "--config", SOFT, *sum((["--guess", g] for g in items), []),
                       "--json")  # fmt: skip
    assert rc == 0, err
    api = find_general_orbit(
        model,
        guess={"t": [t for t, _ in moved], "y_minus": [y for _, y in moved],
               "events": list(want.events), "modes": list(want.modes)},
    )  # fmt: skip
    got = json.loads(out)
    assert _rows(got) == (api.t.tolist(), api.y_minus.tolist())
    assert [e["mode_after"] for e in got["orbit"]["events"]] == list(want.modes)
    np.testing.assert_allclose(api.t, want.t, rtol=0, atol=1e-9)
    with_modes = [f"{g}:{m}" for g, m in zip(items, want.modes, strict=True)]
    rc, out2, _ = run(capsys, "orbit", "--config", SOFT,
                      *sum((["--guess", g] for g in with_modes), []), "--json")  # fmt: skip
    assert rc == 0 and _rows(json.loads(out2)) == _rows(got)


def test_continue_starts_from_the_guessed_orbit(capsys):
    """The branch's first point is the orbit found from the guess (the API's, exactly)."""
    t, v, s = _closed_form_guess()
    tg = t + 1e-3
    rc, out, err = run(capsys, "continue", "--config", PAPER, "--param", "R", "--to", "0.64",
                       "--max-steps", "3", "--no-delayed", "--guess", f"{tg!r}:{s!r},{v!r}",
                       "--json")  # fmt: skip
    assert rc in (0, 1), err
    got = json.loads(out)
    api = find_general_orbit(
        load_general_model(PAPER),
        guess={"t": [tg], "y_minus": [[s, v]], "events": ["impact"], "modes": ["default"]},
    )
    assert got["branch"]["t_event"][0] == api.t.tolist()
    assert list(got["branch"]["y_minus"][0][0].values()) == api.y_minus[0].tolist()


@pytest.mark.parametrize(
    "command, guesses, words",
    [
        ("orbit", ["1:0.1"], ["'guess'", "'1:0.1'", "T:Y1,..,Yn", "2 states (x, v)"]),
        ("orbit", ["1:0.2,x"], ["'guess'", "'1:0.2,x'", "T:Y1,..,Yn"]),
        ("orbit", ["9:0.2,0.3:touch", "9.5:0.2,-0.3:leave"], ["'9:0.2,0.3:touch'",
                                                               "[0, 4.48798950"]),
        ("orbit", ["1:0.2,0.3:touch", "0.5:0.2,-0.3:leave"], ["'0.5:0.2,-0.3:leave'",
                                                              "after the one before"]),
        ("orbit", ["1:0.2,0.3:bump"], ["'1:0.2,0.3:bump'", "touch, leave"]),
        ("orbit", ["1:0.2,0.3:touch:stuck"], ["'1:0.2,0.3:touch:stuck'", "free, contact"]),
        ("orbit", ["1:0.2,0.3:touch"], ["'touch'", "free", "mode before it is 'contact'"]),
        ("continue", ["1:0.1"], ["'guess'", "'1:0.1'", "T:Y1,..,Yn"]),
    ],
)  # fmt: skip
def test_a_bad_guess_is_one_line_naming_it_and_the_valid_form(capsys, command, guesses, words):
    """Shape, number, range and order of the times, event and mode names, the event's modes."""
    extra = ["--param", "F", "--to", "0.4"] if command == "continue" else []
    rc, out, err = run(capsys, command, "--config", SOFT, *extra,
                       *sum((["--guess", g] for g in guesses), []))  # fmt: skip
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert (
        len(lines) == 1
        and lines[0].startswith("vibroimpact: error: ")
        and "soft_stop.toml" in lines[0]
    ), err
    for w in words:
        assert w in lines[0], (w, lines[0])


def test_a_guess_is_refused_where_the_orbit_is_collocated_and_for_built_in_continue(capsys):
    """A delay that is not a multiple of the period: no shooting to start; and the built-in
    models' continue has no --guess."""
    rc, _, err = run(capsys, "orbit", "--config", EXAMPLES / "duffing_impact_delay.toml",
                     "--guess", "1:0.1,0.2")  # fmt: skip
    assert rc == 2 and "'guess'" in err and "collocat" in err and "--transient-periods" in err
    rc, _, err = run(capsys, "continue", "--preset", "paper-1dof", "--param", "q", "--to", "0",
                     "--guess", "1:0.1")  # fmt: skip
    assert rc == 2 and "--guess" in err and "general models" in err
