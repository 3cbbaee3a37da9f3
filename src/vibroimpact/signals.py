"""Signals held back around work that must not be interrupted half-way.

Used around atomic file writes and reads (the NetCDF library must not be interrupted inside
a close) and around compiled kernel calls (numba compiles a kernel on its first call in a
process; an exception raised by a Python signal handler inside the compiler can leave it in
a state that crashes the process on exit; and a handler run while numba boxes the kernel's
result, in the few Python calls it makes there, turns a Ctrl-C into a SystemError). Python
cannot deliver a signal while a compiled kernel runs anyway, so holding it back there changes
nothing else.
"""

from __future__ import annotations

import signal
from types import TracebackType
from typing import Any

try:  # the C module behind signal: the same calls without wrapping each handler in an enum
    import _signal as _raw
except ImportError:  # pragma: no cover - CPython always has it
    _raw = signal  # type: ignore[assignment]

__all__ = ["signals_deferred", "handlers_deferred"]

_HELD = (signal.SIGINT, signal.SIGTERM)
_IGNORE = signal.SIG_IGN
_DEFAULT = signal.SIG_DFL


class _Deferred:
    """The context manager :func:`signals_deferred` returns (one per ``with``)."""

    __slots__ = ("pending", "previous", "default")

    def __init__(self, default: bool = True) -> None:
        self.pending: list[int] = []
        self.previous: list[tuple[int, Any]] = []
        self.default = default  # hold the signals whose action is the default one too

    def _hold(self, signum: int, frame: Any) -> None:
        if signum not in self.pending:
            self.pending.append(signum)

    def __enter__(self) -> None:
        hold = self._hold
        for sig in _HELD:
            handler = _raw.getsignal(sig)
            if handler is None or handler == _IGNORE or (handler == _DEFAULT and not self.default):
                continue
            try:
                _raw.signal(sig, hold)
            except ValueError:  # not the main thread: Python delivers no signals here
                return
            self.previous.append((sig, handler))

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for sig, handler in self.previous:
            _raw.signal(sig, handler)
        for signum in self.pending:
            signal.raise_signal(signum)


def signals_deferred() -> _Deferred:
    """Hold SIGINT and SIGTERM back while the body runs; deliver them once it is done.

    In the main thread only (elsewhere Python delivers no signals anyway). A signal whose
    handler is "ignore" stays ignored; one that arrived is re-raised after the body, to the
    handler that was in place before (so Ctrl-C still raises KeyboardInterrupt, just later).

    Examples
    --------
    >>> with signals_deferred():
    ...     pass
    """
    return _Deferred()


def handlers_deferred() -> _Deferred:
    """:func:`signals_deferred` for the signals that have a Python handler only.

    A signal whose action is the default one (SIGTERM's, unless a handler was installed: the
    process ends at once) runs no Python code, so it cannot land inside the body; it is left
    alone, and ends the process as it would anywhere else. What the compiled kernels' calls
    need (no Python handler inside numba's compiler or its boxing of the result), with one
    handler swapped instead of two in a process that installed none for SIGTERM (each swap is
    a system call, about 1 us).

    Examples
    --------
    >>> with handlers_deferred():
    ...     pass
    """
    return _Deferred(default=False)
