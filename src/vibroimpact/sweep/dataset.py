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

__all__ = ["assemble", "Assembly", "write_netcdf", "load_sweep", "READABLE_FORMATS"]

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

# the per-impact variables (the last ``keep`` impacts of each window, padded): attributes
_IMPACT_ATTRS: dict[str, dict[str, str]] = {
    "v_minus": {"units": "m/s", "long_name": "velocity towards the stop just before the impact"},
    "phase": {"units": "rad", "long_name": "impact phase omega t mod 2 pi"},
    "impact_dof": {"long_name": "DOF of the impact (-1: padding)"},
    "impact_stop": {"long_name": "stop index of the impact (-1: padding)"},
}

# the counts, settling times and period per point: attributes
_COUNT_ATTRS: dict[str, dict[str, str]] = {
    "n_impacts": {"long_name": "impacts in the kept window"},
    "n_impacts_per_period": {"long_name": "impacts per excitation period in the kept window"},
    "settling_time": {
        "units": "s",
        "long_name": "settling time |x(t) - x(t-T)| < mu (NaN: not settled)",
    },
    "period_n": {
        "long_name": "excitation periods per repeat of the impacts (0: none, -1: no repeat)"
    },
}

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


class Assembly:
    """A sweep's dataset made while its results arrive: :func:`assemble`'s dataset.

    ``put`` takes each point's result, in any order. At the first one the dataset's arrays
    are allocated and the dataset itself is made around them (variables, coordinates,
    attributes); each result's impacts and settling times are written into the arrays as it
    comes. :meth:`dataset` then writes the per-point values in (converted as a whole, in
    index order) and adds the grazing transitions. A local pool's parent makes all but the
    last part while its workers compute, so that less is left after the last result. Where
    the dataset does not hold the arrays themselves (another xarray could copy them), it is
    made at the end from the filled arrays instead: the same dataset.
    """

    def __init__(
        self,
        model: Any,
        axes: list[tuple[str, np.ndarray]],
        s: SweepSettings,
        options: SolverOptions,
        count: int,
    ) -> None:
        self.model, self.axes, self.s, self.options = model, axes, s, options
        self.shape = tuple(len(v) for _, v in axes)
        self.dims = tuple(name for name, _ in axes)
        self.results: list[dict | None] = [None] * count
        self.arrays: dict[str, np.ndarray] | None = None
        self.ds: Any = None

    def _make(self) -> None:
        """Allocate the arrays and make the dataset around them."""
        import xarray as xr

        model, s, n_pts = self.model, self.s, len(self.results)
        names = tuple(model.states if is_general(model) else model.system().names)
        keep, dims, shape = s.keep, self.dims, self.shape
        a = {
            "v_minus": np.full((n_pts, keep), np.nan),
            "phase": np.full((n_pts, keep), np.nan),
            "impact_dof": np.full((n_pts, keep), -1, dtype=np.int64),
            "impact_stop": np.full((n_pts, keep), -1, dtype=np.int64),
            "n_impacts": np.zeros(shape, dtype=np.int64),
            "n_impacts_per_period": np.zeros(shape),
            "settling_time": np.full((n_pts, len(names)), np.nan),
            "period_n": np.zeros(shape, dtype=np.int64),
        }
        for key, _ in _STRINGS:
            a[key] = _strings([""] * n_pts, shape)
        for key, dtype, _ in _PER_POINT:
            a[key] = np.zeros(shape, dtype=dtype)
        self.arrays = a
        grid, full = dims + ("impact",), shape + (keep,)
        variables: dict[str, tuple] = {
            key: (grid, a[key].reshape(full), attrs) for key, attrs in _IMPACT_ATTRS.items()
        }
        variables["n_impacts"] = (dims, a["n_impacts"], _COUNT_ATTRS["n_impacts"])
        variables["n_impacts_per_period"] = (
            dims,
            a["n_impacts_per_period"],
            _COUNT_ATTRS["n_impacts_per_period"],
        )
        variables["settling_time"] = (
            dims + ("dof",),
            a["settling_time"].reshape(shape + (len(names),)),
            _COUNT_ATTRS["settling_time"],
        )
        variables["period_n"] = (dims, a["period_n"], _COUNT_ATTRS["period_n"])
        for key, attrs in _STRINGS:
            variables[key] = (dims, a[key], attrs)
        for key, _, attrs in _PER_POINT:
            variables[key] = (dims, a[key], attrs)
        coords = {name: (name, values) for name, values in self.axes}
        coords["impact"] = ("impact", np.arange(keep, dtype=np.int64))
        coords["dof"] = ("dof", _strings(names, (len(names),)))
        attrs = _attributes(model, self.axes, s, self.options)
        ds = xr.Dataset(variables, coords=coords, attrs=attrs)
        self.ds = ds if all(_holds(ds.variables[k].data, a[k]) for k in a) else None
        self._variables, self._coords, self._attrs = variables, coords, attrs

    def put(self, index: int, result: dict) -> None:
        """Take the result of point ``index`` (C order of the grid)."""
        if self.arrays is None:
            self._make()
        a = self.arrays
        self.results[index] = result
        m = len(result["v_minus"])
        a["v_minus"][index, :m] = result["v_minus"]
        a["phase"][index, :m] = result["phase"]
        a["impact_dof"][index, :m] = result["impact_dof"]
        a["impact_stop"][index, :m] = result["impact_stop"]
        a["settling_time"][index, :] = result["settling_time"]

    def dataset(self) -> Any:
        """The dataset of every point's result, with the grazing transitions."""
        import xarray as xr

        if self.arrays is None:
            self._make()
        a, results, shape = self.arrays, self.results, self.shape
        if any(r is None for r in results):
            missing = next(p for p, r in enumerate(results) if r is None)
            raise ValueError(f"the sweep's point {missing} has no result")

        def per_point(key: str, dtype: Any) -> np.ndarray:
            # a point stored by an older version lacks the newer fields: NaN there
            return np.array([r.get(key, np.nan) for r in results], dtype=dtype).reshape(shape)

        n_imp = per_point("n_impacts", np.int64)
        a["n_impacts"][...] = n_imp
        a["n_impacts_per_period"][...] = n_imp / float(self.s.window)
        a["period_n"][...] = per_point("period_n", np.int64)
        for key, _ in _STRINGS:
            a[key][...] = _strings((r[key] for r in results), shape)
        for key, dtype, _ in _PER_POINT:
            a[key][...] = per_point(key, dtype)
        ds = self.ds
        if ds is None:
            ds = xr.Dataset(self._variables, coords=self._coords, attrs=self._attrs)
        return ds.merge(grazing_transitions(ds), combine_attrs="override")


def _holds(data: Any, array: np.ndarray) -> bool:
    """Whether ``data`` (a dataset variable's) is ``array``'s memory, element for element."""
    return (
        isinstance(data, np.ndarray)
        and data.dtype == array.dtype
        and data.size == array.size
        and data.flags.c_contiguous
        and array.flags.c_contiguous
        and data.ctypes.data == array.ctypes.data
    )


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
    built = Assembly(model, axes, s, options, len(results))
    for index, result in enumerate(results):
        built.put(index, result)
    return built.dataset()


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
