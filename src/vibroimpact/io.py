"""Saving and loading results: NetCDF (complete, reloadable) and CSV (a sampled time history).

The NetCDF file (``.nc``, written with xarray's ``h5netcdf`` engine) holds everything a
:class:`~vibroimpact.Trajectory` is made of: the step arrays and interpolant coefficients, the
initial history, the impact table, the loop's intervals, the events, the status, the system it
integrated (matrices, stops, friction, delay), the model's class and parameters (as a JSON
attribute) and the package version. :func:`load` rebuilds a Trajectory that evaluates exactly as
the one saved (all floats are stored as float64, unrounded).

The CSV export is for people and other tools: a time history sampled ``n_per_period`` times per
excitation period, with the parameters in a ``#`` comment header, and the impacts in a second
file ``<stem>_impacts.csv``. It cannot be loaded back.

Every write is atomic: the data go to a temporary file in the target's directory that replaces
the target only once complete; on any error the temporary file is removed and nothing partial is
left behind.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib
import json
import math
import os
import secrets
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError

__all__ = ["save", "load", "save_netcdf", "save_csv", "atomic_path", "impacts_csv_path"]

FORMAT_NAME = "vibroimpact.trajectory"
FORMAT_VERSION = 1


# --- atomic writes --------------------------------------------------------------------------
def _temp_sibling(path: Path) -> Path:
    """Create (exclusively, mode 0666 & ~umask) an empty temporary file next to ``path``.

    The temporary file keeps ``path``'s suffix, so writers that look at it (matplotlib) pick the
    right format.
    """
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp{path.suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        except OSError as exc:  # report the target, not the temporary name
            raise type(exc)(exc.errno, exc.strerror, str(path)) from None
        os.close(fd)
        return tmp
    raise FileExistsError(f"could not create a temporary file next to {path}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it replaces ``path`` atomically.

    If the body raises, the temporary file is removed and ``path`` is left untouched.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text()
    'done'
    """
    path = Path(path)
    tmp = _temp_sibling(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise


@contextlib.contextmanager
def _atomic_paths(paths: list[Path]) -> Iterator[list[Path]]:
    """Like :func:`atomic_path` for several files that are written together."""
    tmps: list[Path] = []
    try:
        for p in paths:
            tmps.append(_temp_sibling(p))
        yield tmps
        for tmp, p in zip(tmps, paths, strict=True):
            os.replace(tmp, p)
    except BaseException:
        for tmp in tmps:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise


# --- JSON helpers ---------------------------------------------------------------------------
def _jsonable(value: Any) -> Any:
    """Plain Python (JSON-encodable) values; floats keep their exact repr."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if value is None or isinstance(value, str):
        return value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _jsonable(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return repr(value)


def model_parameters(model: Any) -> dict[str, Any]:
    """The physical parameters of ``model`` as a plain dict ({} for None)."""
    if model is None:
        return {}
    if hasattr(model, "parameters"):
        return _jsonable(model.parameters())
    if dataclasses.is_dataclass(model):
        return _jsonable(model)
    return {}


def _dumps(value: Any) -> str:
    # NaN/inf are kept (json's extension), so parameters round-trip exactly
    return json.dumps(_jsonable(value))


# --- NetCDF ---------------------------------------------------------------------------------
def _dataset(trajectory):
    import xarray as xr

    tr = trajectory
    sys = tr.system
    n2 = tr.y0.shape[1]
    imp = tr.impacts
    ev = tr.events
    model = tr.model
    fr = sys.friction
    variables = {
        "t0": (("step",), np.asarray(tr.t0, float)),
        "h": (("step",), np.asarray(tr.h, float)),
        "y0": (("step", "state"), np.asarray(tr.y0, float).reshape(-1, n2)),
        "F": (("step", "stage", "state"), np.asarray(tr.F, float)),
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
        "event_t": (("event",), np.array([float(e.t) for e in ev], dtype=float)),
        "event_kind": (("event",), np.array([e.kind for e in ev], dtype=object)),
        "event_detail": (("event",), np.array([e.detail for e in ev], dtype=object)),
        "M": (("dof", "dof_"), np.asarray(sys.M, float)),
        "C": (("dof", "dof_"), np.asarray(sys.C, float)),
        "K": (("dof", "dof_"), np.asarray(sys.K, float)),
        "G_x": (("dof", "dof_"), np.asarray(sys.G_x, float)),
        "G_v": (("dof", "dof_"), np.asarray(sys.G_v, float)),
        "f_cos": (("dof",), np.asarray(sys.f_cos, float)),
        "f_sin": (("dof",), np.asarray(sys.f_sin, float)),
        "stop_dof": (("stop",), np.array([s.dof for s in sys.stops], dtype=np.int64)),
        "stop_position": (("stop",), np.array([s.position for s in sys.stops], dtype=float)),
        "stop_side": (("stop",), np.array([s.side for s in sys.stops], dtype=np.int64)),
        "stop_R": (("stop",), np.array([s.R for s in sys.stops], dtype=float)),
        "friction_a": (("friction",), np.array([f.a for f in fr], dtype=np.int64)),
        "friction_b": (
            ("friction",),
            np.array([-1 if f.b is None else f.b for f in fr], dtype=np.int64),
        ),
        "friction_f": (("friction",), np.array([f.f for f in fr], dtype=float)),
    }
    from ._version import __version__

    attrs = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "vibroimpact_version": __version__,
        "t_start": float(tr.t_start),
        "t_end": float(tr.t_end),
        "status": tr.status.value,
        "message": str(tr.message),
        "loop_mode": str(tr.loop_mode),
        "omega": float(sys.omega),
        "delay": float(sys.delay),
        "names": json.dumps(list(sys.names)),
        "model_class": "" if model is None else type(model).__name__,
        "model_module": "" if model is None else type(model).__module__,
        "model_parameters": _dumps(model_parameters(model)),
        "options_class": "" if tr.options is None else type(tr.options).__name__,
        "options": _dumps(tr.options) if tr.options is not None else "null",
        "info": _dumps(tr.info),
    }
    ds = xr.Dataset(variables, attrs=attrs)
    ds["friction_b"].attrs["comment"] = "-1: the ground"
    return ds


def save_netcdf(trajectory, path: str | os.PathLike) -> Path:
    """Write ``trajectory`` to a NetCDF file (atomically); see :func:`load`."""
    path = Path(path)
    ds = _dataset(trajectory)
    encoding = {
        name: {"_FillValue": None} for name, var in ds.variables.items() if var.dtype.kind == "f"
    }
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)
    return path


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _strings(values: np.ndarray) -> list[str]:
    return [v.decode() if isinstance(v, bytes) else str(v) for v in np.asarray(values).tolist()]


def _rebuild_model(cls_name: str, module: str, params: dict[str, Any]):
    if not cls_name:
        return None
    cls = None
    if module.split(".")[0] == "vibroimpact":
        with contextlib.suppress(ImportError):
            cls = getattr(importlib.import_module(module), cls_name, None)
    if cls is None:
        import vibroimpact

        cls = getattr(vibroimpact, cls_name, None)
    if cls is None:
        warnings.warn(
            f"model class {cls_name!r} ({module}) is unknown to this version of vibroimpact; "
            "the trajectory is loaded without its model",
            stacklevel=3,
        )
        return None
    return cls(**params)


def load(path: str | os.PathLike):
    """Read a :class:`~vibroimpact.Trajectory` saved by :func:`save` to a ``.nc`` file.

    The result evaluates exactly as the trajectory that was saved (``state``, ``x``, ``v`` on
    either side of an impact, ``delay_difference``, ``settling_time``).

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, vibroimpact as vi
    >>> tr = vi.simulate(vi.preset("paper-1dof"), t_end=5.0)
    >>> back = vi.load(vi.save(tr, pathlib.Path(tempfile.mkdtemp()) / "run.nc"))
    >>> bool(np.array_equal(back.state(3.0), tr.state(3.0)))
    True
    """
    import xarray as xr

    from .engine.options import SolverOptions
    from .models import Friction, LinearSystem, Stop
    from .trajectory import Event, ImpactTable, Status, Trajectory

    path = Path(path)
    if path.suffix.lower() != ".nc":
        raise ParameterError("path", str(path), "must be a .nc file written by vibroimpact.save")
    if not path.is_file():
        raise FileNotFoundError(2, "No such file", str(path))
    try:
        with xr.open_dataset(path, engine="h5netcdf", mask_and_scale=False) as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise ParameterError("path", str(path), f"not a readable NetCDF file ({exc})") from exc
    a = ds.attrs
    if a.get("format") != FORMAT_NAME:
        raise ParameterError("path", str(path), "not a vibroimpact trajectory file")
    if int(a.get("format_version", 0)) > FORMAT_VERSION:
        raise ParameterError(
            "path",
            str(path),
            f"written in format version {a['format_version']} by vibroimpact "
            f"{a.get('vibroimpact_version')}; this version reads up to {FORMAT_VERSION}",
        )

    def arr(name, dtype=float):
        return np.asarray(ds[name].values, dtype=dtype)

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
    system = LinearSystem(
        M=arr("M"),
        C=arr("C"),
        K=arr("K"),
        f_cos=arr("f_cos"),
        f_sin=arr("f_sin"),
        omega=float(a["omega"]),
        stops=stops,
        friction=friction,
        G_x=arr("G_x"),
        G_v=arr("G_v"),
        delay=float(a["delay"]),
        names=tuple(json.loads(a["names"])),
    )
    model = _rebuild_model(
        str(a.get("model_class", "")),
        str(a.get("model_module", "")),
        json.loads(a.get("model_parameters", "{}")),
    )
    options_dict = json.loads(a.get("options", "null"))
    options = None
    if options_dict is not None:
        try:
            options = SolverOptions(**options_dict)
        except TypeError:  # written by a version with other option fields
            options = None
    impacts = ImpactTable(
        t=_frozen(arr("impact_t")),
        dof=_frozen(arr("impact_dof", int)),
        stop=_frozen(arr("impact_stop", int)),
        v_minus=_frozen(arr("impact_v_minus")),
        v_plus=_frozen(arr("impact_v_plus")),
    )
    n_events = ds.sizes.get("event", 0)
    events = tuple(
        Event(float(t), k, d)
        for t, k, d in zip(
            arr("event_t").reshape(n_events),
            _strings(ds["event_kind"].values) if n_events else [],
            _strings(ds["event_detail"].values) if n_events else [],
            strict=True,
        )
    )
    n2 = ds.sizes["state"]
    return Trajectory(
        system=system,
        model=model,
        t_start=float(a["t_start"]),
        t_end=float(a["t_end"]),
        t0=_frozen(arr("t0")),
        h=_frozen(arr("h")),
        y0=_frozen(arr("y0").reshape(-1, n2)),
        F=_frozen(arr("F")),
        y_hist=arr("y_hist").copy(),
        impacts=impacts,
        loop_intervals=_frozen(arr("loop_intervals").reshape(-1, 2)),
        events=events,
        status=Status(a["status"]),
        message=str(a["message"]),
        options=options,
        loop_mode=str(a.get("loop_mode", "on")),
        info=json.loads(a.get("info", "{}")),
    )


# --- CSV ------------------------------------------------------------------------------------
def impacts_csv_path(path: str | os.PathLike) -> Path:
    """The impacts file written beside a CSV time history: ``<stem>_impacts.csv``."""
    path = Path(path)
    return path.with_name(f"{path.stem}_impacts.csv")


def _fmt(x: float) -> str:
    return repr(float(x)) if math.isfinite(x) else ("nan" if math.isnan(x) else str(float(x)))


def _header(trajectory, what: str) -> list[str]:
    from ._version import __version__

    tr = trajectory
    model = tr.model
    return [
        f"# vibroimpact {__version__}: {what}",
        f"# model: {'LinearSystem' if model is None else type(model).__name__}",
        f"# parameters: {json.dumps(model_parameters(model))}",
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


def save_csv(trajectory, path: str | os.PathLike, n_per_period: int = 200) -> Path:
    """Export a sampled time history to CSV, and the impacts to ``<stem>_impacts.csv``.

    Columns of the time history: ``t``, ``x1 .. xn``, ``v1 .. vn``, ``dx1 .. dxn``
    (dx_i = x_i(t) - x_i(t - T), the signal the loop feeds back) and ``loop_on`` (0/1), one row
    per point of ``trajectory.sample(n_per_period)``. Columns of the impacts: ``t``, ``dof``,
    ``stop``, ``v_minus``, ``v_plus``. Both files start with a block of lines beginning with
    ``#`` holding the version, the model's class and its parameters (as JSON), the delay and the
    run's status. Floats are written unrounded (Python's repr). Both files are written atomically.

    Returns the path of the time history.
    """
    from .errors import check_int

    n_per_period = check_int("n_per_period", n_per_period, ge=1)
    path = Path(path)
    tr = trajectory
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

    with _atomic_paths([path, impacts_csv_path(path)]) as (tmp, itmp):
        _write_lines(tmp, lines)
        _write_lines(itmp, ilines)
    return path


# --- dispatch -------------------------------------------------------------------------------
_WRITERS = {".nc": "netcdf", ".csv": "csv"}


def save(trajectory, path: str | os.PathLike, **kwargs: Any) -> Path:
    """Save ``trajectory``: ``.nc`` -> :func:`save_netcdf` (complete, reloadable with
    :func:`load`), ``.csv`` -> :func:`save_csv` (sampled export; ``kwargs`` go to it).

    Any other suffix raises :class:`~vibroimpact.ParameterError` naming ``out``. Returns the
    path written.
    """
    path = Path(path)
    kind = _WRITERS.get(path.suffix.lower())
    if kind is None:
        raise ParameterError(
            "out", str(path), "unsupported file type: the name must end in .nc or .csv"
        )
    if kind == "netcdf":
        if kwargs:
            raise ParameterError("out", str(path), f"NetCDF output takes no options {kwargs}")
        return save_netcdf(trajectory, path)
    return save_csv(trajectory, path, **kwargs)
