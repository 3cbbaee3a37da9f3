"""The 2-DOF system of section 4 of the paper, eqs. (18)-(19)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import check_int, check_real
from ._base import LIMIT, ModelBase, bounded
from .system import Friction, LinearSystem, Stop, diagonal_decides

__all__ = ["TwoDOF"]


#: The ranges ``__post_init__`` checks, in its order (``bounded``: the magnitude limit on the
#: open sides), made once.
_RANGES: tuple[tuple[str, dict[str, float]], ...] = tuple(
    (name, bounded(kw))
    for name, kw in (
        ("m1", {"gt": 0.0}),
        ("m2", {"gt": 0.0}),
        ("c1", {"ge": 0.0}),
        ("c2", {"ge": 0.0}),
        ("f", {"ge": 0.0}),
        ("k1", {"ge": 0.0}),
        ("k2", {"gt": 0.0}),
        ("P0", {}),
        ("omega", {"gt": 0.0}),
        ("R", {"ge": 0.0, "le": 1.0}),
        ("s", {}),
        ("p", {}),
        ("q", {}),
        ("p1", {}),
        ("q1", {}),
    )
)


@dataclass(frozen=True)
class TwoDOF(ModelBase):
    """Eqs. (18)-(19): mass 1 on the ground spring k1, mass 2 on k2 between the masses.

    Mass 1 carries the harmonic force P0 cos(omega t) [N] and dampers c1, c2 act on the absolute
    velocities (as eq. 18 is printed). Coulomb friction f [N] acts between the masses; mass 2 hits
    the stop at x2 = s. The delay loop acts on mass 2 with gains p [N/m], q [Ns/m]
    (S = p/m2, Q = q/m2); ``p1``, ``q1`` add a loop on mass 1, the paper's "second fundamental
    way" (S1 = p1/m1, Q1 = q1/m1).

    The paper prints the unit of P0 as [m] and defines P = P0/m1; with m1 = 1 kg both readings
    give the same equations. Here P0 is a force.

    Examples
    --------
    >>> model = TwoDOF(q=-0.05)
    >>> model.system().n_dof, round(model.T, 4)
    (2, 7.854)
    >>> model.replace(omega=0.9).omega
    0.9
    """

    m1: float = 1.0
    m2: float = 0.36
    c1: float = 0.05
    c2: float = 0.05
    f: float = 0.0
    k1: float = 0.64
    k2: float = 0.36
    P0: float = 0.1
    omega: float = 0.8
    R: float = 0.65
    s: float = 0.28
    p: float = 0.0
    q: float = 0.0
    p1: float = 0.0
    q1: float = 0.0
    k: int = 1
    mu: float = 1e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", check_real("mu", self.mu, gt=0.0, le=LIMIT))
        for name, kw in _RANGES:
            object.__setattr__(self, name, check_real(name, getattr(self, name), **kw))
        object.__setattr__(self, "k", check_int("k", self.k, ge=1))

    @property
    def T(self) -> float:
        """The delay T = 2 pi k / omega."""
        return 2.0 * math.pi * self.k / self.omega

    def coefficients(self) -> dict[str, float]:
        """The paper's coefficients of eq. (18)."""
        return {
            "b1": self.c1 / (2 * self.m1),
            "b2": self.c2 / (2 * self.m2),
            "F1": self.f / self.m1,
            "F2": self.f / self.m2,
            "alpha11_sq": (self.k1 + self.k2) / self.m1,
            "alpha12_sq": self.k2 / self.m1,
            "alpha22_sq": self.k2 / self.m2,
            "P": self.P0 / self.m1,
            "S": self.p / self.m2,
            "Q": self.q / self.m2,
            "S1": self.p1 / self.m1,
            "Q1": self.q1 / self.m1,
            "omega": self.omega,
            "T": self.T,
            "R": self.R,
            "s": self.s,
        }

    def _admits(self, x0: tuple[float, ...] | None) -> bool:
        """Whether ``self.system().check_state(x0)`` passes (x0 None: at rest), unbuilt.

        True only when building the system cannot raise and the start is on the admissible
        side of the stop (:meth:`LinearSystem.check_state`'s arithmetic): the arrays' entries
        finite, the masses > 0 with the larger in the range where the mass matrix's
        definiteness is decided on its diagonal (``system.diagonal_decides``), omega and the
        delay finite and > 0.
        False when unsure: the caller then builds the system, which raises its own error. A
        sweep checks every point this way (~1 us instead of ~30 us).
        """
        if type(self) is not TwoDOF:  # a subclass may build another system
            return False
        start = self._start_and_delay(x0, 2, 1)
        if start is None:
            return False
        x, delay = start
        entries = (
            self.c1,
            self.c2,
            self.k1 + self.k2,
            self.k2,
            self.P0,
            self.p1,
            self.p,
            self.q1,
            self.q,
            self.f,
            self.s,
            self.omega,
            delay,
        )
        if not all(map(math.isfinite, entries)):
            return False
        big = max(self.m1, self.m2)
        if not (self.m1 > 0.0 and self.m2 > 0.0 and diagonal_decides(big)):
            return False
        if not (self.omega > 0.0 and delay > 0.0 and self.f >= 0.0 and 0.0 <= self.R <= 1.0):
            return False
        return not self.s - x < -0.0  # the stop's gap, side +1, as check_state computes it

    def system(self) -> LinearSystem:
        """The model as a general :class:`LinearSystem` in force units."""
        friction = (Friction(a=0, b=1, f=self.f),) if self.f > 0 else ()
        return LinearSystem(
            M=np.diag([self.m1, self.m2]),
            C=np.diag([self.c1, self.c2]),
            K=np.array([[self.k1 + self.k2, -self.k2], [-self.k2, self.k2]]),
            f_cos=np.array([self.P0, 0.0]),
            f_sin=np.zeros(2),
            omega=self.omega,
            stops=(Stop(dof=1, position=self.s, side=1, R=self.R),),
            friction=friction,
            G_x=np.diag([self.p1, self.p]),
            G_v=np.diag([self.q1, self.q]),
            delay=self.T,
            names=("x1", "x2"),
        )
