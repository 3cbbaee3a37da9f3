"""The corrector of every continuation.

Newton's method, the bordered tangent and the pseudo-arclength frame of an underdetermined
system r(x) = 0 (N - 1 equations, N unknowns).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ...errors import NoOrbitError, ParameterError

__all__ = [
    "NEWTON_TOL",
    "NEWTON_MAX_ITER",
    "MIN_COS",
    "NoConvergence",
    "newton",
    "bordered_tangent",
    "next_step",
    "ArclengthProblem",
]

#: Newton stops when the scaled update is below this.
NEWTON_TOL = 1e-11
NEWTON_MAX_ITER = 12
#: Smallest cosine between consecutive tangents of an accepted step.
MIN_COS = 0.97


class NoConvergence(Exception):
    """Newton's method did not converge (the step is retried smaller)."""


def newton(
    fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    x: np.ndarray,
    tol: float = NEWTON_TOL,
    max_iter: int = NEWTON_MAX_ITER,
) -> tuple[np.ndarray, int]:
    """Solve fun(x) = 0 by Newton's method.

    Parameters
    ----------
    fun : callable
        x -> (residual, square Jacobian).
    x : ndarray
        The start.
    tol : float
        Newton stops when max |update| < tol.
    max_iter : int
        Most iterations.

    Returns
    -------
    x : ndarray
        The solution.
    iterations : int
        Iterations used.

    Raises
    ------
    NoConvergence
        On a failed evaluation, a singular Jacobian, a non-finite value or too many iterations.
    """
    for it in range(1, max_iter + 1):
        try:
            r, J = fun(x)
        except (NoOrbitError, ParameterError, np.linalg.LinAlgError) as exc:
            raise NoConvergence(str(exc)) from exc
        if not np.all(np.isfinite(r)):
            raise NoConvergence("non-finite residual")
        try:
            dx = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError as exc:
            raise NoConvergence("singular Jacobian") from exc
        if not np.all(np.isfinite(dx)):
            raise NoConvergence("non-finite update")
        x = x + dx
        if np.max(np.abs(dx)) < tol:
            return x, it
    raise NoConvergence(f"Newton did not converge in {max_iter} iterations")


def bordered_tangent(J: np.ndarray, T_prev: np.ndarray) -> np.ndarray:
    """Return the unit null vector of ``J`` (N - 1 by N) on the side of ``T_prev``.

    Parameters
    ----------
    J : ndarray, shape (N - 1, N)
        The Jacobian of the underdetermined system.
    T_prev : ndarray, shape (N,)
        The previous tangent (borders the system, fixes the orientation).

    Returns
    -------
    ndarray, shape (N,)
        The tangent, of unit norm, with T_prev . T > 0.
    """
    A = np.vstack([J, T_prev])
    rhs = np.zeros(A.shape[0])
    rhs[-1] = 1.0
    t = np.linalg.solve(A, rhs)
    return t / np.linalg.norm(t)


def next_step(h: float, iterations: int, h_max: float) -> float:
    """Return the step after an accepted one: longer after an easy Newton, shorter after a hard one.

    Parameters
    ----------
    h : float
        The accepted step.
    iterations : int
        Newton iterations it took.
    h_max : float
        The largest step.

    Returns
    -------
    float
        The next step.
    """
    return min(h * 1.6, h_max) if iterations <= 3 else (h * 0.7 if iterations >= 7 else h)


class ArclengthProblem:
    """An underdetermined system r(x) = 0 (size N - 1 in N scaled unknowns) to continue."""

    N: int

    def rj(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover
        """Return the residual r(x), shape (N - 1,), and its Jacobian, shape (N - 1, N)."""
        raise NotImplementedError

    def on_frame(
        self, xa: np.ndarray, Ta: np.ndarray, sigma: float, guess: np.ndarray
    ) -> tuple[np.ndarray, int]:
        """Return the solution with Ta . (x - xa) = sigma, by Newton from ``guess``.

        Parameters
        ----------
        xa : ndarray, shape (N,)
            The frame's origin.
        Ta : ndarray, shape (N,)
            The frame's direction.
        sigma : float
            The arclength along ``Ta``.
        guess : ndarray, shape (N,)
            Newton's start.

        Returns
        -------
        x : ndarray, shape (N,)
            The solution.
        iterations : int
            Newton iterations used.
        """

        def fun(x):
            r, J = self.rj(x)
            return np.append(r, Ta @ (x - xa) - sigma), np.vstack([J, Ta])

        return newton(fun, guess)

    def tangent(self, x: np.ndarray, T_prev: np.ndarray) -> np.ndarray:
        """Return the unit tangent at ``x`` oriented like ``T_prev`` (:func:`bordered_tangent`)."""
        _, J = self.rj(x)
        return bordered_tangent(J, T_prev)
