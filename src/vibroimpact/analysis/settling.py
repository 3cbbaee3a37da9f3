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


def _step_samples(trajectory, theta: np.ndarray) -> np.ndarray:
    """Return the displacements at t0_k + theta_j h_k for every step k and theta_j in [0, 1).

    In the order (k, j): the dense output's nested form at fixed theta, vectorised over the
    steps (no lookup).
    """
    n = trajectory.n_dof
    F = trajectory.F[:, :, :n]
    out = np.empty((F.shape[0], theta.size, n))
    for j, th in enumerate(theta):
        y = np.zeros((F.shape[0], n))
        for i in range(F.shape[1] - 1, -1, -1):
            y = y + F[:, i]
            y = y * th if (F.shape[1] - 1 - i) % 2 == 0 else y * (1.0 - th)
        out[:, j] = y + trajectory.y0[:, :n]
    return out.reshape(-1, n)


def settling_time(
    trajectory: Trajectory, mu: float | None = None, samples_per_step: int = 8
) -> SettlingTime:
    """The time after which |x_i(t) - x_i(t - T)| < mu for good, for each DOF i.

    The difference is sampled on every step of the run (``samples_per_step`` points each) and the
    last upward crossing of mu is located by root finding on the dense output.

    Parameters
    ----------
    trajectory : Trajectory
    mu : float, optional
        The threshold (default: the model's ``mu``: 1e-6 for the paper's 1-DOF case, 1e-3 for
        its 2-DOF case).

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
    if mu is None:
        mu = getattr(trajectory.model, "mu", None)
        if mu is None:
            raise ValueError("mu is required: the trajectory's model carries no default mu")
    mu = check_real("mu", mu, gt=0.0)
    T = trajectory.T
    theta = np.linspace(0.0, 1.0, samples_per_step + 1)[:-1]
    t = (trajectory.t0[:, None] + trajectory.h[:, None] * theta[None, :]).ravel()
    t = np.append(t, trajectory.t_end)
    x_now = np.concatenate([_step_samples(trajectory, theta), trajectory.x(t[-1:])])
    keep = t >= trajectory.t_start
    t = t[keep]
    e = np.abs(x_now[keep] - trajectory.x(t - T))
    out: list[float | None] = []
    for i in range(trajectory.n_dof):
        above = np.nonzero(e[:, i] >= mu)[0]
        if above.size == 0:
            out.append(float(trajectory.t_start))
            continue
        k = above[-1]
        if k == t.size - 1 or t[k] > trajectory.t_end - T:
            out.append(None)
            continue

        def g(tt, i=i):
            return float(abs(trajectory.delay_difference(tt)[i]) - mu)

        try:
            out.append(float(brentq(g, t[k], t[k + 1], xtol=1e-12)))
        except ValueError:  # the sign change is a jump (e.g. at an impact): take the sample time
            out.append(float(t[k + 1]))
    return SettlingTime(mu=mu, per_dof=tuple(out), names=tuple(trajectory.system.names))
