"""Files of a general model's orbits and branches: NetCDF (complete, reloadable) and CSV.

Each file holds the model's equations (the layout-3 record of
:func:`vibroimpact.io.general_attrs`: the provenance of :func:`vibroimpact.serialize.provenance`
with ``model_definition``), so that :func:`vibroimpact.load` parses the model again and rebuilds
the result: a :class:`~vibroimpact.analysis.general.GeneralOrbit` (format
``vibroimpact.general_orbit``), a :class:`~vibroimpact.analysis.general.GeneralBranch`
(``vibroimpact.general_branch``, its points' and special points' orbits in full) or a
:class:`~vibroimpact.analysis.general.DDEOrbit` (``vibroimpact.dde_orbit``, its mesh and node
values). Every float is stored as float64, unrounded, and complex numbers as ``*_real`` /
``*_imag`` pairs, so a loaded result holds exactly the numbers that were saved; what is not
data (the shooting equations behind :meth:`GeneralOrbit.state`, the collocation problem behind
:meth:`DDEOrbit.state`) is rebuilt from the model, and evaluates as the original.

A branch's CSV (:func:`save_general_branch_csv`) has one row per point: the parameter, each
event's time, speed and state before it (``y_minus_<state>_<j>``), the margin, the multipliers,
``max_abs_multiplier``, ``rate`` and ``stable``, after ``#`` lines holding the same provenance
(the model's definition among them: :func:`vibroimpact.io.model_from_csv` rebuilds the model).
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ParameterError
from ...serialize import dumps

__all__ = [
    "GENERAL_ORBIT_FORMAT",
    "GENERAL_BRANCH_FORMAT",
    "DDE_ORBIT_FORMAT",
    "general_orbit_dataset",
    "general_branch_dataset",
    "dde_orbit_dataset",
    "save_general_orbit",
    "save_general_branch",
    "save_general_branch_csv",
    "save_dde_orbit",
    "load_general_orbit",
    "load_general_branch",
    "load_dde_orbit",
]

#: The ``format`` attribute of a GeneralOrbit's file.
GENERAL_ORBIT_FORMAT = "vibroimpact.general_orbit"
#: The ``format`` attribute of a GeneralBranch's file.
GENERAL_BRANCH_FORMAT = "vibroimpact.general_branch"
#: The ``format`` attribute of a DDEOrbit's file.
DDE_ORBIT_FORMAT = "vibroimpact.dde_orbit"
_VERSION = 1


# --- GeneralOrbit fields as variables along one dimension ------------------------------------
def _orbit_variables(orbits: list, dim: str, prefix: str) -> dict[str, Any]:
    """Every field of ``orbits`` (one event sequence, one state size) as dataset variables."""
    n_orb = len(orbits)
    m = orbits[0].n_events if orbits else 0
    n = orbits[0].monodromy.shape[0] if orbits else 0
    ev, st = f"{prefix}event", f"{prefix}state"

    def stack(name: str, shape: tuple[int, ...], dtype: Any = float) -> np.ndarray:
        return np.array([getattr(o, name) for o in orbits], dtype).reshape((n_orb, *shape))

    mu = stack("multipliers", (n,), complex)
    return {
        f"{prefix}period": ((dim,), stack("period", ())),
        f"{prefix}k": ((dim,), np.array([o.k for o in orbits], np.int64)),
        f"{prefix}t": ((dim, ev), stack("t", (m,))),
        f"{prefix}y_minus": ((dim, ev, st), stack("y_minus", (m, n))),
        f"{prefix}y_plus": ((dim, ev, st), stack("y_plus", (m, n))),
        f"{prefix}durations": ((dim, ev), stack("durations", (m,))),
        f"{prefix}speeds": ((dim, ev), stack("speeds", (m,))),
        f"{prefix}margin": ((dim,), stack("margin", ())),
        f"{prefix}monodromy": ((dim, st, f"{st}_"), stack("monodromy", (n, n))),
        f"{prefix}multiplier_real": ((dim, f"{prefix}multiplier"), mu.real),
        f"{prefix}multiplier_imag": ((dim, f"{prefix}multiplier"), mu.imag),
        f"{prefix}start_t": ((dim,), np.array([o.start[0] for o in orbits], float)),
        f"{prefix}start_y": ((dim, st), np.array([o.start[1] for o in orbits], float)),
        f"{prefix}start_mode": ((dim,), np.array([o.start[2] for o in orbits], np.int64)),
        f"{prefix}residual": ((dim,), stack("residual", ())),
        f"{prefix}autonomous": ((dim,), np.array([o.autonomous for o in orbits], np.int8)),
        f"{prefix}sequence": (
            (dim,),
            np.array(
                [
                    dumps(
                        {
                            "events": o.events,
                            "event_index": o.event_index,
                            "modes": o.modes,
                            "delay_multiples": o.delay_multiples,
                        }
                    )  # fmt: skip
                    for o in orbits
                ],
                dtype=object,
            ),
        ),
        f"{prefix}parameters": (
            (dim,),
            np.array([dumps(o.model.parameters()) for o in orbits], dtype=object),
        ),
        f"{prefix}info": ((dim,), np.array([dumps(o.info) for o in orbits], dtype=object)),
    }


def _strings(values: Any) -> list[str]:
    return [v.decode() if isinstance(v, bytes) else str(v) for v in np.asarray(values).tolist()]


def _orbits_from(ds: Any, prefix: str, model: Any, eqs: Any = None) -> list:
    """The GeneralOrbits stored by :func:`_orbit_variables`, each with its shooting rebuilt."""
    from .equations import ModelEquations
    from .orbits import GeneralOrbit, GeneralShooting

    if f"{prefix}period" not in ds or ds[f"{prefix}period"].size == 0:
        return []
    eqs = eqs if eqs is not None else ModelEquations(model)
    seqs = [json.loads(s) for s in _strings(ds[f"{prefix}sequence"].values)]
    params = [json.loads(s) for s in _strings(ds[f"{prefix}parameters"].values)]
    infos = [json.loads(s) for s in _strings(ds[f"{prefix}info"].values)]
    base = model.parameters()
    out = []
    for i, (seq, par, info) in enumerate(zip(seqs, params, infos, strict=True)):

        def arr(name: str, dtype: Any = float, i: int = i) -> np.ndarray:
            return np.array(ds[f"{prefix}{name}"].values[i], dtype=dtype)

        if "closest" in info:  # a tuple (event, time) before JSON, NaN written as null
            name, tm = info["closest"]
            info["closest"] = (name, float("nan") if tm is None else float(tm))
        changed = {k: v for k, v in par.items() if base.get(k) != v}
        orbit_model = model.replace(**changed) if changed else model
        k = int(arr("k", np.int64))
        shooting = GeneralShooting(
            orbit_model, info.get("period"), k, eqs=eqs, rtol=info.get("rtol", 1e-12),
            atol=info.get("atol", 1e-14), autonomous_ok=True,
        )  # fmt: skip
        out.append(
            GeneralOrbit(
                model=orbit_model,
                period=float(arr("period")),
                k=k,
                events=tuple(seq["events"]),
                event_index=tuple(int(j) for j in seq["event_index"]),
                modes=tuple(seq["modes"]),
                t=arr("t"),
                y_minus=arr("y_minus"),
                y_plus=arr("y_plus"),
                durations=arr("durations"),
                speeds=arr("speeds"),
                margin=float(arr("margin")),
                monodromy=arr("monodromy"),
                multipliers=arr("multiplier_real") + 1j * arr("multiplier_imag"),
                delay_multiples=tuple(int(j) for j in seq["delay_multiples"]),
                start=(float(arr("start_t")), arr("start_y"), int(arr("start_mode", np.int64))),
                residual=float(arr("residual")),
                info=info,
                shooting=shooting,
                autonomous=bool(arr("autonomous", np.int8)),
            )
        )
    return out


def _open(path: str | os.PathLike, fmt: str, what: str) -> Any:
    from ...io import check_format, open_result

    ds = open_result(path, what)
    check_format(ds, path, fmt, _VERSION, what)
    return ds


def _check_nc(path: str | os.PathLike, what: str) -> Path:
    path = Path(path)
    if path.suffix.lower() != ".nc":
        raise ParameterError("path", str(path), f"must end in .nc (a {what} file)")
    return path


# --- GeneralOrbit --------------------------------------------------------------------------
def general_orbit_dataset(orbit: Any) -> Any:
    """Return a :class:`GeneralOrbit` as an :class:`xarray.Dataset` (see the module doc).

    Parameters
    ----------
    orbit : GeneralOrbit

    Returns
    -------
    xarray.Dataset
        Dimensions ``orbit`` (length 1), ``event``, ``state``, ``multiplier``.
    """
    import xarray as xr

    from ...io import general_attrs

    data = _orbit_variables([orbit], "orbit", "")
    return xr.Dataset(data, attrs=general_attrs(GENERAL_ORBIT_FORMAT, _VERSION, orbit.model))


def save_general_orbit(orbit: Any, path: str | os.PathLike) -> Path:
    """Write a :class:`GeneralOrbit` to a NetCDF file, atomically; read it with ``vi.load``.

    Parameters
    ----------
    orbit : GeneralOrbit
    path : str or path-like
        Must end in ``.nc``.

    Returns
    -------
    Path
    """
    from ...io import write_netcdf

    return write_netcdf(general_orbit_dataset(orbit), _check_nc(path, "general orbit"))


def load_general_orbit(path: str | os.PathLike) -> Any:
    """Read a :class:`GeneralOrbit` written by :func:`save_general_orbit`.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    GeneralOrbit
        Its model parsed again from the file (equal to the one saved), every array as saved,
        and its shooting equations rebuilt (so :meth:`GeneralOrbit.state` evaluates).

    Raises
    ------
    ParameterError
        If the file is not a general orbit's or its model cannot be rebuilt.
    """
    from ...io import general_model_from

    ds = _open(path, GENERAL_ORBIT_FORMAT, "general orbit")
    (orbit,) = _orbits_from(ds, "", general_model_from(ds, path))
    return orbit


# --- GeneralBranch -------------------------------------------------------------------------
def general_branch_dataset(br: Any) -> Any:
    """Return a :class:`GeneralBranch` as an :class:`xarray.Dataset` (see the module doc).

    Parameters
    ----------
    br : GeneralBranch

    Returns
    -------
    xarray.Dataset
        Dimensions ``point`` (the parameter's values are the coordinate named after it),
        ``special`` and those of the orbits (variables ``orbit_*`` per point,
        ``special_orbit_*`` per special point), ``rate``, ``stable``,
        ``max_abs_multiplier``; the special points' ``special_kind``, ``special_value``,
        ``special_info``.
    """
    import xarray as xr

    from ...io import general_attrs

    sp = br.special
    orbits = list(br.orbits)
    data = {
        **_orbit_variables(orbits, "point", "orbit_"),
        "max_abs_multiplier": (
            ("point",),
            np.array([np.max(np.abs(o.multipliers)) for o in orbits], float),
        ),
        "rate": (("point",), np.full(len(orbits), np.nan) if br.rates is None else br.rates),
        "stable": (("point",), np.asarray(br.stable, np.int8)),
        "special_kind": (("special",), np.array([s.kind for s in sp], dtype=object)),
        "special_value": (("special",), np.array([s.value for s in sp], float)),
        "special_info": (("special",), np.array([dumps(s.info) for s in sp], dtype=object)),
    }
    if sp:
        data.update(_orbit_variables([s.orbit for s in sp], "special", "special_orbit_"))
    # the values' coordinate is named after the parameter, unless a variable has that name
    name = br.parameter if br.parameter not in data else f"{br.parameter}_value"
    attrs = {
        **general_attrs(GENERAL_BRANCH_FORMAT, _VERSION, orbits[0].model),
        "parameter": br.parameter,
        "values_name": name,
        "status": br.status,
        "message": br.message,
        "has_rates": int(br.rates is not None),
    }
    coords = {name: (("point",), np.asarray(br.values, float))}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def save_general_branch(br: Any, path: str | os.PathLike) -> Path:
    """Write a :class:`GeneralBranch` to a NetCDF file, atomically; read it with ``vi.load``.

    Parameters
    ----------
    br : GeneralBranch
    path : str or path-like
        ``.nc``; a ``.csv`` goes to :func:`save_general_branch_csv`.

    Returns
    -------
    Path
    """
    from ...io import write_netcdf

    if Path(path).suffix.lower() == ".csv":
        return save_general_branch_csv(br, path)
    return write_netcdf(general_branch_dataset(br), _check_nc(path, "general branch"))


def save_general_branch_csv(br: Any, path: str | os.PathLike) -> Path:
    """Write a :class:`GeneralBranch` as CSV, one row per point (see the module doc).

    Parameters
    ----------
    br : GeneralBranch
    path : str or path-like

    Returns
    -------
    Path
    """
    import xarray as xr

    from ...cli.tables import write_dataset_csv

    full = general_branch_dataset(br)
    name = full.attrs["values_name"]
    keep = {
        "t": "orbit_t", "speed": "orbit_speeds", "margin": "orbit_margin",
        "multiplier_real": "orbit_multiplier_real", "multiplier_imag": "orbit_multiplier_imag",
        "max_abs_multiplier": "max_abs_multiplier", "rate": "rate", "stable": "stable",
    }  # fmt: skip
    values = full[name].values
    name = name if name not in keep and not name.startswith("y_minus_") else f"{name}_value"
    data: dict[str, tuple[tuple[str, ...], Any]] = {name: (("point",), values)}  # first column
    data.update({
        new: (("point", *[d for d in full[old].dims if d != "point"]), full[old].values)
        for new, old in keep.items()
    })  # fmt: skip
    states = br.orbits[0].model.states
    ym = full["orbit_y_minus"].values
    for i, s in enumerate(states):
        data[f"y_minus_{s}"] = (("point", "orbit_event"), ym[:, :, i])
    attrs = dict(full.attrs)
    attrs["events"] = dumps(list(br.orbits[0].events))
    ds = xr.Dataset(data, attrs=attrs)
    return write_dataset_csv(ds, path, ("point",))


def load_general_branch(path: str | os.PathLike) -> Any:
    """Read a :class:`GeneralBranch` written by :func:`save_general_branch` (NetCDF).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    GeneralBranch
        Its model parsed again; every point's and special point's orbit rebuilt as saved.

    Raises
    ------
    ParameterError
        If the file is not a general branch's or its model cannot be rebuilt.
    """
    from ...io import general_model_from
    from .continuation import GeneralBranch, GeneralSpecialPoint
    from .equations import ModelEquations

    ds = _open(path, GENERAL_BRANCH_FORMAT, "general branch")
    a = ds.attrs
    model = general_model_from(ds, path)
    eqs = ModelEquations(model)
    orbits = _orbits_from(ds, "orbit_", model, eqs)
    sp_orbits = _orbits_from(ds, "special_orbit_", model, eqs)
    kinds = _strings(ds["special_kind"].values) if ds.sizes.get("special", 0) else []
    infos = [json.loads(s) for s in _strings(ds["special_info"].values)] if kinds else []
    special = tuple(
        GeneralSpecialPoint(kind, float(v), orb, info)
        for kind, v, orb, info in zip(
            kinds, np.asarray(ds["special_value"].values, float), sp_orbits, infos, strict=True
        )
    )
    rates = np.array(ds["rate"].values, float) if int(a.get("has_rates", 1)) else None
    return GeneralBranch(
        parameter=str(a["parameter"]),
        values=np.array(ds[a.get("values_name", a["parameter"])].values, float),
        orbits=tuple(orbits),
        special=special,
        status=str(a["status"]),
        message=str(a["message"]),
        rates=rates,
    )


# --- DDEOrbit ------------------------------------------------------------------------------
def _items(problem: Any) -> list[list]:
    return [[it.j, it.level, it.tau, it.w] for it in problem.items]


def dde_orbit_dataset(orbit: Any) -> Any:
    """Return a :class:`DDEOrbit` as an :class:`xarray.Dataset` (see the module doc).

    Parameters
    ----------
    orbit : DDEOrbit

    Returns
    -------
    xarray.Dataset
        ``t``, ``y_minus``, ``y_plus`` per event, the mesh ``bounds`` and the node ``values``
        (piece, node, state); the attributes hold the period, N, the breakpoint levels, the
        event sequence and the mesh's structure.
    """
    import xarray as xr

    from ...io import general_attrs

    pr = orbit.problem
    data = {
        "t": (("event",), np.asarray(orbit.t, float)),
        "y_minus": (("event", "state"), np.asarray(orbit.y_minus, float)),
        "y_plus": (("event", "state"), np.asarray(orbit.y_plus, float)),
        "bounds": (("bound",), np.asarray(orbit.bounds, float)),
        "values": (("piece", "node", "state"), np.asarray(orbit.values, float)),
    }
    attrs = {
        **general_attrs(DDE_ORBIT_FORMAT, _VERSION, orbit.model),
        "period": float(orbit.period),
        "N": int(orbit.N),
        "levels": int(pr.L),
        "events": dumps(list(orbit.events)),
        "modes": dumps(list(orbit.modes)),
        "sequence": dumps([list(s) for s in pr.seq]),
        "mesh": dumps(_items(pr)),
        "residual": float(orbit.residual),
        "iterations": int(orbit.iterations),
    }
    return xr.Dataset(data, attrs=attrs)


def save_dde_orbit(orbit: Any, path: str | os.PathLike) -> Path:
    """Write a :class:`DDEOrbit` to a NetCDF file, atomically; read it with ``vi.load``.

    Parameters
    ----------
    orbit : DDEOrbit
    path : str or path-like
        Must end in ``.nc``.

    Returns
    -------
    Path
    """
    from ...io import write_netcdf

    return write_netcdf(dde_orbit_dataset(orbit), _check_nc(path, "DDE orbit"))


def load_dde_orbit(path: str | os.PathLike) -> Any:
    """Read a :class:`DDEOrbit` written by :func:`save_dde_orbit`.

    The collocation problem is rebuilt from the model, the event sequence and times, and must
    give the mesh the file records (else the file is refused).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    DDEOrbit
        Its model parsed again, its mesh and node values as saved.

    Raises
    ------
    ParameterError
        If the file is not a DDE orbit's, its model cannot be rebuilt, or the rebuilt mesh is
        not the file's.
    """
    from ...io import general_model_from
    from .dde_orbit import CollocationProblem, DDEOrbit

    ds = _open(path, DDE_ORBIT_FORMAT, "DDE orbit")
    a = ds.attrs
    model = general_model_from(ds, path)
    seq = tuple((int(e), int(m)) for e, m in json.loads(a["sequence"]))
    t = np.array(ds["t"].values, float)
    N, P = int(a["N"]), float(a["period"])
    prob = CollocationProblem(model, P, seq, t, N, int(a["levels"]))
    if _items(prob) != json.loads(a["mesh"]):
        raise ParameterError(
            "path", str(path), "its collocation mesh differs from the one its model gives"
        )
    return DDEOrbit(
        model, P, t, np.array(ds["y_minus"].values, float), np.array(ds["y_plus"].values, float),
        tuple(json.loads(a["events"])), tuple(json.loads(a["modes"])), N,
        np.array(ds["bounds"].values, float), np.array(ds["values"].values, float),
        float(a["residual"]), int(a["iterations"]), prob,
    )  # fmt: skip
