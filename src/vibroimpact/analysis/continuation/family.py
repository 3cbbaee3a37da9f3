"""The orbit family and the one-parameter problem.

The shooting equations F(z; p) of one impact sequence as a function of model parameters, and
the one-parameter problem (z, p) -> F that a branch continues.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...errors import NoOrbitError, ParameterError, check_real
from ..delayed import delayed_spectrum
from ..flow import LinearFlow
from ..orbits import PeriodicOrbit, monodromy, orbit_from_shooting
from ..shooting import shooting_residual, sorted_multipliers
from .corrector import ArclengthProblem
from .detection import Node, test_values

__all__ = [
    "FastFlow",
    "OrbitFamily",
    "OrbitProblem",
    "model_values",
    "check_parameter",
    "state_scale",
    "z_of",
    "frozen",
]


def frozen(a: Any) -> np.ndarray:
    """Return ``a`` as a read-only array."""
    a = np.array(a)
    a.setflags(write=False)
    return a


def model_values(model: Any, names: tuple[str, ...]) -> tuple[float, ...]:
    """Return the values of the parameters ``names`` of ``model`` (omega_ratio, omega derived).

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The model.
    names : tuple of str
        Parameter names.

    Returns
    -------
    tuple of float
        Their values, checked finite.
    """
    out = []
    for name in names:
        v = getattr(model, name, None)
        if v is None and name == "omega_ratio" and hasattr(model, "alpha"):
            v = model.omega / model.alpha
        if v is None and name == "omega" and hasattr(model, "w"):
            v = model.omega
        out.append(check_real(name, v))
    return tuple(out)


def check_parameter(model: Any, name: str) -> None:
    """Raise :class:`ParameterError` unless ``name`` is a real parameter of ``model``.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The model.
    name : str
        The parameter to continue in.
    """
    if not hasattr(model, "replace") or not hasattr(model, "parameter_names"):
        raise ParameterError(
            "model", type(model).__name__, "must be a model with named parameters (OneDOF, TwoDOF)"
        )
    names = model.parameter_names()
    if name not in names or name in ("k",):
        valid = ", ".join(n for n in names if n != "k")
        raise ParameterError("parameter", name, f"must be a real model parameter: {valid}")


class FastFlow(LinearFlow):
    """LinearFlow with exp(A dt) from the eigendecomposition of A when it is well conditioned.

    scipy's expm on tiny matrices can be very slow under BLAS thread contention.
    """

    def __init__(self, system: Any) -> None:
        super().__init__(system)
        lam, V = np.linalg.eig(self.A)
        self._ev = (lam, V, np.linalg.inv(V)) if np.linalg.cond(V) < 1e4 else None

    def E(self, dt: float) -> np.ndarray:
        """Return exp(A dt), shape (2 n, 2 n)."""
        if self._ev is None:
            return super().E(dt)
        lam, V, Vinv = self._ev
        return np.real((V * np.exp(lam * dt)) @ Vinv)


def state_scale(orbit: PeriodicOrbit) -> np.ndarray:
    """Return the amplitude of each state component over one period (the unknowns' scale)."""
    ts = orbit.t[0] + np.linspace(0.0, orbit.period, 129)[:-1]
    amp = np.max(np.abs(orbit.state(ts)), axis=0)
    return np.maximum(amp, 1e-9 * max(float(np.max(amp)), 1e-300))


def z_of(orbit: PeriodicOrbit) -> np.ndarray:
    """Return the shooting unknowns (impact times, states before the impacts) of ``orbit``."""
    return np.concatenate([np.asarray(orbit.t, float), np.asarray(orbit.y_minus, float).ravel()])


class OrbitFamily:
    """F(z; p) for one impact sequence and k, with the model rebuilt at each parameter value.

    Parameters
    ----------
    model : OneDOF or TwoDOF
        The model; the parameters ``names`` are replaced by each value asked for.
    names : tuple of str
        The varied parameters.
    k : int
        Excitation periods per orbit period.
    seq : tuple of int
        The impact sequence.
    """

    def __init__(self, model: Any, names: tuple[str, ...], k: int, seq: tuple[int, ...]) -> None:
        self.model, self.names, self.k, self.seq = model, tuple(names), int(k), tuple(seq)
        self._cache: dict[tuple[float, ...], tuple] = {}
        sysm = model.system()
        self.n = sysm.n_dof
        self.dim = 2 * self.n
        self.m = len(self.seq)
        self.nz = self.m * (1 + self.dim)

    def at(self, values: Any) -> tuple[Any, Any, FastFlow, float]:
        """Return (model, system, flow, period) at the parameter ``values``."""
        key = tuple(float(v) for v in values)
        hit = self._cache.get(key)
        if hit is None:
            model = self.model.replace(**dict(zip(self.names, key, strict=True)))
            system = model.system()
            flow = FastFlow(system)
            period = 2 * math.pi * self.k / system.omega
            hit = (model, system, flow, period)
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = hit
        return hit

    def F(self, z: np.ndarray, values: Any) -> tuple[np.ndarray, np.ndarray]:
        """Return the shooting equations and dF/dz at ``values``."""
        _, _, flow, period = self.at(values)
        return shooting_residual(z, flow, self.seq, period)

    def dF_dp(self, z: np.ndarray, values: Any, i: int, h: float) -> np.ndarray:
        """Return dF/dp_i by central differences (one-sided at the edge of a valid range)."""
        vals = list(values)
        try:
            up = list(vals)
            up[i] += h
            lo = list(vals)
            lo[i] -= h
            return (self.F(z, up)[0] - self.F(z, lo)[0]) / (2 * h)
        except (ParameterError, NoOrbitError):
            pass
        for sgn in (1.0, -1.0):
            try:
                up = list(vals)
                up[i] += sgn * h
                return sgn * (self.F(z, up)[0] - self.F(z, vals)[0]) / h
            except (ParameterError, NoOrbitError):
                continue
        raise NoOrbitError(f"cannot vary {self.names[i]} around {vals[i]!r}")

    def orbit(self, z: np.ndarray, values: Any, *, margin: bool = True) -> PeriodicOrbit:
        """Return the PeriodicOrbit of a solution ``z`` at ``values``."""
        _, system, flow, period = self.at(values)
        return orbit_from_shooting(
            system, flow, self.k, self.seq, z, period, margin=margin, info={"from": "continuation"}
        )


class OrbitProblem(ArclengthProblem):
    """The one-parameter problem: x = (z, p) scaled, r(x) = F(z; p).

    Parameters
    ----------
    family : OrbitFamily
        With one parameter name.
    zscale : ndarray, shape (nz,)
        Scale of each shooting unknown.
    pscale : float
        Scale of the parameter.
    delayed : bool
        Compute the delayed spectrum at each node (when the system has a loop with T = P).
    N_cheb : int
        Chebyshev degree of the delayed spectrum.
    """

    def __init__(
        self, family: OrbitFamily, zscale: Any, pscale: float, delayed: bool, N_cheb: int
    ) -> None:
        self.fam = family
        self.Dz = np.asarray(zscale, float)
        self.Dp = float(pscale)
        self.D = np.append(self.Dz, self.Dp)
        self.N = family.nz + 1
        self.delayed = delayed
        self.N_cheb = N_cheb

    def unscale(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """Return (z, p) of the scaled unknowns ``x``."""
        X = x * self.D
        return X[:-1], float(X[-1])

    def scale(self, z: np.ndarray, p: float) -> np.ndarray:
        """Return the scaled unknowns of (z, p)."""
        return np.append(z, p) / self.D

    def rj(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return F and its Jacobian in the scaled unknowns."""
        z, p = self.unscale(x)
        F, Jz = self.fam.F(z, (p,))
        Fp = self.fam.dF_dp(z, (p,), 0, 1e-7 * self.Dp)
        return F, np.hstack([Jz * self.Dz, (Fp * self.Dp)[:, None]])

    def param(self, x: np.ndarray) -> float:
        """Return the parameter value of ``x``."""
        return float(x[-1] * self.Dp)

    def node(self, x: np.ndarray, T: np.ndarray, arclength: float) -> Node:
        """Return the branch point at ``x``: orbit, multipliers, delayed spectrum, tests."""
        z, p = self.unscale(x)
        orbit = self.fam.orbit(z, (p,))
        M = monodromy(orbit, self.fam.at((p,))[2])
        mu = sorted_multipliers(M)
        spec = None
        system = orbit.system
        if (
            self.delayed
            and system.has_loop
            and math.isclose(system.delay, orbit.period, rel_tol=1e-10)
        ):
            spec = delayed_spectrum(orbit, N=self.N_cheb, n_show=4)
        test = test_values(orbit, M, mu, float(T[-1]))
        return Node(x=x, T=T, s=arclength, p=p, orbit=orbit, mu=mu, spec=spec, test=test)
