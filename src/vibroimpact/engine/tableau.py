"""The Dormand-Prince 8(5,3) tableau with its 7th-order dense output, and the step control.

The coefficients are scipy's (``scipy.integrate._ivp.dop853_coefficients``, from Hairer's
DOP853): read from scipy at import so the engine never carries a hand-typed copy. The step-size
control constants are scipy's too (``scipy.integrate._ivp.rk``). Both engine twins read this
module (the kernels receive the arrays as arguments).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _d

__all__ = [
    "A",
    "B",
    "C",
    "E3",
    "E5",
    "D",
    "N_STAGES",
    "N_STAGES_EXTENDED",
    "ORDER",
    "ERROR_ORDER",
    "DENSE_POWER",
    "STAGE_SIDE",
    "SAFETY",
    "MIN_FACTOR",
    "MAX_FACTOR",
    "ERR_EXP",
    "PHASE_RANGE",
    "COS_TAYLOR",
    "SIN_TAYLOR",
    "STAGE_TERMS",
    "B_TERMS",
    "ERROR_TERMS",
    "DENSE_TERMS",
]

N_STAGES: int = _d.N_STAGES  # 12 stages for the step
N_STAGES_EXTENDED: int = _d.N_STAGES_EXTENDED  # 16 with the dense-output stages
ORDER: int = 8
ERROR_ORDER: int = 7
DENSE_POWER: int = _d.INTERPOLATOR_POWER  # 7 coefficient vectors per step

A = np.array(_d.A, dtype=float)  # (16, 16)
B = np.array(_d.B, dtype=float)  # (12,)
C = np.array(_d.C, dtype=float)  # (16,)
E3 = np.array(_d.E3, dtype=float)  # (13,)
E5 = np.array(_d.E5, dtype=float)  # (13,)
D = np.array(_d.D, dtype=float)  # (4, 16)
for _a in (A, B, C, E3, E5, D):
    _a.setflags(write=False)

#: side of the history lookup for each stage: the first stage (c = 0) takes the right limit at a
#: step boundary, the stages at c = 1 the left one. Interior stages (side 0) look up their own
#: time with no boundary tolerance: on a step only a few times longer than the tolerance
#: (4e-15 |t|, 1e-9 s at t = 3e5) the tolerance would carry them across the jump at the step's
#: end, and the error estimate of a tiny step would stay above 1 however short it got.
STAGE_SIDE = np.where(C >= 1.0, -1, np.where(C > 0.0, 0, 1))
STAGE_SIDE.setflags(write=False)

#: step-size control: h_new = h * clip(SAFETY * err ** ERR_EXP, MIN_FACTOR, MAX_FACTOR)
SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERR_EXP = -1.0 / (ERROR_ORDER + 1)

#: the forcing's phase by angle addition (:func:`.dynamics.stage_forcing`): a step with
#: |omega h| <= PHASE_RANGE takes cos and sin of its stages' angles from one sincos at its
#: midpoint and the small angles b = omega (c - 1/2) h (|b| <= PHASE_RANGE / 2 = 0.8) from the
#: Taylor polynomials below; a longer step calls libm at each stage. The built-in engines' steps
#: are at most a quarter of the forcing period (|omega h| <= pi / 2), so only a direct call
#: with a longer step takes the other path.
PHASE_RANGE = 1.6
#: (-1)^k / (2k)!, k = 1 .. 8 (the double nearest each): cos b to b^16. On |b| <= 0.8 the first
#: term left out, b^18 / 18!, is below 2.9e-18 (0.03 of 2^-53)
COS_TAYLOR = tuple((-1) ** k / math.factorial(2 * k) for k in range(1, 9))
#: (-1)^k / (2k + 1)!, k = 1 .. 8: sin b to b^17; the first term left out, b^19 / 19!, is below
#: 1.3e-19 on |b| <= 0.8 (b^17 / 17! itself is up to 6.3e-17, 0.57 of 2^-53: it is needed)
SIN_TAYLOR = tuple((-1) ** k / math.factorial(2 * k + 1) for k in range(1, 9))


def _span(rows: np.ndarray, trailing: bool = True) -> np.ndarray:
    """The terms a sum with the coefficient rows ``rows`` (p, m) takes: 0, then lo .. hi - 1.

    lo is the first column after 0 that is nonzero in some row, hi the end of the last such
    column (m if not ``trailing``): the zero coefficients between column 0 and lo and after
    hi - 1 are left out. With a nonzero first coefficient a sum without the terms 0 * K[i]
    has the same value, to the sign of a zero result (the sum of the terms kept: it does not
    depend on the K[i] left out); a zero inside the span stays a term. The kernels find the
    same span by scanning the coefficients (``_kernels.rk_step_dense``).
    """
    m = rows.shape[1]
    lo = 1
    while lo < m and not rows[:, lo].any():
        lo += 1
    hi = m
    while trailing and hi > lo and not rows[:, hi - 1].any():
        hi -= 1
    return np.concatenate([[0], np.arange(lo, hi)]).astype(np.intp)


#: the terms of stage s's sum A[s, :s] K[:s], s >= 1: the leading zeros after A[s, 0] left out
#: (DOP853's k2 .. k5 in the later stages: 87 terms instead of 120 over the 15 sums)
STAGE_TERMS = (np.zeros(0, np.intp),) + tuple(
    _span(A[s : s + 1, :s], trailing=False) for s in range(1, A.shape[0])
)
#: the terms of y_new = y + h B K[:12] (B is A[12, :12]: the kernels take y_new from stage 12)
B_TERMS = _span(B[None, :], trailing=False)
#: the terms of the error estimates E5 K[:13] and E3 K[:13] (one span for both)
ERROR_TERMS = _span(np.vstack([E5, E3]))
#: the terms of the dense-output rows D K[:16] (one span for the four rows; no trailing skip)
DENSE_TERMS = _span(D, trailing=False)
for _a in (*STAGE_TERMS, B_TERMS, ERROR_TERMS, DENSE_TERMS):
    _a.setflags(write=False)
