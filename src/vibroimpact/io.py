"""Saving and loading results: NetCDF (complete, reloadable) and CSV (a sampled time history).

The NetCDF file (``.nc``, written with xarray's ``h5netcdf`` engine) holds everything a
:class:`~vibroimpact.Trajectory` is made of: the step arrays and interpolant coefficients, the
initial history (the constant state, or the periodic orbit the run started on, as data), the
impact table, the loop's intervals, the events, the status, the system it integrated
(matrices, stops, friction, delay) and the provenance attributes of
:func:`vibroimpact.serialize.provenance` (format, version, the model's class and parameters).
:func:`load_trajectory` rebuilds a Trajectory that evaluates exactly as the one saved (all
floats are stored as float64, unrounded).

A general model's run (:class:`~vibroimpact.models.general.GeneralModel`, layout 3) has no
LinearSystem: its file holds the same steps and impacts, every event with its user fields
(name, modes before and after, states before and after), the tabulated history of the run
(when it is not constant) and, in the provenance attributes, the model's equations
(``model_definition``, see :mod:`vibroimpact.serialize`), from which :func:`load_trajectory`
rebuilds the model: loaded, it equals the model that was saved.

:func:`load` reads any result file the package writes: it dispatches on the file's ``format``
attribute to the loader of that kind of result (a trajectory, a continuation branch, ...).

The CSV export is for people and other tools: a time history sampled ``n_per_period`` times per
excitation period, with the parameters in a ``#`` comment header, and the impacts in a second
file ``<stem>_impacts.csv``. It cannot be loaded back. For a general model the columns are the
model's states and its mode, the user events go to ``<stem>_events.csv``, and the header holds
the model's definition, from which :func:`model_from_csv` rebuilds the model.

Every write is atomic (:func:`atomic_path`): the data go to a hidden temporary file
``.NAME.PID.XXXXXXXX.tmp.SUFFIX`` in the target's directory that replaces the target only once
complete; on any error the temporary file is removed and nothing partial is left behind. SIGINT
and SIGTERM arriving during the write take effect once it is complete, so an interruption
never leaves a temporary file and never interrupts the NetCDF library mid-close. A process
killed outright (SIGKILL, the OOM killer) cannot clean up: its temporary files are removed by
the next process that writes into the same directory (only files of this naming whose writer no
longer runs and that are older than the process that removes them).
"""

from __future__ import annotations

import importlib
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError, check_int
from .files import atomic_path, atomic_paths, remove_stale_temporaries
from .serialize import dumps, model_parameters, provenance, rebuild_model
from .signals import signals_deferred

__all__ = [
    "save",
    "load",
    "load_trajectory",
    "save_netcdf",
    "save_csv",
    "atomic_path",
    "signals_deferred",
    "remove_stale_temporaries",
    "impacts_csv_path",
    "events_csv_path",
    "model_from_csv",
    "write_netcdf",
    "save_kept_run",
    "load_kept_run",
    "open_result",
    "check_format",
    "general_attrs",
    "general_model_from",
    "LOADERS",
    "loader",
]

FORMAT_NAME = "vibroimpact.trajectory"
#: The newest layout this version reads and writes: 3 is a general model's run (no
#: LinearSystem; the model's equations, the user events and a tabulated history inside).
FORMAT_VERSION = 3
#: A built-in model's run keeps layout 2 (unchanged, so earlier versions still read it).
_LINEAR_VERSION = 2


def _system_variables(system: Any, prefix: str = "") -> tuple[dict[str, Any], dict[str, Any]]:
    """A LinearSystem as dataset variables and attributes, names prefixed with ``prefix``."""
    d, st, fr = f"{prefix}dof", f"{prefix}stop", f"{prefix}friction"
    dd = (d, f"{prefix}dof_")
    variables: dict[str, Any] = {
        f"{prefix}{name}": (dd, np.asarray(getattr(system, name), float))
        for name in ("M", "C", "K", "G_x", "G_v")
    }
    variables.update(
        {
            f"{prefix}f_cos": ((d,), np.asarray(system.f_cos, float)),
            f"{prefix}f_sin": ((d,), np.asarray(system.f_sin, float)),
            f"{prefix}stop_dof": ((st,), np.array([s.dof for s in system.stops], np.int64)),
            f"{prefix}stop_position": ((st,), np.array([s.position for s in system.stops], float)),
            f"{prefix}stop_side": ((st,), np.array([s.side for s in system.stops], np.int64)),
            f"{prefix}stop_R": ((st,), np.array([s.R for s in system.stops], float)),
            f"{prefix}friction_a": ((fr,), np.array([f.a for f in system.friction], np.int64)),
            f"{prefix}friction_b": (
                (fr,),
                np.array([-1 if f.b is None else f.b for f in system.friction], np.int64),
                {"comment": "-1: the ground"},
            ),
            f"{prefix}friction_f": ((fr,), np.array([f.f for f in system.friction], float)),
        }
    )
    attrs = {
        f"{prefix}omega": float(system.omega),
        f"{prefix}delay": float(system.delay),
        f"{prefix}names": json.dumps(list(system.names)),
    }
    return variables, attrs


def system_from_dataset(ds: Any, prefix: str = "") -> Any:
    """The LinearSystem stored by :func:`_system_variables`."""
    from .models import Friction, LinearSystem, Stop

    def arr(name: str, dtype: Any = float) -> np.ndarray:
        return np.asarray(ds[prefix + name].values, dtype=dtype)

    stops = tuple(
        Stop(dof=int(d), position=float(p), side=int(s), R=float(r))
        for d, p, s, r in zip(
            arr("stop_dof", np.int64),
            arr("stop_position"),
            arr("stop_side", np.int64),
            arr("stop_R"),
            strict=True,
        )
    )
    friction = tuple(
        Friction(a=int(fa), b=None if int(fb) < 0 else int(fb), f=float(ff))
        for fa, fb, ff in zip(
            arr("friction_a", np.int64), arr("friction_b", np.int64), arr("friction_f"), strict=True
        )
    )
    a = ds.attrs
    return LinearSystem(
        M=arr("M"),
        C=arr("C"),
        K=arr("K"),
        f_cos=arr("f_cos"),
        f_sin=arr("f_sin"),
        omega=float(a[prefix + "omega"]),
        stops=stops,
        friction=friction,
        G_x=arr("G_x"),
        G_v=arr("G_v"),
        delay=float(a[prefix + "delay"]),
        names=tuple(json.loads(a[prefix + "names"])),
    )


#: The periodic orbit of a run started on it: its fields, stored with this prefix.
_ORBIT = "history_orbit_"


def _history_variables(trajectory: Any) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return the initial history as dataset variables and attributes.

    Nothing for a constant one (``y_hist`` holds it); for a periodic orbit every field of the
    PeriodicOrbit (its system included) and the breakpoint depth the run tabulated it with.
    """
    hist = trajectory.history
    if hist is None:
        return {}, {"history": "constant"}
    orbit = getattr(hist, "orbit", None)
    if orbit is None or trajectory.options is None:
        raise ParameterError(
            "trajectory",
            type(hist).__name__,
            "has an initial history that cannot be saved: only a constant state or a periodic "
            "orbit (simulate(..., history=orbit)) can",
        )
    from .analysis.orbit_io import orbit_variables

    variables, attrs = _system_variables(orbit.system, _ORBIT)
    variables.update(orbit_variables([orbit], f"{_ORBIT}index", _ORBIT))
    attrs.update(
        {"history": "periodic_orbit", "history_depth": int(trajectory.options.breakpoint_depth)}
    )
    return variables, attrs


def _history_from(ds: Any, t_start: float, delay: float) -> Any:
    """Return the initial history stored by :func:`_history_variables` (None if constant)."""
    a = ds.attrs
    if a.get("history", "constant") == "constant":
        return None
    from .analysis.orbit_io import orbits_from_dataset
    from .engine.history import OrbitHistory

    (orbit,) = orbits_from_dataset(ds, _ORBIT, [system_from_dataset(ds, _ORBIT)])
    return OrbitHistory(orbit, t_start, int(a["history_depth"]), delay)


def trajectory_dataset(trajectory: Any) -> Any:
    """The xarray Dataset :func:`save_netcdf` writes for ``trajectory`` (layout 2 or 3)."""
    if trajectory.system is None:
        return _general_dataset(trajectory)
    import xarray as xr

    tr = trajectory
    ev = tr.events
    variables = {
        **_step_variables(tr, tr.y0.shape[1]),
        "event_t": (("event",), np.array([float(e.t) for e in ev], dtype=float)),
        "event_kind": (("event",), np.array([e.kind for e in ev], dtype=object)),
        "event_detail": (("event",), np.array([e.detail for e in ev], dtype=object)),
    }
    system_vars, system_attrs = _system_variables(tr.system)
    history_vars, history_attrs = _history_variables(tr)
    attrs = {
        **provenance(FORMAT_NAME, _LINEAR_VERSION, tr.model),
        "t_start": float(tr.t_start),
        "t_end": float(tr.t_end),
        "status": tr.status.value,
        "message": str(tr.message),
        "loop_mode": str(tr.loop_mode),
        **system_attrs,
        "options_class": "" if tr.options is None else type(tr.options).__name__,
        "options": dumps(tr.options),
        "info": dumps(tr.info),
        **history_attrs,
    }
    return xr.Dataset({**variables, **system_vars, **history_vars}, attrs=attrs)


# --- a general model's run -------------------------------------------------------------------
#: The tabulated history of a general model's run (GeneralHistory), stored with this prefix.
_GENERAL_HISTORY = "history_"


def _step_variables(tr: Any, n: int) -> dict[str, Any]:
    """The steps, impacts and loop intervals of a run (both layouts; see :func:`_steps_from`)."""
    imp = tr.impacts
    return {
        "t0": (("step",), np.asarray(tr.t0, float)),
        "h": (("step",), np.asarray(tr.h, float)),
        "y0": (("step", "state"), np.asarray(tr.y0, float).reshape(-1, n)),
        "F": (("step", "stage", "state"), np.asarray(tr.F, float).reshape(-1, 7, n)),
        "y_hist": (("state",), np.asarray(tr.y_hist, float)),
        "impact_t": (("impact",), np.asarray(imp.t, float)),
        "impact_dof": (("impact",), np.asarray(imp.dof, np.int64)),
        "impact_stop": (("impact",), np.asarray(imp.stop, np.int64)),
        "impact_v_minus": (("impact",), np.asarray(imp.v_minus, float)),
        "impact_v_plus": (("impact",), np.asarray(imp.v_plus, float)),
        "loop_intervals": (
            ("interval", "bound"),
            np.asarray(tr.loop_intervals, float).reshape(-1, 2),
        ),
    }


def _steps_from(ds: Any) -> dict[str, Any]:
    """The Trajectory fields stored by :func:`_step_variables` (both layouts)."""
    from .trajectory import ImpactTable

    def arr(name: str, dtype: Any = float) -> np.ndarray:
        return np.asarray(ds[name].values, dtype=dtype)

    n = ds.sizes["state"]
    return {
        "t0": _frozen(arr("t0")),
        "h": _frozen(arr("h")),
        "y0": _frozen(arr("y0").reshape(-1, n)),
        "F": _frozen(arr("F").reshape(-1, 7, n)),
        "y_hist": arr("y_hist").copy(),
        "impacts": ImpactTable(
            t=_frozen(arr("impact_t")),
            dof=_frozen(arr("impact_dof", int)),
            stop=_frozen(arr("impact_stop", int)),
            v_minus=_frozen(arr("impact_v_minus")),
            v_plus=_frozen(arr("impact_v_plus")),
        ),
        "loop_intervals": _frozen(arr("loop_intervals").reshape(-1, 2)),
    }


def general_attrs(fmt: str, version: int, model: Any) -> dict[str, Any]:
    """Return the attributes of a general model's file (layout 3): provenance and the states.

    The one record of every file that holds a result of a
    :class:`~vibroimpact.models.general.GeneralModel` (a run, an orbit, a branch):
    :func:`vibroimpact.serialize.provenance` (with the model's equations) and the ``layout``
    and ``states`` that :func:`general_model_from` checks.

    Parameters
    ----------
    fmt : str
        The file's ``format``.
    version : int
        Its ``format_version``.
    model : GeneralModel
        The model the result belongs to.

    Returns
    -------
    dict
    """
    return {
        **provenance(fmt, version, model),
        "layout": "general",
        "states": json.dumps(list(model.states)),
    }


def general_model_from(ds: Any, path: str | os.PathLike) -> Any:
    """Return the general model stored by :func:`general_attrs` in ``ds`` (parsed again).

    Parameters
    ----------
    ds : xarray.Dataset
        A loaded file.
    path : str or path-like
        Its name, for the error.

    Returns
    -------
    GeneralModel
        Equal to the model that was saved.

    Raises
    ------
    ParameterError
        If the file holds no general model, or one whose states are not the file's.
    """
    from .models.general import GeneralModel

    a = ds.attrs
    try:
        model: Any = rebuild_model(a)
        states = json.loads(a["states"])
    except (KeyError, TypeError, ValueError) as exc:  # a definition that does not parse
        raise ParameterError(
            "path", str(path), f"its model's equations cannot be rebuilt ({exc})"
        ) from None
    if not (isinstance(model, GeneralModel) and list(model.states) == states):
        raise ParameterError("path", str(path), "its model's equations cannot be rebuilt")
    return model


def _general_event_variables(events: Any, n: int) -> dict[str, Any]:
    """Every event with the fields of a user event (states NaN where an event has none)."""

    def states(which: str) -> np.ndarray:
        out = np.full((len(events), n), np.nan)
        for i, e in enumerate(events):
            if getattr(e, which):
                out[i] = getattr(e, which)
        return out

    def strings(which: str) -> np.ndarray:
        return np.array([str(getattr(e, which)) for e in events], dtype=object)

    return {
        "event_t": (("event",), np.array([float(e.t) for e in events], dtype=float)),
        "event_kind": (("event",), np.array([str(e.kind.value) for e in events], dtype=object)),
        "event_detail": (("event",), strings("detail")),
        "event_name": (("event",), strings("name")),
        "event_mode_before": (("event",), strings("mode_before")),
        "event_mode_after": (("event",), strings("mode_after")),
        "event_y_before": (("event", "state"), states("y_before")),
        "event_y_after": (("event", "state"), states("y_after")),
    }


def _general_history_variables(tr: Any, n: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """A general run's history: nothing when constant, else its tabulated steps and jumps."""
    hist = tr.history
    if hist is None:
        return {}, {"history": "constant"}
    if type(hist).__name__ != "GeneralHistory":
        raise ParameterError(
            "trajectory",
            type(hist).__name__,
            "has an initial history that cannot be saved: only a constant state or the "
            "tabulated history of a general model's run can",
        )
    g, dims = _GENERAL_HISTORY, (f"{_GENERAL_HISTORY}step",)
    variables = {
        f"{g}t0": (dims, np.asarray(hist.t0, float)),
        f"{g}h": (dims, np.asarray(hist.h, float)),
        f"{g}y0": ((*dims, "state"), np.asarray(hist.y0, float).reshape(-1, n)),
        f"{g}F": ((*dims, "stage", "state"), np.asarray(hist.F, float).reshape(-1, 7, n)),
        f"{g}y_hist": (("state",), np.asarray(hist.y_hist, float)),
        f"{g}jumps": ((f"{g}jump",), np.asarray(hist.jumps, float)),
    }
    return variables, {"history": "general"}


def _general_dataset(tr: Any) -> Any:
    """The dataset of a general model's run (layout 3): see :func:`save_netcdf`."""
    import xarray as xr

    model = tr.model
    n = len(model.states)
    history_vars, history_attrs = _general_history_variables(tr, n)
    attrs = {
        **general_attrs(FORMAT_NAME, FORMAT_VERSION, model),
        "t_start": float(tr.t_start),
        "t_end": float(tr.t_end),
        "status": tr.status.value,
        "message": str(tr.message),
        "loop_mode": str(tr.loop_mode),
        "options_class": "" if tr.options is None else type(tr.options).__name__,
        "options": dumps(tr.options),
        "info": dumps(tr.info),
        **history_attrs,
    }
    variables = {**_step_variables(tr, n), **_general_event_variables(tr.events, n)}
    return xr.Dataset({**variables, **history_vars}, attrs=attrs)


def _general_history_from(ds: Any) -> Any:
    if ds.attrs.get("history", "constant") == "constant":
        return None
    from .engine.general import GeneralHistory

    g = _GENERAL_HISTORY
    n = ds.sizes["state"]

    def arr(name: str) -> np.ndarray:
        return np.asarray(ds[g + name].values, dtype=float)

    return GeneralHistory(
        t0=_frozen(arr("t0")),
        h=_frozen(arr("h")),
        y0=_frozen(arr("y0").reshape(-1, n)),
        F=_frozen(arr("F").reshape(-1, 7, n)),
        y_hist=arr("y_hist").copy(),
        jumps=tuple(float(t) for t in arr("jumps")),
    )


def _general_events_from(ds: Any) -> tuple[Any, ...]:
    from .events import Event

    n_events = ds.sizes.get("event", 0)
    if not n_events:
        return ()
    cols = {
        k: decode_strings(ds[f"event_{k}"].values)
        for k in ("kind", "detail", "name", "mode_before", "mode_after")
    }
    before = np.asarray(ds["event_y_before"].values, float).reshape(n_events, -1)
    after = np.asarray(ds["event_y_after"].values, float).reshape(n_events, -1)
    t = np.asarray(ds["event_t"].values, float).reshape(n_events)

    def state(row: np.ndarray) -> tuple[float, ...]:
        return () if np.all(np.isnan(row)) else tuple(float(v) for v in row)

    return tuple(
        Event(
            float(t[i]),
            cols["kind"][i],  # type: ignore[arg-type]
            cols["detail"][i],
            name=cols["name"][i],
            mode_before=cols["mode_before"][i],
            mode_after=cols["mode_after"][i],
            y_before=state(before[i]),
            y_after=state(after[i]),
        )
        for i in range(n_events)
    )


def _general_trajectory(ds: Any, path: Path) -> Any:
    """The Trajectory of a general model's run stored by :func:`_general_dataset`."""
    from .trajectory import Status, Trajectory

    a = ds.attrs
    return Trajectory(
        system=None,  # type: ignore[arg-type]  # a general run: no LinearSystem
        model=general_model_from(ds, path),
        t_start=float(a["t_start"]),
        t_end=float(a["t_end"]),
        **_steps_from(ds),
        events=_general_events_from(ds),
        status=Status(a["status"]),
        message=str(a["message"]),
        options=options_from_attrs(a),
        loop_mode=str(a.get("loop_mode", "off")),
        history=_general_history_from(ds),
        info=json.loads(a.get("info", "{}")),
    )


def write_netcdf(ds: Any, path: str | os.PathLike) -> Path:
    """Write the dataset ``ds`` to ``path`` atomically, float64 unrounded and without fill values.

    The one NetCDF writer of the package (h5netcdf engine), for every kind of result.

    Parameters
    ----------
    ds : xarray.Dataset
    path : str or path-like

    Returns
    -------
    Path
    """
    path = Path(path)
    encoding = {
        name: {"_FillValue": None} for name, var in ds.variables.items() if var.dtype.kind == "f"
    }
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
    return path


def save_netcdf(trajectory: Any, path: str | os.PathLike) -> Path:
    """Write ``trajectory`` to a NetCDF file (atomically); see :func:`load_trajectory`.

    Parameters
    ----------
    trajectory : Trajectory
    path : str or path-like

    Returns
    -------
    Path
    """
    return write_netcdf(trajectory_dataset(trajectory), path)


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def decode_strings(values: Any) -> list[str]:
    """Return the str entries of a string variable read from NetCDF (bytes decoded)."""
    return [v.decode() if isinstance(v, bytes) else str(v) for v in np.asarray(values).tolist()]


def open_result(path: str | os.PathLike, what: str = "result") -> Any:
    """Read a ``.nc`` file written by the package into memory as an :class:`xarray.Dataset`.

    Parameters
    ----------
    path : str or path-like
    what : str
        What the file should hold, for the errors.

    Returns
    -------
    xarray.Dataset
        Loaded, with the file closed.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ParameterError
        If the name does not end in ``.nc`` or the file is not readable NetCDF.
    """
    import xarray as xr

    path = Path(path)
    if path.suffix.lower() != ".nc":
        raise ParameterError("path", str(path), f"must be a .nc file holding a vibroimpact {what}")
    if not path.is_file():
        raise FileNotFoundError(2, "No such file", str(path))
    try:
        with (
            signals_deferred(),
            xr.open_dataset(path, engine="h5netcdf", mask_and_scale=False) as ds,
        ):
            return ds.load()
    except (OSError, ValueError) as exc:
        raise ParameterError("path", str(path), f"not a readable NetCDF file ({exc})") from exc


def check_format(ds: Any, path: str | os.PathLike, name: str, version: int, what: str) -> None:
    """Refuse a file whose ``format`` is not ``name`` or whose layout is newer than ``version``.

    Parameters
    ----------
    ds : xarray.Dataset
        The loaded file.
    path : str or path-like
        Its name, for the error.
    name : str
        The format expected.
    version : int
        The newest ``format_version`` this version reads.
    what : str
        What the file should hold, for the error.

    Raises
    ------
    ParameterError
        Naming the file and what its ``format`` attribute says.
    """
    a = ds.attrs
    if a.get("format") != name:
        found = a.get("format")
        said = f"its format attribute is {found!r}" if found else "it has no format attribute"
        raise ParameterError(
            "path", str(path), f"not a vibroimpact {what} file ({said}, not {name!r})"
        )
    if int(a.get("format_version", 0)) > version:
        raise ParameterError(
            "path",
            str(path),
            f"written in format version {a['format_version']} by vibroimpact "
            f"{a.get('vibroimpact_version')}; this version reads up to {version}",
        )


def options_from_attrs(attrs: dict[str, Any]) -> Any:
    """The SolverOptions stored in a file's ``options`` attribute (None if absent)."""
    from .engine.options import SolverOptions

    options_dict = json.loads(attrs.get("options", "null"))
    if options_dict is None:
        return None
    try:
        return SolverOptions(**options_dict)
    except TypeError:  # written by a version with other option fields
        return None


def load_trajectory(path: str | os.PathLike) -> Any:
    """Read a :class:`~vibroimpact.Trajectory` saved by :func:`save` to a ``.nc`` file.

    The result evaluates exactly as the trajectory that was saved (``state``, ``x``, ``v`` on
    either side of an impact, before the start on its initial history, ``delay_difference``,
    ``settling_time``).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, vibroimpact as vi
    >>> tr = vi.simulate(vi.preset("paper-1dof"), t_end=5.0)
    >>> back = load_trajectory(vi.save(tr, pathlib.Path(tempfile.mkdtemp()) / "run.nc"))
    >>> bool(np.array_equal(back.state(3.0), tr.state(3.0)))
    True
    """
    from .trajectory import Event, Status, Trajectory

    path = Path(path)
    ds = open_result(path, "trajectory")
    check_format(ds, path, FORMAT_NAME, FORMAT_VERSION, "trajectory")
    if ds.attrs.get("layout") == "general":
        return _general_trajectory(ds, path)
    a = ds.attrs

    def arr(name: str, dtype: Any = float) -> np.ndarray:
        return np.asarray(ds[name].values, dtype=dtype)

    n_events = ds.sizes.get("event", 0)
    # Event converts each str kind to its EventKind
    events = tuple(
        Event(float(t), k, d)  # type: ignore[arg-type]
        for t, k, d in zip(
            arr("event_t").reshape(n_events),
            decode_strings(ds["event_kind"].values) if n_events else [],
            decode_strings(ds["event_detail"].values) if n_events else [],
            strict=True,
        )
    )
    system = system_from_dataset(ds)
    t_start = float(a["t_start"])
    return Trajectory(
        system=system,
        model=rebuild_model(a),
        t_start=t_start,
        t_end=float(a["t_end"]),
        **_steps_from(ds),
        events=events,
        status=Status(a["status"]),
        message=str(a["message"]),
        options=options_from_attrs(a),
        loop_mode=str(a.get("loop_mode", "on")),
        history=_history_from(ds, t_start, system.delay),
        info=json.loads(a.get("info", "{}")),
    )


# --- any result file: dispatch on the format attribute --------------------------------------
#: The loader of each file format the package writes: ``format`` attribute -> "module:function".
#: The hyphenated names are those of files written by earlier releases.
LOADERS: dict[str, str] = {
    FORMAT_NAME: "vibroimpact.io:load_trajectory",
    "vibroimpact.branch": "vibroimpact.analysis:load_branch",
    "vibroimpact-branch": "vibroimpact.analysis:load_branch",
    "vibroimpact.curve": "vibroimpact.analysis:load_curve",
    "vibroimpact-special-curve": "vibroimpact.analysis:load_curve",
    "vibroimpact.chart": "vibroimpact.analysis:load_chart",
    "vibroimpact.sweep": "vibroimpact.sweep:load_sweep",
    "vibroimpact.general_orbit": "vibroimpact.analysis.general:load_general_orbit",
    "vibroimpact.general_branch": "vibroimpact.analysis.general:load_general_branch",
    "vibroimpact.dde_orbit": "vibroimpact.analysis.general:load_dde_orbit",
    "vibroimpact.kept_run": "vibroimpact.io:load_kept_run",
    "vibroimpact-sweep": "vibroimpact.sweep:load_sweep",
}


def loader(fmt: str) -> Any:
    """Return the function that reads files of format ``fmt`` (see :data:`LOADERS`).

    Parameters
    ----------
    fmt : str
        A file's ``format`` attribute.

    Returns
    -------
    callable
        ``loader(path) -> result``.

    Raises
    ------
    ParameterError
        If no loader of this version of the package reads that format.
    """
    spec = LOADERS.get(fmt)
    func = None
    if spec is not None:
        module, _, name = spec.partition(":")
        func = getattr(importlib.import_module(module), name, None)
    if func is None:
        readable = sorted(f for f in LOADERS if f == FORMAT_NAME or _resolves(f))
        what = f"format {fmt!r}" if fmt else "no format attribute"
        raise ParameterError(
            "format",
            fmt,
            f"not a vibroimpact result file this version reads ({what}; it reads: "
            + ", ".join(readable)
            + ")",
        )
    return func


def _resolves(fmt: str) -> bool:
    module, _, name = LOADERS[fmt].partition(":")
    return hasattr(importlib.import_module(module), name)


def _file_format(path: Path) -> str:
    """The ``format`` attribute of a result file ('' if it has none)."""
    import xarray as xr

    if path.suffix.lower() != ".nc":
        raise ParameterError("path", str(path), "must be a .nc file written by vibroimpact")
    if not path.is_file():
        raise FileNotFoundError(2, "No such file", str(path))
    try:
        with signals_deferred(), xr.open_dataset(path, engine="h5netcdf") as ds:
            return str(ds.attrs.get("format", ""))
    except (OSError, ValueError) as exc:
        raise ParameterError("path", str(path), f"not a readable NetCDF file ({exc})") from exc


def load(path: str | os.PathLike) -> Any:
    """Read a result file written by the package, whatever it holds.

    The file's ``format`` attribute picks the loader (:data:`LOADERS`, imported only when
    needed): a trajectory (:func:`load_trajectory`), a continuation branch or special curve
    (:func:`vibroimpact.analysis.load_branch`, ``load_curve``), a stability chart
    (``vibroimpact.analysis.load_chart``), a sweep (``vibroimpact.sweep.load_sweep``), a
    general model's orbit, branch or collocated delay orbit
    (:mod:`vibroimpact.analysis.general.files`: the model is parsed again from the file).
    SIGINT and SIGTERM arriving while the file is read take effect once it is read.

    Parameters
    ----------
    path : str or path-like
        A ``.nc`` file.

    Returns
    -------
    object
        What was saved (a Trajectory, Branch, SpecialCurve, StabilityChart, xarray.Dataset,
        GeneralOrbit, GeneralBranch or DDEOrbit), evaluating exactly as it did.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ParameterError
        If the file is not NetCDF, or not one of the formats this version reads.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, vibroimpact as vi
    >>> tr = vi.simulate(vi.preset("paper-1dof"), t_end=5.0)
    >>> back = vi.load(vi.save(tr, pathlib.Path(tempfile.mkdtemp()) / "run.nc"))
    >>> bool(np.array_equal(back.state(3.0), tr.state(3.0)))
    True
    """
    path = Path(path)
    fmt = _file_format(path)
    try:
        read = loader(fmt)
    except ParameterError as exc:
        raise ParameterError("path", str(path), exc.valid) from None
    with signals_deferred():  # Ctrl-C must not land inside the NetCDF library's close
        return read(path)


# --- CSV ------------------------------------------------------------------------------------
def impacts_csv_path(path: str | os.PathLike) -> Path:
    """Return the impacts file written beside a CSV time history: ``<stem>_impacts.csv``."""
    path = Path(path)
    return path.with_name(f"{path.stem}_impacts.csv")


def _fmt(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else ("nan" if math.isnan(x) else str(float(x)))


def events_csv_path(path: str | os.PathLike) -> Path:
    """Return the events file written beside a general model's CSV: ``<stem>_events.csv``."""
    path = Path(path)
    return path.with_name(f"{path.stem}_events.csv")


def _header(trajectory: Any, what: str) -> list[str]:
    from ._version import __version__

    tr = trajectory
    model = tr.model
    if tr.system is None:
        return [
            f"# vibroimpact {__version__}: {what}",
            f"# model: {type(model).__name__}",
            f"# parameters: {dumps(model_parameters(model))}",
            f"# definition: {dumps(model.definition())}",
            f"# source: {dumps(str(model.source))}",
            f"# t_start: {_fmt(tr.t_start)}",
            f"# t_end: {_fmt(tr.t_end)}",
            f"# status: {tr.status.value}",
            f"# terminal: {tr.info.get('terminal') or ''}",
            f"# message: {' '.join(str(tr.message).split())}",
        ]
    return [
        f"# vibroimpact {__version__}: {what}",
        f"# model: {'LinearSystem' if model is None else type(model).__name__}",
        f"# parameters: {dumps(model_parameters(model))}",
        f"# T: {_fmt(tr.T)}",
        f"# period: {_fmt(tr.system.period)}",
        f"# t_start: {_fmt(tr.t_start)}",
        f"# t_end: {_fmt(tr.t_end)}",
        f"# loop_mode: {tr.loop_mode}",
        f"# status: {tr.status.value}",
        f"# message: {' '.join(str(tr.message).split())}",
    ]


def _write_lines(path: Path, lines: list[str]) -> None:
    with open(path, "w", encoding="utf-8", newline="\n") as fh:
        for line in lines:
            fh.write(line)
            fh.write("\n")


def save_csv(trajectory: Any, path: str | os.PathLike, n_per_period: int = 200) -> Path:
    """Export a sampled time history to CSV, and the impacts to ``<stem>_impacts.csv``.

    For a general model's run: columns ``t``, the model's states by name and ``mode`` (the
    mode in force, right limit), one row per ``1 / n_per_period`` units of time (such a model
    declares no excitation period); the impacts of its declared stops as below; its user events
    in ``<stem>_events.csv`` (``t``, ``name``, ``mode_before``, ``mode_after``, then each
    state before and after); the header adds the model's definition as JSON
    (:func:`model_from_csv`). Otherwise:

    Columns of the time history: ``t``, ``x1 .. xn``, ``v1 .. vn``, ``dx1 .. dxn``
    (dx_i = x_i(t) - x_i(t - T), the signal the loop feeds back) and ``loop_on`` (0/1), one row
    per point of ``trajectory.sample(n_per_period)``. Columns of the impacts: ``t``, ``dof``,
    ``stop``, ``v_minus``, ``v_plus``. Both files start with a block of lines beginning with
    ``#`` holding the version, the model's class and its parameters (as JSON), the delay and the
    run's status. Floats are written unrounded (Python's repr). Both files are written atomically.

    Parameters
    ----------
    trajectory : Trajectory
    path : str or path-like
        The time history's file.
    n_per_period : int
        Samples per excitation period, >= 1.

    Returns
    -------
    Path
        The path of the time history.
    """
    n_per_period = check_int("n_per_period", n_per_period, ge=1)
    path = Path(path)
    tr = trajectory
    if tr.system is None:
        return _save_general_csv(tr, path, n_per_period)
    n = tr.n_dof
    t = tr.sample(n_per_period)
    y = np.atleast_2d(tr.state(t)) if t.size else np.empty((0, 2 * n))
    dx = np.atleast_2d(tr.delay_difference(t)) if t.size else np.empty((0, n))
    on = tr.loop_on(t)
    cols = (
        ["t"]
        + [f"x{i + 1}" for i in range(n)]
        + [f"v{i + 1}" for i in range(n)]
        + [f"dx{i + 1}" for i in range(n)]
        + ["loop_on"]
    )
    names = ", ".join(f"x{i + 1} = {name}" for i, name in enumerate(tr.system.names))
    lines = _header(tr, "time history")
    lines.append(f"# dofs: {names}; dx_i = x_i(t) - x_i(t - T)")
    lines.append(",".join(cols))
    for k in range(t.size):
        vals = [_fmt(t[k])] + [_fmt(v) for v in y[k]] + [_fmt(v) for v in dx[k]]
        lines.append(",".join(vals) + f",{int(on[k])}")

    imp = tr.impacts
    ilines = _header(tr, "impacts")
    ilines.append("# v_minus, v_plus: velocity towards the stop just before / after the impact")
    ilines.append("t,dof,stop,v_minus,v_plus")
    for k in range(len(imp)):
        ilines.append(
            f"{_fmt(imp.t[k])},{int(imp.dof[k])},{int(imp.stop[k])},"
            f"{_fmt(imp.v_minus[k])},{_fmt(imp.v_plus[k])}"
        )

    with atomic_paths([path, impacts_csv_path(path)]) as (tmp, itmp):
        _write_lines(tmp, lines)
        _write_lines(itmp, ilines)
    return path


def _modes_at(tr: Any, t: np.ndarray) -> list[str]:
    """The mode in force at each time (right limits), from the user events' mode changes."""
    user = [e for e in tr.events if e.mode_after]
    first = user[0].mode_before if user else tr.info.get("mode", tr.model.mode_names[0])
    times = np.array([float(e.t) for e in user])
    names = [first, *(e.mode_after for e in user)]
    return [names[int(k)] for k in np.searchsorted(times, t, side="right")]


def _save_general_csv(tr: Any, path: Path, n: int) -> Path:
    """:func:`save_csv` for a general model's run (see there)."""
    model = tr.model
    dt = 1.0 / n
    t = tr.t_start + dt * np.arange(int(np.floor((tr.t_end - tr.t_start) / dt)) + 1)
    y = np.atleast_2d(tr.state(t)) if t.size else np.empty((0, len(model.states)))
    lines = _header(tr, "time history")
    lines.append(",".join(["t", *model.states, "mode"]))
    for k, mode in enumerate(_modes_at(tr, t)):
        lines.append(",".join([_fmt(t[k]), *(_fmt(v) for v in y[k]), mode]))

    ilines = _header(tr, "impacts")
    ilines.append("# v_minus, v_plus: velocity towards the stop just before / after the impact")
    ilines.append("t,dof,stop,v_minus,v_plus")
    imp = tr.impacts
    for k in range(len(imp)):
        ilines.append(
            f"{_fmt(imp.t[k])},{int(imp.dof[k])},{int(imp.stop[k])},"
            f"{_fmt(imp.v_minus[k])},{_fmt(imp.v_plus[k])}"
        )

    elines = _header(tr, "events")
    before = [f"{s}_before" for s in model.states]
    after = [f"{s}_after" for s in model.states]
    elines.append(",".join(["t", "name", "mode_before", "mode_after", *before, *after]))
    for e in tr.events:
        if e.name:
            cells = [_fmt(e.t), e.name, e.mode_before, e.mode_after]
            elines.append(",".join(cells + [_fmt(v) for v in (*e.y_before, *e.y_after)]))

    targets = [path, impacts_csv_path(path), events_csv_path(path)]
    with atomic_paths(targets) as (tmp, itmp, etmp):
        _write_lines(tmp, lines)
        _write_lines(itmp, ilines)
        _write_lines(etmp, elines)
    return path


def model_from_csv(path: str | os.PathLike) -> Any:
    """Rebuild the general model whose run a CSV export holds (its ``# definition:`` line).

    Parameters
    ----------
    path : str or path-like
        A time history, impacts or events file written by :func:`save_csv` for a general model,
        or a table of a general model's result (a branch) with its provenance in ``#`` lines.

    Returns
    -------
    GeneralModel
        Equal to the model that was saved.

    Raises
    ------
    ParameterError
        If the file has no definition line (not a general model's export).
    """
    from .models.general import GeneralModel

    path = Path(path)
    header: dict[str, Any] = {}
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.startswith("# "):
                break
            key, sep, value = line[2:].partition(": ")
            if sep and key in ("definition", "source"):
                header[key] = json.loads(value)
            elif sep and key in ("model_definition", "model_source"):  # a result's provenance
                text = value.rstrip("\n")
                header[key[6:]] = json.loads(text) if key == "model_definition" else text
    if "definition" in header:
        return GeneralModel.from_dict(header["definition"], source=header.get("source", ""))
    raise ParameterError("path", str(path), "holds no model definition (not a general model's CSV)")


# --- kept runs (keep="events") ------------------------------------------------------------
def save_kept_run(run: Any, path: str | os.PathLike) -> Path:
    """Write a kept run (``keep='events'``) to NetCDF, with the history it started on.

    :func:`vibroimpact.engine.longrun.save_kept` writes what the run kept; a run started on a
    periodic orbit (``simulate(..., history=orbit, keep="events")``, a tabulated history) also
    gets that orbit, stored as a Trajectory's file stores it (:func:`_history_variables`), and
    whether the kept tail starts on it (a run shorter than its last delay): one dataset, written
    once and atomically (:func:`write_netcdf`). :func:`load_kept_run` reads it back.

    Parameters
    ----------
    run : DecimatedTrajectory
    path : str or path-like
        A ``.nc`` file.

    Returns
    -------
    Path

    Raises
    ------
    ParameterError
        If the run's initial history is neither constant nor a periodic orbit.
    """
    import dataclasses

    from .engine.longrun import kept_dataset, save_kept

    path = Path(path)
    if getattr(run, "history", None) is None:
        return save_kept(run, path)
    variables, attrs = _history_variables(run)  # refuses a history it cannot store
    on_initial = run.tail.history is run.history
    ds = kept_dataset(dataclasses.replace(run, history=None)).assign(variables)
    ds.attrs.update({**attrs, "tail_history": "initial" if on_initial else "none"})
    return write_netcdf(ds, path)


def load_kept_run(path: str | os.PathLike) -> Any:
    """Read a kept run written by :func:`save_kept_run` (or :func:`~.engine.longrun.save_kept`).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    DecimatedTrajectory
        Equal to the run saved: the same arrays to the bit, and the periodic orbit it started
        on as its ``history`` (evaluating as the saved run's).
    """
    import dataclasses

    from .engine.longrun import kept_from_dataset

    path = Path(path)
    ds = open_result(path, "kept run")
    run = kept_from_dataset(ds, path)
    if ds.attrs.get("history", "constant") == "constant":
        return run
    history = _history_from(ds, float(run.t_start), float(run.system.delay))
    tail = run.tail
    if ds.attrs.get("tail_history") == "initial":
        tail = dataclasses.replace(tail, history=history)
    return dataclasses.replace(run, history=history, tail=tail)


# --- dispatch by suffix ---------------------------------------------------------------------
_WRITERS = {".nc": "netcdf", ".csv": "csv"}


def save(trajectory: Any, path: str | os.PathLike, **kwargs: Any) -> Path:
    """Save ``trajectory`` to ``.nc`` (complete, reloadable) or ``.csv`` (a sampled export).

    ``.nc`` goes to :func:`save_netcdf` (read back with :func:`load`), ``.csv`` to
    :func:`save_csv` (``kwargs`` go to it). Any other result with a ``save`` method (a branch,
    a general model's orbit, branch or collocated orbit) is written by it.

    Parameters
    ----------
    trajectory : Trajectory or a result with a ``save(path)`` method
    path : str or path-like
    **kwargs
        Options of :func:`save_csv`.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    ParameterError
        For any other suffix (naming ``out``).
    """
    path = Path(path)
    kind = _WRITERS.get(path.suffix.lower())
    if kind is None:
        raise ParameterError(
            "out", str(path), "unsupported file type: the name must end in .nc or .csv"
        )
    if hasattr(trajectory, "sample_t"):  # a long run that kept only events and a trace
        if kind != "netcdf" or kwargs:
            raise ParameterError(
                "out", str(path), "a kept run (keep='events') is written to .nc, with no options"
            )
        return save_kept_run(trajectory, path)
    if not hasattr(trajectory, "t0") and callable(getattr(trajectory, "save", None)):
        if kwargs:
            raise ParameterError("out", str(path), f"this result's file takes no options {kwargs}")
        return trajectory.save(path)
    if kind == "netcdf":
        if kwargs:
            raise ParameterError("out", str(path), f"NetCDF output takes no options {kwargs}")
        return save_netcdf(trajectory, path)
    return save_csv(trajectory, path, **kwargs)
