"""Models from TOML files and from ``NAME=VALUE`` overrides (the CLI's ``--config``/``--set``).

A config file names either a preset to start from or a model class, and gives parameters::

    preset = "paper-1dof"      # start from a preset of vibroimpact.paper ...
    [parameters]
    q = -0.01                  # ... and override some of its parameters

or::

    model = "TwoDOF"           # a model class; parameters not given take the class defaults
    [parameters]
    m1 = 1.0
    q = -0.05

Unknown keys and unknown parameter names raise :class:`~vibroimpact.ParameterError` listing the
valid ones; values of the wrong type raise the model's own ParameterError naming the parameter.
"""

from __future__ import annotations

import os
import re
import tomllib
from pathlib import Path
from typing import Any

from .errors import ParameterError
from .models import OneDOF, TwoDOF
from .paper import PRESETS, preset

__all__ = ["MODELS", "CONFIG_KEYS", "load_config", "model_from_dict", "parse_set"]

#: The model classes a config file may name with ``model = "..."``.
MODELS: dict[str, Any] = {"OneDOF": OneDOF, "TwoDOF": TwoDOF}

#: The valid top-level keys of a config file.
CONFIG_KEYS: tuple[str, ...] = ("preset", "model", "parameters")


def model_from_dict(config: dict[str, Any], *, source: str = "config") -> Any:
    """Build a model from a parsed config (the dict a TOML file gives); see :func:`load_config`.

    >>> model_from_dict({"preset": "paper-1dof", "parameters": {"q": -0.01}}).q
    -0.01
    >>> model_from_dict({"model": "TwoDOF", "parameters": {"s": 0.3}}).s
    0.3
    """
    if not isinstance(config, dict):
        raise ParameterError(source, config, "must be a table of keys")
    unknown = [k for k in config if k not in CONFIG_KEYS]
    if unknown:
        raise ParameterError(
            unknown[0],
            config[unknown[0]],
            f"unknown key in {source}; valid keys are: " + ", ".join(CONFIG_KEYS),
        )
    params = config.get("parameters", {})
    if not isinstance(params, dict):
        raise ParameterError("parameters", params, "must be a table [parameters] of NAME = VALUE")
    has_preset, has_model = "preset" in config, "model" in config
    if has_preset == has_model:
        raise ParameterError(
            "preset",
            config.get("preset"),
            f"{source} must give exactly one of preset (one of: {', '.join(sorted(PRESETS))}) "
            f"and model (one of: {', '.join(MODELS)})",
        )
    if has_preset:
        name = config["preset"]
        if not isinstance(name, str):
            raise ParameterError("preset", name, "must be one of: " + ", ".join(sorted(PRESETS)))
        return preset(name, **params)
    name = config["model"]
    if not isinstance(name, str) or name not in MODELS:
        raise ParameterError("model", name, "must be one of: " + ", ".join(MODELS))
    cls = MODELS[name]
    names = cls.parameter_names()
    for key in params:
        if key not in names:
            raise ParameterError(
                key,
                params[key],
                f"unknown parameter of {name}; valid names are: " + ", ".join(names),
            )
    return cls(**params)


def load_config(path: str | os.PathLike) -> Any:
    """Read a TOML config file and return the model it describes.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    tomllib.TOMLDecodeError
        If the file is not valid TOML.
    ParameterError
        For unknown keys or parameter names, or invalid values.
    """
    path = Path(path)
    with open(path, "rb") as fh:
        config = tomllib.load(fh)
    return model_from_dict(config, source=f"config file {str(path)!r}")


_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_INT = re.compile(r"[+-]?[0-9]+\Z")


def _parse_value(text: str) -> Any:
    s = text.strip()
    if _INT.match(s):
        return int(s)
    if s.lower() in ("none", "null"):
        return None
    try:
        return float(s)
    except ValueError:
        return s  # left to the model's validation, which names the parameter


def parse_set(items: list[str] | tuple[str, ...] | None) -> dict[str, Any]:
    """Parse ``NAME=VALUE`` overrides into a dict.

    Integer literals become int, other numbers float, ``none``/``null`` None; anything else
    stays a string (and the model rejects it by name).

    Parameters
    ----------
    items : list of str or None
        The ``--set`` values.

    Returns
    -------
    dict

    Examples
    --------
    >>> parse_set(["q=-0.01", "k=2"])
    {'q': -0.01, 'k': 2}
    """
    out: dict[str, Any] = {}
    for item in items or ():
        if not isinstance(item, str) or "=" not in item:
            raise ParameterError("set", item, "must be NAME=VALUE, e.g. q=-0.01")
        name, _, value = item.partition("=")
        name = name.strip()
        if not _NAME.match(name):
            raise ParameterError("set", item, "must be NAME=VALUE with NAME a parameter name")
        if not value.strip():
            raise ParameterError("set", item, f"gives no value for {name!r}")
        if name in out:
            raise ParameterError("set", item, f"sets {name!r} more than once")
        out[name] = _parse_value(value)
    return out
