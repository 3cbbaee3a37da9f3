"""Signals held back around work that must not be interrupted half-way.

Used around atomic file writes and reads (the NetCDF library must not be interrupted inside
a close) and around compiled kernel calls (numba compiles a kernel on its first call in a
process; an exception raised by a Python signal handler inside the compiler can leave it in
a state that crashes the process on exit). Python cannot deliver a signal while a compiled
kernel runs anyway, so holding it back there changes nothing else.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["signals_deferred"]


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM back while the body runs; deliver them once it is done.

    In the main thread only (elsewhere Python delivers no signals anyway). A signal whose
    handler is "ignore" stays ignored; one that arrived is re-raised after the body, to the
    handler that was in place before (so Ctrl-C still raises KeyboardInterrupt, just later).

    Examples
    --------
    >>> with signals_deferred():
    ...     pass
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def hold(signum: int, frame: Any) -> None:
        if signum not in pending:
            pending.append(signum)

    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        handler = signal.getsignal(sig)
        if handler not in (signal.SIG_IGN, None):
            previous[sig] = signal.signal(sig, hold)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        for signum in pending:
            signal.raise_signal(signum)
