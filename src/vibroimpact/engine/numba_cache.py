"""Where numba caches the compiled kernels, and whether the next run will compile them.

The kernels (:mod:`._kernels`, :mod:`._general_kernels`, the sweep's) are compiled with
``cache=True``. numba's default puts the cache next to the sources, which a read-only
installation (a system or conda site-packages) cannot write: every process would compile again.
:func:`use_user_cache` routes each cached function of a kernel module to
:func:`numba_cache_directory` instead (``NUMBA_CACHE_DIR`` when set: numba's own setting wins;
else the user's cache directory), so a read-only install compiles once per user.

:func:`kernels_cached` tells a caller (the command line's one-line compile notice) whether the
next run compiles. It reads a marker file that this module writes after a kernel module's
``run`` was compiled or loaded in this process, keyed on what numba keys its own cache on (the
kernel source file's size and modification time, the numba and Python versions, the CPU); it
does not read numba's private cache index. A marker that cannot be written only means a
notice too many.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from typing import Any

from .compiled import cache_directory, numba_cache_directory

try:  # numba >= 0.61 names these classes without the underscore
    from numba.core.caching import CompileResultCacheImpl as _ResultCacheImpl
    from numba.core.caching import UserProvidedCacheLocator as _ProvidedLocator
except ImportError:  # pragma: no cover - older numba
    from numba.core.caching import _CacheImpl as _ResultCacheImpl
    from numba.core.caching import _UserProvidedCacheLocator as _ProvidedLocator
from numba.core.caching import FunctionCache as _FunctionCache
from numba.core.dispatcher import Dispatcher as _Dispatcher

__all__ = [
    "cache_directory",
    "numba_cache_directory",
    "use_user_cache",
    "kernels_cached",
    "marker_path",
    "mark_compiled",
]

#: The subdirectory of :func:`numba_cache_directory` holding the markers.
MARKERS = "vibroimpact-compiled"


class _UserCacheLocator(_ProvidedLocator):
    """numba's cache locator for :func:`numba_cache_directory` (as NUMBA_CACHE_DIR)."""

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        subpath = self.get_suitable_cache_subpath(py_file)
        self._cache_path = str(numba_cache_directory() / subpath)

    @classmethod
    def from_function(cls, py_func, py_file):
        """The locator, or None if the directory cannot be created or written."""
        if not Path(py_file).exists():
            return None
        self = cls(py_func, py_file)
        try:
            self.ensure_cache_path()
        except OSError:
            return None
        return self


class _UserCacheImpl(_ResultCacheImpl):
    # NUMBA_CACHE_DIR first, then the user's cache directory, then numba's own choices
    _locator_classes = [
        _ProvidedLocator,
        _UserCacheLocator,
        *(c for c in _ResultCacheImpl._locator_classes if c is not _ProvidedLocator),
    ]


class _UserFunctionCache(_FunctionCache):
    _impl_class = _UserCacheImpl


def use_user_cache(namespace: dict) -> None:
    """Route the cache of every cached numba function in ``namespace`` to the user's cache.

    Call at the end of a kernel module, before anything is compiled or loaded. The directory
    is :func:`numba_cache_directory`. The module's ``run`` (if any) also writes its marker
    (:func:`mark_compiled`) the first time it is compiled or loaded in a process.

    Parameters
    ----------
    namespace : dict
        The kernel module's ``globals()``.
    """
    for obj in list(namespace.values()):
        if isinstance(obj, _Dispatcher) and isinstance(obj._cache, _FunctionCache):
            obj._cache = _UserFunctionCache(obj.py_func)
    run = namespace.get("run")
    if isinstance(run, _Dispatcher):
        _mark_after_compile(run)


def _mark_after_compile(disp: _Dispatcher) -> None:
    """Have ``disp`` write its marker after its first successful compile (or cache load)."""
    original = disp.compile
    state = {"marked": False}

    def compile(sig):
        result = original(sig)
        if not state["marked"]:
            state["marked"] = True
            mark_compiled(disp)
        return result

    disp.compile = compile


def _key(disp: Any) -> str:
    """What numba's cache of ``disp`` depends on, hashed (SHA-256 hex).

    The source file's size and modification time (numba's own staleness check), the
    function's module and name, the numba and Python versions and the CPU (numba's "magic
    tuple": target triple, CPU name and features).
    """
    import numba
    from numba.core.registry import cpu_target

    src = Path(disp.py_func.__code__.co_filename)
    st = src.stat()
    parts = [
        str(src.resolve()),
        disp.py_func.__module__,
        disp.py_func.__qualname__,
        str(st.st_size),
        repr(st.st_mtime),
        numba.__version__,
        sys.version.split()[0],
        repr(cpu_target.target_context.codegen().magic_tuple()),
    ]
    return hashlib.sha256("\0".join(parts).encode()).hexdigest()


def marker_path(kernel: Any = None) -> Path:
    """The marker file of ``kernel`` (a cached numba dispatcher; default the engine's ``run``).

    Parameters
    ----------
    kernel : numba dispatcher, optional
        The kernel module's entry point (``_general_kernels.run`` for the general engine).
    """
    disp = _default(kernel)
    name = disp.py_func.__module__.rsplit(".", 1)[-1] + "." + disp.py_func.__qualname__
    return numba_cache_directory() / MARKERS / f"{name}-{_key(disp)[:32]}"


def mark_compiled(kernel: Any = None) -> bool:
    """Write the marker of ``kernel``: it is in numba's cache for this source, numba and CPU.

    Returns whether the marker exists afterwards (False: the directory is not writable).

    Parameters
    ----------
    kernel : numba dispatcher, optional
        As for :func:`marker_path`.
    """
    try:
        path = marker_path(kernel)
        if path.exists():
            return True
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        tmp.write_text(f"{path.name}\n")
        os.replace(tmp, path)
        return True
    except (OSError, AttributeError, TypeError, ValueError):
        return False


def kernels_cached(kernel: Any = None) -> bool:
    """Whether ``kernel`` (default the engine's ``run``) was compiled into the cache before.

    True when its marker (:func:`marker_path`) exists: a process with this source, numba and
    CPU compiled or loaded it with this cache directory. False means the next run compiles
    (a caller may print a notice). Imports numba, compiles nothing.

    Parameters
    ----------
    kernel : numba dispatcher, optional
        As for :func:`marker_path`.
    """
    try:
        return marker_path(kernel).exists()
    except (OSError, AttributeError, TypeError, ValueError):
        return False


def _default(kernel: Any) -> Any:
    if kernel is not None:
        return kernel
    from . import _kernels

    return _kernels.run
