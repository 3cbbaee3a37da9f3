"""Shared behaviour of the physical-parameter models."""

from __future__ import annotations

import dataclasses
from typing import Any

from ..errors import ParameterError

__all__ = ["ModelBase", "LIMIT", "bounded"]

#: the largest magnitude of a physical parameter: states scale with forces over stiffnesses and
#: the engine's error norm squares them, so values near the float range (1e308) overflow into a
#: "successful" run with x ~ 1e300; 1e100 leaves room for both
LIMIT = 1e100


def bounded(kw: dict[str, float]) -> dict[str, float]:
    """The ``check_real`` range ``kw`` with the magnitude limit +-LIMIT on the open sides."""
    out = dict(kw)
    if "le" not in kw and "lt" not in kw:
        out["le"] = LIMIT
    if "ge" not in kw and "gt" not in kw:
        out["ge"] = -LIMIT
    return out


#: Each model class's field names (:meth:`ModelBase.parameter_names`; a dataclass's fields are
#: fixed once the class is made): a sweep's checks replace one field per point.
_NAMES: dict[type, tuple[str, ...]] = {}


class ModelBase:
    """Mixin for frozen parameter dataclasses: overrides by name, listing of parameters."""

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        names = _NAMES.get(cls)
        if names is None:
            names = _NAMES[cls] = tuple(f.name for f in dataclasses.fields(cls))  # type: ignore[arg-type]
        return names

    def _start_and_delay(
        self, x0: tuple[float, ...] | None, n_dof: int, dof: int
    ) -> tuple[float, float] | None:
        """``(x0[dof], self.T)`` for a model's ``_admits`` (x0 None: at rest), or None if unsure.

        None when x0 is not ``n_dof`` plain Python floats or the delay cannot be computed: the
        caller then builds the system, which raises its own error.
        """
        if x0 is None:
            x = 0.0
        elif len(x0) == n_dof and all(type(v) is float for v in x0):
            x = x0[dof]
        else:
            return None
        try:
            return x, self.T  # type: ignore[attr-defined]
        except (ArithmeticError, TypeError, ValueError):
            return None

    def parameters(self) -> dict[str, Any]:
        """The physical parameters as a plain dict (for output files and JSON)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}  # type: ignore[arg-type]

    def replace(self, **overrides: Any) -> Any:
        """Return a copy with some parameters changed (unknown names raise ParameterError).

        Setting ``omega`` clears ``omega_ratio`` and the other way round, so a preset given as a
        frequency ratio can be overridden by an absolute frequency; a model given by its ratio
        keeps the ratio (omega follows alpha).
        """
        names = self.parameter_names()
        for key in overrides:
            if key not in names:
                raise ParameterError(
                    key, overrides[key], "unknown parameter; valid names are: " + ", ".join(names)
                )
        if "omega" in names and "omega_ratio" in names:
            if overrides.get("omega") is not None and "omega_ratio" not in overrides:
                overrides["omega_ratio"] = None
            if overrides.get("omega_ratio") is not None and "omega" not in overrides:
                overrides["omega"] = None
            if "omega" not in overrides and getattr(self, "omega_ratio", None) is not None:
                overrides["omega"] = None  # recomputed from the ratio (alpha may change)
        return dataclasses.replace(self, **overrides)  # type: ignore[type-var]
