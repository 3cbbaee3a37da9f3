"""The modes of a general model's run: ``Trajectory.modes()``, the JSON and the figure.

Checked against the motion itself: the soft stop (examples/soft_stop.toml) is in mode
'contact' exactly while x >= s (its events switch the mode where x - s changes sign), so
inside every 'contact' interval x >= s and inside every 'free' one x <= s, to the event
location's accuracy (1e-9 in x near the ends; the interiors are clear of it).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

import vibroimpact as vi
from vibroimpact import plot
from vibroimpact.cli import main
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_soft_stops_modes_follow_the_contact_condition(capsys):
    m = load_general_model(EXAMPLES / "soft_stop.toml")
    s = m.parameters()["s"]
    tr = vi.simulate(m, 20.0)
    modes = tr.modes()
    assert modes[0][0] == 0.0 and modes[-1][1] == 20.0
    assert all(a[1] == b[0] for a, b in zip(modes, modes[1:], strict=False))
    assert {mode for _, _, mode in modes} == {"free", "contact"}
    for a, b, mode in modes:
        t = np.linspace(a, b, 50)[1:-1]
        x = tr.state(t)[:, 0]
        assert np.all(x >= s - 1e-9) if mode == "contact" else np.all(x <= s + 1e-9)
    # the figure shades the contact intervals, the JSON lists them
    fig = plot.overview(tr)
    labels = [p.get_label() for p in fig.axes[0].patches]
    assert labels.count("mode contact") == 1 and len(fig.axes[0].patches) == sum(
        mode == "contact" for *_, mode in modes
    )
    rc = main(["simulate", "--config", str(EXAMPLES / "soft_stop.toml"), "--t-end", "20", "--json"])
    got = json.loads(capsys.readouterr().out)["modes"]
    assert rc == 0 and [(r["t_start"], r["t_end"], r["mode"]) for r in got] == list(modes)


def test_a_built_in_run_has_one_mode():
    tr = vi.simulate(vi.preset("paper-1dof"), 5.0)
    assert tr.modes() == ((0.0, 5.0, "free"),)
