"""What every subcommand shares: model and start-state options, JSON output, one-line errors.

A subcommand is a :class:`Command`: a name, a one-line help, ``configure(parser)`` adding its
options and ``run(args) -> int`` returning the exit code. Errors raised by ``run`` are reported
by :func:`vibroimpact.cli.main` as one line on stderr (see :func:`error_line`).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from ..config import RunConfig, load_run_config, parse_set
from ..errors import ParameterError
from ..paper import PRESETS, preset
from ..serialize import dumps

__all__ = [
    "PROG",
    "Command",
    "UsageError",
    "CommandError",
    "Parser",
    "add_model_arguments",
    "config_from_args",
    "model_from_args",
    "is_general",
    "require_analysable",
    "start_hint",
    "model_source",
    "add_start_arguments",
    "parse_vector",
    "check_outputs",
    "check_netcdf_out",
    "check_writable",
    "check_not_finished",
    "print_json",
    "error_line",
    "warning_line",
]

#: The program name in usage and error lines.
PROG = "vibroimpact"


@dataclass(frozen=True)
class Command:
    """A subcommand: its name, one-line help, how to add its options, and what it runs."""

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


class UsageError(Exception):
    """A command line that argparse rejects (reported as one line, exit code 2)."""


class CommandError(Exception):
    """A command that cannot do what was asked (reported as one line, exit code 2)."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises :class:`UsageError` instead of printing and exiting."""

    def error(self, message: str) -> NoReturn:  # noqa: D102 - argparse's hook
        raise UsageError(f"{message} (see '{self.prog} --help')")


def add_model_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--preset NAME | --config FILE.toml`` (one required) and ``--set NAME=VALUE``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    src = parser.add_mutually_exclusive_group(required=True)
    src.add_argument(
        "--preset", metavar="NAME", help="a preset model: " + ", ".join(sorted(PRESETS))
    )
    src.add_argument(
        "--config", metavar="FILE.toml", help="a TOML file with preset or model and [parameters]"
    )
    parser.add_argument(
        "--set",
        dest="set",
        metavar="NAME=VALUE",
        action="append",
        default=[],
        help="override a model parameter (repeatable), e.g. --set q=-0.01",
    )


def config_from_args(args: argparse.Namespace) -> RunConfig:
    """Return the run config of ``--preset``/``--config``, its model with ``--set`` applied.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of a parser configured by :func:`add_model_arguments`.

    Returns
    -------
    RunConfig
        For ``--preset``, without run or output settings.
    """
    overrides = parse_set(args.set)
    if args.config is None:
        return RunConfig(model=preset(args.preset, **overrides), source=args.preset)
    cfg = load_run_config(args.config)
    if overrides:
        cfg = RunConfig(cfg.model.replace(**overrides), cfg.run, cfg.output, cfg.source)
    return cfg


def model_from_args(args: argparse.Namespace) -> Any:
    """Return the model named by ``--preset``/``--config``, with the ``--set`` overrides applied.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of a parser configured by :func:`add_model_arguments`.

    Returns
    -------
    OneDOF, TwoDOF or GeneralModel
    """
    return config_from_args(args).model


def is_general(model: Any) -> bool:
    """Whether ``model`` is a general model (:class:`~vibroimpact.models.general.GeneralModel`)."""
    from ..models.general import GeneralModel

    return isinstance(model, GeneralModel)


def require_analysable(model: Any, command: str) -> None:
    """Refuse, in one line, a model that ``command`` (orbit, design, continue) cannot analyse.

    The orbit analyses (exact flow, shooting, delayed spectrum) cover the built-in linear
    models without friction elements.

    Parameters
    ----------
    model : object
        The model.
    command : str
        The subcommand, for the message.
    """
    if is_general(model):
        raise CommandError(
            f"{command} analyses the built-in models (OneDOF, TwoDOF) only: the general model "
            f"of {model.source or 'the config'} runs with 'vibroimpact simulate', and its "
            "orbits with 'vibroimpact orbit' and 'vibroimpact continue'"
        )
    friction = model.system().friction
    if friction:
        values = getattr(model, "f", None)
        what = f"f = {values:g}" if isinstance(values, (int, float)) else f"{len(friction)}"
        raise CommandError(
            f"{command} cannot analyse a model with friction elements ({what}): its orbits, "
            "multipliers and stability cover frictionless systems only; use --set f=0, or "
            "'vibroimpact simulate' / 'vibroimpact sweep', which run friction"
        )


def start_hint(model: Any, exc: ParameterError) -> ParameterError:
    """Return ``exc`` (the default start at rest violates a stop) with the fix: ``--x0``.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The model whose stop the start violates.
    exc : ParameterError
        The error about ``x0``.

    Returns
    -------
    ParameterError
        The same parameter and value, the message extended with an admissible ``--x0``.
    """
    system = model.system()
    x = [0.0] * system.n_dof
    for st in system.stops:
        if float(st.gap(x)) < 0.0:
            x[st.dof] = float(st.position)
    example = ",".join(repr(v) for v in x)
    return ParameterError(
        exc.name,
        exc.value,
        f"the default start (at rest at x = 0) {exc.valid}; give an admissible start, e.g. "
        f"--x0={example} (on the stop; write --x0=... when the value is negative)",
    )


def model_source(args: argparse.Namespace) -> str:
    """Return the preset name or the config file the model came from (for human output)."""
    return args.preset if args.preset is not None else args.config


def add_start_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--x0`` and ``--v0``: the start state, comma-separated, one value per DOF.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument(
        "--x0",
        metavar="X[,X2,...]",
        default=None,
        help="start displacements [m], one per DOF, comma-separated (default: rest at 0)",
    )
    parser.add_argument(
        "--v0",
        metavar="V[,V2,...]",
        default=None,
        help="start velocities [m/s], one per DOF, comma-separated (default 0)",
    )


def parse_vector(text: str | None, option: str) -> tuple[float, ...] | None:
    """Parse ``'0.1,-0.2'`` into ``(0.1, -0.2)``; None stays None (the API checks the length).

    Parameters
    ----------
    text : str or None
        The option's value.
    option : str
        The option's name, for the error.

    Returns
    -------
    tuple of float or None
    """
    if text is None:
        return None
    try:
        return tuple(float(part) for part in text.split(","))
    except ValueError as exc:
        raise ParameterError(
            option, text, "must be comma-separated real numbers, one per DOF, e.g. 0.01,0"
        ) from exc


def check_outputs(out: str | None, plot: str | None) -> None:
    """Refuse a bad output name before a run, not after it.

    Parameters
    ----------
    out : str or None
        The data file (``.nc`` or ``.csv``).
    plot : str or None
        The figure file (any format matplotlib writes).
    """
    if out is not None and Path(out).suffix.lower() not in (".nc", ".csv"):
        raise ParameterError("out", out, "unsupported file type: must end in .nc or .csv")
    if plot is not None:
        from matplotlib.backend_bases import FigureCanvasBase

        supported = FigureCanvasBase.get_supported_filetypes()
        if Path(plot).suffix[1:].lower() not in supported:
            raise ParameterError(
                "plot", plot, "unsupported figure type; use one of: " + ", ".join(sorted(supported))
            )
    check_writable(out, option="out")
    check_writable(plot, option="plot")


def check_writable(*paths: str | None, option: str = "out") -> None:
    """Refuse, before a run, an output path that cannot be written (no directory, read-only).

    Creates and removes a temporary file beside each path: that is the only check that also
    holds on read-only file systems and under access-control lists.

    Parameters
    ----------
    *paths : str or None
        The output files (None: not asked for).
    option : str
        The option's name, for the error.
    """
    for name in paths:
        if name is None:
            continue
        path = Path(name)
        parent = path.absolute().parent
        if not parent.is_dir():
            raise FileNotFoundError(2, "No such directory", str(parent))
        if path.is_dir():
            raise ParameterError(option, name, "cannot be written: it is a directory")
        if path.exists() and not os.access(path, os.W_OK):
            raise ParameterError(option, name, "cannot be written: the file is read-only")
        try:
            with tempfile.NamedTemporaryFile(dir=parent, prefix=".vibroimpact-probe-"):
                pass
        except OSError as exc:
            raise ParameterError(
                option, name, f"cannot be written: {exc.strerror} in {parent}"
            ) from None


def check_not_finished(out: str | None, force: bool, option: str = "out") -> None:
    """Refuse to overwrite a finished output file unless ``--force`` is given.

    Parameters
    ----------
    out : str or None
        The output file.
    force : bool
        Whether ``--force`` was given.
    option : str
        The option's name, for the error.
    """
    if out is not None and not force and Path(out).exists():
        raise CommandError(
            f"{out} exists (a finished result); pass --force to compute it again and "
            "overwrite it, or choose another --" + option.replace("_", "-")
        )


def check_netcdf_out(out: str | None) -> None:
    """Refuse an ``--out`` that is not a ``.nc`` file (for results that only NetCDF holds)."""
    if out is not None and Path(out).suffix.lower() != ".nc":
        raise ParameterError("out", out, "unsupported file type: must end in .nc")


def print_json(obj: Any) -> None:
    """Write ``obj`` as one line of strict JSON to stdout (:func:`vibroimpact.serialize.dumps`).

    Parameters
    ----------
    obj : object
        Plain data; NaN and infinities are written as null.
    """
    sys.stdout.write(dumps(obj) + "\n")


def error_line(message: str) -> int:
    """Write ``vibroimpact: error: <message>`` as one line on stderr and return 2.

    Parameters
    ----------
    message : str
        The error; its whitespace (newlines included) is collapsed to single spaces.

    Returns
    -------
    int
        2, the exit code of an error.
    """
    sys.stderr.write(f"{PROG}: error: {' '.join(str(message).split())}\n")
    return 2


def warning_line(
    message: Any, category: Any, filename: Any, lineno: Any, file: Any = None, line: Any = None
) -> None:
    """Show a warning as one line ``vibroimpact: warning: <message>`` on stderr.

    A drop-in for :func:`warnings.showwarning`.
    """
    sys.stderr.write(f"{PROG}: warning: {' '.join(str(message).split())}\n")


def complex_list(values: Any) -> list[list[float]]:
    """Complex numbers as [real, imag] pairs, for JSON."""
    import numpy as np

    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def delayed_data(ds: Any) -> dict[str, Any]:
    """The JSON of a :class:`~vibroimpact.analysis.delayed.DelayedSpectrum` (``orbit --json``)."""
    return {
        "rate": ds.rate,
        "rate_error": ds.rate_error,
        "radius_A": ds.radius["A"],
        "radius_B": ds.radius["B"],
        "pattern": ds.pattern,
        "multipliers_A": complex_list(ds.multipliers["A"][:4]),
        "multipliers_B": complex_list(ds.multipliers["B"][:4]),
        "N": ds.N,
        "stable": ds.stable,
    }
