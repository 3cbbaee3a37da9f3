"""What the command line shows on a terminal while it works: a compile notice, progress bars.

Only when stderr is a terminal: piped or captured output stays exactly the result (and the
library itself prints nothing; it reports progress through callbacks).
"""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator
from typing import Any

from .common import PROG

__all__ = ["on_terminal", "kernels_cached", "compile_notice", "progress_bar", "working"]


def on_terminal() -> bool:
    """Whether stderr is a terminal (notices and bars are shown only then)."""
    isatty = getattr(sys.stderr, "isatty", None)
    return bool(isatty and isatty())


def kernels_cached(general: bool = False) -> bool | None:
    """Whether the compiled engine's kernels are cached (None: that cannot be told).

    The engine's own answer (:func:`vibroimpact.engine.compiled.kernels_cached`: the marker
    :mod:`vibroimpact.engine.numba_cache` writes after a compile, in ``NUMBA_CACHE_DIR`` or the
    user cache directory); any failure only means no notice.

    Parameters
    ----------
    general : bool
        Ask about the general models' engine instead of the built-in models' one.
    """
    try:
        from ..engine.compiled import kernels_cached as engine_cached

        return engine_cached(general)
    except Exception:  # unknown: show no notice
        return None


@contextlib.contextmanager
def compile_notice(engine: str = "auto", general: bool = False) -> Iterator[None]:
    """Print one line on a terminal while the body compiles the engine for the first time.

    Parameters
    ----------
    engine : {'auto', 'compiled', 'python'}
        The engine asked for: 'python' compiles nothing.
    general : bool
        Whether the body runs a general model (another engine's kernels).
    """
    show = engine != "python" and on_terminal() and kernels_cached(general) is False
    if show:
        sys.stderr.write(
            f"{PROG}: compiling the engine (first run only, about 20-40 s on 2 cores; cached "
            "for later runs) ...\n"
        )
        sys.stderr.flush()
    t0 = time.perf_counter()
    yield
    if show:
        sys.stderr.write(
            f"{PROG}: engine compiled and cached in {time.perf_counter() - t0:.0f} s\n"
        )
        sys.stderr.flush()


@contextlib.contextmanager
def progress_bar(desc: str, unit: str = "point") -> Iterator[Callable[[int, int], Any] | None]:
    """Yield a ``progress(done, total)`` callback drawing a tqdm bar on a terminal, else None.

    Parameters
    ----------
    desc : str
        The bar's label.
    unit : str
        What is counted.
    """
    if not on_terminal():
        yield None
        return
    from tqdm import tqdm

    bar: dict[str, Any] = {}

    def update(done: int, total: int) -> None:
        if "bar" not in bar:
            bar["bar"] = tqdm(total=total, initial=done, file=sys.stderr, desc=desc, unit=unit)
        else:
            if total != bar["bar"].total:  # the work grew (a design's range was extended)
                bar["bar"].total = total
            bar["bar"].update(done - bar["bar"].n)

    try:
        yield update
    finally:
        if "bar" in bar:
            bar["bar"].close()


@contextlib.contextmanager
def working(desc: str, after: float = 3.0) -> Iterator[None]:
    """On a terminal, show the elapsed time of a body that runs longer than ``after`` seconds.

    For calls that report no progress of their own (a simulation): a tqdm counter of seconds,
    drawn from a background thread, so a long run never looks frozen.

    Parameters
    ----------
    desc : str
        The label.
    after : float
        Seconds before the counter appears.
    """
    if not on_terminal():
        yield
        return
    import threading

    from tqdm import tqdm

    stop = threading.Event()

    def tick() -> None:
        if stop.wait(after):
            return
        with tqdm(desc=desc, file=sys.stderr, unit="s", bar_format="{desc}: {elapsed}") as bar:
            while not stop.wait(0.5):
                bar.refresh()

    thread = threading.Thread(target=tick, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
