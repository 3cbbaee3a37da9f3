"""What every subcommand shares: model and start-state options, JSON output, one-line errors.

A subcommand is a :class:`Command`: a name, a one-line help, ``configure(parser)`` adding its
options and ``run(args) -> int`` returning the exit code. Errors raised by ``run`` are reported
by :func:`vibroimpact.cli.main` as one line on stderr (see :func:`error_line`).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from ..config import load_config, parse_set
from ..errors import ParameterError
from ..paper import PRESETS, preset
from ..serialize import dumps

__all__ = [
    "PROG",
    "Command",
    "UsageError",
    "Parser",
    "add_model_arguments",
    "model_from_args",
    "model_source",
    "add_start_arguments",
    "parse_vector",
    "check_outputs",
    "check_netcdf_out",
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


def model_from_args(args: argparse.Namespace) -> Any:
    """Return the model named by ``--preset``/``--config``, with the ``--set`` overrides applied.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed options of a parser configured by :func:`add_model_arguments`.

    Returns
    -------
    OneDOF or TwoDOF
    """
    overrides = parse_set(args.set)
    if args.config is not None:
        model = load_config(args.config)
        return model.replace(**overrides) if overrides else model
    return preset(args.preset, **overrides)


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
    for name in (out, plot):
        if name is not None and not Path(name).absolute().parent.is_dir():
            raise FileNotFoundError(2, "No such directory", str(Path(name).absolute().parent))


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
