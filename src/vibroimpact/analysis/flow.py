"""The exact flow of a linear system between impacts (no loop: it vanishes on a T-periodic orbit).

y' = A y + b(t), y = (x, x'), A = [[0, I], [-M^-1 K, -M^-1 C]],
b = (0, M^-1 (f_cos cos wt + f_sin sin wt)).
The solution is y(t) = y_p(t) + expm(A (t - t0)) (y0 - y_p(t0)) with the harmonic particular
solution y_p(t) = Re(Y e^{i w t}), (i w I - A) Y = (0, M^-1 (f_cos - i f_sin)).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

from ..errors import NoOrbitError

__all__ = ["LinearFlow"]


class LinearFlow:
    """Exact propagation of ``system`` with the delay loop switched off (and no friction).

    Parameters
    ----------
    system : LinearSystem
    with_loop_instant : bool
        Unused placeholder for symmetry; the loop terms vanish on a T-periodic orbit.
    """

    def __init__(self, system: Any) -> None:
        if system.friction:
            raise NotImplementedError(
                "the exact linear flow covers systems without friction elements"
            )
        n = system.n_dof
        self.system = system
        self.n = n
        Minv = np.linalg.inv(system.M)
        self.A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ system.K, -Minv @ system.C]])
        self.omega = system.omega
        self.bc = np.concatenate([np.zeros(n), Minv @ system.f_cos])
        self.bs = np.concatenate([np.zeros(n), Minv @ system.f_sin])
        rhs = self.bc - 1j * self.bs
        Z = 1j * self.omega * np.eye(2 * n) - self.A
        if np.linalg.cond(Z) > 1e14:
            raise NoOrbitError(
                "the forced response is singular: excitation at an undamped natural frequency"
            )
        self.Y = np.linalg.solve(Z, rhs)
        lam, V = np.linalg.eig(self.A)
        # eigen-propagation for many times at once when A is safely diagonalisable
        self._eig = (lam, V, np.linalg.inv(V)) if np.linalg.cond(V) < 1e8 else None

    def particular(self, t: ArrayLike) -> np.ndarray:
        """The harmonic steady state y_p(t): (2n,) or (m, 2n)."""
        t = np.asarray(t, dtype=float)
        e = np.exp(1j * self.omega * t)
        return np.real(np.multiply.outer(e, self.Y))

    def b(self, t: float) -> np.ndarray:
        """Return the forcing vector b(t) of y' = A y + b(t), shape (2 n,)."""
        wt = self.omega * t
        return self.bc * np.cos(wt) + self.bs * np.sin(wt)

    def field(self, t: float, y: np.ndarray) -> np.ndarray:
        """The vector field A y + b(t)."""
        return self.A @ y + self.b(t)

    def E(self, dt: float) -> np.ndarray:
        """expm(A dt)."""
        return expm(self.A * dt)

    def propagate(self, t0: float, y0: np.ndarray, t: ArrayLike) -> np.ndarray:
        """The state at time(s) ``t`` from (t0, y0): (2n,) or (m, 2n)."""
        t = np.asarray(t, dtype=float)
        d0 = y0 - self.particular(t0)
        if t.ndim == 0:
            if self._eig is not None:
                return self.propagate(t0, y0, t[None])[0]
            return self.particular(t) + self.E(float(t - t0)) @ d0
        if self._eig is None:
            return np.array([self.particular(tt) + self.E(tt - t0) @ d0 for tt in t])
        lam, V, Vinv = self._eig
        c = Vinv @ d0
        hom = np.real((np.exp(np.multiply.outer(t - t0, lam)) * c) @ V.T)
        return self.particular(t) + hom
