"""The codes both engine twins share: event kinds, run status, hand-back reasons.

:class:`EventKind` names the kinds of :class:`~vibroimpact.trajectory.Event` (a ``str`` enum:
``kind == "contact"`` and saved files keep working). The integer codes below are what the numba
kernels (:mod:`._kernels`) return and record; numba freezes module globals into the compiled code,
so they are plain ints, and a change to this file must reach the kernels' on-disk cache: see
``_kernels.DEPENDENCY_HASH``.
"""

from __future__ import annotations

import enum

__all__ = [
    "EventKind",
    "NeedsPythonEngine",
    "MAX_CONTACTS",
    "REASONS",
    "RECORDED_EVENTS",
    "STEP_EVENTS",
]


class EventKind(enum.StrEnum):
    """The kind of a run's :class:`~vibroimpact.trajectory.Event`.

    The engine records IMPACT (as rows of the impact table), KICK, LOOP_ON, LOOP_OFF, STICK,
    SLIP, CONTACT, RELEASE and CHATTER; :func:`vibroimpact.analysis.find_grazing` adds GRAZING
    and NEAR_GRAZING after the run. USER is an event surface of a general model
    (:class:`~vibroimpact.models.general.GeneralModel`) that fired.
    """

    IMPACT = "impact"
    KICK = "kick"
    LOOP_ON = "loop_on"
    LOOP_OFF = "loop_off"
    STICK = "stick"
    SLIP = "slip"
    CONTACT = "contact"
    RELEASE = "release"
    CHATTER = "chatter"
    GRAZING = "grazing"
    NEAR_GRAZING = "near-grazing"
    USER = "event"


class NeedsPythonEngine(Exception):
    """The run needs the Python engine (see :mod:`vibroimpact.engine.compiled` for when).

    Parameters
    ----------
    reason : str
        Why the compiled engine hands the run back.
    t : float, optional
        The time the compiled run reached (None: it did not start).
    n_steps : int, optional
        The steps it had taken (None: it did not start).
    """

    def __init__(self, reason: str, t: float | None = None, n_steps: int | None = None) -> None:
        self.reason = reason
        self.t = t
        self.n_steps = n_steps
        where = "" if t is None else f" (at t = {t:.17g})"
        super().__init__(f"the compiled engine does not handle this run: {reason}{where}")


# --- run status (mapped to vibroimpact.Status by the wrapper) ---------------------------------
ST_SUCCESS = 0
ST_MAX_STEPS = 1
ST_UNDERFLOW = 2
ST_KICK_VIOLATION = 3  # a kick pushed the mass through a stop: the wrapper raises like Python
ST_NEEDS_PYTHON = 4  # the run needs what only the Python engine does (see REASONS)
ST_STALLED = 5  # a run of events without time advancing (the Python engine's guard)
ST_REJECTED = 6  # too many rejected steps in a row (the Python engine's STEP_UNDERFLOW)
ST_MAX_REJECTED = 7  # max_steps rejected steps in all (the Python engine's MAX_STEPS)
ST_DIVERGED = 8  # a non-finite state or interpolant after a step (integrator._finite)

# --- why the Python engine is needed (codes 1 and 2 are unused) --------------------------------
R_NONE = 0
R_BRACKET = 3  # impact bracket on real steps without a sign change (Python raises ValueError)
R_NOCONV = 4  # Brent's method did not converge in 100 iterations (Python raises RuntimeError)
R_NONFINITE = 5  # non-finite interpolant or event function (Python raises an error)
R_EIG = 6  # the eigenvalue solver failed (Python raises SimulationError)
R_CONTACTS = 7  # a contact mode the wrapper did not tabulate (compiled.contact_tables)
R_DIVERGED = 8  # not a hand-back: an event step overflowed (the run ends with ST_DIVERGED)

#: the most stops the compiled engine lets masses rest on at once (all such contact modes are
#: tabulated before the run: 1 + ns + ns (ns - 1) / 2 + ... of them)
MAX_CONTACTS = 3

#: the message of each hand-back reason
REASONS = {
    R_BRACKET: "an impact bracket on real steps without a sign change",
    R_NOCONV: "Brent's method did not converge",
    R_NONFINITE: "a non-finite interpolant or event function",
    R_EIG: "the eigenvalue solver failed",
    R_CONTACTS: (
        f"masses would rest on more than {MAX_CONTACTS} stops at once (fewer with over 29 "
        "stops), on two stops of one DOF, or on a stop beyond the 62nd (contact modes the "
        "compiled engine does not tabulate)"
    ),
}

# --- mode events as the kernels record them (RECORDED_EVENTS names them) -----------------------
EV_KICK = 0
EV_CONTACT = 1
EV_CHATTER = 2
EV_RELEASE = 3
EV_STICK = 4  # detail "friction e"
EV_SLIP = 5  # detail "friction e"
EV_REVERSE = 6  # a slip, detail "friction e reverses" (a stick refused: _Integrator.stick)
EV_LOOP_ON = 7
EV_LOOP_OFF = 8

#: the EventKind of each EV_* code
RECORDED_EVENTS = (
    EventKind.KICK,
    EventKind.CONTACT,
    EventKind.CHATTER,
    EventKind.RELEASE,
    EventKind.STICK,
    EventKind.SLIP,
    EventKind.SLIP,
    EventKind.LOOP_ON,
    EventKind.LOOP_OFF,
)

# --- the event a step ends at (find_event's name; STEP_EVENTS names them) ----------------------
EVN_NONE = 0
EVN_IMPACT = 1
EVN_TOUCHDOWN = 2
EVN_RELEASE = 3
EVN_STICK = 4
EVN_SLIP = 5
EVN_LOOP_ON = 6

#: the name of each EVN_* code, as the Python engine's find_event returns it
STEP_EVENTS = {
    EVN_IMPACT: "impact",
    EVN_TOUCHDOWN: "touchdown",
    EVN_RELEASE: "release",
    EVN_STICK: "stick",
    EVN_SLIP: "slip",
    EVN_LOOP_ON: "loop_on",
}
