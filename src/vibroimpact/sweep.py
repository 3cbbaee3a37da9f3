"""Parameter sweeps and bifurcation data: one simulation per parameter point, locally or on Dask.

Each point of a sweep is an independent task: the model with one (or two) parameters changed by
``model.replace``, simulated from rest for ``transient_periods + periods_kept`` periods of the
excitation (``system.period`` of that point: the period changes when omega does), then summarised
from its *kept window*, the last ``periods_kept`` periods:

* the last ``keep`` impacts of the window: ``v_minus``, the impact phase ``omega t mod 2 pi``,
  which DOF and which stop (NaN / -1 padded at the end when the window holds fewer);
* ``n_impacts`` in the window and ``n_impacts_per_period`` = n_impacts / periods_kept;
* the settling time per DOF by the paper's definition (:func:`vibroimpact.settling_time`, with
  the model's ``mu``; NaN where the run has not settled);
* ``period_n``: the smallest n such that the window's impact sequence repeats after n excitation
  periods (same stop, phase within ``tol`` rad, v_minus within ``tol`` times the largest
  v_minus of the window); 0 when there is no impact in the window, -1 when no repetition with
  n <= periods_kept // 2 is found or the run failed;
* ``classification``, checked in this order: ``'failed'`` (the run raised or ended early without
  a chatter diagnosis), ``'no impact'``, ``'chatter'`` (the engine reports chatter, contact or
  sticking in the window or in its stop message, or at least
  :data:`CHATTER_IMPACTS_PER_PERIOD` impacts per period), ``'period-n'``, ``'irregular'``.

A point depends only on the model, its parameter values and the fixed settings, so results are
the same whether the points run in-process (``workers=1``), in local processes
(:class:`concurrent.futures.ProcessPoolExecutor`) or on a Dask distributed cluster
(``scheduler=``), and in whatever order they finish: they are assembled by index.

Files
-----
``out=FILE.nc`` writes the final :class:`xarray.Dataset` as NetCDF (h5netcdf engine, floats
unrounded, NaN stored as NaN), atomically. While the sweep runs, finished points go to a sidecar
directory ``FILE.nc.partial/``: ``manifest.json`` (the settings that define the sweep: model
class and parameters, swept names and values, transient/kept periods, keep, tolerances, loop,
engine, tol, package version) and one ``p<index>.json`` per point (its parameter values and
results; floats as exact JSON reprs, so a resumed point is bit-identical to a computed one),
each written atomically. A re-run with the same settings loads those points and computes only the
others; one with different settings raises :class:`~vibroimpact.ParameterError` instead of mixing
results. The sidecar is removed once the final file is written.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import re
import shutil
import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ParameterError, VibroimpactError, check_int, check_real

__all__ = ["sweep", "sweep2d", "classify_impacts", "CLASSIFICATIONS", "CHATTER_IMPACTS_PER_PERIOD"]

#: The values the ``classification`` variable takes ('period-n' stands for 'period-1', ...).
CLASSIFICATIONS: tuple[str, ...] = ("no impact", "period-n", "chatter", "irregular", "failed")

#: A window with at least this many impacts per excitation period is classified 'chatter'.
CHATTER_IMPACTS_PER_PERIOD: int = 20

FORMAT_NAME = "vibroimpact-sweep"
FORMAT_VERSION = 1
_PARTIAL_FORMAT = "vibroimpact-sweep-partial"
_CHATTER_EVENTS = ("chatter", "contact", "stick")
_RESERVED = ("impact", "dof")
_POINT_FILE = re.compile(r"p(\d+)\.json\Z")

Progress = bool | Callable[[int, int], Any]


# --- one point ----------------------------------------------------------------------------
@dataclass(frozen=True)
class _Settings:
    """The fixed settings of a sweep: everything a point's result depends on besides its model."""

    transient_periods: int
    periods_kept: int
    keep: int
    rtol: float
    atol: float
    loop: str
    engine: str
    tol: float


def classify_impacts(
    t: np.ndarray,
    v_minus: np.ndarray,
    stop: np.ndarray,
    period: float,
    n_max: int,
    tol: float,
) -> int:
    """The smallest n <= n_max such that an impact sequence repeats after n periods, or -1.

    The sequence ``(t, v_minus, stop)`` (time order) repeats after n periods when some m >= 1
    impacts make up n periods: impact i + m comes ``n * period`` after impact i (to ``tol``
    in phase, i.e. ``2 pi / period * dt``), at the same stop, with v_minus within
    ``tol * max|v_minus|``, for every i, and the sequence holds at least two copies (2 m impacts).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(8.0)  # one impact per period of 1.0
    >>> classify_impacts(t, np.ones(8), np.zeros(8, int), 1.0, 4, 1e-6)
    1
    >>> classify_impacts(t, np.tile([1.0, 2.0], 4), np.zeros(8, int), 1.0, 4, 1e-6)
    2
    """
    t = np.asarray(t, dtype=float)
    v = np.asarray(v_minus, dtype=float)
    stop = np.asarray(stop)
    n_imp = t.size
    if n_imp < 2:
        return -1
    omega = 2.0 * math.pi / period
    v_tol = tol * max(float(np.max(np.abs(v))), np.finfo(float).tiny)
    for n in range(1, n_max + 1):
        target = t[-1] - n * period
        j = int(np.searchsorted(t, target))
        cands = [c for c in (j - 1, j) if 0 <= c < n_imp - 1]
        if not cands:
            continue
        j = min(cands, key=lambda c: abs(t[c] - target))
        if omega * abs(t[j] - target) > tol:
            continue
        m = n_imp - 1 - j
        if n_imp < 2 * m:
            continue
        d_phase = np.abs(omega * (t[m:] - t[:-m]) - 2.0 * math.pi * n)
        d_v = np.abs(v[m:] - v[:-m])
        if np.all(d_phase <= tol) and np.all(d_v <= v_tol) and np.all(stop[m:] == stop[:-m]):
            return n
    return -1


def _settling_times(traj, mu: float) -> list[float]:
    """:func:`vibroimpact.settling_time` of ``traj`` with None (not settled) as NaN."""
    from .analysis.settling import settling_time

    return [np.nan if v is None else float(v) for v in settling_time(traj, mu).per_dof]


def _compute_point(index: int, model: Any, s: _Settings) -> dict[str, Any]:
    """Simulate one point and summarise its kept window (see the module docstring).

    Returns plain Python values only (they go through pickling and JSON unchanged).
    """
    from .simulation import simulate

    system = model.system()
    n_dof = system.n_dof
    period = system.period
    t_window = s.transient_periods * period
    t_end = (s.transient_periods + s.periods_kept) * period
    result: dict[str, Any] = {
        "index": int(index),
        "v_minus": [],
        "phase": [],
        "impact_dof": [],
        "impact_stop": [],
        "n_impacts": 0,
        "settling_time": [math.nan] * n_dof,
        "period_n": -1,
        "classification": "failed",
        "status": "error",
        "message": "",
        "engine": "",
    }
    try:
        traj = simulate(model, t_end, rtol=s.rtol, atol=s.atol, loop=s.loop, engine=s.engine)
    except VibroimpactError as exc:
        result["message"] = " ".join(str(exc).split())
        return result
    result["status"] = traj.status.value
    result["message"] = str(traj.message)
    result["engine"] = str(traj.info.get("engine", ""))
    imp = traj.impacts
    sel = np.nonzero(imp.t >= t_window)[0]
    last = sel[-s.keep :]
    result["v_minus"] = [float(v) for v in imp.v_minus[last]]
    result["phase"] = [float(p) for p in np.mod(system.omega * imp.t[last], 2.0 * math.pi)]
    result["impact_dof"] = [int(d) for d in imp.dof[last]]
    result["impact_stop"] = [int(j) for j in imp.stop[last]]
    result["n_impacts"] = int(sel.size)
    result["settling_time"] = _settling_times(traj, float(model.mu))
    chatter = any(e.kind in _CHATTER_EVENTS for e in traj.events if e.t >= t_window)
    if not traj.status.ok:
        said = str(traj.message).lower()
        if chatter or any(word in said for word in _CHATTER_EVENTS):
            result["classification"] = "chatter"
        return result
    if sel.size == 0:
        result["period_n"] = 0
        result["classification"] = "no impact"
        return result
    n = classify_impacts(
        imp.t[sel], imp.v_minus[sel], imp.stop[sel], period, s.periods_kept // 2, s.tol
    )
    result["period_n"] = int(n)
    if chatter or sel.size >= CHATTER_IMPACTS_PER_PERIOD * s.periods_kept:
        result["classification"] = "chatter"
    elif n > 0:
        result["classification"] = f"period-{n}"
    else:
        result["classification"] = "irregular"
    return result


# --- validation ---------------------------------------------------------------------------
def _check_values(name: str, values: Any) -> np.ndarray:
    try:
        a = np.asarray(values)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, values, "must be a 1-D sequence of real numbers") from exc
    if a.ndim != 1:
        raise ParameterError(name, values, "must be a 1-D sequence of real numbers")
    if a.size == 0:
        raise ParameterError(name, values, "must not be empty: give at least one value")
    if a.dtype.kind == "b" or a.dtype.kind not in "iuf":
        raise ParameterError(name, values, "must be real numbers")
    if a.dtype.kind in "iu":
        return a.astype(np.int64)
    a = a.astype(np.float64)
    if not np.all(np.isfinite(a)):
        bad = a[~np.isfinite(a)][0]
        raise ParameterError(name, float(bad), "must be finite numbers (no NaN or infinity)")
    return a


def _check_parameter(model: Any, what: str, name: Any) -> str:
    names = tuple(model.parameter_names())
    if not isinstance(name, str) or name not in names:
        raise ParameterError(
            what,
            name,
            f"unknown parameter of {type(model).__name__}; valid names are: " + ", ".join(names),
        )
    if name in _RESERVED:
        raise ParameterError(what, name, "cannot be swept (a dimension of the result)")
    return name


def _point_models(model: Any, axes: list[tuple[str, np.ndarray]]) -> list[Any]:
    """The model of every point, in C order of the grid (validates each value up front)."""
    grids = np.meshgrid(*[v for _, v in axes], indexing="ij")
    flat = [g.ravel() for g in grids]
    models = []
    for p in range(flat[0].size):
        overrides = {name: flat[a][p].item() for a, (name, _) in enumerate(axes)}
        pm = model.replace(**overrides)
        system = pm.system()
        try:
            system.check_state(np.zeros(system.n_dof))
        except ParameterError as exc:
            name, value = next(iter(overrides.items()))
            raise ParameterError(
                name, value, f"the start at rest is not admissible: {exc.valid}"
            ) from exc
        models.append(pm)
    return models


def _settings_record(model: Any, axes, s: _Settings) -> dict[str, Any]:
    """Everything that defines the sweep's results, as plain JSON values (floats exact)."""
    from . import __version__
    from .io import model_parameters

    return {
        "model_class": type(model).__name__,
        "model_module": type(model).__module__,
        "model_parameters": model_parameters(model),
        "axes": [[name, values.tolist()] for name, values in axes],
        **asdict(s),
        "chatter_impacts_per_period": CHATTER_IMPACTS_PER_PERIOD,
        "vibroimpact_version": __version__,
    }


# --- the partial store --------------------------------------------------------------------
def _partial_dir(out: Path) -> Path:
    return out.with_name(out.name + ".partial")


def _write_json(path: Path, obj: Any) -> None:
    from .io import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(obj), encoding="utf-8")


def _open_partial(out: Path, record: dict[str, Any], point_values: list[list]) -> dict[int, dict]:
    """Create or reopen ``out``'s sidecar; return the results already stored there by index."""
    store = _partial_dir(out)
    manifest = store / "manifest.json"
    if store.exists() and not store.is_dir():
        raise ParameterError("out", str(out), f"{store} exists and is not a directory")
    if not store.exists():
        store.mkdir()
    if not manifest.exists():
        if any(_POINT_FILE.match(p.name) for p in store.iterdir()):
            raise ParameterError(
                "out", str(out), f"{store} holds points but no manifest; remove it to start over"
            )
        _write_json(manifest, {"format": _PARTIAL_FORMAT, "settings": record})
        return {}
    try:
        stored = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ParameterError("out", str(out), f"unreadable checkpoint {manifest}: {exc}") from exc
    old = stored.get("settings") if isinstance(stored, dict) else None
    if not isinstance(old, dict) or stored.get("format") != _PARTIAL_FORMAT:
        raise ParameterError("out", str(out), f"{manifest} is not a vibroimpact sweep checkpoint")
    # compare through JSON, so the exact float reprs are compared
    new = json.loads(json.dumps(record))
    if old != new:
        differ = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
        raise ParameterError(
            "out",
            str(out),
            f"a partial sweep with different settings ({', '.join(differ)}) is stored in "
            f"{store}; remove it or choose another output file",
        )
    done: dict[int, dict] = {}
    for p in store.iterdir():
        match = _POINT_FILE.match(p.name)
        if not match:
            continue
        try:
            item = json.loads(p.read_text(encoding="utf-8"))
            index = int(item["index"])
            values, res = item["values"], item["result"]
        except (OSError, ValueError, KeyError, TypeError):
            continue  # unreadable: computed again (and overwritten)
        if index != int(match.group(1)) or not 0 <= index < len(point_values):
            continue
        if values != point_values[index] or res.get("index") != index:
            raise ParameterError(
                "out", str(out), f"{p} does not belong to this sweep; remove {store} to start over"
            )
        done[index] = res
    return done


def _store_point(out: Path, index: int, values: list, result: dict[str, Any]) -> None:
    path = _partial_dir(out) / f"p{index:07d}.json"
    _write_json(path, {"index": index, "values": values, "result": result})


# --- progress -----------------------------------------------------------------------------
class _Progress:
    """tqdm on stderr if installed, else a counter line; or the user's callback(done, total)."""

    def __init__(self, progress: Progress, total: int, done: int):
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
        sys.stderr.write(f"\rsweep: {self.done}/{self.total} points")
        sys.stderr.flush()

    def update(self) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.update(1)
        elif self.show:
            self._line()
        if self.callback is not None:
            self.callback(self.done, self.total)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.show:
            sys.stderr.write("\n")
            sys.stderr.flush()


# --- runners: each yields results as they finish ------------------------------------------
Task = tuple[int, Any, _Settings]


def _run_inprocess(tasks: list[Task]) -> Iterator[dict]:
    for index, model, s in tasks:
        yield _compute_point(index, model, s)


def _run_processes(tasks: list[Task], workers: int) -> Iterator[dict]:
    import multiprocessing

    # the default start method (or the one set by multiprocessing.set_start_method): 'fork' on
    # Linux before Python 3.14, so unguarded scripts work; 'spawn' and 'forkserver' need the
    # caller's script to run the sweep under `if __name__ == "__main__":`
    ctx = multiprocessing.get_context()
    pending = iter(tasks)
    in_flight = 4 * workers
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        running: set = set()
        try:
            for task in _take(pending, in_flight):
                running.add(ex.submit(_compute_point, *task))
            while running:
                finished, running = wait(running, return_when=FIRST_COMPLETED)
                for task in _take(pending, len(finished)):
                    running.add(ex.submit(_compute_point, *task))
                for fut in finished:
                    yield fut.result()
        finally:
            for fut in running:
                fut.cancel()
            ex.shutdown(wait=True, cancel_futures=True)


def _take(it: Iterator, n: int) -> list:
    out = []
    for _ in range(n):
        try:
            out.append(next(it))
        except StopIteration:
            break
    return out


def _dask_client(scheduler: Any) -> tuple[Any, bool]:
    """The Client for ``scheduler`` and whether this sweep owns it (and must close it)."""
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


def _run_dask(tasks: list[Task], client: Any) -> Iterator[dict]:
    import distributed

    if not tasks:
        return
    n_threads = sum(client.nthreads().values()) or 1
    pending = iter(tasks)
    futures = [
        client.submit(_compute_point, *task, pure=False)
        for task in _take(pending, max(64, 4 * n_threads))
    ]
    seq = distributed.as_completed(futures, loop=client.loop, with_results=True)
    try:
        for _fut, result in seq:
            for task in _take(pending, 1):
                fut = client.submit(_compute_point, *task, pure=False)
                futures.append(fut)
                seq.add(fut)
            yield result
    finally:
        seq.clear()
        client.cancel(futures)


# --- assembly -----------------------------------------------------------------------------
def _strings(items: Iterable[str], shape: tuple[int, ...]) -> np.ndarray:
    """An object array of str (what xarray reads back from NetCDF, so files round-trip)."""
    items = list(items)
    a = np.empty(len(items), dtype=object)
    a[:] = items
    return a.reshape(shape)


def _dataset(model: Any, axes, s: _Settings, record: dict, results: list[dict]):
    import xarray as xr

    shape = tuple(len(v) for _, v in axes)
    dims = tuple(name for name, _ in axes)
    keep = s.keep
    names = tuple(model.system().names)
    n_pts = len(results)
    vm = np.full((n_pts, keep), np.nan)
    ph = np.full((n_pts, keep), np.nan)
    idof = np.full((n_pts, keep), -1, dtype=np.int64)
    istop = np.full((n_pts, keep), -1, dtype=np.int64)
    st = np.full((n_pts, len(names)), np.nan)
    for p, r in enumerate(results):
        m = len(r["v_minus"])
        vm[p, :m] = r["v_minus"]
        ph[p, :m] = r["phase"]
        idof[p, :m] = r["impact_dof"]
        istop[p, :m] = r["impact_stop"]
        st[p, :] = r["settling_time"]
    n_imp = np.array([r["n_impacts"] for r in results], dtype=np.int64).reshape(shape)
    grid_i = dims + ("impact",)
    variables = {
        "v_minus": (
            grid_i,
            vm.reshape(shape + (keep,)),
            {
                "units": "m/s",
                "long_name": "velocity towards the stop just before the impact",
            },
        ),
        "phase": (
            grid_i,
            ph.reshape(shape + (keep,)),
            {
                "units": "rad",
                "long_name": "impact phase omega t mod 2 pi",
            },
        ),
        "impact_dof": (
            grid_i,
            idof.reshape(shape + (keep,)),
            {
                "long_name": "DOF of the impact (-1: padding)",
            },
        ),
        "impact_stop": (
            grid_i,
            istop.reshape(shape + (keep,)),
            {
                "long_name": "stop index of the impact (-1: padding)",
            },
        ),
        "n_impacts": (dims, n_imp, {"long_name": "impacts in the kept window"}),
        "n_impacts_per_period": (
            dims,
            n_imp / float(s.periods_kept),
            {
                "long_name": "impacts per excitation period in the kept window",
            },
        ),
        "settling_time": (
            dims + ("dof",),
            st.reshape(shape + (len(names),)),
            {
                "units": "s",
                "long_name": "settling time |x(t) - x(t-T)| < mu (NaN: not settled)",
            },
        ),
        "period_n": (
            dims,
            np.array([r["period_n"] for r in results], dtype=np.int64).reshape(shape),
            {"long_name": "excitation periods per repeat of the impacts (0: none, -1: no repeat)"},
        ),
        "classification": (
            dims,
            _strings((r["classification"] for r in results), shape),
            {
                "long_name": "no impact, period-n, chatter, irregular or failed",
            },
        ),
        "status": (
            dims,
            _strings((r["status"] for r in results), shape),
            {
                "long_name": "status of the run ('error': it raised)",
            },
        ),
        "message": (dims, _strings((r["message"] for r in results), shape), {}),
        "engine": (
            dims,
            _strings((r["engine"] for r in results), shape),
            {
                "long_name": "engine that ran the point",
            },
        ),
    }
    coords = {name: (name, values) for name, values in axes}
    coords["impact"] = ("impact", np.arange(keep, dtype=np.int64))
    coords["dof"] = ("dof", _strings(names, (len(names),)))
    attrs = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "vibroimpact_version": record["vibroimpact_version"],
        "model_class": record["model_class"],
        "model_module": record["model_module"],
        "model_parameters": json.dumps(record["model_parameters"]),
        "parameters": json.dumps([name for name, _ in axes]),
        "transient_periods": s.transient_periods,
        "periods_kept": s.periods_kept,
        "keep": s.keep,
        "rtol": s.rtol,
        "atol": s.atol,
        "loop": s.loop,
        "engine": s.engine,
        "tol": s.tol,
        "chatter_impacts_per_period": CHATTER_IMPACTS_PER_PERIOD,
    }
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def _write_netcdf(ds, out: Path) -> None:
    from .io import atomic_path

    encoding = {
        name: {"_FillValue": None} for name, var in ds.variables.items() if var.dtype.kind == "f"
    }
    with atomic_path(out) as tmp:
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)


# --- the entry points ---------------------------------------------------------------------
def _run(
    model: Any,
    axes_in: list[tuple[str, str, Any, Any]],
    *,
    transient_periods: int,
    keep: int,
    periods_kept: int | None,
    workers: int | None,
    scheduler: Any,
    out: str | os.PathLike | None,
    progress: Progress,
    rtol: float,
    atol: float,
    loop: str,
    engine: str,
    tol: float,
):
    if not (hasattr(model, "replace") and hasattr(model, "parameter_names")):
        raise ParameterError(
            "model",
            type(model).__name__,
            "must be a model with replace() and parameter_names() (OneDOF, TwoDOF)",
        )
    axes = []
    for what, vwhat, name, values in axes_in:
        axes.append((_check_parameter(model, what, name), _check_values(vwhat, values)))
    if len(axes) == 2 and axes[0][0] == axes[1][0]:
        raise ParameterError("parameter2", axes[1][0], "must differ from parameter")
    keep = check_int("keep", keep, ge=1)
    transient_periods = check_int("transient_periods", transient_periods, ge=0)
    periods_kept = max(keep, 2) if periods_kept is None else periods_kept
    periods_kept = check_int("periods_kept", periods_kept, ge=2)
    from .engine.options import SolverOptions

    opts = SolverOptions(rtol=rtol, atol=atol)
    if loop not in ("on", "off", "supervised"):
        raise ParameterError("loop", loop, "must be 'on', 'off' or 'supervised'")
    if engine not in ("auto", "compiled", "python"):
        raise ParameterError("engine", engine, "must be 'auto', 'compiled' or 'python'")
    tol = check_real("tol", tol, gt=0.0)
    if workers is not None:
        workers = check_int("workers", workers, ge=1)
        if scheduler is not None:
            raise ParameterError("workers", workers, "give workers or scheduler, not both")
    if not (isinstance(progress, bool) or callable(progress)):
        raise ParameterError("progress", progress, "must be True, False or a callable")
    out_path = None
    if out is not None:
        out_path = Path(out)
        if out_path.suffix.lower() != ".nc":
            raise ParameterError("out", str(out), "must be a .nc file")
        if not out_path.absolute().parent.is_dir():
            raise FileNotFoundError(2, "No such directory", str(out_path.absolute().parent))
    s = _Settings(
        transient_periods=transient_periods,
        periods_kept=periods_kept,
        keep=keep,
        rtol=float(opts.rtol),
        atol=float(opts.atol),
        loop=str(loop),
        engine=str(engine),
        tol=tol,
    )
    models = _point_models(model, axes)
    grids = np.meshgrid(*[v for _, v in axes], indexing="ij")
    point_values = [[g.ravel()[p].item() for g in grids] for p in range(len(models))]
    record = _settings_record(model, axes, s)
    client, own_client = _dask_client(scheduler) if scheduler is not None else (None, False)
    try:
        results: list[dict | None] = [None] * len(models)
        if out_path is not None:
            for index, res in _open_partial(out_path, record, point_values).items():
                results[index] = res
        tasks = [(p, models[p], s) for p in range(len(models)) if results[p] is None]
        if client is not None:
            runner = _run_dask(tasks, client)
        else:
            n_workers = (os.cpu_count() or 1) if workers is None else workers
            n_workers = min(n_workers, len(tasks))
            runner = _run_inprocess(tasks) if n_workers <= 1 else _run_processes(tasks, n_workers)
        bar = _Progress(progress, len(models), len(models) - len(tasks))
        try:
            with contextlib.closing(runner):
                for res in runner:
                    index = res["index"]
                    results[index] = res
                    if out_path is not None:
                        _store_point(out_path, index, point_values[index], res)
                    bar.update()
        finally:
            bar.close()
    finally:
        if own_client:
            client.close()
    ds = _dataset(model, axes, s, record, results)  # type: ignore[arg-type]
    if out_path is not None:
        _write_netcdf(ds, out_path)
        shutil.rmtree(_partial_dir(out_path), ignore_errors=True)
    return ds


def sweep(
    model: Any,
    parameter: str,
    values: Sequence[float] | np.ndarray,
    *,
    transient_periods: int = 200,
    keep: int = 32,
    periods_kept: int | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    out: str | os.PathLike | None = None,
    progress: Progress = True,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    loop: str = "on",
    engine: str = "auto",
    tol: float = 1e-4,
):
    """Simulate ``model`` at each value of one parameter and summarise the steady motion.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The base model; each point is ``model.replace(**{parameter: value})``.
    parameter : str
        A name from ``model.parameter_names()`` (e.g. 'omega_ratio', 'q').
    values : array_like, shape (n,)
        Finite real values (integers stay integers, e.g. for ``k``).
    transient_periods : int
        Excitation periods simulated (from rest) before the kept window.
    keep : int
        Impacts recorded per point (the last ones of the kept window), >= 1.
    periods_kept : int, optional
        Length of the kept window in excitation periods (default ``max(keep, 2)``); the period
        search goes up to ``periods_kept // 2``.
    workers : int, optional
        Local worker processes (default ``os.cpu_count()``; 1: in this process). They start
        with multiprocessing's default method; where that is 'spawn' or 'forkserver' (macOS,
        Windows, Python >= 3.14) a script must call the sweep under
        ``if __name__ == "__main__":``.
    scheduler : str or distributed.Client, optional
        Run the points on this Dask cluster instead (needs the ``dask`` extra).
    out : path, optional
        Write the result to this ``.nc`` file, with resumable partial results beside it
        (see the module docstring).
    progress : bool or callable
        True: a progress line on stderr; False: silent; a callable: called as
        ``progress(done, total)`` once at the start and after each point (an exception it raises
        stops the sweep; the points finished so far stay in the partial store).
    rtol, atol : float
        Integration tolerances.
    loop : {'on', 'off', 'supervised'}
        The delay loop (as in :func:`vibroimpact.simulate`).
    engine : {'auto', 'compiled', 'python'}
    tol : float
        Tolerance of the repetition test: phase [rad], and v_minus relative to its largest value.

    Returns
    -------
    xarray.Dataset
        Dims ``(parameter, 'impact')`` and ``(parameter, 'dof')``; variables ``v_minus``,
        ``phase``, ``impact_dof``, ``impact_stop`` (per impact, NaN / -1 padded),
        ``n_impacts``, ``n_impacts_per_period``, ``settling_time`` (per DOF), ``period_n``,
        ``classification``, ``status``, ``message``, ``engine``; attrs: the model class and
        parameters (JSON), the settings and the package version.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> ds = vi.sweep(vi.preset("paper-1dof"), "omega_ratio", [0.99, 1.2], transient_periods=40,
    ...               keep=8, workers=1, progress=False)
    >>> [str(c) for c in ds.classification.values]
    ['period-1', 'period-1']
    """
    return _run(
        model,
        [("parameter", "values", parameter, values)],
        transient_periods=transient_periods,
        keep=keep,
        periods_kept=periods_kept,
        workers=workers,
        scheduler=scheduler,
        out=out,
        progress=progress,
        rtol=rtol,
        atol=atol,
        loop=loop,
        engine=engine,
        tol=tol,
    )


def sweep2d(
    model: Any,
    parameter: str,
    values: Sequence[float] | np.ndarray,
    parameter2: str,
    values2: Sequence[float] | np.ndarray,
    *,
    transient_periods: int = 200,
    keep: int = 32,
    periods_kept: int | None = None,
    workers: int | None = None,
    scheduler: Any = None,
    out: str | os.PathLike | None = None,
    progress: Progress = True,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    loop: str = "on",
    engine: str = "auto",
    tol: float = 1e-4,
):
    """:func:`sweep` over the grid ``values x values2`` of two parameters.

    Dims ``(parameter, parameter2, 'impact')``; everything else as in :func:`sweep`.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> ds = vi.sweep2d(vi.preset("paper-1dof"), "omega_ratio", [0.99, 1.2], "q", [0.0, -0.01],
    ...                 transient_periods=40, keep=8, workers=1, progress=False)
    >>> ds.period_n.shape
    (2, 2)
    """
    return _run(
        model,
        [
            ("parameter", "values", parameter, values),
            ("parameter2", "values2", parameter2, values2),
        ],
        transient_periods=transient_periods,
        keep=keep,
        periods_kept=periods_kept,
        workers=workers,
        scheduler=scheduler,
        out=out,
        progress=progress,
        rtol=rtol,
        atol=atol,
        loop=loop,
        engine=engine,
        tol=tol,
    )
