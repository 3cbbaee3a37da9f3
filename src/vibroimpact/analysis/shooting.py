"""The multiple-shooting equations of a periodic impact orbit, with their exact Jacobian.

Unknowns z = (t_1..t_m, y_1^-..y_m^-): the impact times in one period and the states just
before the impacts, for the impact sequence ``seq`` (which stop at each impact). Equations:
y_j^- on stop j's surface, and flow(t_j -> t_{j+1}; reset_j(y_j^-)) = y_{j+1}^- with
t_{m+1} = t_1 + P, y_{m+1}^- = y_1^-. The flow between impacts is the exact linear flow
(:class:`~vibroimpact.analysis.flow.LinearFlow`); the Jacobian is exact (matrix exponentials
and vector fields). :func:`~vibroimpact.analysis.find_periodic_orbit` solves them by Newton's
method, :func:`~vibroimpact.analysis.continue_orbit` follows their solutions in a parameter.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .flow import LinearFlow

__all__ = ["reset_matrix", "split_unknowns", "shooting_residual", "sorted_multipliers"]


def reset_matrix(system: Any, j: int) -> np.ndarray:
    """Return the Jacobian of Newton's impact law at stop ``j``: v_d -> -R v_d.

    Parameters
    ----------
    system : LinearSystem
        The system whose stop ``j`` is hit.
    j : int
        Index of the stop.

    Returns
    -------
    ndarray, shape (2 n, 2 n)
        The identity with -R at the velocity of the stop's degree of freedom.
    """
    n = system.n_dof
    st = system.stops[j]
    Rm = np.eye(2 * n)
    Rm[n + st.dof, n + st.dof] = -st.R
    return Rm


def split_unknowns(z: np.ndarray, m: int, dim: int) -> tuple[np.ndarray, np.ndarray]:
    """Return the impact times and the states before the impacts held in ``z``.

    Parameters
    ----------
    z : ndarray, shape (m (1 + dim),)
        The shooting unknowns.
    m : int
        Impacts per period.
    dim : int
        State dimension 2 n.

    Returns
    -------
    t : ndarray, shape (m,)
        Impact times (a view of ``z``).
    y_minus : ndarray, shape (m, dim)
        States just before the impacts (a view of ``z``).
    """
    t = z[:m]
    y = z[m:].reshape(m, dim)
    return t, y


def shooting_residual(
    z: np.ndarray, flow: LinearFlow, seq: tuple[int, ...], period: float
) -> tuple[np.ndarray, np.ndarray]:
    """Return the shooting equations F(z) and their exact Jacobian dF/dz.

    Parameters
    ----------
    z : ndarray, shape (m (1 + 2 n),)
        Impact times and states just before the impacts (see :func:`split_unknowns`).
    flow : LinearFlow
        The exact flow of the system between impacts.
    seq : tuple of int
        The impact sequence: the stop hit at each impact.
    period : float
        The orbit's period P.

    Returns
    -------
    F : ndarray, shape (m (1 + 2 n),)
        The stop surfaces (m rows), then the flight mismatches (2 n rows per flight).
    J : ndarray, shape (m (1 + 2 n), m (1 + 2 n))
        dF/dz.
    """
    system = flow.system
    m = len(seq)
    dim = 2 * system.n_dof
    t, ym = split_unknowns(z, m, dim)
    nvar = m * (1 + dim)
    F = np.empty(nvar)
    J = np.zeros((nvar, nvar))
    for j in range(m):
        st = system.stops[seq[j]]
        # surface: gap = side (s - x_d) = 0
        F[j] = st.side * (st.position - ym[j, st.dof])
        J[j, m + j * dim + st.dof] = -st.side
    for j in range(m):
        jn = (j + 1) % m
        t0 = t[j]
        t1 = t[jn] + (period if jn == 0 else 0.0)
        Rm = reset_matrix(system, seq[j])
        y0 = Rm @ ym[j]
        E = flow.E(t1 - t0)
        y1 = flow.particular(t1) + E @ (y0 - flow.particular(t0))
        rows = slice(m + j * dim, m + (j + 1) * dim)
        F[rows] = y1 - ym[jn]
        # d/dt1, d/dt0 of the flow
        J[rows, jn] += flow.field(t1, y1)
        J[rows, j] += -E @ flow.field(t0, y0)
        J[rows, m + j * dim : m + (j + 1) * dim] += E @ Rm
        J[rows, m + jn * dim : m + (jn + 1) * dim] -= np.eye(dim)
    return F, J


def sorted_multipliers(M: np.ndarray) -> np.ndarray:
    """Return the eigenvalues of ``M`` sorted by decreasing modulus.

    Parameters
    ----------
    M : ndarray, shape (d, d)
        A monodromy matrix.

    Returns
    -------
    ndarray, shape (d,), complex
        Its eigenvalues (Floquet multipliers), largest modulus first.
    """
    mu = np.linalg.eigvals(M)
    return mu[np.argsort(-np.abs(mu))]
