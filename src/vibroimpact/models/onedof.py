"""The 1-DOF kinematically excited oscillator with a rigid stop, eq. (1) of the paper."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError, check_int, check_real
from ._base import LIMIT, ModelBase, bounded
from .system import LinearSystem, Stop

__all__ = ["OneDOF"]


#: The ranges ``__post_init__`` checks, in its order (``bounded``: the magnitude limit on the
#: open sides), made once.
_RANGES: tuple[tuple[str, dict[str, float]], ...] = tuple(
    (name, bounded(kw))
    for name, kw in (
        ("m", {"gt": 0.0}),
        ("c1", {"ge": 0.0}),
        ("k1", {"ge": 0.0}),
        ("k2", {"gt": 0.0}),
        ("y0", {}),
        ("R", {"ge": 0.0, "le": 1.0}),
        ("s", {}),
        ("p", {}),
        ("q", {}),
    )
)


@dataclass(frozen=True)
class OneDOF(ModelBase):
    """Eq. (1): x'' + c x' + alpha^2 x = P0 cos(omega t) + S[x - x(t-T)] + Q[x' - x'(t-T)], x < s.

    Physical parameters (SI units). The mass m is tied to the ground by k1 and to the exciter
    y(t) = y0 cos(omega t) by k2; the loop acts through the exciter with gains p [N/m], q [Ns/m].

    Give exactly one of ``omega`` [rad/s] and ``omega_ratio`` = omega / alpha. ``mu`` is the
    settling threshold on |x(t) - x(t-T)| used by :func:`~vibroimpact.settling_time` (the
    paper uses 1e-6 for this system).

    Examples
    --------
    >>> m = OneDOF(omega_ratio=0.99)
    >>> round(m.alpha, 6), round(m.P0, 6)
    (2.828427, 0.01)
    """

    m: float = 1.0
    c1: float = 0.02
    k1: float = 7.0
    k2: float = 1.0
    y0: float = 0.01
    # None on input means "from omega_ratio": __post_init__ sets it, so it is a float afterwards
    omega: float = None  # type: ignore[assignment]
    omega_ratio: float | None = None
    R: float = 0.65
    s: float = 0.0005
    p: float = 0.0
    q: float = 0.0
    k: int = 1
    mu: float = 1e-6

    def __post_init__(self) -> None:
        object.__setattr__(self, "mu", check_real("mu", self.mu, gt=0.0, le=LIMIT))
        for name, kw in _RANGES:
            object.__setattr__(self, name, check_real(name, getattr(self, name), **kw))
        object.__setattr__(self, "k", check_int("k", self.k, ge=1))
        if self.omega_ratio is None:
            if self.omega is None:
                raise ParameterError(
                    "omega",
                    (self.omega, self.omega_ratio),
                    "give exactly one of omega (> 0) and omega_ratio = omega/alpha (> 0)",
                )
            object.__setattr__(self, "omega", check_real("omega", self.omega, gt=0.0, le=LIMIT))
            return
        ratio = check_real("omega_ratio", self.omega_ratio, gt=0.0, le=LIMIT)
        object.__setattr__(self, "omega_ratio", ratio)
        omega = ratio * self.alpha
        if self.omega is not None and self.omega != omega:
            raise ParameterError(
                "omega",
                (self.omega, self.omega_ratio),
                "give exactly one of omega (> 0) and omega_ratio = omega/alpha (> 0)",
            )
        object.__setattr__(self, "omega", omega)

    def parameters(self) -> dict[str, Any]:
        """The parameters as given: ``omega`` is None for a model given by ``omega_ratio``.

        Returns
        -------
        dict
            One entry per field; ``OneDOF(**p)`` rebuilds the model.
        """
        p = super().parameters()
        if self.omega_ratio is not None:
            p["omega"] = None
        return p

    # --- the paper's coefficients (eq. 1) -------------------------------------------------
    @property
    def c(self) -> float:
        """C = c1 / m."""
        return self.c1 / self.m

    @property
    def alpha(self) -> float:
        """Alpha = sqrt((k1 + k2) / m)."""
        return math.sqrt((self.k1 + self.k2) / self.m)

    @property
    def P0(self) -> float:
        """P0 = k2 y0 / m."""
        return self.k2 * self.y0 / self.m

    @property
    def S(self) -> float:
        """S = k2 p / m."""
        return self.k2 * self.p / self.m

    @property
    def Q(self) -> float:
        """Q = k2 q / m."""
        return self.k2 * self.q / self.m

    @property
    def T(self) -> float:
        """The delay T = 2 pi k / omega."""
        return 2.0 * math.pi * self.k / self.omega

    def coefficients(self) -> dict[str, float]:
        """The paper's coefficients of eq. (1)."""
        return {
            "c": self.c,
            "alpha": self.alpha,
            "omega": self.omega,
            "P0": self.P0,
            "S": self.S,
            "Q": self.Q,
            "T": self.T,
            "R": self.R,
            "s": self.s,
        }

    def _admits(self, x0: tuple[float, ...] | None) -> bool:
        """Whether ``self.system().check_state(x0)`` passes (x0 None: at rest), unbuilt.

        True only when building the system cannot raise and the start is on the admissible
        side of the stop (:meth:`LinearSystem.check_state`'s arithmetic): the arrays' entries
        finite, m > 0 (the mass matrix positive definite), omega and the delay finite and > 0.
        False when unsure: the caller then builds the system, which raises its own error. A
        sweep checks every point this way (~1 us instead of ~30 us).
        """
        if type(self) is not OneDOF:  # a subclass may build another system
            return False
        start = self._start_and_delay(x0, 1, 0)
        if start is None:
            return False
        x, delay = start
        entries = (
            self.m,
            self.c1,
            self.k1 + self.k2,
            self.k2 * self.y0,
            self.k2 * self.p,
            self.k2 * self.q,
            self.s,
            self.omega,
            delay,
        )
        if not (self.m > 0.0 and all(map(math.isfinite, entries))):
            return False
        if not (self.omega > 0.0 and delay > 0.0 and 0.0 <= self.R <= 1.0):
            return False
        return not self.s - x < -0.0  # the stop's gap, side +1, as check_state computes it

    def system(self) -> LinearSystem:
        """The model as a general :class:`LinearSystem` in force units (the engine's input)."""
        return LinearSystem(
            M=np.array([[self.m]]),
            C=np.array([[self.c1]]),
            K=np.array([[self.k1 + self.k2]]),
            f_cos=np.array([self.k2 * self.y0]),
            f_sin=np.zeros(1),
            omega=self.omega,
            stops=(Stop(dof=0, position=self.s, side=1, R=self.R),),
            G_x=np.array([[self.k2 * self.p]]),
            G_v=np.array([[self.k2 * self.q]]),
            delay=self.T,
            names=("x",),
        )
