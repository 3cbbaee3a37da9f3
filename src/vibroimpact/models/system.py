"""The general linear n-DOF vibro-impact system with delayed feedback.

    M x'' + C x' + K x = f_cos cos(omega t) + f_sin sin(omega t)
                         + G_x [x(t) - x(t - T)] + G_v [x'(t) - x'(t - T)]
                         + friction forces + contact forces,

with rigid stops (Newton restitution) on any DOF and Coulomb friction elements between two DOFs
or between a DOF and the ground. Eq. (1) and eqs. (18)-(19) of the paper are instances of it
(:class:`~vibroimpact.models.OneDOF`, :class:`~vibroimpact.models.TwoDOF`).

This module holds data only: no integration code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ParameterError, check_int, check_real

__all__ = ["Stop", "Friction", "LinearSystem"]


def _frozen_array(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(name, value, f"must be a real array of shape {shape}") from exc
    if a.shape != shape:
        raise ParameterError(name, a.shape, f"must have shape {shape}")
    if not np.isfinite(a).all():
        raise ParameterError(name, value, "must contain finite numbers only")
    a.setflags(write=False)
    return a


#: the range of max |M_ii| of a diagonal mass matrix in which LAPACK's eigvalsh does not scale
#: it (its rmin ~1e-146, rmax ~1e146): its eigenvalues are then exactly the diagonal
_UNSCALED = (1e-140, 1e140)


def diagonal_decides(largest: float) -> bool:
    """Whether a diagonal mass matrix's definiteness is decided on its diagonal.

    True for a largest ``|M_ii|`` = ``largest`` in :data:`_UNSCALED`, as :class:`LinearSystem`
    decides it (:func:`_positive_definite`).
    """
    return _UNSCALED[0] <= largest <= _UNSCALED[1]


def _positive_definite(M: np.ndarray) -> bool:
    """``np.linalg.eigvalsh(M).min() > 0`` (M symmetric and finite), the same decision.

    A diagonal M in :data:`_UNSCALED` (every built-in model's) is decided on its diagonal:
    LAPACK's eigenvalues of a diagonal matrix it does not scale are its diagonal entries.
    """
    d = np.diagonal(M)
    if M.shape[0] == 1 or (
        np.count_nonzero(M) == np.count_nonzero(d) and diagonal_decides(np.abs(d).max())
    ):
        return bool(d.min() > 0)
    return bool(np.linalg.eigvalsh(M).min() > 0)


@dataclass(frozen=True)
class Stop:
    """A rigid stop on one DOF.

    Parameters
    ----------
    dof : int
        Index of the DOF that hits the stop.
    position : float
        The stop position s.
    side : {+1, -1}
        +1: the stop is above, the motion is confined to x <= s (the paper's case);
        -1: the stop is below, x >= s. A two-sided gap is two stops.
    R : float
        Newton restitution coefficient, 0 <= R <= 1: v+ = -R v-.
    """

    dof: int
    position: float
    side: int = 1
    R: float = 0.65

    def __post_init__(self) -> None:
        object.__setattr__(self, "dof", check_int("stop.dof", self.dof, ge=0))
        object.__setattr__(self, "position", check_real("s", self.position))
        if self.side not in (1, -1):
            raise ParameterError("stop.side", self.side, "must be +1 (x <= s) or -1 (x >= s)")
        object.__setattr__(self, "R", check_real("R", self.R, ge=0.0, le=1.0))

    def gap(self, x: np.ndarray) -> np.ndarray:
        """Signed distance to the stop, >= 0 where the motion is admissible."""
        return self.side * (self.position - np.asarray(x)[..., self.dof])


@dataclass(frozen=True)
class Friction:
    """Coulomb friction of magnitude ``f`` between DOF ``a`` and DOF ``b`` (``b=None``: ground).

    The force on ``a`` is ``-f sgn(v_a - v_b)``, on ``b`` the opposite; while the relative
    velocity is zero the element sticks as long as the force it must carry is at most ``f``.
    """

    a: int
    b: int | None
    f: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "a", check_int("friction.a", self.a, ge=0))
        if self.b is not None:
            object.__setattr__(self, "b", check_int("friction.b", self.b, ge=0))
            if self.b == self.a:
                raise ParameterError("friction.b", self.b, "must differ from friction.a")
        object.__setattr__(self, "f", check_real("f", self.f, ge=0.0))

    def direction(self, n: int) -> np.ndarray:
        """The vector w with relative velocity w . v, shape (n,)."""
        w = np.zeros(n)
        w[self.a] = 1.0
        if self.b is not None:
            w[self.b] = -1.0
        return w


@dataclass(frozen=True)
class LinearSystem:
    """A linear n-DOF system with stops, Coulomb friction and one delay loop.

    Parameters
    ----------
    M, C, K : array_like, shape (n, n)
        Mass (symmetric positive definite), damping and stiffness matrices.
    f_cos, f_sin : array_like, shape (n,)
        Amplitudes of the harmonic force.
    omega : float
        Excitation frequency, > 0.
    stops : tuple of Stop
    friction : tuple of Friction
    G_x, G_v : array_like, shape (n, n)
        Gains of the delay loop: force G_x [x - x(t-T)] + G_v [x' - x'(t-T)].
    delay : float
        The delay T (the paper's T = 2 pi k / omega), > 0.
    names : tuple of str
        Names of the DOFs, for output.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    f_cos: np.ndarray
    f_sin: np.ndarray
    omega: float
    stops: tuple[Stop, ...] = ()
    friction: tuple[Friction, ...] = ()
    G_x: np.ndarray | None = None
    G_v: np.ndarray | None = None
    delay: float = 1.0
    names: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        M = np.atleast_2d(np.array(self.M, dtype=float))
        n = M.shape[0]
        M = _frozen_array("M", M, (n, n))
        # an exactly symmetric M is close to its transpose: allclose only for the others
        if not (M == M.T).all() and not np.allclose(M, M.T):
            raise ParameterError("M", M.tolist(), "must be symmetric")
        if not _positive_definite(M):
            raise ParameterError("M", M.tolist(), "must be positive definite (masses > 0)")
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "C", _frozen_array("C", np.atleast_2d(self.C), (n, n)))
        object.__setattr__(self, "K", _frozen_array("K", np.atleast_2d(self.K), (n, n)))
        object.__setattr__(self, "f_cos", _frozen_array("f_cos", np.atleast_1d(self.f_cos), (n,)))
        object.__setattr__(self, "f_sin", _frozen_array("f_sin", np.atleast_1d(self.f_sin), (n,)))
        gx = np.zeros((n, n)) if self.G_x is None else np.atleast_2d(self.G_x)
        gv = np.zeros((n, n)) if self.G_v is None else np.atleast_2d(self.G_v)
        object.__setattr__(self, "G_x", _frozen_array("G_x", gx, (n, n)))
        object.__setattr__(self, "G_v", _frozen_array("G_v", gv, (n, n)))
        object.__setattr__(self, "omega", check_real("omega", self.omega, gt=0.0))
        object.__setattr__(self, "delay", check_real("T", self.delay, gt=0.0))
        stops = tuple(self.stops)
        for st in stops:
            if not isinstance(st, Stop):
                raise ParameterError("stops", st, "must be Stop instances")
            if st.dof >= n:
                raise ParameterError("stop.dof", st.dof, f"must be < n_dof = {n}")
        object.__setattr__(self, "stops", stops)
        fr = tuple(self.friction)
        for el in fr:
            if not isinstance(el, Friction):
                raise ParameterError("friction", el, "must be Friction instances")
            if el.a >= n or (el.b is not None and el.b >= n):
                raise ParameterError("friction", (el.a, el.b), f"DOF indices must be < {n}")
        object.__setattr__(self, "friction", fr)
        names = tuple(self.names) if self.names else tuple(f"x{i + 1}" for i in range(n))
        if len(names) != n:
            raise ParameterError("names", names, f"must have {n} entries")
        object.__setattr__(self, "names", names)

    @property
    def n_dof(self) -> int:
        """The number of degrees of freedom."""
        return self.M.shape[0]

    @property
    def has_loop(self) -> bool:
        """True when the delay loop has a non-zero gain."""
        return bool(np.any(self.G_x != 0) or np.any(self.G_v != 0))

    @property
    def period(self) -> float:
        """The excitation period 2 pi / omega."""
        return 2.0 * math.pi / self.omega

    def system(self) -> LinearSystem:
        """Return self, so a LinearSystem can be passed wherever a model is expected."""
        return self

    def check_state(self, x: np.ndarray, *, tol: float = 0.0) -> None:
        """Raise ParameterError if the displacement ``x`` violates a stop by more than ``tol``."""
        xa = np.asarray(x)
        exact = xa.ndim == 1 and xa.dtype == np.float64
        for j, st in enumerate(self.stops):
            # Stop.gap's arithmetic on one double (the same IEEE operations)
            g = st.side * (st.position - float(xa[st.dof])) if exact else float(st.gap(x))
            if g < -tol:
                rel = "<=" if st.side == 1 else ">="
                raise ParameterError(
                    "x0",
                    np.asarray(x).tolist(),
                    f"violates stop {j}: must satisfy x[{st.dof}] {rel} {st.position:g}",
                )
