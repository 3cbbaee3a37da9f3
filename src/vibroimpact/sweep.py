"""Parameter sweeps and bifurcation data: one simulation per parameter point, locally or on Dask.

Each point of a sweep is an independent task: the model with one (or two) parameters changed by
``model.replace``, simulated from rest (or from the start state ``x0``, ``v0``, the same for every
point) for ``transient_periods + periods_kept`` periods of the excitation (``system.period`` of
that point: the period changes when omega does), then summarised from its *kept window*, the last
``periods_kept`` periods:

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
  a chatter diagnosis), ``'contact'`` (no impact in the window, and a mass rests on a stop in it:
  pressed there by the net force), ``'no impact'``, ``'chatter'`` (the engine reports chatter,
  contact or sticking in the window or in its stop message, or at least
  :data:`CHATTER_IMPACTS_PER_PERIOD` impacts per period), ``'period-n'``, ``'irregular'``;
* how close the window comes to grazing: ``min_v_minus``, the incoming velocity of its slowest
  impact (NaN without impacts); ``min_gap``, the smallest interior minimum of the gap to any stop
  over its flights, i.e. the closest approach of a flight that turns back before the stop
  (:func:`vibroimpact.analysis.closest_approach`; NaN if no flight turns back); the scales
  ``amplitude`` (peak-to-peak displacement) and ``peak_speed`` (largest speed, impacts included)
  of the DOFs that carry a stop, from the step starts and 64 samples per period (to ~0.1 %);
  and ``grazing``: the window holds a grazing impact or a near-grazing flight at the run's
  tolerances, as :func:`vibroimpact.analysis.find_grazing` decides (v_minus <
  ``grazing_velocity`` = 1e-6 m/s, or a gap minimum within ``atol + rtol |s|`` of the stop).

Grazing transitions
-------------------
Between neighbouring points along each swept axis (neighbours in the order of the parameter's
values; variables on the extra dim ``axis``, stored at the point with the smaller value), the
sweep marks (:func:`grazing_transitions`):

* ``transition``: the *impact pattern* differs and neither point failed. The pattern of a
  'no impact' or 'period-n' point is (classification, period_n, n_impacts_per_period); of a
  'chatter' or 'irregular' point only its classification (their counts are not a pattern).
* ``grazing_transition``: a transition that a grazing explains. Two dimensionless measures of a
  point vanish linearly at a grazing bifurcation at p*, where a flight's gap minimum reaches the
  stop: on the side without the new impact the closest approach
  ``g_F = min_gap / amplitude ~ |p - p*|``; on the side with it the new impact is slow,
  ``v_minus ~ sqrt(|p - p*|)``, so ``g_M = (min_v_minus / peak_speed)^2 ~ |p - p*|`` (for a
  near-harmonic motion g_M ~ 4 x the relative depth the orbit without the impact would reach
  beyond the stop). The side with fewer impacts per period is tested with g_F, the one with more
  with g_M (with equal counts both sides with both; a chatter side is not tested with g_M, its
  accumulating impacts are always slow). A side f, with its neighbour c across the transition
  and its outer neighbour o (the next point beyond f, away from c), and g finite at f:

  - if o can give a rate (o has f's pattern, both are 'no impact' or 'period-n', g is finite
    at o), f is *grazing* when g closes towards the transition, g(o) > g(f), and its linear
    extrapolation through o and f vanishes within :data:`GRAZING_SPACINGS` (2) spacings
    |p_c - p_f| of f: ``delta = g(f) |p_f - p_o| / (g(o) - g(f)) <= 2 |p_c - p_f|``;
    ``grazing_parameter`` is then p_f + delta towards c, the estimated p*;
  - if not (the end of the sweep, another pattern beyond f, irregular motion), f is grazing
    when ``g(f) <= ``:data:`GRAZING_MEASURE` (0.01; no estimate).

  The transition is grazing when a side is (the first in the order g_F, g_M gives the
  estimate).

  What this implies on a grid of spacing d: a grazing bifurcation lies within d of the point
  on either side of it, so there g ~ g' delta with delta <= d, and the secant through that
  point and the next one recovers delta: the grazing is marked whatever d, as long as g is
  close to linear over a couple of spacings (the factor 2 absorbs the secant's bias from the
  curvature of g, and a p* right next to c). Which side carries it depends on the grazing: if
  the motion past it is the orbit born with the slow impact, both; if it jumps to a distant
  motion, only the side that follows the grazing orbit (the paper's 1-DOF case at
  omega_ratio = 0.826 is of this kind: the two-impact motion below has its slowest impact at
  55 % of the peak speed). Another transition (a fold, a period doubling) at a distance D from
  the extrapolated grazing of an orbit beside it is marked only if D <= 2 d, when the grid
  cannot separate the two; refining the grid removes the mark. Near a fold at p_f the
  measures stay away from zero, g ~ g0 + b sqrt|p - p_f| with g0 > 0, and the secant slope
  grows only like b / sqrt(d), so delta / d >~ g0 / (b sqrt(d)) grows as the grid is refined
  (the fold of the two-impact motion at 0.8745 in that case: delta ~ 4 d at d = 0.01). The fixed
  threshold 0.01 (1 % of the amplitude, or a slow impact at 10 % of the peak speed) is the
  fallback where no rate can be measured; it catches a grazing only within 0.01 / g' of it
  (0.003 in omega_ratio for the paper's 1-DOF case, where g' ~ 3.5 per unit omega_ratio).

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
engine, tol, start state, package version) and one ``p<index>.json`` per point (its parameter
values and results; floats as exact JSON reprs, so a resumed point is bit-identical to a computed
one), each written atomically. A re-run with the same settings loads those points and computes
only the others; one with different settings raises :class:`~vibroimpact.ParameterError` instead
of mixing results. The manifest also names :data:`FORMAT_VERSION`, the layout of a point's
results: a store of another version (version 1 wrote none) is refused in the same way, naming
both versions. The sidecar is removed once the final file is written.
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

__all__ = [
    "sweep",
    "sweep2d",
    "classify_impacts",
    "grazing_transitions",
    "CLASSIFICATIONS",
    "CHATTER_IMPACTS_PER_PERIOD",
    "GRAZING_SPACINGS",
    "GRAZING_MEASURE",
]

#: The values the ``classification`` variable takes ('period-n' stands for 'period-1', ...).
CLASSIFICATIONS: tuple[str, ...] = (
    "no impact",
    "contact",
    "period-n",
    "chatter",
    "irregular",
    "failed",
)

#: A window with at least this many impacts per excitation period is classified 'chatter'.
CHATTER_IMPACTS_PER_PERIOD: int = 20

#: A grazing measure that extrapolates to zero within this many grid spacings marks a grazing
#: transition (see "Grazing transitions" in the module docstring).
GRAZING_SPACINGS: float = 2.0

#: The threshold on a grazing measure where no rate can be measured (no outer neighbour).
GRAZING_MEASURE: float = 0.01

FORMAT_NAME = "vibroimpact-sweep"
#: Version of the per-point results (partial store) and the dataset. 2: min_v_minus, min_gap,
#: amplitude, peak_speed, grazing per point; the grazing transitions; the start state x0, v0.
FORMAT_VERSION = 3
_PARTIAL_FORMAT = "vibroimpact-sweep-partial"
_CHATTER_EVENTS = ("chatter", "contact", "stick")
_RESERVED = ("impact", "dof", "axis")
_SAMPLES_PER_PERIOD = 64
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
    x0: tuple[float, ...] | None = None
    v0: tuple[float, ...] | None = None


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


def _closeness(traj, system, t_window: float) -> dict[str, Any]:
    """min_v_minus, min_gap, amplitude, peak_speed and grazing of the window ``t >= t_window``."""
    from .analysis.grazing import closest_approach, find_grazing

    imp = traj.impacts
    vm = imp.v_minus[imp.t >= t_window]
    approach = closest_approach(traj, t_from=t_window)
    dofs = sorted({st.dof for st in system.stops})
    amplitude = peak_speed = math.nan
    if dofs and traj.n_steps and traj.t_end > t_window:
        ts = traj.sample(_SAMPLES_PER_PERIOD, t_from=t_window)
        y = np.vstack([traj.state(ts[ts <= traj.t_end]), traj.y0[traj.t0 >= t_window]])
        x = y[:, dofs]
        amplitude = float(np.max(np.max(x, axis=0) - np.min(x, axis=0)))
        speed = np.abs(y[:, [system.n_dof + d for d in dofs]])
        peak_speed = float(max(np.max(speed), np.max(vm, initial=0.0)))
    return {
        "min_v_minus": float(np.min(vm)) if vm.size else math.nan,
        "min_gap": math.nan if approach is None else float(approach.gap),
        "amplitude": amplitude,
        "peak_speed": peak_speed,
        "grazing": bool(find_grazing(traj, t_from=t_window)),
    }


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
        "min_v_minus": math.nan,
        "min_gap": math.nan,
        "amplitude": math.nan,
        "peak_speed": math.nan,
        "grazing": False,
    }
    try:
        traj = simulate(
            model,
            t_end,
            x0=s.x0,
            v0=s.v0,
            rtol=s.rtol,
            atol=s.atol,
            loop=s.loop,
            engine=s.engine,
        )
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
    result.update(_closeness(traj, system, t_window))
    chatter = any(e.kind in _CHATTER_EVENTS for e in traj.events if e.t >= t_window)
    if not traj.status.ok:
        said = str(traj.message).lower()
        if chatter or any(word in said for word in _CHATTER_EVENTS):
            result["classification"] = "chatter"
        return result
    if sel.size == 0:
        result["period_n"] = 0
        resting = any(
            label == "contact" and b > t_window for a, b, label in traj.regimes() if b > a
        )
        result["classification"] = "contact" if resting else "no impact"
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


def _check_start(model: Any, name: str, value: Any) -> tuple[float, ...] | None:
    """``x0`` / ``v0``: None (rest) or one finite real number per DOF, as a tuple."""
    from .simulation import _vector

    if value is None:
        return None
    return tuple(float(v) for v in _vector(name, value, model.system().n_dof))


def _point_models(
    model: Any, axes: list[tuple[str, np.ndarray]], x0: tuple[float, ...] | None = None
) -> list[Any]:
    """The model of every point, in C order of the grid (validates each value up front)."""
    grids = np.meshgrid(*[v for _, v in axes], indexing="ij")
    flat = [g.ravel() for g in grids]
    models = []
    start = "at rest" if x0 is None else f"x0 = {list(x0)}"
    for p in range(flat[0].size):
        overrides = {name: flat[a][p].item() for a, (name, _) in enumerate(axes)}
        pm = model.replace(**overrides)
        system = pm.system()
        try:
            system.check_state(np.zeros(system.n_dof) if x0 is None else np.array(x0))
        except ParameterError as exc:
            name, value = next(iter(overrides.items()))
            raise ParameterError(
                name, value, f"the start {start} is not admissible: {exc.valid}"
            ) from exc
        models.append(pm)
    return models


def _settings_record(model: Any, axes, s: _Settings) -> dict[str, Any]:
    """Everything that defines the sweep's results, as plain JSON values (floats exact)."""
    from ._version import __version__
    from .io import model_parameters

    return {
        "model_class": type(model).__name__,
        "model_module": type(model).__module__,
        "model_parameters": model_parameters(model),
        "axes": [[name, values.tolist()] for name, values in axes],
        **asdict(s),
        "chatter_impacts_per_period": CHATTER_IMPACTS_PER_PERIOD,
        "grazing_spacings": GRAZING_SPACINGS,
        "grazing_measure": GRAZING_MEASURE,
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
        _write_json(
            manifest,
            {"format": _PARTIAL_FORMAT, "format_version": FORMAT_VERSION, "settings": record},
        )
        return {}
    try:
        stored = json.loads(manifest.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ParameterError("out", str(out), f"unreadable checkpoint {manifest}: {exc}") from exc
    old = stored.get("settings") if isinstance(stored, dict) else None
    if not isinstance(old, dict) or stored.get("format") != _PARTIAL_FORMAT:
        raise ParameterError("out", str(out), f"{manifest} is not a vibroimpact sweep checkpoint")
    version = stored.get("format_version", 1)  # version 1 did not write it
    if version != FORMAT_VERSION:
        raise ParameterError(
            "out",
            str(out),
            f"the partial sweep in {store} has format version {version}, this vibroimpact "
            f"(version {record['vibroimpact_version']}) writes and resumes format version "
            f"{FORMAT_VERSION} only (its points lack or differ in per-point results); remove "
            f"{store} to start over",
        )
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


# --- grazing transitions ------------------------------------------------------------------
def _is_periodic(cls: str) -> bool:
    return cls == "no impact" or cls.startswith("period-")


def _pattern(cls: str, period_n: int, per_period: float) -> tuple:
    if cls in ("chatter", "irregular"):
        return (cls,)
    return (cls, int(period_n), float(per_period))


def _graze_side(p, pattern, periodic, g, f: int, c: int, o: int | None):
    """Whether side ``f`` (across: ``c``, outer neighbour: ``o``) is grazing by measure ``g``.

    Returns (grazing, estimated grazing parameter or NaN). See the module docstring.
    """
    gf = g[f]
    if not math.isfinite(gf):
        return False, math.nan
    spacing = abs(p[c] - p[f])
    usable = o is not None and p[o] != p[f] and math.isfinite(g[o])
    if usable and periodic[f] and pattern[o] == pattern[f]:
        if not g[o] > gf:
            return False, math.nan  # the approach does not close towards the transition
        delta = gf * abs(p[f] - p[o]) / (g[o] - gf)
        if delta <= GRAZING_SPACINGS * spacing:
            return True, p[f] + math.copysign(delta, p[c] - p[f])
        return False, math.nan
    return gf <= GRAZING_MEASURE, math.nan


def _line_marks(p, cls, pattern, per_period, g_f, g_m):
    """Marks along one line of points, ``p`` sorted ascending: arrays for the intervals."""
    m = len(p)
    trans = np.zeros(m, dtype=bool)
    graz = np.zeros(m, dtype=bool)
    est = np.full(m, np.nan)
    periodic = [_is_periodic(c) for c in cls]
    for i in range(m - 1):
        j = i + 1
        if "failed" in (cls[i], cls[j]) or pattern[i] == pattern[j] or not p[j] > p[i]:
            continue
        trans[i] = True
        if per_period[i] < per_period[j]:
            roles = [(i, j, g_f), (j, i, g_m)]  # (side, across, measure)
        elif per_period[i] > per_period[j]:
            roles = [(j, i, g_f), (i, j, g_m)]
        else:
            roles = [(i, j, g_f), (j, i, g_f), (i, j, g_m), (j, i, g_m)]
        for f, c, g in roles:
            if g is g_m and cls[f] == "chatter":
                continue  # a chatter sequence's accumulating impacts are always slow
            o = 2 * f - c
            hit, at = _graze_side(p, pattern, periodic, g, f, c, o if 0 <= o < m else None)
            if hit:
                graz[i], est[i] = True, at
                break
    return trans, graz, est


def grazing_transitions(ds):
    """The transitions of a sweep between neighbouring points, and which of them are grazing.

    The criterion is in the module docstring ("Grazing transitions"). Works on any dataset with
    the per-point variables of a sweep (``classification``, ``period_n``,
    ``n_impacts_per_period``, ``min_v_minus``, ``min_gap``, ``amplitude``, ``peak_speed``) over
    one or more swept dims; :func:`sweep` and :func:`sweep2d` add its result to theirs.

    Returns
    -------
    xarray.Dataset
        ``transition``, ``grazing_transition`` (bool) and ``grazing_parameter`` (float, NaN
        where not estimated), dims ``(*swept dims, 'axis')``, the coordinate ``axis`` naming the
        swept dims: the value at a point and axis refers to the interval between that point and
        its neighbour with the next larger value along that axis (False / NaN at the largest).

    Examples
    --------
    >>> import numpy as np, xarray as xr
    >>> w = np.array([0.82, 0.825, 0.83, 0.835])
    >>> per_point = dict(
    ...     classification=["period-1"] * 4, period_n=[1] * 4,
    ...     n_impacts_per_period=[2.0, 2.0, 1.0, 1.0],
    ...     min_v_minus=[0.0039, 0.0039, 0.0089, 0.0087],
    ...     min_gap=[np.nan, np.nan, 3.8e-5, 8.3e-5],  # closing in linearly towards 0.826
    ...     amplitude=[0.0027] * 4, peak_speed=[0.009] * 4)
    >>> ds = xr.Dataset({k: ("omega_ratio", v) for k, v in per_point.items()},
    ...                 coords={"omega_ratio": w})
    >>> marks = grazing_transitions(ds)
    >>> marks.grazing_transition.sel(axis="omega_ratio").values
    array([False,  True, False, False])
    >>> round(float(marks.grazing_parameter.sel(axis="omega_ratio")[1]), 4)
    0.8258
    """
    import xarray as xr

    cls_da = ds["classification"]
    dims = tuple(cls_da.dims)
    shape = tuple(cls_da.shape)
    cls = np.asarray(cls_da.values, dtype=object).astype(str)

    def values(name):
        return np.asarray(ds[name].transpose(*dims).values)

    per_period = values("n_impacts_per_period").astype(float)
    period_n = values("period_n").astype(np.int64)
    with np.errstate(divide="ignore", invalid="ignore"):
        g_f = values("min_gap").astype(float) / values("amplitude").astype(float)
        g_m = (values("min_v_minus").astype(float) / values("peak_speed").astype(float)) ** 2
    g_f = np.where(np.isfinite(g_f), g_f, np.nan)
    g_m = np.where(np.isfinite(g_m), g_m, np.nan)
    trans = np.zeros(shape + (len(dims),), dtype=bool)
    graz = np.zeros(shape + (len(dims),), dtype=bool)
    est = np.full(shape + (len(dims),), np.nan)
    for a, name in enumerate(dims):
        coord = np.asarray(ds[name].values, dtype=float)
        order = np.argsort(coord, kind="stable")
        p = coord[order].tolist()
        for rest in np.ndindex(*(shape[:a] + shape[a + 1 :])):
            idx = [rest[:a] + (int(k),) + rest[a:] for k in order]
            line_cls = [cls[i] for i in idx]
            pattern = [_pattern(cls[i], period_n[i], per_period[i]) for i in idx]
            t, g, e = _line_marks(
                p,
                line_cls,
                pattern,
                [per_period[i] for i in idx],
                [float(g_f[i]) for i in idx],
                [float(g_m[i]) for i in idx],
            )
            for k, i in enumerate(idx):
                trans[i + (a,)], graz[i + (a,)], est[i + (a,)] = t[k], g[k], e[k]
    grid = dims + ("axis",)
    axis = np.empty(len(dims), dtype=object)
    axis[:] = list(dims)
    return xr.Dataset(
        {
            "transition": (
                grid,
                trans,
                {
                    "long_name": "the impact pattern changes between this point and the next "
                    "larger value along axis",
                },
            ),
            "grazing_transition": (
                grid,
                graz,
                {
                    "long_name": "a grazing explains the transition to the next larger value "
                    "along axis",
                    "grazing_spacings": GRAZING_SPACINGS,
                    "grazing_measure": GRAZING_MEASURE,
                },
            ),
            "grazing_parameter": (
                grid,
                est,
                {
                    "long_name": "estimated parameter value of the grazing (the axis' "
                    "parameter; NaN: none or not estimated)",
                },
            ),
        },
        coords={"axis": ("axis", axis)},
    )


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

    def per_point(key: str, dtype) -> np.ndarray:
        return np.array([r[key] for r in results], dtype=dtype).reshape(shape)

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
        "min_v_minus": (
            dims,
            per_point("min_v_minus", float),
            {
                "units": "m/s",
                "long_name": "v_minus of the slowest impact in the kept window (NaN: none)",
            },
        ),
        "min_gap": (
            dims,
            per_point("min_gap", float),
            {
                "units": "m",
                "long_name": "closest approach to a stop of a flight that turns back before it "
                "(smallest interior gap minimum in the kept window; NaN: none)",
            },
        ),
        "amplitude": (
            dims,
            per_point("amplitude", float),
            {
                "units": "m",
                "long_name": "peak-to-peak displacement of the DOFs with a stop in the window",
            },
        ),
        "peak_speed": (
            dims,
            per_point("peak_speed", float),
            {
                "units": "m/s",
                "long_name": "largest speed of the DOFs with a stop in the window",
            },
        ),
        "grazing": (
            dims,
            per_point("grazing", bool),
            {
                "long_name": "a grazing impact or near-grazing flight in the kept window at the "
                "run's tolerances (find_grazing)",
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
        "x0": json.dumps(None if s.x0 is None else list(s.x0)),
        "v0": json.dumps(None if s.v0 is None else list(s.v0)),
        "chatter_impacts_per_period": CHATTER_IMPACTS_PER_PERIOD,
        "grazing_spacings": GRAZING_SPACINGS,
        "grazing_measure": GRAZING_MEASURE,
    }
    ds = xr.Dataset(variables, coords=coords, attrs=attrs)
    return ds.merge(grazing_transitions(ds), combine_attrs="override")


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
    x0: Any = None,
    v0: Any = None,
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
    x0 = _check_start(model, "x0", x0)
    v0 = _check_start(model, "v0", v0)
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
        x0=x0,
        v0=v0,
    )
    models = _point_models(model, axes, x0)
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
    x0: Sequence[float] | float | None = None,
    v0: Sequence[float] | float | None = None,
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
    x0, v0 : array_like, shape (n_dof,), optional
        The start state of every point (default: at rest at x = 0; the history before it is
        that state, as in :func:`vibroimpact.simulate`). Where attractors coexist, this picks
        the one a sweep follows, e.g. a start near a periodic orbit of one point of the sweep.

    Returns
    -------
    xarray.Dataset
        Dims ``(parameter, 'impact')`` and ``(parameter, 'dof')``; variables ``v_minus``,
        ``phase``, ``impact_dof``, ``impact_stop`` (per impact, NaN / -1 padded),
        ``n_impacts``, ``n_impacts_per_period``, ``settling_time`` (per DOF), ``period_n``,
        ``classification``, ``status``, ``message``, ``engine``, ``min_v_minus``, ``min_gap``,
        ``amplitude``, ``peak_speed``, ``grazing``; over ``(parameter, 'axis')``:
        ``transition``, ``grazing_transition``, ``grazing_parameter`` (see
        :func:`grazing_transitions`); attrs: the model class and parameters (JSON), the settings
        and the package version.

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
        x0=x0,
        v0=v0,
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
    x0: Sequence[float] | float | None = None,
    v0: Sequence[float] | float | None = None,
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
        x0=x0,
        v0=v0,
    )
