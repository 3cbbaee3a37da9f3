"""Atomic file writes: a result file is complete or absent, never half-written.

:func:`atomic_path` writes to a temporary sibling named ``.TARGET.PID.XXXXXXXX.tmp.SUFFIX``
and renames it over the target when the body succeeds; SIGINT and SIGTERM are held back
meanwhile (:mod:`vibroimpact.signals`). Temporary files that an interrupted or killed writer
left behind are removed by :func:`remove_stale_temporaries`, which a process's first write
into a directory calls: only files of our own naming, whose writer process is gone and which
are older than the current process.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import threading
import time
from collections.abc import Iterator
from pathlib import Path

from .signals import signals_deferred

__all__ = ["atomic_path", "atomic_paths", "remove_stale_temporaries"]


#: Our temporary names: ``.TARGET.PID.XXXXXXXX.tmp.SUFFIX`` (PID absent in older files).
_TEMP_NAME = re.compile(
    r"\.(?P<target>.+?)\.(?:(?P<pid>[0-9]+)\.)?[0-9a-f]{8}\.tmp(?P<suffix>(\.[^.]*)?)\Z"
)
#: Directories this process has already cleaned of stale temporary files.
_CLEANED: set[str] = set()
_CLEANED_LOCK = threading.Lock()


def _process_start_time() -> float:
    """When this process started (wall clock, s), from /proc; else when this module loaded."""
    try:
        with open("/proc/self/stat", encoding="ascii") as fh:
            ticks = int(fh.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/stat", encoding="ascii") as fh:
            boot = next(float(ln.split()[1]) for ln in fh if ln.startswith("btime "))
        return boot + ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return _LOADED


_LOADED = time.time()
#: Temporary files older than this (and whose writer is gone) are stale.
_STARTED = _process_start_time()


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return True
    return True


def remove_stale_temporaries(directory: str | os.PathLike) -> list[Path]:
    """Remove the temporary files that interrupted writes left in ``directory``.

    Only files named as :func:`atomic_path` names them are considered, and one is removed only
    if the process that wrote it no longer runs and it is older than the current process (so
    a write in progress elsewhere is never touched).

    Parameters
    ----------
    directory : str or path-like

    Returns
    -------
    list of Path
        The files removed.
    """
    removed: list[Path] = []
    try:
        entries = list(os.scandir(os.fspath(directory)))
    except OSError:
        return removed
    for entry in entries:
        m = _TEMP_NAME.match(entry.name)
        if m is None or Path(m["target"]).suffix != m["suffix"]:
            continue
        pid = m["pid"]
        try:
            old = entry.stat(follow_symlinks=False).st_mtime < _STARTED
            if old and entry.is_file(follow_symlinks=False) and not (pid and _running(int(pid))):
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def _clean_once(directory: Path) -> None:
    """:func:`remove_stale_temporaries` at this process's first write into ``directory``."""
    key = os.path.abspath(directory)
    with _CLEANED_LOCK:
        if key in _CLEANED:
            return
        _CLEANED.add(key)
    remove_stale_temporaries(directory)


def _temp_sibling(path: Path) -> Path:
    """Create (exclusively, mode 0666 & ~umask) an empty temporary file next to ``path``.

    The temporary file keeps ``path``'s suffix, so writers that look at it (matplotlib) pick the
    right format.
    """
    for _ in range(100):
        tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp{path.suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        except OSError as exc:  # report the target, not the temporary name
            raise type(exc)(exc.errno, exc.strerror, str(path)) from None
        os.close(fd)
        return tmp
    raise FileExistsError(f"could not create a temporary file next to {path}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success it replaces ``path`` atomically.

    If the body raises, the temporary file is removed and ``path`` is left untouched. SIGINT
    and SIGTERM are held back while the body runs (see :func:`signals_deferred`), so the body
    should do the writing only. The first write of a process into a directory removes the
    stale temporary files of interrupted writes there (:func:`remove_stale_temporaries`).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> target = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> with atomic_path(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> target.read_text()
    'done'
    """
    path = Path(path)
    _clean_once(path.absolute().parent)
    with signals_deferred():
        tmp = _temp_sibling(path)
        try:
            yield tmp
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise


@contextlib.contextmanager
def atomic_paths(paths: list[Path]) -> Iterator[list[Path]]:
    """Like :func:`atomic_path` for several files that are written together."""
    for p in paths:
        _clean_once(p.absolute().parent)
    tmps: list[Path] = []
    with signals_deferred():
        try:
            for p in paths:
                tmps.append(_temp_sibling(p))
            yield tmps
            for tmp, p in zip(tmps, paths, strict=True):
                os.replace(tmp, p)
        except BaseException:
            for tmp in tmps:
                with contextlib.suppress(OSError):
                    tmp.unlink()
            raise


# --- NetCDF: the pieces of a trajectory ---------------------------------------------------
