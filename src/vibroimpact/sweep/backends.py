"""Where the points of a sweep run: in this process, in local processes, or on Dask.

Each backend is a generator over tasks ``(index, model, settings, options)`` that yields the
results (dicts from :func:`~vibroimpact.sweep.point.compute_point`) as they finish, in any
order; the caller stores and assembles them by index. Interruptions end with one error:

* a local worker process that dies (SIGKILL, e.g. from the out-of-memory killer) raises
  :class:`WorkerLostError`; a Dask scheduler that goes away (or cancels the sweep's tasks)
  raises :class:`SchedulerLostError`. The points finished before are yielded first (so they are
  in the store), and the message says how to resume;
* SIGTERM (while the signal has its default action) and KeyboardInterrupt terminate the local
  workers before the process ends: no worker outlives the sweep (see :func:`interruptible`).
  Workers ignore SIGINT (Ctrl-C reaches the whole process group; the parent handles it) and on
  Linux are killed when the parent dies, even by SIGKILL.

The local pool runs no thread: each worker process reads chunks of points from a pipe of its
own and writes their results back, and the parent waits on the pipes and on the processes'
sentinels (:func:`run_processes`). After a clean finish each worker leaves once it has sent its
last result, and the sweep returns without waiting for the end of its exit
(:func:`reap_workers`).

A forked pool inherits the kernels its parent has loaded: a parent that has not computed a
point of the model's kind computes the first one itself before it forks, so that the workers
of this and every later pool do not each load the kernels again. The kernels that only later
points reach, which each worker then loads from numba's cache, are named back to the parent,
which loads them before its next pool forks.

Worker processes limit the BLAS and OpenMP thread pools to one thread (threadpoolctl): the
parallelism is over points. Local workers forked by the pool set it on the pools of the
parent's scan, which they inherit, without starting an OpenBLAS thread pool (the parent's own
pools are left alone); spawned ones, and Dask workers in other processes (under a nanny or
not), scan and set it at their first point.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
import pickle
import signal
import threading
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from ..errors import ParameterError, VibroimpactError
from . import point

__all__ = [
    "SweepInterruptedError",
    "WorkerLostError",
    "SchedulerLostError",
    "run_inprocess",
    "run_processes",
    "run_dask",
    "dask_client",
    "interruptible",
    "join_workers",
    "reap_workers",
    "quiet_dask_client",
]

Task = tuple[int, Any, Any, Any]


class SweepInterruptedError(VibroimpactError):
    """A sweep stopped before all its points were computed; it resumes from its ``out`` file."""


class WorkerLostError(SweepInterruptedError):
    """A local worker process of the sweep died (killed by a signal, e.g. out of memory)."""


class SchedulerLostError(SweepInterruptedError):
    """The Dask scheduler of the sweep went away, or the sweep's tasks were cancelled."""


# --- worker processes ---------------------------------------------------------------------
_PINNED_PID: int | None = None
#: Set in the parent while it forks a pool's workers (:func:`_forking_pool`), after a scan of
#: its thread pools (:func:`_controller`): a worker forked then inherits the scan and this flag.
_FORKING_POOL = False


def _pin_threads(origin: int | None = None) -> None:
    """Limit BLAS / OpenMP pools of this worker process to one thread (once per process).

    Only in a worker process: a local pool worker (a child process), or a Dask worker in
    another process than the one that submitted the point (``origin``, its pid), under a nanny
    or not. A Dask worker thread inside the user's own process leaves that process's pools
    alone. A pool worker forked by :func:`_forking_pool` sets the limit on the pools of the
    parent's scan, which it inherited (:func:`_pin_forked`), without a scan of its own and
    without starting the threads of an OpenBLAS pool; otherwise threadpoolctl scans and sets.
    """
    import multiprocessing

    global _PINNED_PID
    if _PINNED_PID == os.getpid():
        return
    if origin is None:
        if multiprocessing.parent_process() is None:
            return
    elif origin == os.getpid():
        return
    if _FORKING_POOL and origin is None and _pin_forked():
        _PINNED_PID = os.getpid()
        return
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    _PINNED_PID = os.getpid()


def _pin_forked() -> bool:
    """Set the pools of the parent's scan to one thread in this forked worker; True if done.

    A fork ends an OpenBLAS (pthreads) pool in the parent (OpenBLAS's fork handler), and the
    child starts without it; ``openblas_set_num_threads`` would start it again in the child
    (its threads then spin ~0.1 s, 10-20 ms of CPU each, beside the points). So for such a
    library the count the call sets (``blas_cpu_number``) is set directly, as the call sets it,
    and the pool stays unstarted: with one thread OpenBLAS never starts it. Other libraries get
    their own call. False (the caller asks threadpoolctl) where a library does not then report
    one thread.
    """
    if not _CONTROLLER:
        return False
    libs = _CONTROLLER[0][1].lib_controllers
    try:
        for lib in libs:
            if not _openblas_unstarted_to_one(lib):
                lib.set_num_threads(1)
        return all(lib.get_num_threads() == 1 for lib in libs)
    except Exception:  # a library threadpoolctl knows and this shortcut does not
        return False


def _openblas_unstarted_to_one(lib: Any) -> bool:
    """Set an OpenBLAS whose thread pool is not running to one thread; False if not one."""
    import ctypes

    if lib.internal_api != "openblas" or getattr(lib, "threading_layer", "") != "pthreads":
        return False
    try:
        avail = ctypes.c_int.in_dll(lib.dynlib, "blas_server_avail")
        count = ctypes.c_int.in_dll(lib.dynlib, "blas_cpu_number")
    except (AttributeError, ValueError, OSError):
        return False
    if avail.value != 0:  # a running pool: openblas_set_num_threads is the way
        return False
    count.value = 1
    return True


@contextlib.contextmanager
def _forking_pool(ctx: Any) -> Iterator[None]:
    """While the body forks workers, they inherit a scan of this process's thread pools.

    The parent's own pools are left as they are: setting a limit here and restoring it after
    the forks would start the parent's OpenBLAS pools again at once (a fork ends them), and
    their threads would spin beside the workers. Each worker sets its pools to one thread
    (:func:`_pin_forked`). With the 'spawn' or 'forkserver' start methods nothing is inherited:
    each worker scans and pins itself.
    """
    global _FORKING_POOL
    if ctx.get_start_method() != "fork" or _controller() is None:
        yield
        return
    _FORKING_POOL = True
    try:
        yield
    finally:
        _FORKING_POOL = False


#: (len(sys.modules), ThreadpoolController) of this process's last scan (:func:`_controller`).
_CONTROLLER: list[tuple[int, Any]] = []


def _controller() -> Any:
    """The threadpoolctl controller of this process's thread pools (None without it).

    Its scan of the loaded libraries (~5-15 ms here) is made again only when modules were
    imported since the last one (a new BLAS or OpenMP library comes with an extension module).
    """
    import sys

    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:
        return None
    if not _CONTROLLER or _CONTROLLER[0][0] != len(sys.modules):
        _CONTROLLER[:] = [(len(sys.modules), ThreadpoolController())]
    return _CONTROLLER[0][1]


def _init_worker() -> None:
    """Initialise a local pool worker: one BLAS thread, SIGINT ignored, die with the parent.

    Its malloc keeps freed memory (:func:`_keep_freed_memory`).

    SIGTERM gets its default action back (a worker forked during :func:`interruptible`
    inherits the parent's handler): terminated, the worker ends at once.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _die_with_parent()
    _pin_threads()
    _keep_freed_memory()


#: glibc's ``mallopt`` parameters (malloc.h) and the values a pool worker sets
#: (:func:`_keep_freed_memory`): allocations up to 32 MiB (glibc's largest mmap threshold)
#: from the heap, and up to 128 MiB of free memory kept at its top.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
_WORKER_MALLOPT = ((_M_MMAP_THRESHOLD, 32 << 20), (_M_TRIM_THRESHOLD, 128 << 20))


def _keep_freed_memory() -> None:
    """In a pool worker (glibc only): keep freed memory for the next point's arrays.

    By default glibc serves an allocation above its (adaptive) mmap threshold with a fresh
    mapping and returns it to the kernel when it is freed, and trims the heap's free top; the
    next point's arrays then fault their pages in again (~6,000 minor faults, ~12 ms of system
    time per 200 points of the paper's 1-DOF sweep here). A worker exists for one sweep and
    its points reuse the same sizes, so it keeps the memory instead. The user's process is left
    alone. The arithmetic is not touched: the same results to the bit.
    """
    import sys

    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError, AttributeError):
        import ctypes

        libc = ctypes.CDLL(None)
        if not hasattr(libc, "gnu_get_libc_version"):  # mallopt's meaning is glibc's
            return
        for param, value in _WORKER_MALLOPT:
            libc.mallopt(param, value)


def _die_with_parent() -> None:
    """On Linux, ask the kernel to SIGKILL this process when its parent dies."""
    import sys

    if not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(OSError, AttributeError):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        pr_set_pdeathsig = 1
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
        if os.getppid() == 1:  # the parent died before the call
            os._exit(1)


def remote_point(
    index: int, model: Any, settings: Any, options: Any, origin: int | None = None
) -> dict[str, Any]:
    """:func:`~vibroimpact.sweep.point.compute_point` in a worker, BLAS pinned to one thread.

    Parameters
    ----------
    index : int
        The point's index.
    model : OneDOF or TwoDOF
        The point's model.
    settings : SweepSettings
        The sweep's settings.
    options : SolverOptions
        The integrator's options.
    origin : int, optional
        The pid of the process that submitted the point (a Dask sweep's): a worker in another
        process pins its pools, one in that process leaves them alone.

    Returns
    -------
    dict
        The point's result.
    """
    _pin_threads(origin)
    return point.compute_point(index, model, settings, options)


#: The most points a local worker gets in one chunk (:class:`_Chunks`).
MAX_CHUNK = 32
#: The most points of a chunk sent before the pool knows how long a point takes.
FIRST_CHUNK = 8
#: Once it knows, the longest a chunk may take (CPU seconds of its worker, which the load of
#: the machine does not stretch): a slow point's chunk stays short, so that the progress and
#: the partial store follow the sweep.
CHUNK_SECONDS = 0.25


def chunk_size(remaining: int, workers: int, per_point: float | None = None) -> int:
    """The points of the next chunk: a third of what remains per worker, at least 1.

    At most :data:`FIRST_CHUNK` while ``per_point`` (seconds, the mean of the chunks finished)
    is unknown, then at most :data:`MAX_CHUNK` and :data:`CHUNK_SECONDS` of points. Each chunk
    costs the parent a wake-up, a message each way and its bookkeeping (~0.3-0.6 ms of CPU
    here, on the cores the workers use); the chunks shrink to single points towards the end, so
    that no worker is left with a long chunk while the others are idle.

    Parameters
    ----------
    remaining : int
        The points not yet sent.
    workers : int
        The pool's processes.
    per_point : float, optional
        The seconds a point takes, as measured so far.

    Returns
    -------
    int
        The chunk's size (``remaining`` at most, 1 at least).
    """
    cap = FIRST_CHUNK
    if per_point is not None:
        cap = min(MAX_CHUNK, max(1, int(CHUNK_SECONDS / max(per_point, 1e-9))))
    return max(1, min(cap, remaining, -(-remaining // (3 * workers))))


class _Chunks:
    """The tasks in chunks of :func:`chunk_size`, in order, sized by the time points take.

    ``observe`` gives it each finished chunk's points and seconds (its worker's CPU time).
    """

    def __init__(self, tasks: list, workers: int) -> None:
        self.tasks, self.workers = tasks, workers
        self.sent = 0
        self.points = 0
        self.seconds = 0.0

    def __iter__(self) -> _Chunks:
        return self

    def __next__(self) -> list:
        left = len(self.tasks) - self.sent
        if left <= 0:
            raise StopIteration
        per_point = self.seconds / self.points if self.points else None
        n = chunk_size(left, self.workers, per_point)
        self.sent += n
        return self.tasks[self.sent - n : self.sent]

    def observe(self, points: int, seconds: float) -> None:
        """Count a finished chunk of ``points`` points that took ``seconds``."""
        self.points += points
        self.seconds += seconds


# --- interruption ---------------------------------------------------------------------------
class _Terminated(BaseException):
    """SIGTERM arrived during the sweep (re-delivered once the workers are gone)."""


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Turn SIGTERM into an exception while the sweep runs, so its workers are shut down.

    Only in the main thread and only while SIGTERM has its default action (a handler installed
    by the caller, e.g. a CLI, is left alone: its exception unwinds the sweep the same way).
    After the clean-up the default action is restored and SIGTERM delivered again, so the
    process ends as it would have (killed by SIGTERM).
    """
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGTERM) is not signal.SIG_DFL
    ):
        yield
        return

    def handler(signum: int, frame: Any) -> None:
        raise _Terminated

    signal.signal(signal.SIGTERM, handler)
    try:
        yield
    except _Terminated:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        os.kill(os.getpid(), signal.SIGTERM)
        raise  # only if SIGTERM is blocked
    finally:
        if signal.getsignal(signal.SIGTERM) is handler:
            signal.signal(signal.SIGTERM, signal.SIG_DFL)


# --- backends -------------------------------------------------------------------------------
#: The built-in model types whose points this process has computed: the compiled kernels they
#: run (the engine's, the summaries') are loaded here, and a pool forked from here inherits them.
_LOADED: set[type] = set()


def _builtin(model: Any) -> type | None:
    """The type of ``model`` if it is a built-in model (its points share compiled kernels)."""
    from ..models import OneDOF, TwoDOF

    return type(model) if type(model) in (OneDOF, TwoDOF) else None


def _compute_here(task: Task) -> dict[str, Any]:
    """Compute ``task`` in this process and remember that its kernels are loaded here."""
    out = point.compute_point(*task)
    kind = _builtin(task[1])
    if kind is not None:
        _LOADED.add(kind)
    return out


def _first_here(tasks: list[Task], ctx: Any) -> bool:
    """Whether the parent computes the first task itself before it forks the pool.

    With the 'fork' start method the workers inherit what the parent has loaded. A parent that
    has not computed a point of a built-in model of this type loads its kernels once, for
    every pool it forks, instead of each worker of each sweep loading them from numba's cache
    (~0.7 s of CPU per worker, as long as a hundred points). A general model's point compiles
    (or loads) the model's own code: always computed here first. A task without a model (a
    test's stand-in) is not.
    """
    from .general import GeneralPoint

    if not tasks or ctx.get_start_method() != "fork":
        return False
    model = tasks[0][1]
    if isinstance(model, GeneralPoint):
        return True
    kind = _builtin(model)
    return kind is not None and kind not in _LOADED


def run_inprocess(tasks: Iterable[Task]) -> Iterator[dict[str, Any]]:
    """Compute the points one by one in this process.

    Parameters
    ----------
    tasks : iterable of (index, model, settings, options)
        The points to compute.

    Yields
    ------
    dict
        Each point's result, in task order.
    """
    for task in tasks:
        try:
            out = _compute_here(task)
        except Exception as exc:
            exc.sweep_point = task[0]  # type: ignore[attr-defined]
            raise
        yield out


def _take(it: Iterator, n: int) -> list:
    out = []
    for _ in range(n):
        try:
            out.append(next(it))
        except StopIteration:
            break
    return out


#: Chunks a local worker holds at once (:func:`run_processes`): the one it computes and the
#: next, already in its pipe, so that it never waits for the parent between chunks.
AHEAD = 2


class _RemoteTraceback(Exception):
    """The traceback of an exception raised in a worker process (its text)."""

    def __str__(self) -> str:
        return self.args[0]


#: Compiled kernels (``(module, name)`` of a numba dispatcher -> signatures) that the workers of
#: this process's pools loaded and this process has not: loaded here before the next pool forks
#: (:func:`_load_kernels`), so that its workers inherit them instead of each loading them again.
_WANTED: dict[tuple[str, str], set] = {}


class _KernelLoads:
    """The package's numba dispatchers and the signatures each had when the pool forked.

    A forked worker inherits the parent's compiled kernels; a point that reaches a kernel (or
    a signature) the parent never ran loads it from numba's cache, ~5-20 ms each (the
    summaries' gap kernels: ~45 ms a worker for the paper's 1-DOF sweep), in every worker of
    every sweep. The parent keeps one of these (:func:`_kernel_snapshot`, brought up to date
    before each pool forks: a scan of the modules only when modules were imported since, ~3 ms);
    a worker inherits it, and :meth:`new` names what the worker loaded since.
    """

    def __init__(self) -> None:
        self.modules = -1
        self.seen: dict[tuple[str, str], set] = {}
        self.dispatchers: dict[tuple[str, str], Any] = {}
        self.count = 0
        self.settle()

    def _scan(self, loaded_here: bool) -> None:
        """Add the dispatchers of the package's modules imported since the last scan.

        Their current signatures count as seen when ``loaded_here`` (the parent's state),
        as new otherwise (a module a worker imported after the fork).
        """
        import sys
        import types

        if len(sys.modules) == self.modules:
            return
        self.modules = len(sys.modules)
        try:
            from numba.core.dispatcher import Dispatcher
        except ImportError:
            return
        for name, module in list(sys.modules.items()):
            if not (name.startswith("vibroimpact.") and isinstance(module, types.ModuleType)):
                continue
            for attr, obj in list(vars(module).items()):
                key = (name, attr)
                if key in self.dispatchers or not isinstance(obj, Dispatcher):
                    continue
                if getattr(obj.py_func, "__module__", None) != name:  # imported: its own key
                    continue
                self.dispatchers[key] = obj
                self.seen[key] = set(obj.signatures) if loaded_here else set()

    def _loaded(self) -> int:
        return sum(len(d.overloads) for d in self.dispatchers.values())

    def settle(self) -> None:
        """Count everything loaded in this process now as seen (in the parent, at a fork)."""
        self._scan(loaded_here=True)
        count = self._loaded()
        if count != self.count:
            self.seen = {key: set(d.signatures) for key, d in self.dispatchers.items()}
            self.count = count

    def new(self) -> dict[tuple[str, str], list]:
        """The signatures loaded since the last call (or the fork), by dispatcher."""
        self._scan(loaded_here=False)
        count = self._loaded()
        if count == self.count:
            return {}
        self.count = count
        out = {}
        for key, disp in self.dispatchers.items():
            sigs = set(disp.signatures) - self.seen[key]
            if sigs:
                self.seen[key] |= sigs
                out[key] = list(sigs)
        return out


#: The parent's :class:`_KernelLoads` (one, kept across pools), inherited by forked workers.
_KERNELS: list[_KernelLoads] = []


def _kernel_snapshot() -> None:
    """Bring this process's :class:`_KernelLoads` up to date, just before a pool forks."""
    if _KERNELS:
        _KERNELS[0].settle()
    else:
        _KERNELS.append(_KernelLoads())


def _want(loaded: dict[tuple[str, str], list]) -> None:
    """Note the kernels a worker reports it loaded (:func:`_load_kernels` loads them here)."""
    for key, sigs in loaded.items():
        _WANTED.setdefault(key, set()).update(sigs)


def _load_kernels() -> None:
    """Load here the kernels the workers of earlier pools loaded, before the next pool forks.

    numba's ``compile`` of a signature it has cached loads it from the cache. A kernel that
    fails to load is left to the workers (they load or compile it as before): this only saves
    them the time.
    """
    import sys

    while _WANTED:
        (module, attr), sigs = _WANTED.popitem()
        disp = getattr(sys.modules.get(module), attr, None)
        if disp is None:
            continue
        for sig in sigs - set(getattr(disp, "signatures", ())):
            with contextlib.suppress(Exception):
                disp.compile(sig)


def _send(conn: Any, obj: Any) -> None:
    """Send ``obj`` through a pool's pipe, pickled by :mod:`pickle` itself.

    Not ``conn.send``: multiprocessing's pickler copies the whole ``copyreg`` dispatch table
    (~500 entries here) for every message, and that copy writes the reference counts of
    every reducer in it: after a fork, ~340 copy-on-write faults (~1 ms) in the parent and in
    each worker, every sweep. Its extra reducers are for connections and sockets, which no
    task or result holds (bound methods and partials pickle by themselves).
    """
    conn.send_bytes(pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL))


def _recv(conn: Any) -> Any:
    """Read an object :func:`_send` sent (EOFError: the other end is closed)."""
    return pickle.loads(conn.recv_bytes())


def _worker_main(conn: Any) -> None:
    """A local worker: compute the chunks of tasks read from ``conn``, send back their results.

    ``None`` ends the worker after the chunks before it. A point that raises ends the worker
    after it has sent ``("error", index, exception or None, traceback text)``; a chunk done
    sends ``("ok", results, seconds, loaded)``: the CPU seconds its points took (the chunks'
    sizing) and the compiled kernels they loaded that the parent had not (:class:`_KernelLoads`).
    """
    import time
    import traceback

    _init_worker()
    # the parent's snapshot, taken just before the fork; a spawned worker has none: it reports
    # nothing (its parent would not pass on what it loads)
    loads = _KERNELS[0] if _KERNELS else None
    while True:
        try:
            chunk = _recv(conn)
        except EOFError:  # the parent is gone or closed the pipe
            return
        if chunk is None:
            return
        began = time.process_time()
        out = []
        for task in chunk:
            try:
                out.append(point.compute_point(*task))  # pinned once, by _init_worker
            except Exception as exc:
                text = traceback.format_exc()
                try:
                    pickle.dumps(exc)
                except Exception:
                    exc = None
                _send(conn, ("error", task[0], exc, text))
                return
        loaded = loads.new() if loads is not None else {}
        _send(conn, ("ok", out, time.process_time() - began, loaded))


class _Worker:
    """The parent's end of a local worker: its process, its pipe, the chunks it holds."""

    def __init__(self, ctx: Any) -> None:
        self.conn, child = ctx.Pipe(duplex=True)
        self.proc = ctx.Process(target=_worker_main, args=(child,), name="vibroimpact-sweep")
        self.proc.start()
        child.close()
        self.held = 0  # chunks sent and not answered
        self.stopped = False

    def send(self, chunk: list | None) -> None:
        """Send a chunk (or the end) to the worker."""
        _send(self.conn, chunk)
        if chunk is None:
            self.stopped = True
        else:
            self.held += 1


class _Source:
    """The tasks of a pooled sweep, taken from their iterator as the chunks need them.

    The iterator may check each point as it yields it (:func:`vibroimpact.sweep.run`): the
    workers compute the first chunks while the parent checks the later points.
    """

    def __init__(self, tasks: Iterable[Task], count: int) -> None:
        self.it = iter(tasks)
        self.count = count
        self.got: list[Task] = []

    def upto(self, n: int) -> list[Task]:
        """The first ``n`` tasks (taken from the iterator as far as needed)."""
        while len(self.got) < n:
            self.got.append(next(self.it))
        return self.got

    def finish(self) -> None:
        """Take every task, and run the iterator to its end (the checks after its last task)."""
        self.upto(self.count)
        for _ in self.it:
            raise ValueError(f"more tasks than the {self.count} announced")


def _feed(worker: _Worker, pending: _Chunks, source: _Source, ahead: int = AHEAD) -> None:
    """Top up ``worker`` to ``ahead`` chunks; once no chunk is left, tell it to end.

    ``pending`` yields chunks of positions in the task list (:class:`_Chunks`).
    """
    while not worker.stopped and worker.held < ahead:
        chunk = _take(pending, 1)
        if not chunk:
            worker.send(None)
            return
        got = source.upto(chunk[0][-1] + 1)
        worker.send([got[p] for p in chunk[0]])


def _results(
    worker: _Worker, pending: _Chunks | None = None
) -> tuple[list[dict[str, Any]], BaseException | None]:
    """The results waiting in ``worker``'s pipe (read without blocking), and a point's error.

    Reads until the pipe is empty (or closed: the worker is gone); each chunk's answer counts
    one chunk less held, and its points and seconds go to ``pending`` (the later chunks'
    sizes). A chunk that ended in a point's error gives the exception to raise.
    """
    out: list[dict[str, Any]] = []
    error = None
    with contextlib.suppress(EOFError, OSError):
        while worker.held and worker.conn.poll():
            msg = _recv(worker.conn)
            worker.held -= 1
            if msg[0] == "error":
                error = _point_error(msg)
                break
            out += msg[1]
            if msg[3]:
                _want(msg[3])
            if pending is not None:
                pending.observe(len(msg[1]), msg[2])
    return out, error


def _point_error(msg: tuple) -> BaseException:
    """The exception a worker reported for one point, with the worker's traceback."""
    _, index, exc, text = msg
    if exc is None:
        exc = VibroimpactError(f"point {index} of the sweep raised in a worker process:\n{text}")
    exc.__cause__ = _RemoteTraceback(f'\n"""\n{text}"""')
    exc.sweep_point = index  # type: ignore[attr-defined]
    return exc


def run_processes(
    tasks: Iterable[Task], workers: int, resume: Callable[[], str], count: int | None = None
) -> Iterator[dict[str, Any]]:
    """Compute the points in ``workers`` local processes (multiprocessing's default method).

    Each worker reads chunks of tasks (:class:`_Chunks`) from its own pipe and writes their
    results back; the parent waits on the pipes and the processes' sentinels (no threads), and
    keeps :data:`AHEAD` chunks in each worker's pipe, so that a worker does not wait for the
    parent between chunks. The workers start before the parent has taken every task: with
    ``count`` given, ``tasks`` is iterated as the chunks need it, to its end before any result
    is yielded (the caller's checks of the later points run while the workers compute).

    Parameters
    ----------
    tasks : iterable of (index, model, settings, options)
        The points to compute.
    workers : int
        Number of worker processes.
    resume : callable
        Returns how to resume the sweep, appended to the message of a :class:`WorkerLostError`.
    count : int, optional
        The number of tasks ``tasks`` yields (default: ``tasks`` is read into a list first).

    Yields
    ------
    dict
        Each point's result, as its chunk finishes; first the first task's, when this process
        computes it before it forks the workers (:func:`_first_here`).

    Raises
    ------
    WorkerLostError
        A worker process died; the points finished before it were yielded.
    """
    import multiprocessing

    # the default start method (or the one set by multiprocessing.set_start_method): 'fork' on
    # Linux before Python 3.14, so unguarded scripts work; 'spawn' and 'forkserver' need the
    # caller's script to run the sweep under `if __name__ == "__main__":`
    ctx = multiprocessing.get_context()
    join_workers()  # an earlier pool's workers that were still exiting when it returned
    if count is None:
        tasks = list(tasks)
        count = len(tasks)
    source = _Source(tasks, count)
    pool: list[_Worker] = []
    clean = False
    try:
        here = source.upto(1)[:1] if count and _first_here(source.upto(1), ctx) else []
        pending = _Chunks(list(range(len(here), count)), workers)
        forked = ctx.get_start_method() == "fork"
        if forked:
            _load_kernels()  # what earlier pools' workers loaded: inherited from here on
        with _forking_pool(ctx):
            first = [_compute_here(task) for task in here]
            if forked:
                _kernel_snapshot()  # what the workers inherit, to tell what they load
            for _ in range(workers):  # each computes while the next is forked
                pool.append(_Worker(ctx))
                _feed(pool[-1], pending, source, ahead=1)
        for worker in pool:  # the second chunk of each once all compute
            _feed(worker, pending, source)
        source.finish()
        yield from first
        yield from _gather(pool, pending, source, resume)
        clean = True
    finally:
        if clean:
            _EXITING.append([w.proc for w in pool])
        else:
            _stop(pool)


def _gather(
    pool: list[_Worker], pending: _Chunks, source: _Source, resume: Callable[[], str]
) -> Iterator[dict[str, Any]]:
    """The results of the pool's workers as they come, each worker fed as it answers."""
    from multiprocessing.connection import wait

    while True:
        busy = {w.conn: w for w in pool if w.held}
        if not busy:
            return
        sentinels = {w.proc.sentinel: w for w in busy.values()}
        for ready in wait([*busy, *sentinels]):
            worker = busy.get(ready) or sentinels[ready]
            results, error = _results(worker, pending)
            if error is not None:
                yield from results
                raise error
            try:
                if worker.held and not worker.proc.is_alive():
                    raise BrokenPipeError
                _feed(worker, pending, source)
            except OSError:  # the worker is gone: keep what the others finished
                yield from results
                for other in pool:
                    yield from _results(other)[0]
                raise WorkerLostError(
                    "a worker process of the sweep died abruptly (killed by a signal, "
                    f"e.g. SIGKILL from the out-of-memory killer); {resume()}"
                ) from None
            yield from results


def _stop(pool: list[_Worker]) -> None:
    """Terminate the workers at once (SIGTERM, then SIGKILL after 5 s) and join them."""
    for worker in pool:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            worker.proc.terminate()
    for worker in pool:
        with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
            worker.proc.join(5.0)
            if worker.proc.is_alive():
                worker.proc.kill()
                worker.proc.join()
        with contextlib.suppress(OSError):
            worker.conn.close()


#: The worker processes of pools that finished cleanly and may still be exiting (after their
#: last result); :func:`reap_workers` collects those gone, :func:`join_workers` waits for all.
_EXITING: list[list[Any]] = []


def join_workers() -> None:
    """Wait until the worker processes of the pools that finished cleanly have exited.

    A pool's start calls it for the pools before (their workers are long gone by then).
    """
    while _EXITING:
        for proc in _EXITING.pop():
            with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
                proc.join()


def reap_workers() -> None:
    """Collect the exit of every worker of a finished pool that is gone; leave the others.

    A worker leaves after its last result, and its exit is the kernel's teardown of its copy
    of the parent's memory (5-8 ms of the worker's CPU here: as long as what the parent does
    after the last result, the dataset's completion). The sweep calls this before it returns
    instead of waiting for that teardown: a worker still exiting is collected by the next
    pool's start (:func:`join_workers`), by :func:`multiprocessing.active_children`, or at the
    interpreter's exit (multiprocessing joins its children). It has sent everything it
    computed and holds no resource of the sweep.
    """
    left = []
    for procs in _EXITING:
        for proc in procs:
            with contextlib.suppress(OSError, ValueError, AttributeError, AssertionError):
                if proc.is_alive():  # is_alive collects a process that has exited
                    left.append(proc)
    _EXITING[:] = [left] if left else []


def dask_client(scheduler: Any) -> tuple[Any, bool]:
    """Return the Client for ``scheduler`` and whether this sweep owns it (and must close it).

    Parameters
    ----------
    scheduler : str or distributed.Client
        A scheduler address or a client.

    Returns
    -------
    (distributed.Client, bool)
        The client, and True when it was opened here.
    """
    try:
        import distributed
    except ImportError as exc:
        raise ParameterError(
            "scheduler",
            scheduler,
            "needs the optional 'distributed' package: pip install 'vibroimpact[dask]'",
        ) from exc
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    if not isinstance(scheduler, str):
        raise ParameterError(
            "scheduler", scheduler, "must be a scheduler address or a distributed.Client"
        )
    try:
        return distributed.Client(scheduler, set_as_default=False), True
    except (OSError, ValueError) as exc:
        raise ParameterError(
            "scheduler", scheduler, f"cannot connect to the Dask scheduler: {exc}"
        ) from exc


class _LostSchedulerNoise(logging.Filter):
    """Drop the tracebacks of a lost scheduler's connections (cancelled or closed)."""

    def __init__(self, kinds: tuple[type[BaseException], ...]) -> None:
        super().__init__()
        self.kinds = kinds

    def filter(self, record: logging.LogRecord) -> bool:
        """Keep ``record`` unless it carries a cancelled or closed connection's exception."""
        exc = record.exc_info[1] if record.exc_info else None
        return not isinstance(exc, self.kinds)


@contextlib.contextmanager
def quiet_dask_client() -> Iterator[None]:
    """While the body runs, Dask's logs carry no tracebacks of a lost scheduler's connections.

    A client that loses its scheduler logs, with tracebacks, the closed connections of the
    results it was fetching and the cancelled coroutines of its own shutdown; the sweep reports
    the loss as one error (:class:`SchedulerLostError`) instead.
    """
    from distributed.comm.core import CommClosedError

    noise = _LostSchedulerNoise((asyncio.CancelledError, CommClosedError))
    loggers = [logging.getLogger(name) for name in ("distributed.client", "tornado.application")]
    for logger in loggers:
        logger.addFilter(noise)
    try:
        yield
    finally:
        for logger in loggers:
            logger.removeFilter(noise)


def _lost(future: Any, result: Any, resume: Callable[[], str]) -> SweepInterruptedError | None:
    """The error for a future that did not finish with a result (None if it did)."""
    import distributed

    if future.status == "finished" and not isinstance(result, BaseException):
        return None
    if isinstance(result, distributed.KilledWorker):
        return WorkerLostError(
            f"Dask workers running a point of the sweep died repeatedly ({result}); {resume()}"
        )
    if future.status == "cancelled" or isinstance(result, distributed.client.CancelledError):
        said = str(result).strip().splitlines()[0] if str(result).strip() else ""
        return SchedulerLostError(
            "the Dask scheduler of the sweep was lost, or it cancelled the sweep's tasks "
            f"({type(result).__name__}: {said}); {resume()}"
        )
    return None


def run_dask(tasks: list[Task], client: Any, resume: Callable[[], str]) -> Iterator[dict[str, Any]]:
    """Compute the points on the Dask cluster of ``client``.

    Parameters
    ----------
    tasks : list of (index, model, settings, options)
        The points to compute.
    client : distributed.Client
        The cluster's client.
    resume : callable
        Returns how to resume the sweep, appended to the message of a lost scheduler or worker.

    Yields
    ------
    dict
        Each point's result, as it finishes.

    Raises
    ------
    SchedulerLostError
        The scheduler went away or cancelled the tasks.
    WorkerLostError
        Dask gave up on a point whose workers kept dying.
    """
    import distributed

    if not tasks:
        return
    n_threads = sum(client.nthreads().values()) or 1
    origin = os.getpid()  # a worker in another process pins its BLAS pools
    # on each worker's event-loop thread first: threadpoolctl lets only the first thread of a
    # process that sets OpenBLAS's pool set it, and that is seldom a task thread; a worker that
    # joins later pins itself at its first point
    with contextlib.suppress(Exception):
        client.run(_pin_threads, origin)
    pending = iter(tasks)
    futures = [
        client.submit(remote_point, *task, origin, pure=False)
        for task in _take(pending, max(64, 4 * n_threads))
    ]
    seq = distributed.as_completed(futures, loop=client.loop, with_results=True)
    intact = True
    try:
        for fut, result in seq:
            if _lost(fut, result, resume) is not None:
                intact = False
                # the results already received are kept (stored); the rest are lost
                with contextlib.suppress(Exception):
                    for other, res in seq.next_batch(block=False):
                        if _lost(other, res, resume) is None and not isinstance(res, Exception):
                            yield res
                raise _lost(fut, result, resume)  # counts the points kept
            if isinstance(result, BaseException):
                raise result  # a point raised: the error of the computation itself
            for task in _take(pending, 1):
                nxt = client.submit(remote_point, *task, origin, pure=False)
                futures.append(nxt)
                seq.add(nxt)
            yield result
    finally:
        seq.clear()
        if intact:
            with contextlib.suppress(Exception):
                client.cancel(futures)
