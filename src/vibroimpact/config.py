"""Run configs: TOML files that hold a model and everything a run needs (the CLI's ``--config``).

A config file names a preset to start from, a model class, or a general model, and may add a
``[run]`` and an ``[output]`` table (the format is documented in ``docs/cli.md``; a complete
example is ``examples/run_paper_1dof.toml``)::

    preset = "paper-1dof"      # start from a preset of vibroimpact.paper ...
    [parameters]
    q = -0.01                  # ... and override some of its parameters

    [run]                      # read by ``vibroimpact simulate``
    t_end = 200.0
    loop = "supervised"
    x0 = [0.0]
    v0 = [0.0]
    kicks = [{ t = 100.0, dof = 0, dv = 0.005 }]
    rtol = 1e-10

    [output]
    out = "run.nc"
    json = true

Instead of ``preset``, ``model = "TwoDOF"`` names a model class (parameters not given take the
class defaults), and a ``[model]`` table with ``type = "general"`` (plus its ``[initial]``
table) is a user's own model (:class:`vibroimpact.models.general.GeneralModel`).

Unknown keys and unknown parameter names raise :class:`~vibroimpact.ParameterError` naming the
file and the key and listing the valid ones; values of the wrong type raise the model's own
ParameterError naming the parameter; a general model's definition errors are the
:class:`~vibroimpact.models.expressions.ModelDefinitionError` naming the file and the field.
"""

from __future__ import annotations

import math
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import ParameterError
from .models import OneDOF, TwoDOF
from .paper import PRESETS, preset

__all__ = [
    "MODELS",
    "CONFIG_KEYS",
    "RUN_KEYS",
    "OUTPUT_KEYS",
    "KICK_KEYS",
    "RunConfig",
    "load_config",
    "load_run_config",
    "model_from_dict",
    "run_config_from_dict",
    "parse_set",
]

#: The model classes a config file may name with ``model = "..."``.
MODELS: dict[str, Any] = {"OneDOF": OneDOF, "TwoDOF": TwoDOF}

#: The valid top-level keys of a config file.
CONFIG_KEYS: tuple[str, ...] = ("preset", "model", "parameters", "initial", "run", "output")

#: The valid keys of the ``[run]`` table.
RUN_KEYS: tuple[str, ...] = (
    "t_end",
    "loop",
    "x0",
    "v0",
    "state",
    "kicks",
    "rtol",
    "atol",
    "engine",
    "keep",
    "sample_dt",
    "breakpoints",
)

#: The valid keys of the ``[output]`` table.
OUTPUT_KEYS: tuple[str, ...] = ("out", "plot", "json", "force")

#: The valid keys of one kick in ``[run] kicks``.
KICK_KEYS: tuple[str, ...] = ("t", "dof", "dv", "dx")

_LOOPS = ("on", "off", "supervised")
_ENGINES = ("auto", "compiled", "python")
_KEEPS = ("all", "events")
_BREAKPOINTS = ("auto", "adaptive", "exact")


@dataclass(frozen=True)
class RunConfig:
    """A parsed config file: the model, the run's settings and its outputs.

    Attributes
    ----------
    model : OneDOF, TwoDOF or GeneralModel
        The model, with the file's ``[parameters]`` applied.
    run : dict
        The ``[run]`` table, checked: ``t_end`` (float), ``loop`` (str), ``x0``/``v0`` (tuple of
        float), ``state`` (dict of float, general models), ``kicks`` (tuple of
        :class:`~vibroimpact.Kick`), ``rtol``/``atol`` (float), ``engine`` (str), ``keep`` (str),
        ``sample_dt`` (float), ``breakpoints`` (str); only the keys
        the file gives.
    output : dict
        The ``[output]`` table, checked: ``out``/``plot`` (str), ``json``/``force`` (bool).
    source : str
        The file, for messages.
    """

    model: Any
    run: dict[str, Any] = field(default_factory=dict)
    output: dict[str, Any] = field(default_factory=dict)
    source: str = "config"


def _unknown(table: dict[str, Any], valid: tuple[str, ...], where: str, source: str) -> None:
    unknown = [k for k in table if k not in valid]
    if unknown:
        key = unknown[0]
        raise ParameterError(
            key if not where else f"{where}.{key}",
            table[key],
            f"unknown key in {source}; valid keys{' of [' + where + ']' if where else ''} are: "
            + ", ".join(valid),
        )


def _general_model(config: dict[str, Any], file: str) -> Any:
    from .models.general import GeneralModel

    definition = {"model": config["model"], "initial": config.get("initial", {})}
    model = GeneralModel.from_dict(definition, source=file)
    params = config.get("parameters", {})
    return model.replace(**params) if params else model


def model_from_dict(
    config: dict[str, Any], *, source: str = "config", file: str | None = None
) -> Any:
    """Build a model from a parsed config (the dict a TOML file gives); see :func:`load_config`.

    The ``[run]`` and ``[output]`` tables are accepted and ignored here (see
    :func:`run_config_from_dict`). ``source`` names the config in messages; ``file`` (default
    ``source``) is what a general model's errors name (``FILE: field: problem``).

    >>> model_from_dict({"preset": "paper-1dof", "parameters": {"q": -0.01}}).q
    -0.01
    >>> model_from_dict({"model": "TwoDOF", "parameters": {"s": 0.3}}).s
    0.3
    """
    if not isinstance(config, dict):
        raise ParameterError(source, config, "must be a table of keys")
    _unknown(config, CONFIG_KEYS, "", source)
    params = config.get("parameters", {})
    if not isinstance(params, dict):
        raise ParameterError("parameters", params, "must be a table [parameters] of NAME = VALUE")
    if isinstance(config.get("model"), dict):
        if "preset" in config:
            raise ParameterError(
                "preset", config["preset"], f"{source} gives both preset and a [model] table"
            )
        return _general_model(config, source if file is None else file)
    if "initial" in config:
        raise ParameterError(
            "initial", config["initial"], f"in {source}: [initial] is for general models only"
        )
    has_preset, has_model = "preset" in config, "model" in config
    if has_preset == has_model:
        raise ParameterError(
            "preset",
            config.get("preset"),
            f"{source} must give exactly one of preset (one of: {', '.join(sorted(PRESETS))}) "
            f"and model (one of: {', '.join(MODELS)}, or a [model] table with "
            'type = "general")',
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


def _real(name: str, value: Any, source: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(name, value, f"in {source}: must be a finite real number")
    return float(value)


def _vector(name: str, value: Any, source: str) -> tuple[float, ...]:
    items = value if isinstance(value, list) else [value]
    return tuple(_real(name, v, source) for v in items)


def _kicks(value: Any, source: str) -> tuple[Any, ...]:
    from .engine.options import Kick

    if not isinstance(value, list):
        raise ParameterError(
            "run.kicks", value, f"in {source}: must be a list of tables {{ t, dof, dv, dx }}"
        )
    out = []
    for i, item in enumerate(value):
        if not isinstance(item, dict):
            raise ParameterError(
                f"run.kicks[{i}]", item, f"in {source}: must be a table {{ t, dof, dv, dx }}"
            )
        _unknown(item, KICK_KEYS, f"run.kicks[{i}]", source)
        if "t" not in item:
            raise ParameterError(f"run.kicks[{i}]", item, f"in {source}: gives no time t")
        out.append(Kick(**item))
    return tuple(out)


def _run_table(run: Any, source: str, general: bool) -> dict[str, Any]:
    if not isinstance(run, dict):
        raise ParameterError("run", run, f"in {source}: must be a table [run]")
    _unknown(run, RUN_KEYS, "run", source)
    out: dict[str, Any] = {}
    for key, value in run.items():
        if key in ("t_end", "rtol", "atol", "sample_dt"):
            out[key] = _real(f"run.{key}", value, source)
        elif key in ("x0", "v0"):
            if general:
                raise ParameterError(
                    f"run.{key}", value, f"in {source}: a general model's start is run.state"
                )
            out[key] = _vector(f"run.{key}", value, source)
        elif key == "state":
            if not general or not isinstance(value, dict):
                raise ParameterError(
                    "run.state",
                    value,
                    f"in {source}: a table {{ NAME = VALUE }} of a general model's states "
                    "(built-in models use run.x0 and run.v0)",
                )
            out[key] = {k: _real(f"run.state.{k}", v, source) for k, v in value.items()}
        elif key == "kicks":
            out[key] = _kicks(value, source)
        elif key == "loop":
            if value not in _LOOPS:
                raise ParameterError(
                    "run.loop", value, f"in {source}: must be one of: " + ", ".join(_LOOPS)
                )
            out[key] = value
        elif key == "breakpoints":
            if value not in _BREAKPOINTS:
                raise ParameterError(
                    "run.breakpoints",
                    value,
                    f"in {source}: must be one of: " + ", ".join(_BREAKPOINTS),
                )
            out[key] = value
        elif key == "keep":
            if value not in _KEEPS:
                raise ParameterError(
                    "run.keep", value, f"in {source}: must be one of: " + ", ".join(_KEEPS)
                )
            out[key] = value
        else:  # engine
            if value not in _ENGINES:
                raise ParameterError(
                    "run.engine", value, f"in {source}: must be one of: " + ", ".join(_ENGINES)
                )
            out[key] = value
    return out


def _output_table(output: Any, source: str) -> dict[str, Any]:
    if not isinstance(output, dict):
        raise ParameterError("output", output, f"in {source}: must be a table [output]")
    _unknown(output, OUTPUT_KEYS, "output", source)
    for key, value in output.items():
        kind = str if key in ("out", "plot") else bool
        if not isinstance(value, kind):
            raise ParameterError(
                f"output.{key}",
                value,
                f"in {source}: must be {'a file name' if kind is str else 'true or false'}",
            )
    return dict(output)


def run_config_from_dict(
    config: dict[str, Any], *, source: str = "config", file: str | None = None
) -> RunConfig:
    """Build a :class:`RunConfig` from a parsed config file (see the module docstring).

    Parameters
    ----------
    config : dict
        The parsed TOML.
    source : str
        The config, for messages.
    file : str, optional
        The file, for a general model's messages (default ``source``).

    Returns
    -------
    RunConfig

    Examples
    --------
    >>> rc = run_config_from_dict({"preset": "paper-1dof", "run": {"t_end": 20, "loop": "off"}})
    >>> rc.run
    {'t_end': 20.0, 'loop': 'off'}
    """
    model = model_from_dict(config, source=source, file=file)
    general = isinstance(config.get("model"), dict)
    run = _run_table(config.get("run", {}), source, general)
    output = _output_table(config.get("output", {}), source)
    return RunConfig(model=model, run=run, output=output, source=source)


def load_run_config(path: str | os.PathLike) -> RunConfig:
    """Read a TOML config file: the model, the ``[run]`` and the ``[output]`` tables.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    tomllib.TOMLDecodeError
        If the file is not valid TOML.
    ParameterError
        For unknown keys or parameter names, or invalid values.
    ModelDefinitionError
        For an invalid general model.
    """
    path = Path(path)
    with open(path, "rb") as fh:
        config = tomllib.load(fh)
    return run_config_from_dict(config, source=f"config file {str(path)!r}", file=str(path))


def load_config(path: str | os.PathLike) -> Any:
    """Read a TOML config file and return the model it describes (see :func:`load_run_config`).

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    tomllib.TOMLDecodeError
        If the file is not valid TOML.
    ParameterError
        For unknown keys or parameter names, or invalid values.
    """
    return load_run_config(path).model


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
