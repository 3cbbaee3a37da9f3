"""The Dormand-Prince 8(5,3) tableau with its 7th-order dense output.

The coefficients are scipy's (``scipy.integrate._ivp.dop853_coefficients``, from Hairer's
DOP853): read from scipy at import so the engine never carries a hand-typed copy.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _d

__all__ = ["A", "B", "C", "E3", "E5", "D", "N_STAGES", "N_STAGES_EXTENDED", "ORDER", "DENSE_POWER"]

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
