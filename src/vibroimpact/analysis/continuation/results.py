"""Results of continuations as data, and their files.

:class:`Branch`, :class:`SpecialPoint`, :class:`SpecialCurve`, their NetCDF files
(:meth:`Branch.save`, :func:`load_branch`, :meth:`SpecialCurve.save`, :func:`load_curve`).
"""

from __future__ import annotations

import enum
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ParameterError
from ...serialize import dumps, provenance, rebuild_model
from ..orbit_io import decode_strings, orbit_variables, orbits_from_dataset
from ..orbits import PeriodicOrbit, orbit_from_shooting
from .family import FastFlow, frozen

__all__ = [
    "BRANCH_FORMAT",
    "CURVE_FORMAT",
    "BranchStatus",
    "SpecialPoint",
    "Branch",
    "SpecialCurve",
    "load_branch",
    "load_curve",
    "build_branch",
]

#: The ``format`` attribute of branch files (files named "vibroimpact-branch" are read too).
BRANCH_FORMAT = "vibroimpact.branch"
#: The ``format`` attribute of special-curve files ("vibroimpact-special-curve" is read too).
CURVE_FORMAT = "vibroimpact.curve"
_FORMAT_VERSION = 1
_OLD_NAMES = {BRANCH_FORMAT: "vibroimpact-branch", CURVE_FORMAT: "vibroimpact-special-curve"}


class BranchStatus(enum.Enum):
    """Why a continuation stopped."""

    TO_REACHED = "to_reached"
    GRAZING = "grazing"
    LEFT_RANGE = "left_range"
    MAX_STEPS = "max_steps"
    NO_CONVERGENCE = "no_convergence"

    @property
    def ok(self) -> bool:
        """True for the ends a continuation is meant to have (to, grazing, back out of range)."""
        return self in (BranchStatus.TO_REACHED, BranchStatus.GRAZING, BranchStatus.LEFT_RANGE)


@dataclass(frozen=True)
class SpecialPoint:
    """A located special point of a branch.

    Attributes
    ----------
    kind : str
        'fold', 'branch_point', 'period_doubling', 'neimark_sacker', 'grazing' or
        'delayed_stability'.
    parameter : float
        The parameter value.
    index : int
        Its row in the branch's arrays (special points are points of the branch).
    orbit : PeriodicOrbit
        The orbit there.
    multipliers : ndarray, shape (2 n,)
        Its Floquet multipliers (no loop), by decreasing modulus.
    info : dict
        Details: for 'grazing' ``type`` ('interior': a local minimum of a gap on the stop, with
        ``flight``, ``stop`` and ``time``; 'v_minus': a zero-velocity impact, with ``impact``).
    """

    kind: str
    parameter: float
    index: int
    orbit: PeriodicOrbit
    multipliers: np.ndarray
    info: dict = field(default_factory=dict)


def _orbit_at(model: Any, k: int, stops: tuple[int, ...], t, y_minus) -> PeriodicOrbit:
    system = model.system()
    period = 2 * math.pi * k / system.omega
    z = np.concatenate([t, y_minus.ravel()])
    return orbit_from_shooting(
        system, FastFlow(system), k, stops, z, period, info={"from": "continuation"}
    )


def _write(ds: Any, path: str | os.PathLike) -> Path:
    from ...files import atomic_path

    path = Path(path)
    if path.suffix.lower() != ".nc":
        raise ParameterError("path", str(path), "must end in .nc")
    enc = {k: {"_FillValue": None} for k, v in ds.variables.items() if v.dtype.kind == "f"}
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=enc)
    return path


def _read(path: str | os.PathLike, fmt: str, what: str) -> Any:
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(2, "No such file", str(path))
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise ParameterError("path", str(path), f"not a readable NetCDF file ({exc})") from exc
    if ds.attrs.get("format") not in (fmt, _OLD_NAMES[fmt]):
        raise ParameterError("path", str(path), f"not a vibroimpact {what} file")
    if int(ds.attrs.get("format_version", 0)) > _FORMAT_VERSION:
        raise ParameterError(
            "path",
            str(path),
            f"written in format version {ds.attrs['format_version']}; this version reads up "
            f"to {_FORMAT_VERSION}",
        )
    return ds


def _complex(ds: Any, name: str) -> np.ndarray:
    return frozen(ds[f"{name}_real"].values + 1j * ds[f"{name}_imag"].values)


@dataclass(frozen=True)
class Branch:
    """A branch of periodic impact orbits, as data.

    Attributes
    ----------
    model : model
        The model at the start; the point i is ``model.replace(**{parameter: values[i]})``.
    parameter : str
        The continued parameter.
    k : int
        Excitation periods per orbit period.
    stops : tuple of int
        The impact sequence.
    values : ndarray, shape (n,)
        Parameter values along the branch.
    arclength : ndarray, shape (n,)
        Scaled arclength from the start.
    t : ndarray, shape (n, m)
        Impact times in [0, P).
    y_minus : ndarray, shape (n, m, 2 n_dof)
        States just before the impacts.
    v_minus : ndarray, shape (n, m)
        Incoming velocities.
    impact_phase : ndarray, shape (n, m)
        omega t_j mod 2 pi.
    margin : ndarray, shape (n,)
        :func:`~vibroimpact.analysis.gap_margin` (inf: no interior minimum of a gap).
    multipliers : ndarray, shape (n, 2 n_dof), complex
        Floquet multipliers without the loop, by decreasing modulus.
    stable : ndarray, shape (n,), bool
        From the delayed rate where computed, else max |multiplier| < 1 (the branch point that
        starts a period-doubled branch, where a multiplier is exactly 1, takes its neighbour's).
    rate, radius_A, radius_B : ndarray, shape (n,)
        The delayed spectrum's rate and spectral radii (NaN where not computed).
    delayed_multipliers : ndarray, shape (n, 4), complex
        Dominant multipliers of piece A of the delayed map (NaN-padded).
    special : tuple of SpecialPoint
        The located special points, in order along the branch.
    status : BranchStatus
        Why the continuation stopped.
    message : str
        The same in words.
    info : dict
        Start, end, steps and details of the start.
    """

    model: Any
    parameter: str
    k: int
    stops: tuple[int, ...]
    values: np.ndarray
    arclength: np.ndarray
    t: np.ndarray
    y_minus: np.ndarray
    v_minus: np.ndarray
    impact_phase: np.ndarray
    margin: np.ndarray
    multipliers: np.ndarray
    stable: np.ndarray
    rate: np.ndarray
    radius_A: np.ndarray
    radius_B: np.ndarray
    delayed_multipliers: np.ndarray
    special: tuple[SpecialPoint, ...]
    status: BranchStatus
    message: str
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.values.size)

    def special_points(self, kind: str | None = None) -> list[SpecialPoint]:
        """Return the special points (of one ``kind``), in order along the branch."""
        return [sp for sp in self.special if kind is None or sp.kind == kind]

    def model_at(self, i: int) -> Any:
        """Return the model at point i."""
        return self.model.replace(**{self.parameter: float(self.values[i])})

    def orbit(self, i: int) -> PeriodicOrbit:
        """Return the periodic orbit at point i (rebuilt from the stored impacts, exact)."""
        return _orbit_at(self.model_at(i), self.k, self.stops, self.t[i], self.y_minus[i])

    @property
    def max_abs_multiplier(self) -> np.ndarray:
        """Return max |multiplier| at each point, shape (n,)."""
        return np.max(np.abs(self.multipliers), axis=1)

    def to_dataset(self) -> Any:
        """Return the branch as an :class:`xarray.Dataset`.

        Dimensions point, impact, multiplier, special.

        Complex numbers are stored as ``*_real`` and ``*_imag`` pairs; ``stable`` as int8; the
        special points' orbits in full (``special_*`` variables).
        """
        import xarray as xr

        sp = self.special
        n_state = self.y_minus.shape[2]
        n_mu = self.multipliers.shape[1]
        data = {
            "arclength": (("point",), self.arclength),
            "t_impact": (("point", "impact"), self.t),
            "y_minus": (("point", "impact", "state"), self.y_minus),
            "v_minus": (("point", "impact"), self.v_minus),
            "impact_phase": (("point", "impact"), self.impact_phase),
            "margin": (("point",), self.margin),
            "multiplier_real": (("point", "multiplier"), self.multipliers.real),
            "multiplier_imag": (("point", "multiplier"), self.multipliers.imag),
            "max_abs_multiplier": (("point",), self.max_abs_multiplier),
            "stable": (("point",), self.stable.astype(np.int8)),
            "rate": (("point",), self.rate),
            "radius_A": (("point",), self.radius_A),
            "radius_B": (("point",), self.radius_B),
            "delayed_multiplier_real": (("point", "delayed"), self.delayed_multipliers.real),
            "delayed_multiplier_imag": (("point", "delayed"), self.delayed_multipliers.imag),
            "special_kind": (("special",), np.array([s.kind for s in sp], dtype=object)),
            "special_parameter": (("special",), np.array([s.parameter for s in sp], float)),
            "special_index": (("special",), np.array([s.index for s in sp], np.int64)),
            "special_info": (("special",), np.array([dumps(s.info) for s in sp], dtype=object)),
            "special_multiplier_real": (
                ("special", "multiplier"),
                np.array([s.multipliers.real for s in sp], float).reshape(len(sp), n_mu),
            ),
            "special_multiplier_imag": (
                ("special", "multiplier"),
                np.array([s.multipliers.imag for s in sp], float).reshape(len(sp), n_mu),
            ),
            **orbit_variables([s.orbit for s in sp], "special", "special_orbit_"),
        }
        coords = {self.parameter: (("point",), self.values), "state": np.arange(n_state)}
        attrs = {
            **provenance(BRANCH_FORMAT, _FORMAT_VERSION, self.model),
            "parameter": self.parameter,
            "k": int(self.k),
            "stops": dumps(list(self.stops)),
            "status": self.status.value,
            "message": self.message,
            "info": dumps(self.info),
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def save(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dataset` to a NetCDF file, atomically; see :func:`load_branch`.

        Parameters
        ----------
        path : str or path-like
            Must end in ``.nc``.

        Returns
        -------
        Path
            The file written.
        """
        return _write(self.to_dataset(), path)


def _special_points(ds: Any, br: Branch) -> tuple[SpecialPoint, ...]:
    kinds = decode_strings(ds["special_kind"].values)
    infos = decode_strings(ds["special_info"].values)
    idxs = [int(i) for i in ds["special_index"].values]
    if "special_orbit_t" in ds:
        orbits = orbits_from_dataset(ds, "special_orbit_", [br.model_at(i).system() for i in idxs])
        mus = list(_complex(ds, "special_multiplier"))
    else:
        orbits = [br.orbit(i) for i in idxs]
        mus = [br.multipliers[i] for i in idxs]
    return tuple(
        SpecialPoint(kind, float(p), idx, orb, frozen(mu), json.loads(inf))
        for kind, p, idx, orb, mu, inf in zip(
            kinds, ds["special_parameter"].values, idxs, orbits, mus, infos, strict=True
        )
    )


def load_branch(path: str | os.PathLike) -> Branch:
    """Read a :class:`Branch` written by :meth:`Branch.save`, with every field.

    Parameters
    ----------
    path : str or path-like
        A file of format "vibroimpact.branch" (or the older "vibroimpact-branch").

    Returns
    -------
    Branch
        Its model rebuilt from the file's provenance.

    Raises
    ------
    ParameterError
        If the file is not a branch file or was written by a newer format version.
    """
    ds = _read(path, BRANCH_FORMAT, "branch")
    a = ds.attrs
    name = a["parameter"]
    base = dict(
        model=rebuild_model(a),
        parameter=name,
        k=int(a["k"]),
        stops=tuple(json.loads(a["stops"])),
        values=frozen(ds[name].values),
        arclength=frozen(ds["arclength"].values),
        t=frozen(ds["t_impact"].values),
        y_minus=frozen(ds["y_minus"].values),
        v_minus=frozen(ds["v_minus"].values),
        impact_phase=frozen(ds["impact_phase"].values),
        margin=frozen(ds["margin"].values),
        multipliers=_complex(ds, "multiplier"),
        stable=frozen(ds["stable"].values.astype(bool)),
        rate=frozen(ds["rate"].values),
        radius_A=frozen(ds["radius_A"].values),
        radius_B=frozen(ds["radius_B"].values),
        delayed_multipliers=_complex(ds, "delayed_multiplier"),
        special=(),
        status=BranchStatus(a["status"]),
        message=a["message"],
        info=json.loads(a["info"]),
    )
    return Branch(**{**base, "special": _special_points(ds, Branch(**base))})


def _pad(rows: list, width: int, fill: complex, dtype: Any) -> np.ndarray:
    out = np.full((len(rows), width), fill, dtype=dtype)
    for i, r in enumerate(rows):
        r = np.asarray(r)
        out[i, : r.size] = r
    return out


def build_branch(
    name: str,
    k: int,
    stops: tuple[int, ...],
    model: Any,
    nodes: list,
    status: BranchStatus,
    message: str,
    info: dict,
) -> Branch:
    """Return the :class:`Branch` of the continuation's nodes (special points where kind is set).

    Parameters
    ----------
    name : str
        The continued parameter.
    k : int
        Excitation periods per orbit period.
    stops : tuple of int
        The impact sequence.
    model : model
        The model at the start.
    nodes : list of Node
        The branch points in arclength order.
    status : BranchStatus
        Why the continuation stopped.
    message : str
        The same in words.
    info : dict
        Stored as the branch's ``info``.

    Returns
    -------
    Branch
    """
    special = []
    for i, nd in enumerate(nodes):
        if nd.kind is not None:
            special.append(
                SpecialPoint(
                    nd.kind,
                    float(nd.p),
                    i,
                    nd.orbit,
                    frozen(np.asarray(nd.mu, complex)),
                    dict(nd.info),
                )
            )
    nan = math.nan
    return Branch(
        model=model,
        parameter=name,
        k=k,
        stops=stops,
        values=frozen([nd.p for nd in nodes]),
        arclength=frozen([nd.s for nd in nodes]),
        t=frozen([nd.orbit.t for nd in nodes]),
        y_minus=frozen([nd.orbit.y_minus for nd in nodes]),
        v_minus=frozen([nd.orbit.v_minus for nd in nodes]),
        impact_phase=frozen([nd.orbit.impact_phase for nd in nodes]),
        margin=frozen([nd.orbit.margin for nd in nodes]),
        multipliers=frozen(np.array([nd.mu for nd in nodes], dtype=complex)),
        stable=frozen(np.array([nd.stable for nd in nodes], dtype=bool)),
        rate=frozen([nd.spec.rate if nd.spec else nan for nd in nodes]),
        radius_A=frozen([nd.spec.radius["A"] if nd.spec else nan for nd in nodes]),
        radius_B=frozen([nd.spec.radius["B"] if nd.spec else nan for nd in nodes]),
        delayed_multipliers=frozen(
            _pad(
                [nd.spec.multipliers["A"][:4] if nd.spec else [] for nd in nodes],
                4,
                complex(nan, nan),
                complex,
            )
        ),
        special=tuple(special),
        status=status,
        message=message,
        info=info,
    )


@dataclass(frozen=True)
class SpecialCurve:
    """A curve of special points in two parameters.

    Attributes
    ----------
    model : model
        The model at the start, with ``param1`` at the located point.
    kind : str
        'grazing', 'fold', 'period_doubling' or 'neimark_sacker'.
    param1, param2 : str
        The solved-for and the varied parameter.
    k : int
        Excitation periods per orbit period.
    stops : tuple of int
        The impact sequence.
    values1, values2 : ndarray, shape (n,)
        The curve.
    t : ndarray, shape (n, m)
        Impact times.
    y_minus : ndarray, shape (n, m, 2 n_dof)
        States just before the impacts.
    v_minus, impact_phase : ndarray, shape (n, m)
        Incoming velocities and impact phases.
    grazing_time : ndarray, shape (n,)
        For interior grazing: the absolute time of the tangency (NaN otherwise).
    margin : ndarray, shape (n,)
        :func:`~vibroimpact.analysis.gap_margin` of the orbit (~0 on a grazing curve; a
        negative margin on another curve means its orbits are not admissible there).
    multipliers : ndarray, shape (n, 2 n_dof), complex
        Floquet multipliers without the loop.
    status : BranchStatus
        Why the continuation stopped.
    message : str
        The same in words.
    info : dict
        The start point's details.
    """

    model: Any
    kind: str
    param1: str
    param2: str
    k: int
    stops: tuple[int, ...]
    values1: np.ndarray
    values2: np.ndarray
    t: np.ndarray
    y_minus: np.ndarray
    v_minus: np.ndarray
    impact_phase: np.ndarray
    grazing_time: np.ndarray
    margin: np.ndarray
    multipliers: np.ndarray
    status: BranchStatus
    message: str
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.values1.size)

    def model_at(self, i: int) -> Any:
        """Return the model at point i."""
        return self.model.replace(
            **{self.param1: float(self.values1[i]), self.param2: float(self.values2[i])}
        )

    def orbit(self, i: int) -> PeriodicOrbit:
        """Return the periodic orbit at point i (rebuilt from the stored impacts)."""
        return _orbit_at(self.model_at(i), self.k, self.stops, self.t[i], self.y_minus[i])

    def to_dataset(self) -> Any:
        """Return the curve as an :class:`xarray.Dataset` (dims point, impact, multiplier)."""
        import xarray as xr

        data = {
            self.param1: (("point",), self.values1),
            self.param2: (("point",), self.values2),
            "t_impact": (("point", "impact"), self.t),
            "y_minus": (("point", "impact", "state"), self.y_minus),
            "v_minus": (("point", "impact"), self.v_minus),
            "impact_phase": (("point", "impact"), self.impact_phase),
            "grazing_time": (("point",), self.grazing_time),
            "margin": (("point",), self.margin),
            "multiplier_real": (("point", "multiplier"), self.multipliers.real),
            "multiplier_imag": (("point", "multiplier"), self.multipliers.imag),
        }
        attrs = {
            **provenance(CURVE_FORMAT, _FORMAT_VERSION, self.model),
            "kind": self.kind,
            "param1": self.param1,
            "param2": self.param2,
            "k": int(self.k),
            "stops": dumps(list(self.stops)),
            "status": self.status.value,
            "message": self.message,
            "info": dumps(self.info),
        }
        return xr.Dataset(data, attrs=attrs)

    def save(self, path: str | os.PathLike) -> Path:
        """Write :meth:`to_dataset` to a NetCDF file, atomically; see :func:`load_curve`.

        Parameters
        ----------
        path : str or path-like
            Must end in ``.nc``.

        Returns
        -------
        Path
            The file written.
        """
        return _write(self.to_dataset(), path)


def load_curve(path: str | os.PathLike) -> SpecialCurve:
    """Read a :class:`SpecialCurve` written by :meth:`SpecialCurve.save`, with every field.

    Parameters
    ----------
    path : str or path-like
        A file of format "vibroimpact.curve" (or the older "vibroimpact-special-curve").

    Returns
    -------
    SpecialCurve
        Its model rebuilt from the file's provenance.

    Raises
    ------
    ParameterError
        If the file is not a special-curve file.
    """
    ds = _read(path, CURVE_FORMAT, "special-curve")
    a = ds.attrs
    return SpecialCurve(
        model=rebuild_model(a),
        kind=a["kind"],
        param1=a["param1"],
        param2=a["param2"],
        k=int(a["k"]),
        stops=tuple(json.loads(a["stops"])),
        values1=frozen(ds[a["param1"]].values),
        values2=frozen(ds[a["param2"]].values),
        t=frozen(ds["t_impact"].values),
        y_minus=frozen(ds["y_minus"].values),
        v_minus=frozen(ds["v_minus"].values),
        impact_phase=frozen(ds["impact_phase"].values),
        grazing_time=frozen(ds["grazing_time"].values),
        margin=frozen(ds["margin"].values),
        multipliers=_complex(ds, "multiplier"),
        status=BranchStatus(a["status"]),
        message=a["message"],
        info=json.loads(a.get("info", "{}")),
    )
