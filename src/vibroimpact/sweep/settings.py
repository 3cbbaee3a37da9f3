"""What defines a sweep: its settings, its solver options, and the checks of its arguments.

:class:`SweepSettings` holds the sweep's own settings (the window, the repetition test, the
loop, the engine, the start state); :class:`vibroimpact.SolverOptions` the integrator's. Both
are frozen and validated on construction; :func:`settings_record` turns them, with the model
and the swept values, into the JSON record that the partial store and the dataset carry.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..engine.options import SolverOptions
from ..errors import ParameterError, check_int, check_real
from ..serialize import model_parameters, to_json

__all__ = [
    "SweepSettings",
    "DEFAULT_OPTIONS",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MAX_PERIODS",
    "MAX_KEEP",
    "settings_record",
]

#: The ``format`` attribute of a sweep's dataset (:func:`vibroimpact.load` dispatches on it).
FORMAT_NAME = "vibroimpact.sweep"
#: Version of the per-point results (partial store) and of the dataset's layout: 4 adds the
#: solver options and ``mu`` to the record, a checksum per stored point and the package's
#: provenance attributes.
FORMAT_VERSION = 4

#: The solver options of a sweep that is given none (a sweep's own default: rtol = 1e-9).
DEFAULT_OPTIONS = SolverOptions(rtol=1e-9, atol=1e-12)

#: Largest ``transient_periods`` and ``periods_kept``: beyond 1e7 periods the rounding of the
#: time (2.2e-16 t) reaches 1e-8 rad of phase, no longer small against the repetition test.
MAX_PERIODS = 10_000_000
#: Largest ``keep`` (the dataset holds points x keep values per impact variable).
MAX_KEEP = 100_000

_LOOPS = ("on", "off", "supervised")
_ENGINES = ("auto", "compiled", "python")
_RESERVED = ("impact", "dof", "axis")


def _start(name: str, value: Any) -> tuple[float, ...] | None:
    """Return ``x0`` / ``v0`` as a tuple of finite floats (None: at rest).

    The number of values (one per DOF) is checked against the model by the sweep.
    """
    if value is None:
        return None
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else [value]
    valid = "must be real numbers, one per DOF (no booleans, strings or NaN)"
    out = []
    for item in np.asarray(items, dtype=object).reshape(-1):
        if isinstance(item, (bool, np.bool_)) or not isinstance(item, numbers.Real):
            raise ParameterError(name, value, valid)
        v = float(item)
        if not math.isfinite(v):
            raise ParameterError(name, value, valid)
        out.append(v)
    if not out:
        raise ParameterError(name, value, valid)
    return tuple(out)


@dataclass(frozen=True)
class SweepSettings:
    """The settings of a sweep that every point shares, besides the model and solver options.

    Parameters
    ----------
    transient_periods : int
        Excitation periods simulated before the kept window, 0 <= n <= :data:`MAX_PERIODS`.
    periods_kept : int or None
        Length of the kept window in excitation periods, 2 <= n <= :data:`MAX_PERIODS`
        (None: ``max(keep, 2)``, see :attr:`window`); the period search goes up to half of it.
    keep : int
        Impacts recorded per point (the last ones of the window), 1 <= keep <= :data:`MAX_KEEP`.
    tol : float
        Tolerance of the repetition test: phase [rad], and v_minus relative to its largest value
        in the window, 0 < tol < 1 (at 1 any two impact velocities of one sign would match).
    loop : {'on', 'off', 'supervised'}
        The delay loop (as in :func:`vibroimpact.simulate`).
    engine : {'auto', 'compiled', 'python'}
        The engine (as in :func:`vibroimpact.simulate`).
    x0, v0 : sequence of float, optional
        The start state of every point, one value per DOF (default: at rest at x = 0, with that
        state as the history before it). Where attractors coexist, this picks the one followed.
    mu : float, optional
        Settling threshold of the settling time, > 0 (default: each point's model's ``mu``).
    period : float or str, optional
        The excitation period of a general model's sweep (None for the built-in models, whose
        period is their system's): a number > 0 or an expression of the model's parameters
        and named delays, e.g. ``"2*pi/w"``, evaluated at each point; None: read from the
        model's harmonic forcing (:mod:`vibroimpact.sweep.general`).

    Examples
    --------
    >>> SweepSettings(keep=8).window
    8
    >>> SweepSettings(tol=2.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    vibroimpact.errors.ParameterError: parameter 'tol' = 2.0 is invalid: ... > 0 and < 1
    """

    transient_periods: int = 200
    periods_kept: int | None = None
    keep: int = 32
    tol: float = 1e-4
    loop: str = "on"
    engine: str = "auto"
    x0: tuple[float, ...] | None = None
    v0: tuple[float, ...] | None = None
    mu: float | None = None
    period: float | str | None = None

    def __post_init__(self) -> None:
        def put(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        put("transient_periods", _bounded_int("transient_periods", self.transient_periods, 0))
        put("keep", _bounded_int("keep", self.keep, 1, MAX_KEEP))
        if self.periods_kept is not None:
            put("periods_kept", _bounded_int("periods_kept", self.periods_kept, 2))
        put("tol", check_real("tol", self.tol, gt=0.0, lt=1.0))
        if not isinstance(self.loop, str) or self.loop not in _LOOPS:
            raise ParameterError("loop", self.loop, "must be 'on', 'off' or 'supervised'")
        if not isinstance(self.engine, str) or self.engine not in _ENGINES:
            raise ParameterError("engine", self.engine, "must be 'auto', 'compiled' or 'python'")
        put("x0", _start("x0", self.x0))
        put("v0", _start("v0", self.v0))
        if self.mu is not None:
            put("mu", check_real("mu", self.mu, gt=0.0))
        if self.period is not None and not (isinstance(self.period, str) and self.period.strip()):
            put("period", check_real("period", self.period, gt=0.0))

    @property
    def window(self) -> int:
        """The kept window in excitation periods (``periods_kept``, default ``max(keep, 2)``)."""
        return max(self.keep, 2) if self.periods_kept is None else self.periods_kept

    def replace(self, **changes: Any) -> SweepSettings:
        """Return a copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)


def _bounded_int(name: str, value: Any, ge: int, le: int = MAX_PERIODS) -> int:
    v = check_int(name, value, ge=ge)
    if v > le:
        raise ParameterError(name, value, f"must be an integer >= {ge} and <= {le:_}")
    return v


def check_options(options: Any) -> SolverOptions:
    """``options``: None (:data:`DEFAULT_OPTIONS`) or a :class:`~vibroimpact.SolverOptions`."""
    if options is None:
        return DEFAULT_OPTIONS
    if not isinstance(options, SolverOptions):
        raise ParameterError(
            "options", options, "must be a vibroimpact.SolverOptions (or None for the default)"
        )
    return options


def check_settings(settings: Any) -> SweepSettings:
    """``settings``: None (the defaults) or a :class:`SweepSettings`."""
    if settings is None:
        return SweepSettings()
    if not isinstance(settings, SweepSettings):
        raise ParameterError(
            "settings", settings, "must be a vibroimpact.sweep.SweepSettings (or None)"
        )
    return settings


def check_model(model: Any) -> None:
    """A sweep needs a model it can vary: ``replace()`` and ``parameter_names()``."""
    if not (hasattr(model, "replace") and hasattr(model, "parameter_names")):
        raise ParameterError(
            "model",
            type(model).__name__,
            "must be a model with replace() and parameter_names() (OneDOF, TwoDOF, GeneralModel)",
        )


def check_values(name: str, values: Any) -> np.ndarray:
    """Swept values: a non-empty 1-D sequence of finite reals (ints stay ints; no booleans)."""
    flat = values.ravel().tolist() if isinstance(values, np.ndarray) else values
    if isinstance(flat, (list, tuple)) and any(isinstance(v, (bool, np.bool_)) for v in flat):
        raise ParameterError(name, values, "must be real numbers (got a boolean)")
    try:
        a = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, values, "must be a 1-D sequence of real numbers") from exc
    if a.ndim != 1:
        raise ParameterError(name, values, "must be a 1-D sequence of real numbers")
    if a.size == 0:
        raise ParameterError(name, values, "must not be empty: give at least one value")
    if a.dtype.kind == "b" or a.dtype.kind not in "iuf":
        raise ParameterError(name, values, "must be real numbers")
    if a.dtype.kind in "iu":
        return a.astype(np.int64)
    a = a.astype(np.float64)
    if not np.all(np.isfinite(a)):
        bad = a[~np.isfinite(a)][0]
        raise ParameterError(name, float(bad), "must be finite numbers (no NaN or infinity)")
    return a


def check_parameter(model: Any, what: str, name: Any) -> str:
    """A swept parameter: one of ``model.parameter_names()``, not a dimension of the result."""
    names = tuple(model.parameter_names())
    if not isinstance(name, str) or name not in names:
        raise ParameterError(
            what,
            name,
            f"unknown parameter of {type(model).__name__}; valid names are: " + ", ".join(names),
        )
    if name in _RESERVED:
        raise ParameterError(what, name, "cannot be swept (a dimension of the result)")
    return name


def check_start(model: Any, settings: SweepSettings) -> None:
    """``x0`` / ``v0``: one value per DOF of ``model``; a general model's own checks."""
    from ..errors import check_state_vector
    from .general import check_general, is_general

    if is_general(model):
        check_general(model, settings)
        return
    if settings.period is not None:
        raise ParameterError(
            "period",
            settings.period,
            "is for general models only (this model's period is its system's)",
        )
    n_dof = model.system().n_dof
    for name in ("x0", "v0"):
        value = getattr(settings, name)
        if value is not None:
            check_state_vector(name, list(value), n_dof)


def check_out(out: Any) -> Path | None:
    """``out``: None or a path ending in ``.nc`` in an existing directory."""
    if out is None:
        return None
    if not isinstance(out, (str, os.PathLike)):
        raise ParameterError(
            "out", out, f"must be a path to a .nc file (got type {type(out).__name__})"
        )
    path = Path(out)
    if path.suffix.lower() != ".nc":
        raise ParameterError("out", str(out), "must be a .nc file")
    if not path.absolute().parent.is_dir():
        raise FileNotFoundError(2, "No such directory", str(path.absolute().parent))
    return path


def settings_record(
    model: Any,
    axes: list[tuple[str, np.ndarray]],
    settings: SweepSettings,
    options: SolverOptions,
    constants: dict[str, float],
) -> dict[str, Any]:
    """Everything that defines a sweep's results, as plain JSON values (floats exact).

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The base model.
    axes : list of (str, numpy.ndarray)
        The swept parameters and their values.
    settings : SweepSettings
    options : SolverOptions
    constants : dict
        The classification's constants (thresholds of chatter and grazing).

    Returns
    -------
    dict
        The record (its JSON form is what the partial store compares and checksums).
    """
    from .._version import __version__

    fields = to_json(settings)
    fields["periods_kept"] = settings.window
    if settings.period is None:  # a built-in model's record stays as before (resumable)
        del fields["period"]
    definition = getattr(model, "definition", None)
    if callable(definition):  # a general model: its equations define the results too
        funcs = getattr(model, "functions", None)
        if funcs is not None:  # compiled Python functions: by reference (no text form)
            from ..models.functions import function_record

            fields["model_functions"] = function_record(funcs)
        else:
            fields["model_definition"] = definition()
    return to_json(
        {
            "model_class": type(model).__name__,
            "model_module": type(model).__module__,
            "model_parameters": model_parameters(model),
            "axes": [[name, values.tolist()] for name, values in axes],
            **fields,
            "options": to_json(options),
            **constants,
            "vibroimpact_version": __version__,
        }
    )
