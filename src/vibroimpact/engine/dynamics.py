"""The dynamics tables both engine twins read: modes, constraint solves, the packed model.

:class:`Dynamics` is the right-hand side in mass-normalised form (M^-1 applied once), with the
constraint matrices of each :class:`Mode` (G, M^-1 G^T, (G M^-1 G^T)^-1) computed once and
cached. The Python engine calls it directly; the compiled wrapper packs the same arrays
(:func:`pack_model`) and tabulates the same constraint matrices for every contact mode the
kernels may enter (:func:`contact_tables`), so both twins compute with the same bits.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import tableau as tb
from .arith import matvec
from .codes import MAX_CONTACTS

__all__ = [
    "Mode",
    "Dynamics",
    "Constraints",
    "pack_model",
    "contact_tables",
    "MAX_MODES",
    "forcing_phase",
    "stage_forcing",
    "delayed_matvec",
]

#: the most contact modes the compiled engine tabulates (a system with more than 29 stops gets
#: fewer stops at once than MAX_CONTACTS)
MAX_MODES = 4096

#: (G, M^-1 G^T, (G M^-1 G^T)^-1, the DOFs held at their stops) of a constrained mode
Constraints = tuple[np.ndarray, np.ndarray, np.ndarray, list[int]]

# the small angle's Taylor coefficients as plain floats (numba freezes them into the kernels)
_C2, _C4, _C6, _C8, _C10, _C12, _C14, _C16 = tb.COS_TAYLOR
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17 = tb.SIN_TAYLOR


def forcing_phase(omega: float, t: float, h: float) -> tuple[float, float, float]:
    """The forcing's phase at the midpoint of the step from t with length h.

    Parameters
    ----------
    omega : float
        The forcing frequency [rad/s].
    t, h : float
        The step's start and length [s].

    Returns
    -------
    ca, sa : float
        cos and sin of omega t_m (libm), t_m = fl(t + h / 2).
    r : float
        t + h / 2 - t_m: exact where |t| >= h / 2 (Fast2Sum), within ulp(h) else.

    Notes
    -----
    Compiled into the kernels from this source (``_kernels.rk_step_dense``), so both twins
    compute the same bits.
    """
    tm = t + 0.5 * h
    wt = omega * tm
    return math.cos(wt), math.sin(wt), (t - tm) + 0.5 * h


def stage_forcing(
    ca: float, sa: float, r: float, omega: float, h: float, cm: float
) -> tuple[float, float]:
    """The forcing's cos and sin at the stage t + (cm + 1/2) h, by angle addition.

    cos(a + b) = ca cb - sa sb, sin(a + b) = sa cb + ca sb, a = omega t_m
    (:func:`forcing_phase`), b = omega (cm h + r), cb and sb by Horner's scheme from the Taylor
    polynomials of :data:`.tableau.COS_TAYLOR` and :data:`.tableau.SIN_TAYLOR`; for
    |b| <= 0.8 (|omega h| <= :data:`.tableau.PHASE_RANGE`, cm = c - 1/2 in [-1/2, 1/2]).

    Parameters
    ----------
    ca, sa, r : float
        The step's phase (:func:`forcing_phase`).
    omega, h : float
        The forcing frequency and the step's length.
    cm : float
        The stage's node less one half, ``C[s] - 0.5``.

    Returns
    -------
    cw, sw : float
        cos and sin of omega (t + C[s] h).

    Notes
    -----
    Error bound (u = 2^-53, the unit roundoff; |b| <= 0.8): the Taylor remainders are below
    0.03 u (cos) and 0.001 u (sin), the terms alternate and decrease. Horner's rounding,
    counting u per operation and the coefficients' own rounding: |cb - cos b| <= 1.31 u
    (z = b^2, z P and P = -1/2 + z (..): 2.56 u relative on |z P| <= 0.31, plus u / 2 for
    1 + z P) and |sb - sin b| <= 0.88 u (4.6 u relative on |b z P| <= 0.083, plus u / 2). The
    angle addition adds at most 3 u / 2 per value, libm's ca, sa (below 1 ulp) and the rounding
    of b (about 4 u |b|) about 2 u more: about 6 u absolute in all beside the rounding of the
    phase omega t_m itself, ulp(omega t_m) / 2. libm on the stage's own rounded argument
    fl(omega fl(t + C h)) errs by ulp(omega t_s) / 2 + |omega| ulp(t_s) / 2 + u / 2: the
    same leading term and a second one of its size (about u |omega t|); the angle addition is
    no less accurate once |omega t| exceeds about 10 rad, and within a few u (of the forcing
    amplitude) before. No fused multiply-add: numba compiles without fast-math, and Python's
    floats round each operation, so the two twins get the same bits.
    """
    b = omega * (cm * h + r)
    z = b * b
    cb = 1.0 + z * (
        _C2 + z * (_C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (_C14 + z * _C16))))))
    )
    sb = b + b * (
        z
        * (
            _S3
            + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11 + z * (_S13 + z * (_S15 + z * _S17))))))
        )
    )
    return ca * cb - sa * sb, sa * cb + ca * sb


def delayed_matvec(M: np.ndarray, d: np.ndarray) -> np.ndarray:
    """M d for the delayed coupling (MGx or MGv), each row summed over its nonzero entries.

    Row i is -0.0 + M[i, k] d[k] + ... over the k with M[i, k] != 0, left to right (-0.0 is
    the identity of the addition: the sum of those products, the first one exact). The terms
    of the zero coefficients are left out, so the components of the delayed state that no
    nonzero coefficient multiplies are never read: the kernels' stages do not look them up
    (``_kernels.rk_step_dense``; DOF 2's velocity only in the paper's 2-DOF model). Beside
    :func:`.arith.matvec` this differs only where a row's sum is a zero (its sign) and
    where a left-out term would be non-finite.

    Parameters
    ----------
    M : ndarray, shape (n, n)
        The coefficients.
    d : ndarray, shape (n,)
        The differences x - x(t - T) (or of the velocities).

    Returns
    -------
    ndarray, shape (n,)
    """
    with np.errstate(invalid="ignore", over="ignore"):
        terms = np.where(M != 0.0, M * d[None, :], -0.0)
    return np.add.accumulate(np.concatenate([np.full((M.shape[0], 1), -0.0), terms], axis=1),
                             axis=1)[:, -1]  # fmt: skip


@dataclass(frozen=True)
class Mode:
    """What holds the system at an instant.

    Attributes
    ----------
    contact : frozenset of int
        The stops a mass rests on.
    stuck : frozenset of int
        The friction elements sticking.
    slip : tuple of int
        The slip direction of each friction element (+1 / -1; ignored while it sticks).
    """

    contact: frozenset[int]
    stuck: frozenset[int]
    slip: tuple[int, ...]


class Dynamics:
    """The right-hand side in mass-normalised form, with its constraint solves cached by mode.

    Parameters
    ----------
    system : LinearSystem
        The system to integrate.
    """

    def __init__(self, system: Any) -> None:
        n = system.n_dof
        self.n = n
        Minv = np.linalg.inv(system.M)
        self.Minv = Minv
        self.MC = Minv @ system.C
        self.MK = Minv @ system.K
        self.fc = Minv @ system.f_cos
        self.fs = Minv @ system.f_sin
        self.MGx = Minv @ system.G_x
        self.MGv = Minv @ system.G_v
        self.omega = system.omega
        self.T = system.delay
        self.stops = system.stops
        self.fric = system.friction
        self.W = np.array([el.direction(n) for el in self.fric]).reshape(len(self.fric), n)
        self.f = np.array([el.f for el in self.fric])
        self.MW = (Minv @ self.W.T).T if len(self.fric) else np.zeros((0, n))
        self._cache: dict = {}

    def constraints(self, mode: Mode) -> Constraints | None:
        """The constraint matrices of ``mode`` (None: nothing holds), cached.

        Parameters
        ----------
        mode : Mode
            The contacts and the sticking friction elements.

        Returns
        -------
        tuple or None
            ``(G, MGt, Sinv, fixed)``: the constraint rows (contacts in ascending stop order,
            then the stuck elements), M^-1 G^T, (G M^-1 G^T)^-1 and the DOFs resting on stops.
        """
        key = (mode.contact, mode.stuck)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        rows = []
        for j in sorted(mode.contact):
            g = np.zeros(self.n)
            g[self.stops[j].dof] = 1.0
            rows.append(g)
        for e in sorted(mode.stuck):
            rows.append(self.W[e])
        if not rows:
            out = None
        else:
            G = np.array(rows)
            MGt = self.Minv @ G.T
            S = G @ MGt
            fixed = [self.stops[j].dof for j in sorted(mode.contact)]
            out = (G, MGt, np.linalg.inv(S), fixed)
        self._cache[key] = out
        return out

    def accel(
        self,
        t: float,
        x: np.ndarray,
        v: np.ndarray,
        xd: np.ndarray | None,
        vd: np.ndarray | None,
        loop: bool,
        mode: Mode,
        forcing: tuple[float, float] | None = None,
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Acceleration and constraint forces at one instant.

        Parameters
        ----------
        t : float
            Time.
        x, v : ndarray, shape (n,)
            Displacements and velocities.
        xd, vd : ndarray, shape (n,), or None
            The delayed state (read only if ``loop``).
        loop : bool
            Whether the delay loop acts.
        mode : Mode
            The contacts and sticking elements.
        forcing : tuple of float, optional
            cos and sin of the forcing's phase omega t, from :func:`stage_forcing` (a step's
            stage); None: libm's on omega t.

        Returns
        -------
        a : ndarray, shape (n,)
            The acceleration.
        lam : ndarray or None
            The constraint forces (contacts first, then stuck elements); None if free.
        """
        if forcing is None:
            wt = self.omega * t
            cw, sw = math.cos(wt), math.sin(wt)
        else:
            cw, sw = forcing
        a = self.fc * cw + self.fs * sw
        a = a - matvec(self.MC, v) - matvec(self.MK, x)
        if loop:
            a = a + delayed_matvec(self.MGx, x - xd) + delayed_matvec(self.MGv, v - vd)
        for e in range(len(self.fric)):
            if e not in mode.stuck:
                a = a - (self.f[e] * mode.slip[e]) * self.MW[e]
        con = self.constraints(mode)
        if con is None:
            return a, None
        G, MGt, Sinv, fixed = con
        lam = matvec(-Sinv, matvec(G, a))
        a = a + matvec(MGt, lam)
        for d in fixed:
            a[d] = 0.0
        return a, lam


def pack_model(dyn: Dynamics) -> np.ndarray:
    """The kernels' model matrix ``MD = [MC | MK | MGx | MGv | fc | fs]``, shape (n, 4 n + 2).

    Parameters
    ----------
    dyn : Dynamics
        The tables of the system.

    Returns
    -------
    ndarray
        C-contiguous, the same bits as ``dyn``'s arrays.
    """
    MD = np.hstack([dyn.MC, dyn.MK, dyn.MGx, dyn.MGv, dyn.fc[:, None], dyn.fs[:, None]])
    return np.ascontiguousarray(MD, dtype=float)


def contact_tables(system: Any, dyn: Dynamics) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The contact modes the kernels may enter, and their constraint matrices.

    Every set of at most :data:`~.codes.MAX_CONTACTS` stops on distinct DOFs (stops 0 .. 61
    only: a mode is a bit mask; the sets of one more stop only while there are at most
    :data:`MAX_MODES` in all), with the matrices of :meth:`Dynamics.constraints` (the same
    call, so the same bits). A mode outside the table hands the run back to the Python engine.

    Parameters
    ----------
    system : LinearSystem
        The system (its stops).
    dyn : Dynamics
        Its tables.

    Returns
    -------
    masks : ndarray of int64, shape (n_modes,)
        The modes' bit masks, sorted; 0 (the free mode) first.
    CT : ndarray, shape (n_modes, cm, 2 n + cm)
        ``CT[slot, r]`` = [G row r | MGt column r | -Sinv row r].
    CI : ndarray of int64, shape (n_modes, 1 + 2 cm)
        ``CI[slot]`` = [nc, stops (ascending), their DOFs] (:func:`._kernels._constrain`).
    """
    stops = system.stops
    ns = len(stops)
    n = system.n_dof
    cm = max(1, min(MAX_CONTACTS, ns))
    modes = [(0, (), None)]
    if ns <= 62:
        total = 0
        for size in range(1, min(MAX_CONTACTS, ns) + 1):
            total += math.comb(ns, size)
            if total > MAX_MODES:
                break  # many stops: fewer stops at once (62 stops: at most 2)
            for sub in itertools.combinations(range(ns), size):
                if len({stops[j].dof for j in sub}) < size:
                    continue  # S singular: the Python engine raises there
                try:
                    con = dyn.constraints(Mode(frozenset(sub), frozenset(), ()))
                except np.linalg.LinAlgError:  # pragma: no cover - distinct DOFs: S = M^-1 block
                    continue
                modes.append((sum(1 << j for j in sub), sub, con))
    modes.sort(key=lambda m: m[0])
    masks = np.array([m[0] for m in modes], dtype=np.int64)
    CT = np.zeros((len(modes), cm, 2 * n + cm))
    CI = np.zeros((len(modes), 1 + 2 * cm), dtype=np.int64)
    for slot, (_, sub, con) in enumerate(modes):
        if con is None:
            continue
        G, MGt, Sinv, fixed = con
        nc = len(sub)
        CI[slot, 0] = nc
        CI[slot, 1 : 1 + nc] = sorted(sub)
        CI[slot, 1 + cm : 1 + cm + nc] = fixed
        CT[slot, :nc, :n] = G
        CT[slot, :nc, n : 2 * n] = MGt.T
        CT[slot, :nc, 2 * n : 2 * n + nc] = -Sinv
    return masks, CT, CI
