"""Settling time by the paper's definition (sections 3.2 and 4)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import brentq

from ..errors import check_real

if TYPE_CHECKING:
    from ..trajectory import Trajectory

__all__ = ["SettlingTime", "settling_time"]


@dataclass(frozen=True)
class SettlingTime:
    """Per-DOF settling times.

    ``per_dof[i]`` is the time after which |x_i(t) - x_i(t - T)| < mu until the end of the run, or
    None where the signal is still at or above mu within the last delay of the run (not settled:
    the run is too short to say).
    """

    mu: float
    per_dof: tuple[float | None, ...]
    names: tuple[str, ...]

    def __getitem__(self, i: int) -> float | None:
        return self.per_dof[i]


def _columns(trajectory) -> tuple[list[int], tuple[str, ...]]:
    """The state columns whose settling is measured, and their names.

    A built-in model's displacements; a general model's declared stops' position states, or
    every state if it declares no stop.
    """
    if trajectory.system is not None:
        return list(range(trajectory.n_dof)), tuple(trajectory.system.names)
    cols = sorted({int(st.dof) for st in trajectory.stops}) or list(range(len(trajectory.states)))
    return cols, tuple(trajectory.states[i] for i in cols)


def _step_samples(trajectory, theta: np.ndarray, cols: list[int]) -> np.ndarray:
    """Return the columns ``cols`` at t0_k + theta_j h_k for every step k and theta_j in [0, 1).

    In the order (k, j): the dense output's nested form at fixed theta, vectorised over the
    steps (no lookup).
    """
    n = len(cols)
    F = trajectory.F[:, :, cols]
    out = np.empty((F.shape[0], theta.size, n))
    for j, th in enumerate(theta):
        y = np.zeros((F.shape[0], n))
        for i in range(F.shape[1] - 1, -1, -1):
            y = y + F[:, i]
            y = y * th if (F.shape[1] - 1 - i) % 2 == 0 else y * (1.0 - th)
        out[:, j] = y + trajectory.y0[:, cols]
    return out.reshape(-1, n)


def settling_time(
    trajectory: Trajectory,
    mu: float | None = None,
    samples_per_step: int = 8,
    period: float | None = None,
) -> SettlingTime:
    """The time after which |x_i(t) - x_i(t - T)| < mu for good, for each DOF i.

    The difference is sampled on every step of the run (``samples_per_step`` points each) and the
    last upward crossing of mu is located by root finding on the dense output.

    For a general model's run, x_i are the position states of its declared stops (every state
    if it declares none) and T its first delay, or ``period``.

    Parameters
    ----------
    trajectory : Trajectory
    mu : float, optional
        The threshold (default: the model's ``mu``: 1e-6 for the paper's 1-DOF case, 1e-3 for
        its 2-DOF case; for a general model, its parameter named ``mu`` if it has one).
    samples_per_step : int
        Samples of the difference per step.
    period : float, optional
        The T of x(t) - x(t - T) (default: the trajectory's ``T``).

    Returns
    -------
    SettlingTime
        ``per_dof``: one time per DOF, None for a DOF that never settles within the run.

    Examples
    --------
    The paper's 1-DOF case under the loop q = -0.01 (section 3.2):

    >>> import vibroimpact as vi
    >>> traj = vi.simulate(vi.preset("paper-1dof", q=-0.01), t_end=150.0)
    >>> [round(t, 1) for t in vi.settling_time(traj).per_dof]
    [37.9]
    """
    if hasattr(trajectory, "sample_t"):  # a long run's DecimatedTrajectory: computed as it ran
        return trajectory.settling_time(mu, period=period)
    if mu is None:
        mu = getattr(trajectory.model, "mu", None)
        if mu is None and trajectory.system is None:
            mu = trajectory.model.parameters().get("mu")
        if mu is None:
            raise ValueError("mu is required: the trajectory's model carries no default mu")
    mu = check_real("mu", mu, gt=0.0)
    T = trajectory.T if period is None else check_real("period", period, gt=0.0)
    cols, names = _columns(trajectory)
    theta = np.linspace(0.0, 1.0, samples_per_step + 1)[:-1]
    t = (trajectory.t0[:, None] + trajectory.h[:, None] * theta[None, :]).ravel()
    t = np.append(t, trajectory.t_end)

    def part(tt):
        return np.atleast_2d(trajectory.state(tt)).reshape(-1, trajectory.y0.shape[1])[:, cols]

    x_now = np.concatenate([_step_samples(trajectory, theta, cols), part(t[-1:])])
    keep = t >= trajectory.t_start
    t = t[keep]
    e = np.abs(x_now[keep] - part(t - T))
    out: list[float | None] = []
    for i in range(len(cols)):
        above = np.nonzero(e[:, i] >= mu)[0]
        if above.size == 0:
            out.append(float(trajectory.t_start))
            continue
        k = above[-1]
        if k == t.size - 1 or t[k] > trajectory.t_end - T:
            out.append(None)
            continue

        def g(tt, i=i):
            d = part(np.array([tt])) - part(np.array([tt - T]))
            return float(abs(d[0, i]) - mu)

        try:
            out.append(float(brentq(g, t[k], t[k + 1], xtol=1e-12)))
        except ValueError:  # the sign change is a jump (e.g. at an impact): take the sample time
            out.append(float(t[k + 1]))
    return SettlingTime(mu=mu, per_dof=tuple(out), names=names)
