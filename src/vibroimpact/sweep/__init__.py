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
* ``classification``, checked in this order (:data:`CLASS_DESCRIPTIONS`; docs/sweeps.md):
  ``'failed'`` (the run raised or ended early without a chatter or sticking diagnosis),
  ``'contact'`` (no impact in the window, and a mass rests on a stop in it: pressed there by
  the net force), ``'chatter'`` (the engine reports chatter or a rest on a stop in the window
  or in its stop message, or at least :data:`CHATTER_IMPACTS_PER_PERIOD` impacts per period),
  ``'stick-slip'`` (a friction element sticks in the window), ``'no impact'``, ``'period-n'``,
  ``'irregular'``;
* ``stick_fraction``: the fraction of the window during which a friction element sticks
  (:func:`~vibroimpact.sweep.point.stick_fraction`; 0 without friction);
* how close the window comes to grazing: ``min_v_minus``, the incoming velocity of its slowest
  impact (NaN without impacts); ``min_gap``, the smallest interior minimum of the gap to any stop
  over its flights, i.e. the closest approach of a flight that turns back before the stop
  (:func:`vibroimpact.analysis.closest_approach`; NaN if no flight turns back); the scales
  ``amplitude`` (peak-to-peak displacement) and ``peak_speed`` (largest speed, impacts included)
  of the DOFs that carry a stop, from the step starts and 64 samples per period (to ~0.1 %);
  and ``grazing``: the window holds a grazing impact or a near-grazing flight at the run's
  tolerances, as :func:`vibroimpact.analysis.find_grazing` decides (v_minus <
  ``grazing_velocity`` = 1e-6 m/s, or a gap minimum within ``atol + rtol |s|`` of the stop).

A general model (:class:`~vibroimpact.models.general.GeneralModel`) is swept over any of its
parameters in the same way, with ``SweepSettings(period=...)`` giving its excitation period (a
number or an expression of its parameters); its points are summarised by
:mod:`vibroimpact.sweep.general` (the declared impacts, or without them the user events, take
the place of the impacts).

Between neighbouring points along each swept axis the sweep marks ``transition`` (the impact
pattern changes) and ``grazing_transition`` (a grazing explains it): the rule is in
:mod:`vibroimpact.sweep.grazing`.

A point depends only on the model, its parameter values and the fixed settings, so results are
the same whether the points run in-process (``workers=1``), in local processes or on a Dask
distributed cluster (``scheduler=``), and in whatever order they finish: they are assembled by
index. ``out=FILE.nc`` writes the dataset as NetCDF, atomically, and keeps finished points in a
resumable, checksummed store beside it until then (:mod:`vibroimpact.sweep.store`);
:func:`load_sweep` reads the file back.

Modules
-------
``settings``  :class:`SweepSettings`, the default solver options, the checks of the arguments
``point``     one point: simulate, summarise the window, classify (:func:`classify_impacts`)
``general``   one point of a general model (issue 12): its period, impacts or user events
``summary``   a point's settling time, closest approach, grazing, extremes (fast, same numbers)
``_kernels``  the numba kernels of ``summary``
``store``     the resumable partial store (manifest, checksummed points)
``backends``  in-process, local processes, Dask; lost workers / scheduler, SIGTERM
``dataset``   the dataset's assembly, its NetCDF file, :func:`load_sweep`
``grazing``   :func:`grazing_transitions` between neighbouring points
``run``       the entry points :func:`sweep` and :func:`sweep2d`
"""

from __future__ import annotations

from .backends import SchedulerLostError, SweepInterruptedError, WorkerLostError
from .dataset import load_sweep
from .grazing import GRAZING_MEASURE, GRAZING_SPACINGS, grazing_transitions
from .point import (
    CHATTER_IMPACTS_PER_PERIOD,
    CLASS_DESCRIPTIONS,
    CLASSIFICATIONS,
    classify_impacts,
)
from .run import Progress, sweep, sweep2d
from .settings import DEFAULT_OPTIONS, FORMAT_NAME, FORMAT_VERSION, SweepSettings
from .store import SweepStoreWarning

__all__ = [
    "sweep",
    "sweep2d",
    "SweepSettings",
    "DEFAULT_OPTIONS",
    "load_sweep",
    "classify_impacts",
    "grazing_transitions",
    "CLASSIFICATIONS",
    "CLASS_DESCRIPTIONS",
    "CHATTER_IMPACTS_PER_PERIOD",
    "GRAZING_SPACINGS",
    "GRAZING_MEASURE",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "Progress",
    "SweepInterruptedError",
    "WorkerLostError",
    "SchedulerLostError",
    "SweepStoreWarning",
]
