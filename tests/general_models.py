"""General models (issue 12) shared by the general-engine tests, as the dicts a TOML gives."""

from __future__ import annotations

import copy

from vibroimpact.models.general import GeneralModel


def model(definition: dict, **params: float) -> GeneralModel:
    """The GeneralModel of ``definition`` with some parameter values changed."""
    d = copy.deepcopy(definition)
    d["model"]["parameters"].update(params)
    return GeneralModel.from_dict(d, source="test")


#: a forced oscillator with a delayed term and two modes; 'rise' (x crosses b upwards in mode
#: 'low') scales the velocity by e without reversing it and switches to 'high' (another
#: stiffness and forcing); 'fall' (x crosses -b downwards in 'high') switches back
MODE_SWITCH = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"k": 1.0, "c": 0.05, "a": 0.1, "F": 0.6, "w": 1.3, "b": 0.3, "e": 0.8},
        "delays": {"d": "1.7"},
        "modes": {"low": {}, "high": {"k": 1.5, "F": 0.8}},
        "rhs": {"x": "v", "v": "-k*x - c*v + a*x(t - d) + F*cos(w*t)"},
        "events": [
            {
                "name": "rise",
                "surface": "x - b",
                "direction": 1,
                "modes": ["low"],
                "jump": {"v": "e*v"},
                "mode": "high",
            },
            {"name": "fall", "surface": "x + b", "direction": -1, "modes": ["high"], "mode": "low"},
        ],
    },
    "initial": {"state": {"x": 0.0, "v": 0.0}},
}

#: a ball dropped from h0 onto a table at x = 0 under gravity g (the stop is below: side -1)
BALL = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"g": 9.81, "R": 0.5, "A": 0.0, "w": 1.0},
        "rhs": {"x": "v", "v": "-g + A*sin(w*t)"},
        "events": [
            {
                "name": "bounce",
                "surface": "x",
                "direction": -1,
                "jump": {"v": "-R*v"},
                "impact": {"position": "x", "velocity": "v", "stop": "0"},
            }
        ],
    },
    "initial": {"state": {"x": 1.0, "v": 0.0}},
}

#: free flight upwards under gravity; the run ends where x reaches H
FLIGHT = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {"g": 9.81, "H": 2.0},
        "rhs": {"x": "v", "v": "-g"},
        "events": [{"name": "top", "surface": "x - H", "direction": 1, "terminal": True}],
    },
    "initial": {"state": {"x": 0.0, "v": 10.0}},
}

#: a Duffing impact oscillator with two delays (a loop over the period, a term at t - 0.5), a
#: rigid stop and a non-impact event that scales the velocity
DUFFING = {
    "model": {
        "type": "general",
        "states": ["x", "v"],
        "parameters": {
            "c": 0.02,
            "a": 8.0,
            "b": 50.0,
            "P0": 0.02,
            "w": 2.8,
            "Q": -0.01,
            "s": 0.003,
            "R": 0.65,
            "K": 20.0,
            "e": 0.9,
        },  # fmt: skip
        "delays": {"T": "2*pi/w"},
        "rhs": {
            "x": "v",
            "v": "-c*v - a*x - b*x**3 + P0*cos(w*t) + Q*(v - v(t - T)) + K*(x(t - 0.5) - x)",
        },
        "events": [
            {
                "name": "impact",
                "surface": "x - s",
                "direction": 1,
                "jump": {"v": "-R*v"},
                "impact": {"position": "x", "velocity": "v", "stop": "s"},
            },
            {"name": "slow", "surface": "v + 0.001", "direction": -1, "jump": {"v": "e*v"}},
        ],
    },
    "initial": {"state": {"x": 0.0, "v": 0.0}},
}
