"""Periodic orbits inside result files.

Every field of a :class:`PeriodicOrbit` as dataset variables along one dimension, and back
(exact: the arrays are stored, not recomputed).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..serialize import dumps
from .orbits import PeriodicOrbit

__all__ = ["orbit_variables", "orbits_from_dataset", "decode_strings"]


def decode_strings(values: Any) -> list[str]:
    """Return the strings of a NetCDF string variable (bytes decoded)."""
    return [v.decode() if isinstance(v, bytes) else str(v) for v in np.asarray(values).tolist()]


def orbit_variables(orbits: Sequence[PeriodicOrbit], dim: str, prefix: str) -> dict:
    """Return the fields of ``orbits`` (same number of impacts) as dataset variables.

    Parameters
    ----------
    orbits : sequence of PeriodicOrbit
        The orbits; all with the same number of impacts and state dimension.
    dim : str
        The dimension along the orbits.
    prefix : str
        Prefix of the variable names (also of their impact and state dimensions).

    Returns
    -------
    dict
        ``{name: (dims, values)}`` for :class:`xarray.Dataset`.
    """
    m = orbits[0].n_impacts if orbits else 0
    d = orbits[0].y_minus.shape[1] if orbits else 0
    imp, st = f"{prefix}impact", f"{prefix}state"

    def stack(name, shape):
        return np.array([getattr(o, name) for o in orbits], float).reshape((len(orbits), *shape))

    return {
        f"{prefix}period": ((dim,), stack("period", ())),
        f"{prefix}k": ((dim,), np.array([o.k for o in orbits], np.int64)),
        f"{prefix}stops": ((dim,), np.array([dumps(list(o.stops)) for o in orbits], object)),
        f"{prefix}t": ((dim, imp), stack("t", (m,))),
        f"{prefix}y_minus": ((dim, imp, st), stack("y_minus", (m, d))),
        f"{prefix}y_plus": ((dim, imp, st), stack("y_plus", (m, d))),
        f"{prefix}durations": ((dim, imp), stack("durations", (m,))),
        f"{prefix}v_minus": ((dim, imp), stack("v_minus", (m,))),
        f"{prefix}margin": ((dim,), stack("margin", ())),
        f"{prefix}residual": ((dim,), stack("residual", ())),
        f"{prefix}info": ((dim,), np.array([dumps(o.info) for o in orbits], object)),
    }


def orbits_from_dataset(ds: Any, prefix: str, systems: Sequence[Any]) -> list[PeriodicOrbit]:
    """Return the orbits stored by :func:`orbit_variables` in ``ds``.

    Parameters
    ----------
    ds : xarray.Dataset
        The loaded dataset.
    prefix : str
        The prefix given to :func:`orbit_variables`.
    systems : sequence of LinearSystem
        The system of each orbit (rebuilt from the file's model).

    Returns
    -------
    list of PeriodicOrbit
    """
    stops = decode_strings(ds[f"{prefix}stops"].values)
    infos = decode_strings(ds[f"{prefix}info"].values)
    out = []
    for i, system in enumerate(systems):

        def arr(name, i=i):
            a = np.array(ds[f"{prefix}{name}"].values[i], float)
            return a

        out.append(
            PeriodicOrbit(
                system=system,
                period=float(arr("period")),
                k=int(ds[f"{prefix}k"].values[i]),
                stops=tuple(int(s) for s in json.loads(stops[i])),
                t=arr("t"),
                y_minus=arr("y_minus"),
                y_plus=arr("y_plus"),
                durations=arr("durations"),
                v_minus=arr("v_minus"),
                margin=float(arr("margin")),
                residual=float(arr("residual")),
                info=json.loads(infos[i]),
            )
        )
    return out
