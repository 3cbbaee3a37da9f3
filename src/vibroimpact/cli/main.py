"""The parser built from the one list of subcommands, and the entry point :func:`main`.

Exit codes: 0 done; 1 the run ended early (its status is not 'success'; outputs are still
written); 2 an error (bad arguments or parameters, missing or invalid files), reported as one
line ``vibroimpact: error: <message>`` on stderr; 130 interrupted by SIGINT (Ctrl-C) and 143
terminated by SIGTERM (128 + the signal number), each reported as one line on stderr, with the
worker processes stopped and no temporary file left.

Adding a subcommand: write a module with ``configure(parser)``, ``run(args) -> int`` and
``COMMAND = Command(name, help, configure, run)`` (shared options in :mod:`.common`), and add
its ``COMMAND`` to :data:`COMMANDS`.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
import tomllib
import warnings
from collections.abc import Iterator, Sequence
from typing import Any

from .._version import __version__
from ..errors import VibroimpactError
from . import continuation, design, orbit, reproduce, simulate, sweep
from .common import PROG, Command, CommandError, Parser, UsageError, error_line, warning_line

__all__ = ["COMMANDS", "Terminated", "build_parser", "main", "EXIT_SIGINT", "EXIT_SIGTERM"]

#: The subcommands, in the order ``vibroimpact --help`` lists them.
COMMANDS: tuple[Command, ...] = (
    simulate.COMMAND,
    orbit.COMMAND,
    design.COMMAND,
    continuation.COMMAND,
    sweep.COMMAND,
    reproduce.COMMAND,
)

#: Exit code after SIGINT (Ctrl-C): 128 + 2.
EXIT_SIGINT = 128 + signal.SIGINT
#: Exit code after SIGTERM: 128 + 15.
EXIT_SIGTERM = 128 + signal.SIGTERM


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the command line receives SIGTERM.

    A :class:`KeyboardInterrupt`, so that whatever cleans up after Ctrl-C (worker pools,
    temporary files) cleans up after SIGTERM too.
    """


def build_parser() -> argparse.ArgumentParser:
    """Return the parser of the ``vibroimpact`` command with every subcommand of COMMANDS."""
    parser = Parser(
        prog=PROG,
        description="Vibro-impact dynamics under delayed-feedback control.",
        epilog="Exit codes: 0 done, 1 the run ended early (status not 'success'), 2 error, "
        "130 interrupted (SIGINT), 143 terminated (SIGTERM).",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    sub.required = True
    for cmd in COMMANDS:
        p = sub.add_parser(cmd.name, help=cmd.help, description=cmd.help)
        cmd.configure(p)
        p.set_defaults(_run=cmd.run)
    return parser


@contextlib.contextmanager
def _sigterm_raises() -> Iterator[None]:
    """While the body runs, SIGTERM raises :class:`Terminated` in this (the main) thread.

    A later SIGTERM is ignored while the first one is being cleaned up. Processes forked
    meanwhile inherit the handler; there it restores the default action (they die as before).

    A signal handler's exception can land where Python cannot propagate it: in a weakref
    callback (an import's module lock has one), a ``__del__`` or a garbage-collector callback,
    where Python prints "Exception ignored in ..." and goes on as if no signal came (the run
    then finished and wrote its output, exit 0). While the body runs, such a lost
    :class:`KeyboardInterrupt` (a :class:`Terminated` or Ctrl-C's) is not printed: its signal
    is sent again a few milliseconds later, from a short-lived thread, so that it lands
    outside the callback (see :func:`_redeliver_lost`).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pid = os.getpid()
    state = {"raised": False}

    def handler(signum: int, frame: Any) -> None:
        if os.getpid() != pid:
            signal.signal(signum, signal.SIG_DFL)
            os.kill(os.getpid(), signum)
            return
        if not state["raised"]:
            state["raised"] = True
            raise Terminated(signum)

    def lost(signum: int) -> None:
        if signum == signal.SIGTERM:
            state["raised"] = False  # the first one never arrived: let the next one raise

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        with _redeliver_lost(pid, lost):
            yield
    finally:
        signal.signal(signal.SIGTERM, previous)


#: Delay before a lost signal is sent again (s): long enough to be out of the callback.
REDELIVER_AFTER = 0.005


@contextlib.contextmanager
def _redeliver_lost(pid: int, lost: Any) -> Iterator[None]:
    """While the body runs, a :class:`KeyboardInterrupt` Python could not raise is raised again.

    Python reports an exception it cannot propagate (one raised in a weakref callback, a
    ``__del__``, ...) to :data:`sys.unraisablehook`. For a :class:`Terminated` or a
    :class:`KeyboardInterrupt` (what the SIGTERM and SIGINT handlers raise) this hook calls
    ``lost(signum)`` and sends the signal to this process again after
    :data:`REDELIVER_AFTER` seconds, from a daemon thread: the handler then runs in the main
    thread at its next bytecode, almost surely outside the callback (and, if not, is lost and
    sent again). Any other unraisable exception goes to the hook that was in place.
    """
    previous = sys.unraisablehook

    def hook(unraisable: Any) -> None:
        exc = unraisable.exc_value
        if not isinstance(exc, KeyboardInterrupt) or os.getpid() != pid:
            previous(unraisable)
            return
        signum = exc.args[0] if isinstance(exc, Terminated) and exc.args else signal.SIGINT
        lost(signum)
        timer = threading.Timer(REDELIVER_AFTER, os.kill, (pid, signum))
        timer.daemon = True
        timer.start()

    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous


def _os_error_message(exc: OSError) -> str:
    if exc.filename is not None and exc.strerror:
        return f"{exc.strerror}: {exc.filename}"
    return str(exc)


def _run(args: argparse.Namespace) -> int:
    """Run the chosen subcommand and turn its errors into one line and an exit code."""
    try:
        return int(args._run(args))
    except (VibroimpactError, CommandError) as exc:
        return error_line(str(exc))
    except NotImplementedError as exc:  # an analysis that does not cover this model
        return error_line(f"{args.command}: {exc}")
    except tomllib.TOMLDecodeError as exc:
        where = getattr(args, "config", None)
        return error_line(f"invalid TOML in {where}: {exc}" if where else f"invalid TOML: {exc}")
    except OSError as exc:
        return error_line(_os_error_message(exc))


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line with ``argv`` (default ``sys.argv[1:]``) and return the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments after the program name.

    Returns
    -------
    int
        The exit code (see the module docstring).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(list(argv) if argv is not None else None)
    except UsageError as exc:
        return error_line(str(exc))
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0) if not isinstance(exc.code, str) else error_line(exc.code)
    with warnings.catch_warnings(), _sigterm_raises():
        warnings.showwarning = warning_line
        try:
            return _run(args)
        except Terminated:
            sys.stderr.write(f"{PROG}: terminated (SIGTERM)\n")
            return EXIT_SIGTERM
        except KeyboardInterrupt:
            sys.stderr.write(f"{PROG}: interrupted\n")
            return EXIT_SIGINT
