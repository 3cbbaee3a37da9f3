"""``vibroimpact orbit --config MODEL.toml``: the periodic orbit of a general model.

The orbit of the model's own equations (:mod:`vibroimpact.analysis.general`): when every
delay is a multiple of the period (or there is none), Newton shooting over the event sequence
(:func:`~vibroimpact.analysis.general.find_general_orbit`), its Floquet multipliers with the
delays frozen and, when the model has delays, the delayed spectrum
(:func:`~vibroimpact.analysis.general.general_delayed_spectrum`); otherwise the collocated
orbit of the delay equation (:func:`~vibroimpact.analysis.general.find_dde_orbit`) and its
multipliers under the delays. The shooting starts from the last period of a run of the model
(``--transient-periods N``) or from ``--guess T:Y1,..,Yn[:EVENT[:MODE]]``, once per event of the
period (:func:`parse_general_guess`: the general form of the built-in models' ``--guess``).
``--out FILE.nc`` writes the orbit (``vi.load`` reads it, the
model included), ``--plot FILE.png`` draws it (:func:`vibroimpact.plot.general_orbit`).

JSON: ``{"model", "source", "states", "parameters", "method": "shooting" | "collocation",
"period", "k", "autonomous", "orbit": {"t", "events": [{"t", "t_in_period", "name", "mode_before",
"mode_after", "y_before", "y_after", "speed", "duration"}], "admissible", "margin",
"closest", "residual", "iterations"}, "multipliers": {"paper_formula": null, "impact_map",
"impact_map_abs_max", "nontrivial"}, "stable_without_loop", "delay_multiples", "delayed":
null | {"rate", "rate_error", "radius_A", "radius_B", "pattern", "multipliers_A",
"multipliers_B", "N", "stable"}, "stable", "collocation": null | {"N", "levels", "pieces",
"residual", "iterations"}, "out", "plot", "version"}`` (schema in ``docs/cli.md``).
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from .._version import __version__
from ..errors import ParameterError, VibroimpactError
from .common import (
    CommandError,
    check_not_finished,
    check_outputs,
    complex_list,
    delayed_data,
    print_json,
)

__all__ = [
    "general_orbit",
    "general_orbit_summary",
    "parse_general_guess",
    "run_general_orbit",
    "period_argument",
    "refuse_general_only_options",
    "analysis_error",
    "ANALYSIS_ERRORS",
]

#: What an analysis of a general model raises when it cannot analyse it: the package's errors,
#: and a numerical failure inside scipy (a root finder that does not converge, a singular
#: matrix), which becomes one line too.
ANALYSIS_ERRORS = (VibroimpactError, RuntimeError, ArithmeticError, np.linalg.LinAlgError)

#: Options of ``orbit`` and ``continue`` that only general models take (dest, flag).
GENERAL_ONLY = (
    ("period", "--period"),
    ("k", "--k"),
    ("transient_periods", "--transient-periods"),
)


def period_argument(text: str | None) -> float | str | None:
    """Return ``--period`` as a number when it is one, else the expression (None stays None).

    Parameters
    ----------
    text : str or None
        The option's value: a number or an expression of the model's parameters and delays.

    Returns
    -------
    float, str or None
    """
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        return text


def refuse_general_only_options(args: argparse.Namespace, command: str, extra=()) -> None:
    """Refuse, for a built-in model, the options only general models take.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    command : str
        The subcommand, for the message.
    extra : sequence of (dest, flag)
        More such options of this subcommand.
    """
    given = [flag for dest, flag in (*GENERAL_ONLY, *extra) if getattr(args, dest, None)]
    if given:
        raise CommandError(
            f"{command}: {', '.join(given)} {'is' if len(given) == 1 else 'are'} for general "
            'models only (--config with a [model] table of type "general")'
        )


def analysis_error(model: Any, command: str, exc: Exception) -> CommandError:
    """Return the one-line error of an analysis that failed on a general model.

    The line names the file (the model's source), says that it is the general model's
    analysis, and gives the analysis' own reason (which names the field: an event, a delay,
    a parameter).

    Parameters
    ----------
    model : GeneralModel
    command : str
        The subcommand.
    exc : Exception
        The analysis' error.

    Returns
    -------
    CommandError
    """
    where = model.source or "the config"
    why = str(exc) if isinstance(exc, VibroimpactError) else f"{type(exc).__name__}: {exc}"
    if not isinstance(exc, VibroimpactError):
        why = f"the numerical analysis failed ({why})"
    return CommandError(f"{where}: {command} of the general model: {why}")


def _delays_are_multiples(exc: ParameterError) -> bool:
    """Whether ``exc`` is the shooting's refusal of a delay that is not a multiple of P."""
    return exc.name == "delay" and "find_dde_orbit" in str(exc.valid)


GUESS_FORM = "T:Y1,..,Yn[:EVENT[:MODE]]"


def _guess_period(model: Any, period: float | str | None, k: int) -> tuple[float, bool]:
    """The orbit's period k P at the model's values, and whether the model is autonomous.

    For an autonomous model the period is ``period``'s estimate (NaN when not given).
    """
    from ..analysis.general import GeneralShooting

    try:
        sh = GeneralShooting(model, period, k, autonomous_ok=True)
    except ParameterError as exc:
        if _delays_are_multiples(exc):
            raise _no_shooting_guess(exc) from None
        raise
    return float(sh.period), bool(sh.autonomous)


def _no_shooting_guess(exc: ParameterError) -> ParameterError:
    """The refusal of a guess for a model whose orbit is collocated, not shot."""
    return ParameterError(
        "guess", "(given)",
        "--guess starts the shooting, which needs every delay to be a multiple of the "
        f"period ({exc.valid}); this model's orbit is the collocated orbit of the delay "
        "equation, found from a run of the model (--transient-periods N)",
    )  # fmt: skip


def parse_general_guess(
    items: list[str], model: Any, period: float | str | None = None, k: int = 1
) -> dict[str, Any] | None:
    """Parse ``--guess`` values into the guess of :func:`find_general_orbit`'s shooting.

    The general form of the built-in ``--guess T:X1,..,V1,..[:STOP]``: one item per event of
    the orbit's period, in time order, each ``T:Y1,..,Yn[:EVENT[:MODE]]``: the event's time
    T (the first in [0, k P), each next one after the one before, within one period of the
    first), the whole state just before it (the n states in the model's order), the
    event's name (default: the model's first event) and the mode after it (default: the
    event's own mode switch, else the mode in force before it; the first event follows the
    initial mode). A model without events takes one item ``Y1,..,Yn``: the orbit's state at
    t = 0 (in the initial mode).

    Parameters
    ----------
    items : list of str
        The ``--guess`` values (empty: no guess).
    model : GeneralModel
    period : float, str or None
        The forcing period (``--period``); for an autonomous model the estimate of its period,
        which a guess needs.
    k : int
        Forcing periods per orbit period.

    Returns
    -------
    dict or None
        ``{"t", "y_minus", "events", "modes"}`` (with ``"period"`` for an autonomous model),
        ``{"y"}`` for a model without events, or None when ``items`` is empty.

    Raises
    ------
    ParameterError
        Naming ``guess``, the item and the valid form: the number of values, a time outside
        [0, k P) or not after the one before, an unknown event or mode, an event not active in
        the mode before it.
    """
    if not items:
        return None
    n, states = model.n_states, ", ".join(model.states)
    names, modes = [ev.name for ev in model.events], list(model.mode_names)
    if not names:
        valid = (
            f"must be --guess Y1,..,Yn with the {n} states ({states}) at t = 0: the model has "
            "no events, so its orbit is one state"
        )
        if len(items) != 1:
            raise ParameterError("guess", items, valid + " (give it once)")
        try:
            y = [float(v) for v in items[0].split(",")]
        except ValueError:
            raise ParameterError("guess", items[0], valid) from None
        if len(y) != n or not all(math.isfinite(v) for v in y):
            raise ParameterError("guess", items[0], valid)
        return {"y": y}
    P, autonomous = _guess_period(model, period, k)
    if math.isnan(P):
        raise ParameterError(
            "guess", items,
            "an autonomous model's guess needs --period, the estimate of its orbit's period",
        )  # fmt: skip
    valid = (
        f"must be --guess {GUESS_FORM}: the time T (in [0, {P:.10g}) for the first) of an "
        f"event of the orbit's period, the {n} states ({states}) just before it, optionally "
        f"the event's name ({', '.join(names)}) and the mode after it ({', '.join(modes)}); "
        "once per event, in time order"
    )
    tt: list[float] = []
    ys, evs, after = [], [], []
    current = modes[0]
    for item in items:
        parts = item.split(":")
        if not 2 <= len(parts) <= 4:
            raise ParameterError("guess", item, valid)
        try:
            t = float(parts[0])
            y = [float(v) for v in parts[1].split(",")]
        except ValueError:
            raise ParameterError("guess", item, valid) from None
        name = parts[2] if len(parts) > 2 else names[0]
        if name not in names:
            raise ParameterError("guess", item, f"EVENT must be one of {', '.join(names)}")
        ev = model.events[names.index(name)]
        mode = parts[3] if len(parts) > 3 else (ev.mode or current)
        if mode not in modes:
            raise ParameterError("guess", item, f"MODE must be one of {', '.join(modes)}")
        if len(y) != n or not all(math.isfinite(v) for v in [t, *y]):
            raise ParameterError("guess", item, valid)
        if not (tt[-1] < t < tt[0] + P if tt else 0.0 <= t < P):
            raise ParameterError(
                "guess", item,
                f"T must be in [0, {P:.10g}) for the first event, then after the one before "
                "and less than one period after the first",
            )  # fmt: skip
        tt.append(t)
        ys.append(y)
        evs.append(name)
        after.append(mode)
        current = mode
    for j, name in enumerate(evs):  # the mode before event j is the one after event j - 1
        active = model.events[names.index(name)].modes
        if active and after[j - 1] not in active:
            raise ParameterError(
                "guess", items[j],
                f"the event {name!r} is active in the mode(s) {', '.join(active)}, and the "
                f"mode before it is {after[j - 1]!r} here (give :MODE after the event before)",
            )  # fmt: skip
    guess: dict[str, Any] = {"t": tt, "y_minus": ys, "events": evs, "modes": after}
    if autonomous:
        guess["period"] = P
    return guess


def general_orbit(
    model: Any,
    period: float | str | None = None,
    k: int = 1,
    transient_periods: int | None = None,
    guess: dict[str, Any] | None = None,
) -> Any:
    """Return the model's orbit: a GeneralOrbit by shooting, else a DDEOrbit by collocation.

    Shooting when every delay is a multiple of the period (or there is none); collocation of
    the delay equation otherwise (``k`` must then be 1: the period is the forcing's).

    Parameters
    ----------
    model : GeneralModel
    period : float, str or None
        The forcing period (or its expression), by default read from the equations.
    k : int
        Forcing periods per orbit period.
    transient_periods : int, optional
        Periods simulated for the guess (the analyses' defaults: 100, 200 for collocation).
    guess : dict, optional
        The shooting's start (:func:`parse_general_guess`) instead of a run of the model;
        refused when the orbit needs the collocation.

    Returns
    -------
    GeneralOrbit or DDEOrbit
    """
    from ..analysis.general import find_dde_orbit, find_general_orbit

    kw: dict[str, Any] = (
        {} if transient_periods is None else {"transient_periods": transient_periods}
    )
    if guess is not None:
        kw["guess"] = guess
    try:
        return find_general_orbit(model, period=period, k=k, **kw)
    except ParameterError as exc:
        if not _delays_are_multiples(exc):
            raise
        if guess is not None:
            raise _no_shooting_guess(exc) from None
        if k != 1:
            raise ParameterError(
                "k", k, f"1 for a delay that is not a multiple of the period ({exc.valid})"
            ) from None
    return find_dde_orbit(model, period, **kw)


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _named(model: Any, y: Any) -> dict[str, float]:
    return {s: float(v) for s, v in zip(model.states, y, strict=True)}


def _event_rows(orbit: Any, speeds: Any, durations: Any) -> list[dict[str, Any]]:
    m = orbit.n_events
    P = float(orbit.period)
    return [
        {
            "t": float(orbit.t[j]),
            "t_in_period": float(orbit.t[j] % P),
            "name": orbit.events[j],
            "mode_before": orbit.modes[j - 1],
            "mode_after": orbit.modes[j],
            "y_before": _named(orbit.model, orbit.y_minus[j]),
            "y_after": _named(orbit.model, orbit.y_plus[j]),
            "speed": None if speeds is None else float(speeds[j]),
            "duration": float(durations[j]),
        }
        for j in range(m)
    ]


def _spectrum(orbit: Any, N: int) -> Any:
    """The orbit's delayed spectrum (None for a shooting orbit of a model without delays)."""
    from ..analysis.general import general_delayed_spectrum

    if hasattr(orbit, "monodromy"):
        return general_delayed_spectrum(orbit, N=N) if orbit.delay_multiples else None
    return general_delayed_spectrum(orbit)


def _shooting_summary(orbit: Any, spec: Any) -> dict[str, Any]:
    mu = orbit.multipliers
    finite = bool(np.all(np.isfinite(mu)))
    name, tm = orbit.info.get("closest", (None, math.nan))
    out: dict[str, Any] = {
        "method": "shooting",
        "period": orbit.period,
        "k": orbit.k,
        "autonomous": orbit.autonomous,
        "orbit": {
            "t": orbit.t.tolist(),
            "events": _event_rows(orbit, orbit.speeds, orbit.durations),
            "admissible": orbit.admissible,
            "margin": _finite(orbit.margin),
            "closest": {"event": name, "t": _finite(tm) if tm is not None else None},
            "residual": orbit.residual,
            "iterations": orbit.info.get("iterations"),
        },
        "multipliers": {
            "paper_formula": None,
            "impact_map": complex_list(mu),
            "impact_map_abs_max": float(np.abs(mu).max()) if finite else None,
            "nontrivial": complex_list(orbit.nontrivial_multipliers),
        },
        "stable_without_loop": orbit.stable if finite else None,
        "delay_multiples": list(orbit.delay_multiples),
        "delayed": None,
        "collocation": None,
    }
    if spec is not None:
        out["delayed"] = delayed_data(spec)
    verdict = out["delayed"]["stable"] if out["delayed"] else out["stable_without_loop"]
    out["stable"] = verdict
    return out


def _collocation_summary(orbit: Any, spec: Any) -> dict[str, Any]:
    P = orbit.period
    ends = np.append(orbit.t[1:], orbit.t[0] + P)
    return {
        "method": "collocation",
        "period": P,
        "k": 1,
        "autonomous": False,
        "orbit": {
            "t": orbit.t.tolist(),
            "events": _event_rows(orbit, None, ends - orbit.t),
            "admissible": None,
            "margin": None,
            "closest": None,
            "residual": orbit.residual,
            "iterations": orbit.iterations,
        },
        "multipliers": {
            "paper_formula": None,
            "impact_map": None,
            "impact_map_abs_max": None,
            "nontrivial": None,
        },
        "stable_without_loop": None,
        "delay_multiples": None,
        "delayed": delayed_data(spec),
        "stable": spec.stable,
        "collocation": {
            "N": orbit.N,
            "levels": orbit.problem.L,
            "pieces": int(orbit.values.shape[0]),
            "residual": orbit.residual,
            "iterations": orbit.iterations,
        },
    }


def general_orbit_summary(orbit: Any, N: int = 24, spectrum: Any = None) -> dict[str, Any]:
    """Return everything ``vibroimpact orbit`` reports on a general model's orbit, as data.

    Parameters
    ----------
    orbit : GeneralOrbit or DDEOrbit
    N : int
        Chebyshev degree of the delayed spectrum of a shooting orbit.
    spectrum : DelayedSpectrum, optional
        The orbit's delayed spectrum, if already computed.

    Returns
    -------
    dict
        The JSON of the module doc without ``out``, ``plot`` and ``version``.
    """
    model = orbit.model
    head = {
        "model": type(model).__name__,
        "source": str(model.source),
        "states": list(model.states),
        "parameters": model.parameters(),
    }
    spec = spectrum if spectrum is not None else _spectrum(orbit, N)
    if hasattr(orbit, "monodromy"):
        return {**head, **_shooting_summary(orbit, spec)}
    return {**head, **_collocation_summary(orbit, spec)}


def _print_summary(out: dict[str, Any]) -> None:
    o = out["orbit"]
    print(
        f"{out['source'] or out['model']}: {out['method']} orbit, period P = "
        f"{out['period']:.10g}, {len(o['events'])} events per period"
    )
    for e in o["events"]:
        speed = "" if e["speed"] is None else f", speed {e['speed']:.6g}"
        print(
            f"  {e['name']} at t = {e['t']:.10g} ({e['mode_before']} -> {e['mode_after']}{speed})"
        )
    mu = out["multipliers"]
    if mu["impact_map"] is not None and mu["impact_map_abs_max"] is not None:
        frozen = " (delays frozen)" if out["delay_multiples"] else ""
        print(f"  Floquet multipliers{frozen}: |mu|max = {mu['impact_map_abs_max']:.6g}")
    if out["delayed"]:
        d = out["delayed"]
        print(f"  delayed spectrum: rate per period {d['rate']:.6g}")
    print(f"  stable: {out['stable']}")
    for key in ("out", "plot"):
        if out[key] is not None:
            print(f"wrote {out[key]}")


def run_general_orbit(args: argparse.Namespace, model: Any) -> int:
    """Run ``vibroimpact orbit`` on a general model; return 0.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options of ``orbit``.
    model : GeneralModel
        The model (``--set`` applied).

    Returns
    -------
    int
    """
    from .progress import compile_notice, working

    if args.out is not None and not args.out.lower().endswith(".nc"):
        raise ParameterError("out", args.out, "unsupported file type: must end in .nc")
    check_outputs(args.out, args.plot)
    check_not_finished(args.out, args.force)
    try:
        with compile_notice(general=True), working("orbit"):
            period, k = period_argument(args.period), 1 if args.k is None else args.k
            guess = parse_general_guess(args.guess, model, period, k)
            orbit = general_orbit(model, period, k, args.transient_periods, guess)
            spec = _spectrum(orbit, args.N)
            out = general_orbit_summary(orbit, spectrum=spec)
    except ANALYSIS_ERRORS as exc:  # no orbit, a refused model, a guess run that failed
        raise analysis_error(model, "orbit", exc) from None
    if args.out is not None:
        orbit.save(args.out)
    if args.plot is not None:
        from ..plot import general_orbit as draw
        from ..plot import save_figure

        save_figure(draw(orbit, spectrum=spec), args.plot, dpi=120)
    out.update({"out": args.out, "plot": args.plot, "version": __version__})
    if args.json:
        print_json(out)
    else:
        _print_summary(out)
    return 0
