"""The Event contract of issue 12: EventKind.USER and the fields of a general model's events."""

import dataclasses

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.engine.codes import EventKind


def test_user_kind_is_the_string_event():
    assert EventKind.USER == "event"
    assert vi.Event(1.0, "event", "hit").kind is EventKind.USER


def test_new_fields_default_empty_so_old_events_stay_valid():
    ev = vi.Event(1.0, "release", "stop 0")
    assert (ev.name, ev.mode_before, ev.mode_after, ev.y_before, ev.y_after) == (
        "",
        "",
        "",
        (),
        (),
    )
    assert dataclasses.astuple(ev)[:3] == (1.0, EventKind.RELEASE, "stop 0")


def test_states_become_tuples_of_floats():
    ev = vi.Event(
        0.5,
        EventKind.USER,
        "hit",
        name="hit",
        mode_before="free",
        mode_after="contact",
        y_before=np.array([1.0, -2.0]),
        y_after=[1, 3],
    )
    assert ev.y_before == (1.0, -2.0) and ev.y_after == (1.0, 3.0)
    assert all(type(v) is float for v in ev.y_before + ev.y_after)
    assert (ev.mode_before, ev.mode_after) == ("free", "contact")
    hash(ev)  # frozen and hashable: tuples, not arrays
    with pytest.raises(dataclasses.FrozenInstanceError):
        ev.name = "other"  # type: ignore[misc]
