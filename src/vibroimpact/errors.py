"""Exceptions and warnings raised by vibroimpact.

Every error about user input names the parameter, the value it was given and the valid range,
so a CLI can print it as one line (see :mod:`vibroimpact.cli`).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

__all__ = [
    "VibroimpactError",
    "ParameterError",
    "NoOrbitError",
    "SimulationError",
    "check_real",
    "check_int",
    "check_state_vector",
]


class VibroimpactError(Exception):
    """Base class of all errors raised by vibroimpact."""


class ParameterError(VibroimpactError, ValueError):
    """A parameter is missing, of the wrong type, or outside its valid range."""

    def __init__(self, name: str, value: Any, valid: str):
        self.name = name
        self.value = value
        self.valid = valid
        super().__init__(f"parameter {name!r} = {value!r} is invalid: {valid}")


class NoOrbitError(VibroimpactError):
    """A requested periodic orbit does not exist (no real branch, singular closed form, ...)."""


class SimulationError(VibroimpactError):
    """The integrator could not continue (step size underflow, too many steps, ...)."""


def check_real(
    name: str,
    value: Any,
    *,
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> float:
    """Return ``value`` as a finite float, or raise :class:`ParameterError` naming the range.

    >>> check_real("m", 2, gt=0)
    2.0
    """
    if type(value) is float:  # the common case, without the ABC check of numbers.Real
        v = value
    elif isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(
            name, value, _real_range(gt, ge, lt, le) + f" (got type {type(value).__name__})"
        )
    else:
        v = float(value)
    if not (
        math.isfinite(v)
        and (gt is None or v > gt)
        and (ge is None or v >= ge)
        and (lt is None or v < lt)
        and (le is None or v <= le)
    ):
        raise ParameterError(name, value, _real_range(gt, ge, lt, le))
    return v


def _real_range(gt, ge, lt, le) -> str:
    """The valid range :func:`check_real` names in its error (made only when it raises)."""
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g}")
    if ge is not None:
        parts.append(f">= {ge:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    return "must be a finite real number" + (" " + " and ".join(parts) if parts else "")


def check_int(name: str, value: Any, *, ge: int | None = None) -> int:
    """Return ``value`` as an int, or raise :class:`ParameterError`.

    >>> check_int("k", 2, ge=1)
    2
    """
    if type(value) is int and (ge is None or value >= ge):
        return value  # the common case, without the ABC check and the message
    valid = "must be an integer" + (f" >= {ge}" if ge is not None else "")
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise ParameterError(name, value, valid + f" (got type {type(value).__name__})")
    v = int(value)
    if ge is not None and v < ge:
        raise ParameterError(name, value, valid)
    return v


def check_state_vector(name: str, value: Any, n: int) -> np.ndarray:
    """Return ``value`` as n finite floats (None: zeros), or raise :class:`ParameterError`.

    Parameters
    ----------
    name : str
        The parameter's name, for the error message ('x0', 'v0', 'history', ...).
    value : array_like or None
        The given vector (a scalar is accepted for n = 1).
    n : int
        The number of entries it must have.

    Returns
    -------
    ndarray, shape (n,)
        A new float array.

    Examples
    --------
    >>> check_state_vector("x0", [0.1, 0.0], 2)
    array([0.1, 0. ])
    """
    if value is None:
        return np.zeros(n)
    if isinstance(value, np.ndarray):
        ok = value.dtype.kind in "fiu"
    else:  # strings and booleans are refused, not coerced ("1.0" -> 1.0, True -> 1.0)
        ok = all(
            isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))
            for v in np.asarray(value, dtype=object).reshape(-1)
        )
    if not ok:
        raise ParameterError(name, value, f"must be {n} real numbers (not strings or booleans)")
    try:
        a = np.array(value, dtype=float).reshape(-1)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, f"must be {n} real numbers") from exc
    if a.size == 1 and n > 1:
        raise ParameterError(name, value, f"must have {n} entries (one per DOF)")
    if a.size != n or not np.all(np.isfinite(a)):
        raise ParameterError(
            name, value, f"must be {n} finite real number{'' if n == 1 else 's'} (one per DOF)"
        )
    return a
