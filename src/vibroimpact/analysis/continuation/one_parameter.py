"""Branches in one parameter: :func:`continue_orbit` and :func:`continue_period_doubled`."""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np

from ...errors import NoOrbitError, ParameterError, check_int, check_real
from ..orbits import PeriodicOrbit, find_periodic_orbit
from ..shooting import split_unknowns
from .corrector import MIN_COS, NoConvergence, next_step
from .detection import Node, events
from .family import OrbitFamily, OrbitProblem, check_parameter, model_values, state_scale, z_of
from .options import ContinuationOptions
from .results import Branch, BranchStatus, SpecialPoint, build_branch

if TYPE_CHECKING:
    from ...models import Model

__all__ = ["continue_orbit", "continue_period_doubled", "march"]

_DEFAULT_STEPS = 400


def _options(options: ContinuationOptions | None) -> ContinuationOptions:
    if options is None:
        return ContinuationOptions()
    if not isinstance(options, ContinuationOptions):
        raise ParameterError(
            "options", options, "must be a ContinuationOptions (or None for the defaults)"
        )
    return options


def _try_end(prob: OrbitProblem, a: Node, h: float, to: float) -> Node | None:
    """The point at the parameter ``to`` if a step of size h along a's tangent would reach it."""
    dlam = (to - a.p) / prob.Dp
    if a.T[-1] == 0.0 or dlam / a.T[-1] < 0 or abs(dlam) > 1.5 * h * abs(a.T[-1]):
        return None
    e = np.zeros(prob.N)
    e[-1] = 1.0
    try:
        x, _ = prob.on_frame(a.x, e, dlam, a.x + (dlam / a.T[-1]) * a.T)
        x[-1] = to / prob.Dp
        node = prob.node(x, prob.tangent(x, a.T), a.s + float(np.linalg.norm(x - a.x)))
    except (NoConvergence, NoOrbitError, np.linalg.LinAlgError, ParameterError):
        return None
    node.p = to
    return node


def _step(prob: OrbitProblem, a: Node, h: float, h_min: float):
    """One predictor-corrector step of size h from a: (node or None, Newton iterations)."""
    pred = a.x + h * a.T
    try:
        xb, iters = prob.on_frame(a.x, a.T, h, pred)
        Tb = prob.tangent(xb, a.T)
        ok = (Tb @ a.T >= MIN_COS and np.linalg.norm(xb - pred) <= 0.5 * h) or h <= h_min
        b = prob.node(xb, Tb, a.s + h) if ok else None
    except (NoConvergence, NoOrbitError, np.linalg.LinAlgError):
        return None, 0
    if b is not None and np.isinf(a.test["margin"]) and b.test["margin"] < 0 and h > h_min:
        return None, 0  # a gap minimum appeared and crossed the stop within one step
    return b, iters


def _terminal_status(terminal: Node, name: str, lo: float, hi: float, to: float):
    if terminal.kind == "grazing":
        return (
            BranchStatus.GRAZING,
            f"grazing ({terminal.info['type']}) at {name} = {terminal.p:.12g}",
        )
    terminal.kind = None
    if math.isclose(terminal.p, to, rel_tol=0, abs_tol=1e-12 * max(1, abs(to))):
        return BranchStatus.TO_REACHED, f"reached {to:.12g}"
    return (
        BranchStatus.LEFT_RANGE,
        f"the branch turned and left [{lo:.12g}, {hi:.12g}] at {terminal.p:.12g}",
    )


def march(
    prob: OrbitProblem,
    start: Node,
    *,
    lo: float,
    hi: float,
    to: float,
    steps: tuple[float, float, float],
    max_steps: int,
    first: Node | None = None,
) -> tuple[list[Node], BranchStatus, str]:
    """Run the step loop of a one-parameter branch.

    Parameters
    ----------
    prob : OrbitProblem
        The branch's problem.
    start : Node
        The first point.
    lo, hi : float
        The parameter range.
    to : float
        The end value.
    steps : tuple of float
        First, smallest and largest step in scaled units
        (:meth:`ContinuationOptions.steps`).
    max_steps : int
        Most accepted steps.
    first : Node, optional
        A second point already found (the first point of a switched branch).

    Returns
    -------
    nodes : list of Node
        The points, special points included, in arclength order.
    status : BranchStatus
        Why it stopped.
    message : str
        The same in words.
    """
    h, ds_min, ds_max = steps
    nodes = [start] if first is None else [start, first]
    a = nodes[-1]
    name = prob.fam.names[0]
    status, message = BranchStatus.MAX_STEPS, f"stopped after max_steps = {max_steps} steps"
    n_steps = 0
    while n_steps < max_steps:
        b, iters = _step(prob, a, h, ds_min)
        at_end = False
        if b is None:
            # a step that fails beyond ``to`` (``to`` at the edge of the valid range, R = 1, ...)
            b = _try_end(prob, a, h, to)
            if b is None:
                if h <= ds_min:
                    status = BranchStatus.NO_CONVERGENCE
                    message = f"no converged step down to ds_min at {name} = {a.p:.12g}"
                    break
                h = max(h / 2, ds_min)
                continue
            at_end, h, iters = True, float(a.T @ (b.x - a.x)), 99
        n_steps += 1
        terminal = None
        for ev in events(prob, a, b, h, lo, hi):
            nodes.append(ev)
            if ev.kind in ("grazing", "_end"):
                terminal = ev
                break
        if terminal is None and at_end:
            nodes.append(b)
            status, message = BranchStatus.TO_REACHED, f"reached {to:.12g}"
            break
        if terminal is not None:
            status, message = _terminal_status(terminal, name, lo, hi, to)
            break
        nodes.append(b)
        a = b
        h = max(next_step(h, iters, ds_max), ds_min)
    return nodes, status, message


def continue_orbit(
    model: Model,
    parameter: str,
    to: float,
    *,
    orbit: PeriodicOrbit | None = None,
    options: ContinuationOptions | None = None,
    delayed: bool = True,
    N: int = 16,
) -> Branch:
    """Follow a periodic impact orbit as ``parameter`` goes from its model value to ``to``.

    Pseudo-arclength continuation of the shooting equations of
    :func:`~vibroimpact.analysis.find_periodic_orbit` (see
    :mod:`vibroimpact.analysis.continuation`). The period P = 2 pi k / omega follows omega; for
    OneDOF and TwoDOF the delay T = 2 pi k / omega follows through ``model.replace``.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The model at the start.
    parameter : str
        Any real model parameter ('omega_ratio', 'omega', 'R', 's', 'y0', 'p', 'q', ...).
    to : float
        The end value. The branch stops there, at a grazing point, or where it turns back out of
        the interval between the start value and ``to``.
    orbit : PeriodicOrbit, optional
        The orbit at the start (default: :func:`find_periodic_orbit` of ``model``).
    options : ContinuationOptions, optional
        Steps in units of the parameter and the step limit (default: span / 50, 1e-6 span,
        span / 20 and 400 steps).
    delayed : bool
        Compute the delayed spectrum (rate, radii) at each point when the model has a loop.
    N : int
        Chebyshev degree of :func:`~vibroimpact.analysis.delayed_spectrum`.

    Returns
    -------
    Branch
        Points in arclength order; special points located to ~1e-12 in the parameter.

    Examples
    --------
    >>> import vibroimpact as vi
    >>> br = continue_orbit(vi.preset("paper-1dof"), "omega_ratio", 0.95)
    >>> br.status.value, round(float(br.values[-1]), 12)
    ('to_reached', 0.95)
    """
    options = _options(options)
    check_parameter(model, parameter)
    lam0 = model_values(model, (parameter,))[0]
    to = check_real("to", to)
    if to == lam0:
        raise ParameterError("to", to, f"must differ from the start value {parameter} = {lam0!r}")
    max_steps = options.steps_limit(_DEFAULT_STEPS)
    N = check_int("N", N, ge=2)
    if parameter == "omega_ratio" and getattr(model, "omega_ratio", 0) is None:
        model = model.replace(omega_ratio=lam0)
    if parameter == "omega" and getattr(model, "omega", 0) is None:
        model = model.replace(omega=lam0)
    if orbit is None:
        orbit = find_periodic_orbit(model)
    fam = OrbitFamily(model, (parameter,), orbit.k, orbit.stops)
    orbit = find_periodic_orbit(model, k=orbit.k, guess=orbit)
    if not orbit.admissible:
        warnings.warn(
            f"the start orbit is not admissible (margin {orbit.margin:.3g}, v_minus "
            f"{np.min(orbit.v_minus):.3g}): grazing cannot be detected along its branch",
            stacklevel=2,
        )
    span = abs(to - lam0)
    prob = OrbitProblem(
        fam,
        np.concatenate([np.full(fam.m, orbit.period), np.tile(state_scale(orbit), fam.m)]),
        span,
        delayed,
        N,
    )
    steps = options.steps(lam0, to, span)
    x0 = prob.scale(z_of(orbit), lam0)
    e = np.zeros(prob.N)
    e[-1] = 1.0
    T0 = prob.tangent(x0, e)
    T0 = T0 if T0[-1] * (to - lam0) > 0 else -T0
    start = prob.node(x0, T0, 0.0)
    nodes, status, message = march(
        prob,
        start,
        lo=min(lam0, to),
        hi=max(lam0, to),
        to=to,
        steps=steps,
        max_steps=max_steps,
    )
    info = {"start": lam0, "to": to, "steps": len(nodes) - 1}
    return build_branch(parameter, fam.k, fam.seq, model, nodes, status, message, info)


def _doubled_z(orbit: PeriodicOrbit) -> tuple[np.ndarray, tuple[int, ...]]:
    t2 = np.concatenate([orbit.t, orbit.t + orbit.period])
    y2 = np.concatenate([orbit.y_minus, orbit.y_minus])
    return np.concatenate([t2, y2.ravel()]), tuple(orbit.stops) * 2


def _period_doubling_point(branch: Branch, point: SpecialPoint | None) -> SpecialPoint:
    if point is None:
        pds = branch.special_points("period_doubling")
        if not pds:
            raise ParameterError("branch", branch.parameter, "has no period-doubling point")
        point = pds[0]
    if point.kind != "period_doubling":
        raise ParameterError("point", point.kind, "must be a 'period_doubling' point")
    return point


def _switch(prob: OrbitProblem, x_pd: np.ndarray, amp: float) -> np.ndarray:
    """The doubled orbit one step of ``amp`` along the kernel of the doubled Jacobian."""
    _, Jhat = prob.rj(x_pd)
    # the kernel of the doubled shooting Jacobian (z part): the -1 eigenvector over two periods
    _, sv, Vt = np.linalg.svd(Jhat[:, :-1])
    phi = Vt[-1]
    if sv[-1] > 1e-6 * sv[0]:
        raise NoOrbitError(
            "the doubled shooting Jacobian is not singular at the point: not a period doubling"
        )
    T = np.append(phi, 0.0)
    try:
        x1, _ = prob.on_frame(x_pd, T, amp, x_pd + amp * T)
    except NoConvergence as exc:
        raise NoOrbitError(f"no doubled orbit next to the period doubling ({exc})") from exc
    return x1


def continue_period_doubled(
    branch: Branch,
    point: SpecialPoint | None = None,
    to: float | None = None,
    *,
    amplitude: float | None = None,
    options: ContinuationOptions | None = None,
    delayed: bool = True,
    N: int = 16,
) -> Branch:
    """Switch at a period doubling of ``branch`` to the orbit of twice the period; continue it.

    At the period doubling the orbit traversed twice solves the shooting equations with 2k
    excitation periods and the doubled impact sequence, whose Jacobian is singular there: its
    kernel is the -1 eigenvector carried over the two periods, with opposite signs in the two
    halves. The guess is that orbit perturbed along the kernel by ``amplitude`` (scaled units);
    Newton with the amplitude held fixed finds the parameter on the side where the doubled
    orbit exists; the point is checked with ``find_periodic_orbit(..., k=2k, guess=(t pair,
    y_minus pair, stops pair))`` and continued towards ``to``.

    Parameters
    ----------
    branch : Branch
        A branch with a period-doubling point.
    point : SpecialPoint, optional
        A 'period_doubling' point of ``branch`` (default: the first).
    to : float, optional
        Where to continue the doubled branch (default: the branch's start value, i.e. back
        across the doubling's side where the doubled orbit lives, when it does).
    amplitude : float, optional
        Size of the first step along the kernel, in scaled units (default ds / span, at least
        1e-3).
    options : ContinuationOptions, optional
        Steps and step limit, as for :func:`continue_orbit`.
    delayed : bool
        Compute the delayed spectrum where the system has a loop with T = P.
    N : int
        Chebyshev degree of the delayed spectrum.

    Returns
    -------
    Branch
        Starting at the period-doubling point (row 0, a 'branch_point' special point).

    Notes
    -----
    With a delay loop the doubled orbit (period 2P != T) is an orbit of the system without the
    loop only: the loop acts on it. Its stability flags then come from its own multipliers.
    """
    options = _options(options)
    point = _period_doubling_point(branch, point)
    name = branch.parameter
    lam_pd = float(point.parameter)
    model = branch.model.replace(**{name: lam_pd})
    if model.system().has_loop:
        warnings.warn(
            "the doubled orbit is an orbit of the system without the delay loop", stacklevel=2
        )
    to = float(branch.values[0]) if to is None else check_real("to", to)
    span = abs(to - lam_pd)
    if span == 0:
        raise ParameterError("to", to, "must differ from the period-doubling value")
    orb1 = point.orbit
    z2, seq2 = _doubled_z(orb1)
    fam = OrbitFamily(model, (name,), 2 * orb1.k, seq2)
    zscale = np.concatenate([np.full(fam.m, 2 * orb1.period), np.tile(state_scale(orb1), fam.m)])
    prob = OrbitProblem(fam, zscale, span, delayed, N)
    steps = options.steps(lam_pd, to, span)
    x_pd = prob.scale(z2, lam_pd)
    amp = max(steps[0], 1e-3) if amplitude is None else check_real("amplitude", amplitude, gt=0.0)
    x1 = _switch(prob, x_pd, amp)
    z1, lam1 = prob.unscale(x1)
    # check it with the standard solver at that parameter
    m1 = model.replace(**{name: lam1})
    t1, y1 = split_unknowns(z1, fam.m, fam.dim)
    try:
        checked = find_periodic_orbit(m1, k=fam.k, guess=(t1, y1, seq2))
        dist = float(np.max(np.abs(checked.y_minus - y1) / np.tile(state_scale(orb1), (fam.m, 1))))
    except NoOrbitError:  # ill-conditioned so close to the branch point: keep the bordered one
        dist = math.nan
    if (lam1 - lam_pd) * (to - lam_pd) < 0:
        raise NoOrbitError(
            f"the doubled orbit bifurcates towards {name} {'<' if lam1 < lam_pd else '>'} "
            f"{lam_pd:.12g}, away from to = {to:.12g}"
        )
    d = x1 - x_pd
    T1 = prob.tangent(x1, d / np.linalg.norm(d))
    start = prob.node(x_pd, d / np.linalg.norm(d), 0.0)
    start.kind = "branch_point"
    start.info = {"from": "period_doubling", "parameter": lam_pd}
    first = prob.node(x1, T1, float(np.linalg.norm(d)))
    # at the branch point itself a multiplier is exactly 1: draw it as its neighbour
    start.stable_as = first.stable
    nodes, status, message = march(
        prob,
        start,
        lo=min(lam_pd, to),
        hi=max(lam_pd, to),
        to=to,
        steps=steps,
        max_steps=options.steps_limit(_DEFAULT_STEPS),
        first=first,
    )
    info = {
        "start": lam_pd,
        "to": to,
        "from": "period_doubling",
        "steps": len(nodes) - 1,
        "check_distance": dist,
    }
    return build_branch(name, fam.k, fam.seq, model, nodes, status, message, info)
