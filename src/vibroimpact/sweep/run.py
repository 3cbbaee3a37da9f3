"""The entry points :func:`sweep` and :func:`sweep2d`: check everything, then run the points.

All arguments are checked before any result is stored or reported (the settings and options
on construction, the model, the swept values, the start state against the model and every
point's model here). The points already in the partial store are read; the others are computed
by a backend (:mod:`vibroimpact.sweep.backends`), stored and put in the dataset as they finish
(:class:`~vibroimpact.sweep.dataset.Assembly`: a pool's parent makes most of the dataset while
its workers compute), and the dataset is completed after the last. The in-process and Dask
backends get every point checked before the first runs; a local pool's workers compute the
first checked points while the parent checks the later ones (a bad one stops them, nothing
written or reported).
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..engine.options import SolverOptions
from ..errors import ParameterError, check_int
from . import backends

if TYPE_CHECKING:
    from ..models import Model
from .dataset import Assembly, write_netcdf
from .general import GeneralPoint, is_general, point_period
from .grazing import GRAZING_MEASURE, GRAZING_SPACINGS
from .point import CHATTER_IMPACTS_PER_PERIOD
from .settings import (
    SweepSettings,
    check_model,
    check_options,
    check_out,
    check_parameter,
    check_settings,
    check_start,
    check_values,
    settings_record,
)
from .store import PartialStore

__all__ = ["sweep", "sweep2d", "Progress"]

#: True (a progress line on stderr), False (silent) or a callable ``progress(done, total)``.
Progress = bool | Callable[[int, int], Any]

_CONSTANTS = {
    "chatter_impacts_per_period": CHATTER_IMPACTS_PER_PERIOD,
    "grazing_spacings": GRAZING_SPACINGS,
    "grazing_measure": GRAZING_MEASURE,
}


# --- progress ---
class _Progress:
    """tqdm on stderr if installed, else a counter line; or the user's callback(done, total)."""

    def __init__(self, progress: Progress, total: int, done: int) -> None:
        self.total, self.done = total, done
        self.callback = progress if callable(progress) else None
        self.show = progress is True
        self.bar = None
        if self.show:
            try:
                from tqdm import tqdm
            except ImportError:
                self._line()
            else:
                self.bar = tqdm(
                    total=total, initial=done, file=sys.stderr, desc="sweep", unit="point"
                )
        if self.callback is not None:
            self.callback(done, total)

    def _line(self) -> None:
        """Rewrite the counter line on stderr."""
        sys.stderr.write(f"\rsweep: {self.done}/{self.total} points")
        sys.stderr.flush()

    def update(self) -> None:
        """Count one more finished point."""
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.show:
            self._line()
        if self.callback is not None:
            self.callback(self.done, self.total)

    def close(self) -> None:
        """End the bar or the counter line."""
        if self.bar is not None:
            self.bar.close()
        elif self.show:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _point_models(
    model: Any,
    axes: list[tuple[str, np.ndarray]],
    x0: tuple[float, ...] | None,
    period: float | str | None = None,
) -> list[Any]:
    """Return the model of every point, in C order of the grid (each value checked up front).

    For a general model each point's definition and ``period`` are checked, and the point is
    returned as a :class:`~.general.GeneralPoint` (the model with its period).
    """
    return list(_iter_point_models(model, axes, x0, period))


def _iter_point_models(
    model: Any,
    axes: list[tuple[str, np.ndarray]],
    x0: tuple[float, ...] | None,
    period: float | str | None = None,
) -> Iterator[Any]:
    """The models of :func:`_point_models`, one by one, each checked as it is yielded."""
    grids = np.meshgrid(*[v for _, v in axes], indexing="ij")
    flat = [g.ravel() for g in grids]
    start = "at rest" if x0 is None else f"x0 = {list(x0)}"
    general = is_general(model)
    # a built-in model decides most points without its LinearSystem (the same verdict)
    admits = getattr(type(model), "_admits", None)
    if general:
        from ..models.expressions import ModelDefinitionError
    for p in range(flat[0].size):
        overrides = {name: flat[a][p].item() for a, (name, _) in enumerate(axes)}
        if general:  # its own start; the definition is checked again at every point
            try:
                pm = model.replace(**overrides)
                pm = GeneralPoint(pm, point_period(pm, period))
            except ModelDefinitionError as exc:
                name, value = next(iter(overrides.items()))
                raise ParameterError(name, value, f"gives an invalid model: {exc}") from None
            except ParameterError as exc:
                name, value = next(iter(overrides.items()))
                raise ParameterError(name, value, f"gives an invalid period: {exc}") from None
            yield pm
            continue
        pm = model.replace(**overrides)
        if admits is not None and admits(pm, x0):  # decided without building the system
            yield pm
            continue
        system = pm.system()
        try:
            system.check_state(np.zeros(system.n_dof) if x0 is None else np.array(x0))
        except ParameterError as exc:
            name, value = next(iter(overrides.items()))
            raise ParameterError(
                name, value, f"the start {start} is not admissible: {exc.valid}"
            ) from exc
        yield pm


def _check_execution(workers: Any, scheduler: Any, progress: Any) -> int | None:
    """``workers`` (>= 1, or None), not together with ``scheduler``; ``progress``."""
    if workers is not None:
        workers = check_int("workers", workers, ge=1)
        if scheduler is not None:
            raise ParameterError("workers", workers, "give workers or scheduler, not both")
    if not (isinstance(progress, bool) or callable(progress)):
        raise ParameterError("progress", progress, "must be True, False or a callable")
    return workers


def _resume_hint(store: PartialStore | None, done: int) -> str:
    if store is None:
        return f"{done} point(s) had finished; give out= (--out FILE.nc) to make a sweep resumable"
    return (
        f"{done} finished point(s) are stored in {store.directory}; run the same sweep again "
        f"(same out= / --out {store.out}) to resume from them"
    )


def _pool_size(workers: int | None, count: int) -> int:
    """The local processes that compute ``count`` points (1: this process)."""
    n_workers = (os.cpu_count() or 1) if workers is None else workers
    return max(1, min(n_workers, count))


def _runner(
    tasks: Iterator[backends.Task],
    count: int,
    n_workers: int,
    client: Any,
    resume: Callable[[], str],
) -> Iterator[dict[str, Any]]:
    """The backend that computes ``tasks`` (``count`` of them) on ``n_workers`` processes.

    A local pool takes the tasks as its workers need them, the points' checks with them
    (:func:`~.backends.run_processes`); the other backends get them all first.
    """
    if n_workers > 1:
        return backends.run_processes(tasks, n_workers, resume, count=count)
    tasks = list(tasks)
    if client is not None:
        return backends.run_dask(tasks, client, resume)
    return backends.run_inprocess(tasks)


def _run(
    model: Any,
    axes_in: list[tuple[str, str, Any, Any]],
    settings: Any,
    options: Any,
    workers: Any,
    scheduler: Any,
    out: Any,
    progress: Any,
) -> Any:
    """Check the arguments, run the missing points, assemble (and write) the dataset.

    Every point is checked (:func:`_iter_point_models`) before any result is stored or
    reported and before the partial store is created; a local pool's workers compute the
    first checked points while the parent checks the others (a point that fails its check
    stops them: the sweep raises its :class:`~vibroimpact.ParameterError`, nothing written).
    """
    settings = check_settings(settings)
    options = check_options(options)
    check_model(model)
    axes = [(check_parameter(model, w, n), check_values(vw, v)) for w, vw, n, v in axes_in]
    if len(axes) == 2 and axes[0][0] == axes[1][0]:
        raise ParameterError("parameter2", axes[1][0], "must differ from parameter")
    check_start(model, settings)
    workers = _check_execution(workers, scheduler, progress)
    out_path = check_out(out)
    grids = [g.ravel().tolist() for g in np.meshgrid(*[v for _, v in axes], indexing="ij")]
    point_values = [list(values) for values in zip(*grids, strict=True)]
    n = len(point_values)
    record = settings_record(model, axes, settings, options, _CONSTANTS)
    store = None if out_path is None else PartialStore(out_path, record, point_values)
    results: list[dict | None] = [None] * n
    # the dataset, made as the results come (a pool's parent: while its workers compute)
    built = Assembly(model, axes, settings, options, n)
    if store is not None:  # read only: the store is created once every point is checked
        for index, res in store.load().items():
            results[index] = res
            built.put(index, res)
    todo = {p for p in range(n) if results[p] is None}
    done = [n - len(todo)]
    started: list[_Progress] = []

    def describe(p: int) -> str:
        named = zip(axes, point_values[p], strict=True)
        return ", ".join(f"{name} = {v!r}" for (name, _), v in named)

    def start() -> None:  # every point is checked: the store and the progress start
        if store is not None:
            store.create()
        started.append(_Progress(progress, n, done[0]))

    def checked(then_start: bool) -> Iterator[backends.Task]:
        for p, pm in enumerate(_iter_point_models(model, axes, settings.x0, settings.period)):
            if p in todo:
                yield (p, pm, settings, options)
        if then_start:
            start()

    n_workers = 0 if scheduler is not None else _pool_size(workers, len(todo))
    pooled = n_workers > 1
    tasks = checked(True) if pooled else iter(list(checked(False)))
    client, own_client = (None, False)
    quiet: Callable[[], contextlib.AbstractContextManager] = contextlib.nullcontext
    if scheduler is not None:
        client, own_client = backends.dask_client(scheduler)
        quiet = backends.quiet_dask_client
    try:
        try:
            with backends.interruptible(), quiet():
                if not pooled:
                    start()
                resume = lambda: _resume_hint(store, done[0])  # noqa: E731
                run = _runner(tasks, len(todo), n_workers, client, resume)
                _collect(run, store, results, built, started, done, describe)
        finally:
            if started:
                started[0].close()
    finally:
        if own_client:
            with quiet():
                client.close()
    try:  # the pool's workers exit meanwhile (collected when gone: backends.reap_workers)
        ds = built.dataset()
        if store is not None:
            write_netcdf(ds, store.out)
            store.remove()
    finally:
        backends.reap_workers()
    return ds


def _collect(
    it: Iterator[dict[str, Any]],
    store: PartialStore | None,
    results: list[dict | None],
    built: Assembly,
    started: list[_Progress],
    done: list[int],
    describe: Callable[[int], str],
) -> None:
    """Put each result of ``it`` in ``results``, the store and the dataset as it arrives.

    ``started`` holds the progress bar once every point is checked (before the first result).
    An exception a point raised gets a note naming the point and its parameter values.
    """
    try:
        with contextlib.closing(it):
            for res in it:
                index = res["index"]
                results[index] = res
                if store is not None:
                    store.put(index, res)
                built.put(index, res)
                done[0] += 1
                started[0].update()
    except Exception as exc:
        index = getattr(exc, "sweep_point", None)
        if isinstance(index, int):
            exc.add_note(f"raised by point {index} of the sweep ({describe(index)})")
        raise


def sweep(
    model: Model,
    parameter: str,
    values: Sequence[float] | np.ndarray,
    *,
    settings: SweepSettings | None = None,
    options: SolverOptions | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    out: str | os.PathLike | None = None,
    progress: Progress = True,
) -> Any:
    """Simulate ``model`` at each value of one parameter and summarise the steady motion.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The base model; each point is ``model.replace(**{parameter: value})``.
    parameter : str
        A name from ``model.parameter_names()`` (e.g. 'omega_ratio', 'q').
    values : array_like, shape (n,)
        Finite real values (integers stay integers, e.g. for ``k``; no booleans).
    settings : SweepSettings, optional
        The window, the repetition test, the loop, the engine and the start state (default
        ``SweepSettings()``: 200 transient periods, 32 impacts kept, from rest).
    options : SolverOptions, optional
        The integrator's options (default :data:`~vibroimpact.sweep.DEFAULT_OPTIONS`,
        rtol = 1e-9, atol = 1e-12).
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``; 1: in this process). They start
        with multiprocessing's default method; where that is 'spawn' or 'forkserver' (macOS,
        Windows, Python >= 3.14) a script must call the sweep under
        ``if __name__ == "__main__":``.
    scheduler : str or distributed.Client, optional
        Run the points on this Dask cluster instead (needs the ``dask`` extra).
    out : path, optional
        Write the result to this ``.nc`` file, with resumable partial results beside it
        (:mod:`vibroimpact.sweep.store`).
    progress : bool or callable
        True: a progress line on stderr; False: silent; a callable: called as
        ``progress(done, total)`` once at the start and after each point (an exception it raises
        stops the sweep; the points finished so far stay in the partial store).

    Returns
    -------
    xarray.Dataset
        Dims ``(parameter, 'impact')`` and ``(parameter, 'dof')``; variables ``v_minus``,
        ``phase``, ``impact_dof``, ``impact_stop`` (per impact, NaN / -1 padded),
        ``n_impacts``, ``n_impacts_per_period``, ``settling_time`` (per DOF), ``period_n``,
        ``classification``, ``status``, ``message``, ``engine``, ``min_v_minus``, ``min_gap``,
        ``amplitude``, ``peak_speed``, ``grazing``; over ``(parameter, 'axis')``:
        ``transition``, ``grazing_transition``, ``grazing_parameter`` (see
        :func:`~vibroimpact.sweep.grazing_transitions`); attrs: provenance (format
        'vibroimpact.sweep', the model class and parameters), the settings and the options.

    Raises
    ------
    ParameterError
        A bad argument (before any point runs), or a partial store of other settings.
    WorkerLostError, SchedulerLostError
        A worker process died or the Dask scheduler went away; the finished points are in the
        partial store and a re-run resumes from them.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> from vibroimpact.sweep import SweepSettings
    >>> ds = vi.sweep(vi.preset("paper-1dof"), "omega_ratio", [0.99, 1.2], workers=1,
    ...               settings=SweepSettings(transient_periods=40, keep=8), progress=False)
    >>> [str(c) for c in ds.classification.values]
    ['period-1', 'period-1']
    """
    axes = [("parameter", "values", parameter, values)]
    return _run(model, axes, settings, options, workers, scheduler, out, progress)


def sweep2d(
    model: Model,
    parameter: str,
    values: Sequence[float] | np.ndarray,
    parameter2: str,
    values2: Sequence[float] | np.ndarray,
    *,
    settings: SweepSettings | None = None,
    options: SolverOptions | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    out: str | os.PathLike | None = None,
    progress: Progress = True,
) -> Any:
    """Run :func:`sweep` over the grid ``values x values2`` of two parameters.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The base model.
    parameter, parameter2 : str
        Two different names from ``model.parameter_names()``.
    values, values2 : array_like
        Their values (as in :func:`sweep`).
    settings, options, workers, scheduler, out, progress
        As in :func:`sweep`.

    Returns
    -------
    xarray.Dataset
        Dims ``(parameter, parameter2, 'impact')``; everything else as in :func:`sweep`.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> from vibroimpact.sweep import SweepSettings
    >>> ds = vi.sweep2d(vi.preset("paper-1dof"), "omega_ratio", [0.99, 1.2], "q", [0.0, -0.01],
    ...                 settings=SweepSettings(transient_periods=40, keep=8), workers=1,
    ...                 progress=False)
    >>> ds.period_n.shape
    (2, 2)
    """
    axes = [
        ("parameter", "values", parameter, values),
        ("parameter2", "values2", parameter2, values2),
    ]
    return _run(model, axes, settings, options, workers, scheduler, out, progress)
