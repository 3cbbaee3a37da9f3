"""A sweep's results as an :class:`xarray.Dataset`: assembly, the NetCDF file, loading it back.

The dataset carries the package's provenance attributes (:func:`vibroimpact.serialize.provenance`
with format ``'vibroimpact.sweep'``), the sweep's settings and solver options, and the grazing
transitions (:func:`~vibroimpact.sweep.grazing_transitions`). Files are NetCDF (h5netcdf engine,
floats unrounded, NaN stored as NaN) written atomically; :func:`load_sweep` reads them back.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..engine.options import SolverOptions
from ..errors import ParameterError
from ..serialize import dumps, provenance, to_json
from .general import is_general
from .grazing import GRAZING_MEASURE, GRAZING_SPACINGS, grazing_transitions
from .point import CHATTER_IMPACTS_PER_PERIOD
from .settings import FORMAT_NAME, FORMAT_VERSION, SweepSettings

__all__ = ["assemble", "write_netcdf", "load_sweep", "READABLE_FORMATS"]

#: The (format, format_version) pairs :func:`load_sweep` reads: this version's, and the
#: previous layout (format 'vibroimpact-sweep' 3), which holds the same variables.
READABLE_FORMATS: tuple[tuple[str, int], ...] = (
    (FORMAT_NAME, FORMAT_VERSION),
    ("vibroimpact-sweep", 3),
)

# per-point variables: (key, dtype, attributes)
_PER_POINT: tuple[tuple[str, Any, dict[str, str]], ...] = (
    ("min_v_minus", float, {
        "units": "m/s",
        "long_name": "v_minus of the slowest impact in the kept window (NaN: none)",
    }),
    ("min_gap", float, {
        "units": "m",
        "long_name": "closest approach to a stop of a flight that turns back before it "
        "(smallest interior gap minimum in the kept window; NaN: none)",
    }),
    ("amplitude", float, {
        "units": "m",
        "long_name": "peak-to-peak displacement of the DOFs with a stop in the window",
    }),
    ("peak_speed", float, {
        "units": "m/s",
        "long_name": "largest speed of the DOFs with a stop in the window",
    }),
    ("stick_fraction", float, {
        "long_name": "fraction of the kept window during which a friction element sticks "
        "(0: no friction or it never sticks)",
    }),
    ("grazing", bool, {
        "long_name": "a grazing impact or near-grazing flight in the kept window at the "
        "run's tolerances (find_grazing)",
    }),
)  # fmt: skip

_STRINGS: tuple[tuple[str, dict[str, str]], ...] = (
    (
        "classification",
        {
            "long_name": "no impact, contact, period-n, chatter, stick-slip, irregular or failed",
        },
    ),
    ("status", {"long_name": "status of the run ('error': it raised)"}),
    ("message", {}),
    ("engine", {"long_name": "engine that ran the point"}),
)


def _strings(items: Iterable[str], shape: tuple[int, ...]) -> np.ndarray:
    """Return an object array of str (what xarray reads back from NetCDF: files round-trip)."""
    items = list(items)
    a = np.empty(len(items), dtype=object)
    a[:] = items
    return a.reshape(shape)


def _impact_variables(
    dims: tuple[str, ...], shape: tuple[int, ...], keep: int, results: list[dict]
) -> dict[str, tuple]:
    """The per-impact variables (the last ``keep`` impacts of each window, padded)."""
    n_pts = len(results)
    vm = np.full((n_pts, keep), np.nan)
    ph = np.full((n_pts, keep), np.nan)
    idof = np.full((n_pts, keep), -1, dtype=np.int64)
    istop = np.full((n_pts, keep), -1, dtype=np.int64)
    for p, r in enumerate(results):
        m = len(r["v_minus"])
        vm[p, :m] = r["v_minus"]
        ph[p, :m] = r["phase"]
        idof[p, :m] = r["impact_dof"]
        istop[p, :m] = r["impact_stop"]
    grid = dims + ("impact",)
    full = shape + (keep,)
    return {
        "v_minus": (
            grid,
            vm.reshape(full),
            {"units": "m/s", "long_name": "velocity towards the stop just before the impact"},
        ),
        "phase": (
            grid,
            ph.reshape(full),
            {"units": "rad", "long_name": "impact phase omega t mod 2 pi"},
        ),
        "impact_dof": (
            grid,
            idof.reshape(full),
            {"long_name": "DOF of the impact (-1: padding)"},
        ),
        "impact_stop": (
            grid,
            istop.reshape(full),
            {"long_name": "stop index of the impact (-1: padding)"},
        ),
    }


def _point_variables(
    dims: tuple[str, ...],
    shape: tuple[int, ...],
    s: SweepSettings,
    n_names: int,
    results: list[dict],
) -> dict[str, tuple]:
    """The per-point variables: counts, settling times, period, classification, closeness."""

    def per_point(key: str, dtype: Any) -> np.ndarray:
        # a point stored by an older version lacks the newer fields: NaN there
        return np.array([r.get(key, np.nan) for r in results], dtype=dtype).reshape(shape)

    st = np.full((len(results), n_names), np.nan)
    for p, r in enumerate(results):
        st[p, :] = r["settling_time"]
    n_imp = per_point("n_impacts", np.int64)
    variables: dict[str, tuple] = {
        "n_impacts": (dims, n_imp, {"long_name": "impacts in the kept window"}),
        "n_impacts_per_period": (
            dims,
            n_imp / float(s.window),
            {"long_name": "impacts per excitation period in the kept window"},
        ),
        "settling_time": (
            dims + ("dof",),
            st.reshape(shape + (n_names,)),
            {"units": "s", "long_name": "settling time |x(t) - x(t-T)| < mu (NaN: not settled)"},
        ),
        "period_n": (
            dims,
            per_point("period_n", np.int64),
            {"long_name": "excitation periods per repeat of the impacts (0: none, -1: no repeat)"},
        ),
    }
    for key, attrs in _STRINGS:
        variables[key] = (dims, _strings((r[key] for r in results), shape), attrs)
    for key, dtype, attrs in _PER_POINT:
        variables[key] = (dims, per_point(key, dtype), attrs)
    return variables


def _attributes(
    model: Any, axes: list[tuple[str, np.ndarray]], s: SweepSettings, options: SolverOptions
) -> dict[str, Any]:
    """Provenance, the swept names, the settings and the options (JSON where not scalar)."""
    period = {} if s.period is None else {"period": dumps(s.period)}  # a general model's
    return {
        **period,
        **provenance(FORMAT_NAME, FORMAT_VERSION, model, by_reference=True),
        "parameters": dumps([name for name, _ in axes]),
        "transient_periods": s.transient_periods,
        "periods_kept": s.window,
        "keep": s.keep,
        "rtol": options.rtol,
        "atol": options.atol,
        "loop": s.loop,
        "engine": s.engine,
        "tol": s.tol,
        "x0": dumps(s.x0),
        "v0": dumps(s.v0),
        "mu": dumps(s.mu),
        "options": dumps(to_json(options)),
        "chatter_impacts_per_period": CHATTER_IMPACTS_PER_PERIOD,
        "grazing_spacings": GRAZING_SPACINGS,
        "grazing_measure": GRAZING_MEASURE,
    }


def assemble(
    model: Any,
    axes: list[tuple[str, np.ndarray]],
    s: SweepSettings,
    options: SolverOptions,
    results: list[dict],
) -> Any:
    """Return the sweep's dataset from the results of its points (by index, C order).

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The base model.
    axes : list of (str, numpy.ndarray)
        The swept parameters and their values.
    s : SweepSettings
        The sweep's settings.
    options : SolverOptions
        The integrator's options.
    results : list of dict
        The result of every point.

    Returns
    -------
    xarray.Dataset
        The variables described in :func:`vibroimpact.sweep.sweep`, with the grazing
        transitions.
    """
    import xarray as xr

    shape = tuple(len(v) for _, v in axes)
    dims = tuple(name for name, _ in axes)
    names = tuple(model.states if is_general(model) else model.system().names)
    variables = {
        **_impact_variables(dims, shape, s.keep, results),
        **_point_variables(dims, shape, s, len(names), results),
    }
    order = ["v_minus", "phase", "impact_dof", "impact_stop"]
    order += [k for k in variables if k not in order]
    coords = {name: (name, values) for name, values in axes}
    coords["impact"] = ("impact", np.arange(s.keep, dtype=np.int64))
    coords["dof"] = ("dof", _strings(names, (len(names),)))
    ds = xr.Dataset(
        {k: variables[k] for k in order}, coords=coords, attrs=_attributes(model, axes, s, options)
    )
    return ds.merge(grazing_transitions(ds), combine_attrs="override")


def write_netcdf(ds: Any, out: Path) -> None:
    """Write ``ds`` to ``out`` with the package's one NetCDF writer (atomic, NaN kept)."""
    from ..io import write_netcdf as write

    write(ds, out)


def load_sweep(path: str | os.PathLike) -> Any:
    """Return the sweep dataset stored in ``path`` (written by ``sweep(..., out=path)``).

    Parameters
    ----------
    path : path
        A ``.nc`` file of a sweep (this format version, or the previous layout, version 3).

    Returns
    -------
    xarray.Dataset
        The dataset, loaded into memory (the file is closed).

    Raises
    ------
    FileNotFoundError
        There is no such file.
    ParameterError
        The file is not a sweep, or of a format version this package does not read.
    """
    from ..io import open_result

    if not isinstance(path, (str, os.PathLike)):
        raise ParameterError("path", path, "must be a path to a sweep's .nc file")
    ds = open_result(path, "sweep")
    found = (str(ds.attrs.get("format", "")), int(ds.attrs.get("format_version", 0)))
    if found not in READABLE_FORMATS:
        readable = ", ".join(f"{n!r} version {v}" for n, v in READABLE_FORMATS)
        raise ParameterError(
            "path",
            str(path),
            f"is not a sweep file this vibroimpact reads: format {found[0]!r} version "
            f"{found[1]} (reads {readable})",
        )
    return ds
