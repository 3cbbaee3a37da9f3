"""The reproduction of Awrejcewicz & Tomczak behind ``vibroimpact reproduce``: computations only.

:func:`reproduce` runs the seven sections of the report and returns a frozen
:class:`Reproduction` of plain data (models, trajectories, tables, the stability chart, the
bifurcation sweep) and a flat list of :class:`Entry`: every number the report shows, with the
paper's value where the paper gives one (from :data:`vibroimpact.PUBLISHED`, the only numbers
copied from the paper besides the presets' parameters), ours, and how ours was computed.
Nothing here draws or writes files (see :mod:`vibroimpact.report_render`) or prints: progress
goes to an optional callback.

Sections

1. the two systems (sections 3.2 and 4), their coefficients, the start state (the paper gives
   none; we start at rest at x = 0 with a resting history) and how the settling times depend on it;
2. figure 3 redone (1-DOF, p = q = 0 and the paper's q);
3. figure 8 redone (2-DOF, both masses, q = 0 and the paper's q);
4. the stability table: settling times and |gamma| (paper, the paper's formula evaluated by us,
   exact, measured), and the 2-DOF multipliers;
5. the corrected formulas, each with a check value computed in this run;
6. beyond the paper: the exact (p, q) stability chart, the optimal loop against the paper's
   choice, and the loop supervisor switching on at a kick and off once periodic;
7. a bifurcation diagram of the uncontrolled 1-DOF system over omega/alpha.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "Entry",
    "ProgressEvent",
    "ReportSettings",
    "StartCase",
    "Correction",
    "Reproduction",
    "SECTIONS",
    "PLOT_READING",
    "reproduce",
]

#: Titles of the report's sections, in order.
SECTIONS: tuple[str, ...] = (
    "systems and start states",
    "figure 3 (1-DOF)",
    "figure 8 (2-DOF)",
    "stability table",
    "corrected formulas",
    "beyond the paper: loop design and supervisor",
    "bifurcation diagram",
)

#: [s] A settling time "reproduces" when it is within this of the paper's: the paper's times are
#: read off its plots and printed to 0.1-0.5 s.
PLOT_READING: float = 0.5


@dataclass(frozen=True)
class Entry:
    """One number of the report.

    ``paper`` is the paper's value (None where it gives none), ``ours`` the value computed in
    this run; both plain JSON values (complex numbers as ``[re, im]``).
    """

    key: str
    label: str
    paper: Any
    ours: Any
    method: str
    parameters: dict[str, Any] = field(default_factory=dict)
    unit: str = ""
    note: str = ""

    def to_json(self) -> dict[str, Any]:
        return {
            "key": self.key,
            "label": self.label,
            "paper": _plain(self.paper),
            "ours": _plain(self.ours),
            "method": self.method,
            "parameters": _plain(self.parameters),
            "unit": self.unit,
            "note": self.note,
        }


@dataclass(frozen=True)
class ProgressEvent:
    """What :func:`reproduce` is doing: section ``section`` of ``n_sections`` (1-based), and
    within it ``done`` of ``total`` steps of ``detail`` (None when not counted)."""

    section: int
    n_sections: int
    title: str
    detail: str = ""
    done: int | None = None
    total: int | None = None


@dataclass(frozen=True)
class ReportSettings:
    """Everything the report's numbers depend on besides the presets.

    Use :meth:`full` or :meth:`quick`; ``quick`` only coarsens the stability chart and the
    bifurcation sweep (every other number is computed exactly as in the full report).
    """

    quick: bool = False
    t_end_1dof: float = 150.0
    t_end_2dof: float = 200.0
    chart_p: tuple[float, float, int] = (-1.0, 1.0, 15)
    chart_q: tuple[float, float, int] = (-0.1, 0.1, 15)
    chart_N: int = 12
    bifurcation: tuple[float, float, int] = (0.6, 1.4, 200)
    bifurcation_transient_periods: int = 200
    bifurcation_keep: int = 16
    kick_t: float = 100.0
    kick_dv: float = 0.005
    t_end_supervised: float = 200.0
    measure_periods: int = 50
    measure_dv: float = 1e-6
    spectrum_N: int = 16
    start_fraction: float = 0.1
    workers: int | None = None

    @classmethod
    def full(cls, workers: int | None = None) -> ReportSettings:
        return cls(quick=False, workers=workers)

    @classmethod
    def quick_settings(cls, workers: int | None = None) -> ReportSettings:
        return cls(
            quick=True,
            chart_p=(-1.0, 1.0, 5),
            chart_q=(-0.1, 0.1, 5),
            bifurcation=(0.6, 1.4, 30),
            workers=workers,
        )

    def to_json(self) -> dict[str, Any]:
        return _plain(self.__dict__)


@dataclass(frozen=True)
class StartCase:
    """One start state of the sensitivity study of section 1.

    ``settling`` maps a case ('1dof.no_loop', '1dof.loop', '2dof.no_loop', '2dof.loop') to the
    settling times per DOF, counted from ``t_start`` of that system's run (None: not settled).
    """

    key: str
    label: str
    description: dict[str, str]
    t_start: dict[str, float]
    settling: dict[str, tuple[float | None, ...]]


@dataclass(frozen=True)
class Correction:
    """One correction to the paper's formulas, with the check values computed in this run."""

    key: str
    equation: str
    verdict: str
    printed: str
    corrected: str
    checks: tuple[str, ...]  # keys of the entries holding the check values


@dataclass(frozen=True)
class Reproduction:
    """The result of :func:`reproduce`: plain data for :mod:`vibroimpact.report_render`."""

    settings: ReportSettings
    models: dict[str, Any]
    starts: tuple[StartCase, ...]
    runs: dict[str, Any]
    corrections: tuple[Correction, ...]
    chart: Any
    design: Any
    bifurcation: Any
    entries: tuple[Entry, ...]
    timings: dict[str, float]
    version: str

    def entry(self, key: str) -> Entry:
        for e in self.entries:
            if e.key == key:
                return e
        raise KeyError(key)

    def value(self, key: str) -> Any:
        return self.entry(key).ours


# --- helpers -----------------------------------------------------------------------------------
def _plain(value: Any) -> Any:
    """Plain JSON values: complex -> [re, im], numpy -> Python, NaN/inf -> None."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (complex, np.complexfloating)):
        return [_plain(float(value.real)), _plain(float(value.imag))]
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def _published(key: str) -> float:
    from .paper import PUBLISHED

    return PUBLISHED[key]["value"]


def _settling(traj, t_start: float = 0.0) -> tuple[float | None, ...]:
    from .analysis.settling import settling_time

    return tuple(None if v is None else float(v) - t_start for v in settling_time(traj).per_dof)


def _since(t: float | None, t0: float) -> float | None:
    return None if t is None else t - t0


def _run_note(traj) -> str:
    """'' for a complete run, else why and where it stopped."""
    if traj.status.ok:
        return ""
    return f"the run stopped at t = {traj.t_end:.2f} s ({traj.message})"


def _model_params(model, **extra) -> dict[str, Any]:
    params = {k: v for k, v in model.parameters().items() if v is not None}
    params.update(extra)
    return params


def _near_orbit_run(model, orbit, n_periods: int, dv: float):
    """A run started on ``orbit``'s past with the impacting mass's velocity kicked by ``dv``
    just after an impact (as in tests/analytic/test_delayed_spectrum.py)."""
    from .simulation import simulate

    system = model.system()
    n = system.n_dof
    st = system.stops[orbit.stops[0]]
    t0 = float(orbit.t[0] + 5 * orbit.period)
    x0 = orbit.y_plus[0][:n].copy()
    v0 = orbit.y_plus[0][n:].copy()
    v0[st.dof] += dv
    return simulate(
        model,
        t0 + n_periods * orbit.period,
        t_start=t0,
        history=orbit,
        x0=x0,
        v0=v0,
        rtol=1e-13,
        atol=1e-16,
    )


class _Clock:
    def __init__(self, progress: Callable[[ProgressEvent], Any] | None):
        self.progress = progress
        self.timings: dict[str, float] = {}
        self.section = 0
        self._t = time.perf_counter()

    def start(self, section: int) -> None:
        self.section = section
        self._t = time.perf_counter()
        self.tell()

    def stop(self) -> None:
        self.timings[SECTIONS[self.section - 1]] = time.perf_counter() - self._t

    def tell(self, detail: str = "", done: int | None = None, total: int | None = None) -> None:
        if self.progress is not None:
            self.progress(
                ProgressEvent(
                    self.section, len(SECTIONS), SECTIONS[self.section - 1], detail, done, total
                )
            )


# --- section 1: the systems and the start state ------------------------------------------------
_CASES = ("1dof.no_loop", "1dof.loop", "2dof.no_loop", "2dof.loop")


def _starts(models: dict[str, Any], s: ReportSettings, clock: _Clock) -> list[StartCase]:
    """Settling times from a few start states: rest (the default), a small displacement, a small
    velocity of the impacting mass, and the linear steady state (no stop)."""
    from .analysis.flow import LinearFlow
    from .simulation import simulate

    out = []
    specs = ("rest", "small_x", "small_v", "linear")
    labels = {
        "rest": "rest (default)",
        "small_x": "small displacement",
        "small_v": "small velocity",
        "linear": "linear steady state",
    }
    for i, key in enumerate(specs):
        clock.tell(f"start state '{key}'", i, len(specs))
        desc, t_starts, settling = {}, {}, {}
        for sysname in ("1dof", "2dof"):
            base = models[sysname]
            system = base.system()
            n = system.n_dof
            stop = system.stops[0]
            d = stop.dof
            name = system.names[d]
            x0, v0 = np.zeros(n), np.zeros(n)
            t0 = 0.0
            if key == "rest":
                desc[sysname] = "at rest at x = 0 at t = 0, history x(t < 0) = 0 (rest)"
            elif key == "small_x":
                x0[d] = s.start_fraction * stop.position
                desc[sysname] = (
                    f"{name}(0) = {s.start_fraction:g} * s = {x0[d]:.4g} m (s: the stop), at "
                    "rest, history = start"
                )
            elif key == "small_v":
                v0[d] = s.start_fraction * stop.position * system.omega
                desc[sysname] = (
                    f"{name}'(0) = {s.start_fraction:g} * s * omega = {v0[d]:.4g} m/s at x = 0, "
                    "history = start"
                )
            else:
                flow = LinearFlow(system)
                grid = np.linspace(0.0, system.period, 2001)[:-1]
                yp = flow.particular(grid)
                j = int(np.argmin(stop.side * yp[:, d]))
                t0 = float(grid[j])
                x0, v0 = yp[j, :n], yp[j, n:]
                desc[sysname] = (
                    f"on the steady state of the system without the stop, at t0 = {t0:.4g} s "
                    f"where {name} is lowest ({name} = {x0[d]:.4g} m); history = that state; "
                    "times counted from t0"
                )
            t_end = s.t_end_1dof if sysname == "1dof" else s.t_end_2dof
            q_loop = _published(f"{sysname}.q_loop")
            for case, q in (("no_loop", 0.0), ("loop", q_loop)):
                traj = simulate(base.replace(q=q), t0 + t_end, t_start=t0, x0=x0, v0=v0)
                settling[f"{sysname}.{case}"] = _settling(traj, t0)
            t_starts[sysname] = t0
        out.append(StartCase(key, labels[key], desc, t_starts, settling))
    return out


def _section_systems(models, s, clock, entries) -> list[StartCase]:
    for sysname, preset_name in (("1dof", "paper-1dof"), ("2dof", "paper-2dof")):
        model = models[sysname]
        where = "section 3.2" if sysname == "1dof" else "section 4"
        for name, value in model.parameters().items():
            if value is None:
                continue
            entries.append(
                Entry(
                    f"{sysname}.parameter.{name}",
                    f"{sysname} parameter {name}",
                    value,
                    value,
                    f"preset '{preset_name}' ({where} of the paper)",
                    {"preset": preset_name},
                )
            )
        for name, value in model.coefficients().items():
            entries.append(
                Entry(
                    f"{sysname}.coefficient.{name}",
                    f"{sysname} coefficient {name}",
                    None,
                    float(value),
                    f"{type(model).__name__}.coefficients() (eq. "
                    f"{'1' if sysname == '1dof' else '18'})",
                    {"preset": preset_name},
                )
            )
    starts = _starts(models, s, clock)
    names = {"1dof": ("x",), "2dof": ("m1", "m2")}
    for sc in starts:
        for case in _CASES:
            sysname = case.split(".")[0]
            for i, v in enumerate(sc.settling[case]):
                mass = "" if sysname == "1dof" else f".{names[sysname][i]}"
                pkey = f"{sysname}.settling_time.{case.split('.')[1]}{mass}"
                entries.append(
                    Entry(
                        f"start.{sc.key}.{case}{mass}",
                        f"settling time, {case}{mass}, start: {sc.label}",
                        _published(pkey),
                        v,
                        "simulate (compiled engine, rtol 1e-10) from this start + settling_time "
                        "(last upward crossing of mu by |x(t) - x(t-T)|), counted from the start",
                        {
                            "start": sc.description[sysname],
                            "q": _published(f"{sysname}.q_loop") if case.endswith(".loop") else 0.0,
                            "mu": models[sysname].mu,
                            "t_end": s.t_end_1dof if sysname == "1dof" else s.t_end_2dof,
                        },
                        "s",
                    )
                )
        n_ok = sum(
            1
            for case in _CASES
            for i, v in enumerate(sc.settling[case])
            if v is not None
            and abs(
                v
                - _published(
                    f"{case.split('.')[0]}.settling_time.{case.split('.')[1]}"
                    + ("" if case.startswith("1dof") else f".{names['2dof'][i]}")
                )
            )
            <= PLOT_READING
        )
        entries.append(
            Entry(
                f"start.{sc.key}.n_reproduced",
                f"published settling times reproduced, start: {sc.label}",
                None,
                n_ok,
                f"count of the 6 published settling times matched within {PLOT_READING} s",
                {"tolerance_s": PLOT_READING},
            )
        )
    return starts


# --- sections 2 and 3: figures 3 and 8 ---------------------------------------------------------
def _section_figure(sysname, models, s, entries, runs) -> None:
    from .simulation import simulate

    base = models[sysname]
    t_end = s.t_end_1dof if sysname == "1dof" else s.t_end_2dof
    fig = "3" if sysname == "1dof" else "8"
    q_loop = _published(f"{sysname}.q_loop")
    names = ("x",) if sysname == "1dof" else ("m1", "m2")
    for case, q in (("no_loop", 0.0), ("loop", q_loop)):
        model = base.replace(q=q)
        traj = simulate(model, t_end)
        runs[f"fig{fig}.{case}"] = traj
        st = _settling(traj)
        for i, v in enumerate(st):
            mass = "" if sysname == "1dof" else f".{names[i]}"
            key = f"{sysname}.settling_time.{case}{mass}"
            paper = _published(key)
            if v is None:
                verdict = "not settled"
            else:
                diff = abs(v - paper)
                verdict = (
                    f"reproduces (|ours - paper| = {diff:.2f} s <= {PLOT_READING} s)"
                    if diff <= PLOT_READING
                    else f"does NOT reproduce (|ours - paper| = {diff:.2f} s > {PLOT_READING} s)"
                )
            entries.append(
                Entry(
                    key,
                    f"settling time {sysname} {case.replace('_', ' ')}{mass.replace('.', ' ')}",
                    paper,
                    v,
                    "simulate from rest (compiled engine, rtol 1e-10, atol 1e-12) + settling_time: "
                    "the last time |x(t) - x(t-T)| rises to mu",
                    _model_params(model, t_end=t_end, start="rest"),
                    "s",
                    verdict + (f"; {_run_note(traj)}" if _run_note(traj) else ""),
                )
            )
        entries.append(
            Entry(
                f"{sysname}.run.{case}.t_end",
                f"end of the {sysname} {case} run",
                None,
                float(traj.t_end),
                "Trajectory.t_end (t_end asked for unless the run stopped early)",
                {"t_end_asked": t_end, "status": traj.status.value, "message": traj.message},
                "s",
                _run_note(traj),
            )
        )
        entries.append(
            Entry(
                f"{sysname}.run.{case}.impacts",
                f"impacts in the {sysname} {case} run",
                None,
                len(traj.impacts),
                "len(Trajectory.impacts)",
                {"t_end": float(traj.t_end)},
            )
        )


# --- section 4: stability -----------------------------------------------------------------------
def _section_stability(models, s, clock, entries, runs) -> dict[str, Any]:
    from .analysis import (
        delayed_spectrum,
        equivalent_linearisation,
        find_periodic_orbit,
        floquet_multipliers,
        measured_contraction,
        paper_characteristic,
    )
    from .paper import printed

    m1 = models["1dof"]
    q1 = _published("1dof.q_loop")
    m1q = m1.replace(q=q1)
    clock.tell("1-DOF orbit and multipliers", 0, 4)
    orb = find_periodic_orbit(m1)
    orb_q = find_periodic_orbit(m1q, guess=orb)
    fl = floquet_multipliers(orb)
    pc0 = paper_characteristic(m1)
    pcq = paper_characteristic(m1q)
    pcq_dde = paper_characteristic(m1q, method="dde")
    lit0 = max(abs(z) for z in printed.characteristic_roots(pc0.b2, pc0.b1, pc0.b0))
    litq = max(abs(z) for z in printed.characteristic_roots(pcq.b2, pcq.b1, pcq.b0))
    dsq = delayed_spectrum(orb_q, N=s.spectrum_N)
    clock.tell("1-DOF contraction measured near the orbit", 1, 4)
    tr0 = _near_orbit_run(m1, orb, s.measure_periods, s.measure_dv)
    trq = _near_orbit_run(m1q, orb_q, s.measure_periods, s.measure_dv)
    runs["measure.no_loop"], runs["measure.loop"] = tr0, trq
    meas0 = measured_contraction(tr0, orb, stride=2)
    measq = measured_contraction(trq, orb_q, stride=2)

    beta = math.pi * m1.k / m1.w
    lin_q = equivalent_linearisation(m1q)
    paper_q = _published("1dof.abs_gamma.loop")
    h_needed = math.log(m1.R / paper_q) / (2 * beta)
    h_max = m1.c / 2 + abs(m1q.Q)
    p0 = {"preset": "paper-1dof", "p": m1.p, "q": 0.0}
    pq = {"preset": "paper-1dof", "p": m1.p, "q": q1}
    g0, gq = _published("1dof.abs_gamma.no_loop"), paper_q
    entries += [
        Entry(
            "1dof.abs_gamma.no_loop.paper_formula",
            "|gamma| without the loop, eq. (15)-(16) corrected",
            g0,
            pc0.abs_gamma,
            "paper_characteristic: eq. (15) with b1 gamma^2 -> b2 gamma^2, (16) on the orbit "
            "(9) (= orbit (3) for p = q = 0)",
            p0,
            "",
            "reproduces: the paper prints it truncated to 3 digits",
        ),
        Entry(
            "1dof.gamma.no_loop.paper_formula",
            "roots of eq. (15) corrected, no loop",
            None,
            list(pc0.gamma),
            "paper_characteristic(...).gamma",
            p0,
        ),
        Entry(
            "1dof.abs_gamma.no_loop.floquet",
            "|gamma| without the loop, exact",
            g0,
            float(abs(fl[0])),
            "floquet_multipliers of find_periodic_orbit (Newton shooting on "
            "the exact flow; saltation monodromy)",
            p0,
        ),
        Entry(
            "1dof.multipliers.no_loop.floquet",
            "Floquet multipliers, 1-DOF no loop",
            None,
            list(fl),
            "floquet_multipliers",
            p0,
        ),
        Entry(
            "1dof.abs_gamma.no_loop.measured",
            "|gamma| without the loop, measured",
            g0,
            meas0,
            f"measured_contraction (stride-2 Prony on v- of the impacts) of a run started on "
            f"the orbit with dv = {s.measure_dv:g} m/s, {s.measure_periods} periods, "
            "rtol 1e-13",
            {**p0, "dv": s.measure_dv, "periods": s.measure_periods},
        ),
        Entry(
            "1dof.abs_gamma.no_loop.closed_form",
            "R exp(-beta c)",
            None,
            m1.R * math.exp(-beta * m1.c),
            "|gamma| of a complex pair is R exp(-2 beta h_e), h_e = c/2 without the loop",
            p0,
        ),
        Entry(
            "1dof.abs_gamma.loop.paper_formula",
            "|gamma| with the loop, eq. (15)-(16) corrected on the orbit (9) of eq. (8)",
            gq,
            pcq.abs_gamma,
            "paper_characteristic (h_e, alpha_e of eq. 8)",
            pq,
            "",
            "does NOT reproduce: see the note below the table",
        ),
        Entry(
            "1dof.abs_gamma.loop.paper_formula_dde",
            "|gamma| with the loop, eq. (15) with the exact DDE root for h_e, alpha_e",
            gq,
            pcq_dde.abs_gamma,
            "paper_characteristic(method='dde')",
            pq,
        ),
        Entry(
            "1dof.abs_gamma.no_loop.printed_eq15",
            "|gamma| from eq. (15) read literally (b1 gamma^2 + b1 gamma + b0)",
            g0,
            lit0,
            "roots of b1 g^2 + b1 g + b0",
            p0,
        ),
        Entry(
            "1dof.abs_gamma.loop.printed_eq15",
            "|gamma| with the loop from eq. (15) read literally",
            gq,
            litq,
            "roots of b1 g^2 + b1 g + b0",
            pq,
        ),
        Entry(
            "1dof.abs_gamma.loop.delayed_spectrum",
            "|gamma| with the loop, exact (rate)",
            gq,
            dsq.rate,
            f"delayed_spectrum(N={s.spectrum_N}).rate: asymptotic contraction per "
            "period of the piecewise-linear delayed monodromy",
            {**pq, "N": s.spectrum_N},
        ),
        Entry(
            "1dof.abs_gamma.loop.radius_A",
            "spectral radius of piece A (impact first)",
            None,
            dsq.radius["A"],
            "delayed_spectrum .radius['A']",
            {**pq, "N": s.spectrum_N},
        ),
        Entry(
            "1dof.abs_gamma.loop.radius_B",
            "spectral radius of piece B (delayed jump first)",
            None,
            dsq.radius["B"],
            "delayed_spectrum .radius['B']",
            {**pq, "N": s.spectrum_N},
        ),
        Entry(
            "1dof.abs_gamma.loop.measured",
            "|gamma| with the loop, measured",
            gq,
            measq,
            "measured_contraction as without the loop",
            {**pq, "dv": s.measure_dv, "periods": s.measure_periods},
        ),
        Entry(
            "1dof.h_e.loop.eq8",
            "h_e of eq. (8) with the loop",
            None,
            lin_q.h_e,
            "equivalent_linearisation (eq. 8)",
            pq,
        ),
        Entry(
            "1dof.h_e.needed_for_paper",
            f"h_e that the paper's |gamma| = {paper_q:g} would need",
            None,
            h_needed,
            "ln(R / |gamma|_paper) / (2 beta), from |gamma| = R exp(-2 beta h_e)",
            pq,
        ),
        Entry(
            "1dof.h_e.max_with_loop",
            "largest h_e eq. (8) allows with p = 0, any T",
            None,
            h_max,
            "c/2 + |Q| (|Q (1 - cos alpha T)| / 2 <= |Q|)",
            pq,
        ),
    ]

    clock.tell("2-DOF orbit and multipliers", 2, 4)
    m2 = models["2dof"]
    q2 = _published("2dof.q_loop")
    orb2 = find_periodic_orbit(m2)
    orb2q = find_periodic_orbit(m2.replace(q=q2), guess=orb2)
    fl2 = floquet_multipliers(orb2)
    ds2 = delayed_spectrum(orb2q, N=s.spectrum_N)
    p20 = {"preset": "paper-2dof", "q": 0.0}
    p2q = {"preset": "paper-2dof", "q": q2, "N": s.spectrum_N}
    entries += [
        Entry(
            "2dof.multipliers.no_loop.floquet",
            "Floquet multipliers, 2-DOF no loop",
            None,
            list(fl2),
            "floquet_multipliers of find_periodic_orbit",
            p20,
        ),
        Entry(
            "2dof.abs_gamma.no_loop.floquet",
            "largest |multiplier|, 2-DOF no loop",
            None,
            float(abs(fl2[0])),
            "max |floquet_multipliers|",
            p20,
        ),
        Entry(
            "2dof.abs_gamma.loop.delayed_spectrum",
            "contraction per period, 2-DOF with loop",
            None,
            ds2.rate,
            "delayed_spectrum(...).rate",
            p2q,
        ),
        Entry(
            "2dof.abs_gamma.loop.radius_A",
            "spectral radius of piece A, 2-DOF with loop",
            None,
            ds2.radius["A"],
            "delayed_spectrum .radius['A']",
            p2q,
        ),
        Entry(
            "2dof.abs_gamma.loop.radius_B",
            "spectral radius of piece B, 2-DOF with loop",
            None,
            ds2.radius["B"],
            "delayed_spectrum .radius['B']",
            p2q,
        ),
        Entry(
            "2dof.multipliers.loop.A",
            "dominant multipliers of piece A, 2-DOF with loop",
            None,
            list(ds2.multipliers["A"][:4]),
            "delayed_spectrum .multipliers['A']",
            p2q,
        ),
        Entry(
            "2dof.multipliers.loop.B",
            "dominant multipliers of piece B, 2-DOF with loop",
            None,
            list(ds2.multipliers["B"][:4]),
            "delayed_spectrum .multipliers['B']",
            p2q,
        ),
        Entry(
            "2dof.orbit.v_minus",
            "v- of the 2-DOF periodic orbit (mass 2)",
            None,
            float(orb2.v_minus[0]),
            "find_periodic_orbit",
            p20,
            "m/s",
        ),
    ]
    clock.tell("done", 4, 4)
    return {"orbit_1dof": orb, "orbit_1dof_loop": orb_q, "orbit_2dof": orb2, "pc0": pc0, "pcq": pcq}


# --- section 5: the corrections -----------------------------------------------------------------
def _section_corrections(models, orbits, entries) -> list[Correction]:
    from .analysis import (
        LinearFlow,
        dde_root_near_resonance,
        equivalent_linearisation,
        impact_map_multipliers_closed_form,
        periodic_orbit_closed_form,
    )
    from .analysis.closed_form import OscillatorCoefficients
    from .paper import printed

    m1 = models["1dof"]
    q1 = _published("1dof.q_loop")
    m1q = m1.replace(q=q1)
    p0 = {"preset": "paper-1dof", "q": 0.0}
    pq = {"preset": "paper-1dof", "q": q1}
    co = OscillatorCoefficients.from_model(m1)
    o = periodic_orbit_closed_form(m1)[0]
    z = abs(complex(co.alpha**2 - co.omega**2, co.c * co.omega))
    Fp = printed.F1(co)
    # the printed F1 in the (correct) eqs. (5)-(6): the resulting "orbit" misses the stop
    Lp, Mp = printed.LM(co, m1.k, Fp)
    vp = printed.v_minus(co.s, Fp, Lp, Mp)[0]
    theta_p = math.atan2(Lp * vp, co.s / Fp - Mp * vp)
    t0 = (theta_p + math.atan2(co.c * co.omega, co.alpha**2 - co.omega**2)) / co.omega
    flow = LinearFlow(m1.system())
    y1 = flow.propagate(t0, np.array([co.s, -co.R * vp]), t0 + o.period)
    miss = math.hypot(y1[0] - co.s, (y1[1] - vp) / co.omega)
    # eq. (5): D, and the boundary conditions (4) on the corrected orbit
    beta = o.period / 2
    phi = 2 * beta * o.lambda1
    D_printed_c = o.C * (math.exp(beta * co.c) - math.cos(phi)) / math.sin(phi)
    bc = max(
        abs(o.x(0.0) - co.s),
        abs(o.x(o.period, left=True) - co.s),
        abs(o.v(0.0) - o.v_plus),
        abs(o.v(o.period, left=True) - o.v_minus),
    )
    # eqs. (5)-(6): the printed L, M, v- (with the corrected F1) against Newton shooting
    L, M = printed.LM(co, m1.k, o.F1)
    v_printed = printed.v_minus(co.s, o.F1, L, M)[0]
    v_shoot = float(orbits["orbit_1dof"].v_minus[0])
    # eq. (8)
    lin = equivalent_linearisation(m1q)
    root = dde_root_near_resonance(m1q)
    # eq. (9): F printed (missing square) and corrected
    F9p = m1.P0 / math.sqrt((lin.alpha_e**2 - m1.w**2) + 4 * lin.h_e**2 * m1.w**2)
    # eq. (15)-(16)
    pc0 = orbits["pc0"]
    exact = impact_map_multipliers_closed_form(m1)
    g_sorted = sorted(pc0.gamma, key=lambda g: (g.real, g.imag))
    e_sorted = sorted(exact.multipliers, key=lambda g: (g.real, g.imag))
    root_diff = max(abs(a - b) for a, b in zip(g_sorted, e_sorted, strict=True))
    prod = pc0.gamma[0] * pc0.gamma[1]
    prod_id = m1.R**2 * math.exp(-4 * beta * m1.c / 2)
    ob = pc0.orbit
    b2_id = -ob.lambda1 * ob.v_minus / ob.coefficients.omega
    b0_id = (
        m1.R
        * ob.lambda1
        * math.exp(-4 * beta * ob.coefficients.c / 2)
        * ob.v_plus
        / ob.coefficients.omega
    )
    from .paper import printed

    lit = max(abs(g) for g in printed.characteristic_roots(pc0.b2, pc0.b1, pc0.b0))

    E = Entry
    entries += [
        E(
            "correction.eq3.F1.printed",
            "F1 as printed in eq. (3)",
            None,
            Fp,
            "P0 / sqrt((alpha^2 - omega^2) + c^2 omega^2)",
            p0,
            "m",
        ),
        E(
            "correction.eq3.F1.corrected",
            "F1 corrected",
            None,
            o.F1,
            "P0 / sqrt((alpha^2 - omega^2)^2 + c^2 omega^2)",
            p0,
            "m",
        ),
        E(
            "correction.eq3.F1.residual",
            "|F1 |alpha^2 - omega^2 + i c omega| / P0 - 1|, corrected",
            None,
            abs(o.F1 * z / co.P0 - 1.0),
            "forced-response identity",
            p0,
        ),
        E(
            "correction.eq3.F1.printed_ratio",
            "printed F1 |alpha^2 - omega^2 + i c omega| / P0",
            None,
            Fp * z / co.P0,
            "forced-response identity (1 for the true amplitude)",
            p0,
        ),
        E(
            "correction.eq3.F1.printed_orbit_miss",
            "miss of the stop after one period, orbit built with the printed F1",
            None,
            miss,
            "exact flow (LinearFlow) from (s, -R v-) over one period; hypot(x - s, (v - v-)/omega)",
            p0,
            "m",
        ),
        E(
            "correction.eq5.D.difference",
            "D (code) - C (e^{beta c} - cos phi) / sin phi",
            None,
            o.D - D_printed_c,
            "closed-form orbit (3)-(6)",
            p0,
        ),
        E("correction.eq5.D.value", "D of the orbit", None, o.D, "closed-form orbit", p0),
        E(
            "correction.eq4.residual",
            "max residual of the boundary conditions (4)",
            None,
            bc,
            "closed-form orbit evaluated at t = 0 and t = 2 beta",
            p0,
        ),
        E("correction.eq6.L", "L of eq. (6)", None, L, "as printed, with the corrected F1", p0),
        E("correction.eq6.M", "M of eq. (6)", None, M, "as printed, with the corrected F1", p0),
        E(
            "correction.eq5.v_minus.printed",
            "v- from eq. (5) as printed (corrected F1)",
            None,
            v_printed,
            "the '+' root of eq. (5)",
            p0,
            "m/s",
        ),
        E(
            "correction.eq5.v_minus.shooting",
            "v- from Newton shooting on the exact flow",
            None,
            v_shoot,
            "find_periodic_orbit (independent of eqs. 3-6)",
            p0,
            "m/s",
        ),
        E(
            "correction.eq5.v_minus.rel_diff",
            "relative difference of the two v-",
            None,
            abs(v_printed - v_shoot) / abs(v_shoot),
            "|printed - shooting| / |shooting|",
            p0,
        ),
        E(
            "correction.eq8.h_e",
            "h_e of eq. (8), q = paper's",
            None,
            lin.h_e,
            "equivalent_linearisation",
            pq,
        ),
        E(
            "correction.eq8.alpha_e",
            "alpha_e of eq. (8), q = paper's",
            None,
            lin.alpha_e,
            "equivalent_linearisation",
            pq,
            "rad/s",
        ),
        E(
            "correction.eq8.h_exact",
            "-Re of the exact DDE root near i alpha",
            None,
            -root.real,
            "dde_root_near_resonance",
            pq,
        ),
        E(
            "correction.eq8.alpha_exact",
            "|exact DDE root|",
            None,
            abs(root),
            "dde_root_near_resonance",
            pq,
            "rad/s",
        ),
        E("correction.eq8.half_c", "c / 2 (no loop)", None, m1.c / 2, "model.c / 2", p0),
        E(
            "correction.eq9.F.printed",
            "F of eq. (9) as printed, q = paper's",
            None,
            F9p,
            "P0 / sqrt((alpha_e^2 - omega^2) + 4 h_e^2 omega^2)",
            pq,
            "m",
        ),
        E(
            "correction.eq9.F.corrected",
            "F of eq. (9) corrected",
            None,
            lin.F,
            "P0 / sqrt((alpha_e^2 - omega^2)^2 + 4 h_e^2 omega^2)",
            pq,
            "m",
        ),
        E(
            "correction.eq15.corrected",
            "|gamma| from b2 g^2 + b1 g + b0 = 0",
            None,
            pc0.abs_gamma,
            "paper_characteristic",
            p0,
        ),
        E(
            "correction.eq15.printed",
            "|gamma| from b1 g^2 + b1 g + b0 = 0 (as printed)",
            None,
            lit,
            "roots of the printed equation",
            p0,
        ),
        E(
            "correction.eq15.vs_impact_map",
            "max |root - eigenvalue of the exact impact map|",
            None,
            root_diff,
            "impact_map_multipliers_closed_form",
            p0,
        ),
        E(
            "correction.eq16.product_identity",
            "|g1 g2 - R^2 exp(-4 beta h_e)|",
            None,
            abs(prod - prod_id),
            "roots of eq. (15) corrected",
            p0,
        ),
        E(
            "correction.eq16.b2_identity",
            "|b2 + lambda v- / omega| / |b2|",
            None,
            abs(pc0.b2 - b2_id) / abs(pc0.b2),
            "coefficients (16) as printed",
            p0,
        ),
        E(
            "correction.eq16.b0_identity",
            "|b0 - R lambda exp(-4 beta h) v+ / omega| / |b0|",
            None,
            abs(pc0.b0 - b0_id) / abs(pc0.b0),
            "coefficients (16) as printed",
            p0,
        ),
    ]
    return [
        Correction(
            "eq3",
            "(3) forced amplitude F1",
            "wrong: the square is missing",
            "F1 = P0 / sqrt((alpha^2 - omega^2) + c^2 omega^2)",
            "F1 = P0 / sqrt((alpha^2 - omega^2)^2 + c^2 omega^2)",
            (
                "correction.eq3.F1.printed",
                "correction.eq3.F1.corrected",
                "correction.eq3.F1.printed_ratio",
                "correction.eq3.F1.residual",
                "correction.eq3.F1.printed_orbit_miss",
            ),
        ),
        Correction(
            "eq5",
            "(5) coefficient D",
            "wrong: exp(beta x) for exp(beta c)",
            "D = C (exp(beta x) - cos 2 beta lambda1) / sin 2 beta lambda1",
            "D = C (exp(beta c) - cos 2 beta lambda1) / sin 2 beta lambda1 "
            "(evaluated as (1+R)(exp(beta c) - cos phi) v- / (lambda1 Delta), "
            "finite at sin phi = 0)",
            ("correction.eq5.D.value", "correction.eq5.D.difference", "correction.eq4.residual"),
        ),
        Correction(
            "eq56",
            "(5)-(6) L, M and v-",
            "correct as printed (given the corrected F1)",
            "sin theta = L v-, cos theta = s/F1 - M v-, v- = [(s/F1) M +- sqrt(L^2 (1 - s^2/F1^2)"
            " + M^2)] / (L^2 + M^2)",
            "unchanged",
            (
                "correction.eq6.L",
                "correction.eq6.M",
                "correction.eq5.v_minus.printed",
                "correction.eq5.v_minus.shooting",
                "correction.eq5.v_minus.rel_diff",
            ),
        ),
        Correction(
            "eq8",
            "(7)-(8) equivalent linearisation",
            "correct to first order; (7) is undefined for Q = 0 (the intended equation is (1)); "
            "at the paper's parameters the neglected O(c Q T) term exceeds the loop's "
            "first-order term, so (8) gets the sign of the loop's effect on the damping wrong",
            "h_e = -(1/2)[S/alpha sin aT - c + Q(1 - cos aT)], "
            "alpha_e = alpha + (1/2)[S/alpha (cos aT - 1) + Q sin aT]",
            "unchanged as a first-order formula; the exact root of l^2 + c l + alpha^2 = "
            "(S + Q l)(1 - e^{-lT}) near i alpha gives h = -Re l",
            (
                "correction.eq8.half_c",
                "correction.eq8.h_e",
                "correction.eq8.h_exact",
                "correction.eq8.alpha_e",
                "correction.eq8.alpha_exact",
            ),
        ),
        Correction(
            "eq9",
            "(9) forced amplitude F",
            "wrong: the same missing square as (3); e^{-h_s t} means e^{-h_e t}",
            "F = P0 / sqrt((alpha_e^2 - omega^2) + 4 h_e^2 omega^2)",
            "F = P0 / sqrt((alpha_e^2 - omega^2)^2 + 4 h_e^2 omega^2)",
            ("correction.eq9.F.printed", "correction.eq9.F.corrected"),
        ),
        Correction(
            "eq15",
            "(15) characteristic equation",
            "typo: b1 for b2",
            "b1 gamma^2 + b1 gamma + b0 = 0",
            "b2 gamma^2 + b1 gamma + b0 = 0",
            (
                "correction.eq15.corrected",
                "correction.eq15.printed",
                "correction.eq15.vs_impact_map",
            ),
        ),
        Correction(
            "eq16",
            "(16) coefficients b2, b1, b0",
            "correct as printed (reading e^{-2 beta t_i} "
            "in (13) as e^{-2 beta h_e}); they imply b2 = -lambda v-/omega, "
            "b0 = R lambda e^{-4 beta h_e} v+/omega, so gamma1 gamma2 = R^2 e^{-4 beta h_e}",
            "b2, b1, b0 of (16), e.g. b0 = R lambda e^{-4 beta h_e} [(lambda D - h_e C)/omega - "
            "F sin theta]",
            "unchanged",
            (
                "correction.eq16.b2_identity",
                "correction.eq16.b0_identity",
                "correction.eq16.product_identity",
            ),
        ),
    ]


# --- section 6: beyond the paper -----------------------------------------------------------------
def _section_design(models, s, clock, entries, runs):
    from .analysis.design import contraction_rate, optimal_loop, stability_chart
    from .engine.options import Kick
    from .simulation import simulate

    m1 = models["1dof"]
    q1 = _published("1dof.q_loop")
    p_vals = np.linspace(*s.chart_p[:2], s.chart_p[2])
    q_vals = np.linspace(*s.chart_q[:2], s.chart_q[2])
    n_chart = p_vals.size * q_vals.size

    def tick(done, total):
        clock.tell("stability chart", done, total)

    chart = stability_chart(m1, p_vals, q_vals, N=s.chart_N, progress=tick)
    clock.tell("optimal loop (Nelder-Mead from the best grid point)")
    design = optimal_loop(m1, chart, N=s.chart_N)
    rate_paper = contraction_rate(m1, m1.p, q1, chart.orbit, N=s.chart_N, n_iter=1500)
    clock.tell("runs: paper's choice, optimum, supervisor")
    t_end = s.t_end_1dof
    paper_model = m1.replace(q=q1)
    opt_model = m1.replace(p=design.p, q=design.q)
    tr_paper = simulate(paper_model, t_end)
    tr_opt = simulate(opt_model, t_end)
    runs["design.paper"], runs["design.optimum"] = tr_paper, tr_opt
    kick = Kick(t=s.kick_t, dv=s.kick_dv)
    tr_sup = simulate(paper_model, s.t_end_supervised, loop="supervised", kicks=[kick])
    tr_off = simulate(paper_model, s.t_end_supervised, loop="off", kicks=[kick])
    runs["supervisor"], runs["supervisor.off"] = tr_sup, tr_off

    stable = chart.rate < 1.0
    cp = {
        "preset": "paper-1dof",
        "p_range": list(s.chart_p),
        "q_range": list(s.chart_q),
        "N": s.chart_N,
    }
    bp, bq, brate = chart.best()
    E = Entry
    entries += [
        E(
            "design.chart.points",
            "grid points of the stability chart",
            None,
            n_chart,
            "stability_chart (delayed_spectrum per point)",
            cp,
        ),
        E(
            "design.chart.stable_fraction",
            "fraction of the grid with rate < 1",
            None,
            float(np.mean(stable)),
            "stability_chart",
            cp,
        ),
        E(
            "design.chart.rate_min",
            "smallest rate on the grid",
            None,
            float(chart.rate.min()),
            "stability_chart",
            cp,
        ),
        E(
            "design.chart.rate_max",
            "largest rate on the grid",
            None,
            float(chart.rate.max()),
            "stability_chart",
            cp,
        ),
        E(
            "design.chart.best_p",
            "p of the best grid point",
            None,
            bp,
            "StabilityChart.best",
            cp,
            "N/m",
        ),
        E(
            "design.chart.best_q",
            "q of the best grid point",
            None,
            bq,
            "StabilityChart.best",
            cp,
            "Ns/m",
        ),
        E(
            "design.optimum.p",
            "optimal p",
            None,
            design.p,
            "optimal_loop (Nelder-Mead on the exact rate, kept inside the chart's ranges)",
            cp,
            "N/m",
        ),
        E(
            "design.optimum.q",
            "optimal q",
            None,
            design.q,
            "optimal_loop",
            cp,
            "Ns/m",
            "on the boundary of the searched range"
            if design.q in (q_vals.min(), q_vals.max())
            else "",
        ),
        E(
            "design.optimum.rate",
            "contraction per period at the optimum",
            None,
            design.rate,
            "contraction_rate (delayed_spectrum, n_iter 1500)",
            cp,
        ),
        E(
            "design.no_loop.rate",
            "contraction per period without the loop",
            None,
            design.rate_without_loop,
            "contraction_rate at p = q = 0",
            cp,
        ),
        E(
            "design.paper_choice.rate",
            "contraction per period at the paper's (p, q)",
            None,
            rate_paper,
            "contraction_rate at the paper's p, q",
            {**cp, "p": m1.p, "q": q1},
        ),
    ]
    for key, tr, model in (("paper_choice", tr_paper, paper_model), ("optimum", tr_opt, opt_model)):
        st = _settling(tr)[0]
        entries.append(
            E(
                f"design.{key}.settling_time",
                f"settling time from rest, {key.replace('_', ' ')}",
                _published("1dof.settling_time.loop") if key == "paper_choice" else None,
                st,
                "simulate from rest + settling_time",
                _model_params(model, t_end=t_end),
                "s",
                _run_note(tr),
            )
        )
        entries.append(
            E(
                f"design.{key}.t_end",
                f"end of the run, {key.replace('_', ' ')}",
                None,
                float(tr.t_end),
                "Trajectory.t_end",
                {"t_end_asked": t_end, "status": tr.status.value},
                "s",
                _run_note(tr),
            )
        )
    iv = np.asarray(tr_sup.loop_intervals, dtype=float).reshape(-1, 2)
    sup_par = _model_params(
        paper_model,
        loop="supervised",
        kick_t=s.kick_t,
        kick_dv=s.kick_dv,
        t_end=s.t_end_supervised,
        on_threshold=10 * m1.mu,
        off_threshold=m1.mu,
    )
    after = [b for a, b in iv if a >= s.kick_t]
    entries += [
        E(
            "supervisor.loop_intervals",
            "intervals with the loop on",
            None,
            iv.tolist(),
            "Trajectory.loop_intervals of the supervised run",
            sup_par,
            "s",
        ),
        E(
            "supervisor.loop_off_after_kick",
            "loop switched off after the kick at",
            None,
            after[0] if after else None,
            "end of the loop interval that starts at the kick",
            sup_par,
            "s",
        ),
        E(
            "supervisor.settling_after_kick",
            "settling time after the kick, supervised loop",
            None,
            _settling(tr_sup)[0],
            "settling_time of the supervised run",
            sup_par,
            "s",
            _run_note(tr_sup),
        ),
        E(
            "supervisor.settling_after_kick_no_loop",
            "settling time after the kick, loop off",
            None,
            _settling(tr_off)[0],
            "settling_time of the same run with loop='off'",
            {**sup_par, "loop": "off"},
            "s",
            _run_note(tr_off),
        ),
        E(
            "supervisor.settling_since_kick",
            "time from the kick to settling, supervised loop",
            None,
            _since(_settling(tr_sup)[0], s.kick_t),
            "settling time - kick time",
            sup_par,
            "s",
        ),
        E(
            "supervisor.settling_since_kick_no_loop",
            "time from the kick to settling, loop off",
            None,
            _since(_settling(tr_off)[0], s.kick_t),
            "settling time - kick time",
            {**sup_par, "loop": "off"},
            "s",
        ),
    ]
    return chart, design


# --- section 7: bifurcation ----------------------------------------------------------------------
def _section_bifurcation(models, s, clock, entries):
    from collections import Counter

    from .sweep import sweep

    m1 = models["1dof"]
    values = np.linspace(*s.bifurcation[:2], s.bifurcation[2])

    def tick(done, total):
        clock.tell("sweep over omega/alpha", done, total)

    ds = sweep(
        m1,
        "omega_ratio",
        values,
        transient_periods=s.bifurcation_transient_periods,
        keep=s.bifurcation_keep,
        workers=s.workers,
        progress=tick,
        loop="off",
    )
    counts = Counter(str(c) for c in ds["classification"].values)
    per = Counter(
        f"{float(n):g}" for n in np.round(np.asarray(ds["n_impacts_per_period"].values), 3)
    )
    mark = float(m1.omega_ratio)
    i = int(np.argmin(np.abs(values - mark)))
    vm = np.asarray(ds["v_minus"].values[i], dtype=float)
    par = {
        "preset": "paper-1dof",
        "parameter": "omega_ratio",
        "range": list(s.bifurcation),
        "transient_periods": s.bifurcation_transient_periods,
        "keep": s.bifurcation_keep,
        "loop": "off",
    }
    entries += [
        Entry("bifurcation.points", "points of the sweep", None, int(values.size), "sweep", par),
        Entry(
            "bifurcation.classification",
            "points per classification",
            None,
            dict(sorted(counts.items())),
            "sweep classification (period-n, chatter, ...)",
            par,
        ),
        Entry(
            "bifurcation.impacts_per_period",
            "points per number of impacts per period",
            None,
            dict(sorted(per.items())),
            "sweep n_impacts_per_period (kept window)",
            par,
        ),
        Entry(
            "bifurcation.mark",
            "the paper's operating point omega/alpha",
            None,
            mark,
            "preset omega_ratio",
            {"preset": "paper-1dof"},
        ),
        Entry(
            "bifurcation.v_minus_near_mark",
            "v- of the kept impacts at the point nearest the operating point",
            None,
            float(np.nanmean(vm)) if np.any(np.isfinite(vm)) else None,
            f"mean of the kept v- at omega/alpha = {values[i]:.4g}",
            par,
            "m/s",
        ),
    ]
    return ds


# --- the whole reproduction ----------------------------------------------------------------------
def reproduce(
    settings: ReportSettings | None = None,
    *,
    quick: bool = False,
    progress: Callable[[ProgressEvent], Any] | None = None,
) -> Reproduction:
    """Compute every number and run of the reproduction report (no files, no output).

    Parameters
    ----------
    settings : ReportSettings, optional
        Default :meth:`ReportSettings.full` (or :meth:`ReportSettings.quick_settings` with
        ``quick=True``).
    quick : bool
        A coarser stability chart and bifurcation sweep (used when ``settings`` is None).
    progress : callable(ProgressEvent), optional
        Called at the start of each section and during the long ones.

    Returns
    -------
    Reproduction
    """
    from ._version import __version__
    from .paper import preset

    if settings is None:
        settings = ReportSettings.quick_settings() if quick else ReportSettings.full()
    s = settings
    clock = _Clock(progress)
    models = {"1dof": preset("paper-1dof"), "2dof": preset("paper-2dof")}
    entries: list[Entry] = []
    runs: dict[str, Any] = {}

    clock.start(1)
    starts = _section_systems(models, s, clock, entries)
    clock.stop()
    clock.start(2)
    _section_figure("1dof", models, s, entries, runs)
    clock.stop()
    clock.start(3)
    _section_figure("2dof", models, s, entries, runs)
    clock.stop()
    clock.start(4)
    orbits = _section_stability(models, s, clock, entries, runs)
    clock.stop()
    clock.start(5)
    corrections = _section_corrections(models, orbits, entries)
    clock.stop()
    clock.start(6)
    chart, design = _section_design(models, s, clock, entries, runs)
    clock.stop()
    clock.start(7)
    ds = _section_bifurcation(models, s, clock, entries)
    clock.stop()
    keys = [e.key for e in entries]
    dup = {k for k in keys if keys.count(k) > 1}
    if dup:  # a programming error, not a user's
        raise AssertionError(f"duplicate report keys: {sorted(dup)}")
    return Reproduction(
        settings=s,
        models=models,
        starts=tuple(starts),
        runs=runs,
        corrections=tuple(corrections),
        chart=chart,
        design=design,
        bifurcation=ds,
        entries=tuple(entries),
        timings=dict(clock.timings),
        version=__version__,
    )
