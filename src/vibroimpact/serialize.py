"""One JSON policy and one provenance record for every file and every ``--json`` output.

JSON policy (:func:`to_json`): plain Python values only; NaN and infinities become ``null``
(strict JSON, readable by every parser); complex numbers become ``[re, im]``; numpy scalars and
arrays become Python numbers and lists; enums their value; dataclasses a dict of their fields;
paths a string. Floats keep their exact ``repr`` (so parameters round-trip bit for bit).

Provenance (:func:`provenance`): the attributes every file the package writes carries: what
it is (``format``, ``format_version``), who wrote it (``vibroimpact_version``) and the model
it belongs to (``model_class``, ``model_module``, ``model_parameters`` as JSON), so that
:func:`vibroimpact.load` can dispatch on ``format`` and rebuild the model with
:func:`rebuild_model`. A user's own model (:class:`~vibroimpact.models.general.GeneralModel`)
is not a class with parameters but a set of equations: its record adds ``model_definition``
(its :meth:`~vibroimpact.models.general.GeneralModel.definition`, the tables of its TOML file
with the current parameter values, as JSON) and ``model_source`` (the file it was read from),
from which :func:`rebuild_model` parses it again (parsed, never evaluated as code).
"""

from __future__ import annotations

import contextlib
import dataclasses
import enum
import importlib
import json
import math
import os
import warnings
from typing import TYPE_CHECKING, Any

import numpy as np

from ._version import __version__

if TYPE_CHECKING:
    from .models import LinearSystem, Model

__all__ = ["to_json", "dumps", "model_parameters", "provenance", "rebuild_model"]


def to_json(value: Any) -> Any:
    """Return ``value`` as plain JSON-encodable Python values (NaN and inf as None).

    Examples
    --------
    >>> to_json({"a": np.float64("nan"), "b": (1, 2.5), "c": 1 + 2j})
    {'a': None, 'b': [1, 2.5], 'c': [1.0, 2.0]}
    """
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, enum.Enum):
        return to_json(value.value)
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (complex, np.complexfloating)):
        return [to_json(float(value.real)), to_json(float(value.imag))]
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: to_json(getattr(value, f.name)) for f in dataclasses.fields(value)}
    return str(value)


def dumps(value: Any, **kwargs: Any) -> str:
    """Return ``value`` as a strict JSON string under the package's policy (see :func:`to_json`).

    Examples
    --------
    >>> dumps([float("inf"), 0.1])
    '[null, 0.1]'
    """
    return json.dumps(to_json(value), allow_nan=False, **kwargs)


def model_parameters(model: Model | LinearSystem | None) -> dict[str, Any]:
    """Return the physical parameters of ``model`` as a plain dict ({} for None)."""
    if model is None:
        return {}
    if hasattr(model, "parameters"):
        return to_json(model.parameters())
    if dataclasses.is_dataclass(model) and not isinstance(model, type):
        return to_json(model)
    return {}


def provenance(
    format: str,
    format_version: int,
    model: Model | LinearSystem | None = None,
    *,
    by_reference: bool = False,
) -> dict[str, Any]:
    """Return the attributes that every file written by the package carries.

    Parameters
    ----------
    format : str
        What the file holds, e.g. ``"vibroimpact.trajectory"``; :func:`vibroimpact.load`
        dispatches on it.
    format_version : int
        The version of that format's layout.
    model : object, optional
        The model the result belongs to (its class, module and parameters are recorded).
    by_reference : bool, optional
        For a general model of compiled Python functions (``from_functions(...,
        method="numba")``), which has no text form: record its functions by reference
        (``model_functions``, :func:`~vibroimpact.models.functions.function_record`) instead
        of raising. For results that are read without their model (a sweep's dataset); a
        result that is rebuilt with its model (a run, an orbit) cannot be stored and raises.

    Examples
    --------
    >>> sorted(provenance("vibroimpact.example", 1))  # doctest: +NORMALIZE_WHITESPACE
    ['format', 'format_version', 'model_class', 'model_module', 'model_parameters',
     'vibroimpact_version']
    """
    record = {
        "format": str(format),
        "format_version": int(format_version),
        "vibroimpact_version": __version__,
        "model_class": "" if model is None else type(model).__name__,
        "model_module": "" if model is None else type(model).__module__,
        "model_parameters": dumps(model_parameters(model)),
    }
    if _is_general(model):
        funcs = getattr(model, "functions", None)
        if funcs is not None and by_reference:  # compiled functions: named, not stored
            from .models.functions import function_record

            record["model_functions"] = dumps(function_record(funcs))
        else:
            record["model_definition"] = dumps(model.definition())  # type: ignore[union-attr]
        record["model_source"] = str(getattr(model, "source", ""))
    return record


def _is_general(model: object) -> bool:
    """Whether ``model`` is defined by its equations (a GeneralModel; no sympy import here)."""
    return callable(getattr(model, "definition", None))


def rebuild_model(attrs: dict[str, Any]) -> Model | None:
    """Return the model recorded by :func:`provenance` in ``attrs`` (None if there is none).

    The result is a built-in model (a :class:`~vibroimpact.models.protocol.Model`), a
    :class:`~vibroimpact.models.general.GeneralModel`, or None.

    Only classes of this package are rebuilt (a file never names code to import from
    elsewhere); an unknown class gives a warning and None. A general model is parsed again
    from its ``model_definition`` (see the module docstring): the same equations, parameters,
    start state and history, so it equals the model that was saved.

    Examples
    --------
    >>> from vibroimpact.models.general import GeneralModel
    >>> m = GeneralModel.from_dict({"model": {"type": "general", "states": ["x"],
    ...     "parameters": {"a": 0.5}, "rhs": {"x": "-a*x"}}})
    >>> rebuild_model(provenance("vibroimpact.example", 1, m)) == m
    True
    """
    cls_name = str(attrs.get("model_class", ""))
    module = str(attrs.get("model_module", ""))
    if not cls_name:
        return None
    if attrs.get("model_definition"):
        from .models.general import GeneralModel

        definition = json.loads(str(attrs["model_definition"]))
        source = str(attrs.get("model_source", ""))
        # a GeneralModel has no system(), so it is not a Model for the type checker
        return GeneralModel.from_dict(definition, source=source)  # type: ignore[return-value]
    if attrs.get("model_functions"):
        rhs = json.loads(str(attrs["model_functions"])).get("rhs", "?")
        warnings.warn(
            f"the model was built from Python functions (rhs {rhs}, method='numba'), which a "
            "file does not store; the result is loaded without its model: build it again "
            "with GeneralModel.from_functions to run it",
            stacklevel=3,
        )
        return None
    params = json.loads(str(attrs.get("model_parameters", "{}")))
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
            "the result is loaded without its model",
            stacklevel=3,
        )
        return None
    return cls(**params)
