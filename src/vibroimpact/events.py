"""Events of a run: what happened, when, and to which element (data only)."""

from __future__ import annotations

from dataclasses import dataclass

from .engine.codes import EventKind

__all__ = ["Event", "EventKind"]


@dataclass(frozen=True)
class Event:
    """A discrete event of a run.

    ``kind`` is an :class:`~vibroimpact.engine.codes.EventKind` (a ``str`` enum, so
    ``ev.kind == "contact"`` holds): IMPACT, KICK, LOOP_ON, LOOP_OFF, STICK, SLIP, CONTACT,
    RELEASE, CHATTER (recorded by the engine), USER (an event of a general model) or GRAZING,
    NEAR_GRAZING (found after the run by :func:`vibroimpact.analysis.find_grazing`); a string
    naming one of them is converted. ``detail`` says which element ('stop 0', 'friction 1',
    'dof 0', ...; for a USER event, the event's name).

    The engine's mode events: 'contact' (a plastic impact, or a mass lying on a stop that
    touches down, comes to rest on stop j), 'chatter' (a chatter sequence ends: the mass rests
    on stop j; dated at the sequence's accumulation point, see :mod:`vibroimpact.engine.chatter`),
    'release' (it leaves stop j: the contact force changes sign, or a kick moves it),
    'stick' (friction element e sticks), 'slip' (it slips again; 'friction e reverses': it did
    not stick, its slip direction reversed).

    The fields after ``detail`` describe an event of a general model (empty otherwise):
    ``name`` the event's name, ``mode_before`` and ``mode_after`` the mode names around it,
    ``y_before`` and ``y_after`` the full state just before and just after its jump map
    (tuples of floats, converted on construction).

    Examples
    --------
    >>> ev = Event(2.5, "event", "hit", name="hit", y_before=[1, -2], y_after=[1, 1.5])
    >>> ev.kind is EventKind.USER, ev.y_after
    (True, (1.0, 1.5))
    """

    t: float
    kind: EventKind
    detail: str = ""
    name: str = ""
    mode_before: str = ""
    mode_after: str = ""
    y_before: tuple[float, ...] = ()
    y_after: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.kind, EventKind):
            object.__setattr__(self, "kind", EventKind(self.kind))
        for field in ("y_before", "y_after"):
            value = getattr(self, field)
            if not (isinstance(value, tuple) and all(type(v) is float for v in value)):
                object.__setattr__(self, field, tuple(float(v) for v in value))
