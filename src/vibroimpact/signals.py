"""Signals held back around work that must not be interrupted half-way.

Used around atomic file writes and reads (the NetCDF library must not be interrupted inside
a close) and around compiled kernel calls (numba compiles a kernel on its first call in a
process; an exception raised by a Python signal handler inside the compiler can leave it in
a state that crashes the process on exit). Python cannot deliver a signal while a compiled
kernel runs anyway, so holding it back there changes nothing else.
"""

from __future__ import annotations

import signal
import threading
from types import TracebackType
from typing import Any

try:  # the C module behind signal: the same calls without wrapping each handler in an enum
    import _signal as _raw
except ImportError:  # pragma: no cover - CPython always has it
    _raw = signal  # type: ignore[assignment]

__all__ = ["signals_deferred"]

_HELD = (signal.SIGINT, signal.SIGTERM)


class _Deferred:
    """The context manager :func:`signals_deferred` returns (one per ``with``)."""

    __slots__ = ("pending", "previous")

    def __init__(self) -> None:
        self.pending: list[int] = []
        self.previous: dict[int, Any] = {}

    def _hold(self, signum: int, frame: Any) -> None:
        if signum not in self.pending:
            self.pending.append(signum)

    def __enter__(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        for sig in _HELD:
            handler = _raw.getsignal(sig)
            if handler not in (signal.SIG_IGN, None):
                self.previous[sig] = _raw.signal(sig, self._hold)

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        for sig, handler in self.previous.items():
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
