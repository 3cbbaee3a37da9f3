"""The paper's formulas exactly as printed, typos included.

They are kept to show, in the tests and the report, that each typo matters: the corrected
formulas live in :mod:`vibroimpact.analysis.closed_form` (eqs. 3-6) and
:mod:`vibroimpact.analysis.characteristic` (eqs. 15-16); ``docs/corrections.md`` derives each
correction.
"""

from __future__ import annotations

import math

from ..analysis.characteristic import quadratic_roots
from ..analysis.closed_form import OscillatorCoefficients

__all__ = ["F1", "LM", "v_minus", "characteristic_roots"]


def F1(co: OscillatorCoefficients) -> float:
    """Eq. (3) as printed: P0 / sqrt((alpha^2 - omega^2) + c^2 omega^2) (the square is missing)."""
    return co.P0 / math.sqrt((co.alpha**2 - co.omega**2) + co.c**2 * co.omega**2)


def LM(co: OscillatorCoefficients, k: int, F1: float) -> tuple[float, float]:
    """Eq. (6) exactly as printed (given F1): (L, M)."""
    c, R, w = co.c, co.R, co.omega
    lam = math.sqrt(co.alpha**2 - 0.25 * c**2)
    beta = math.pi * k / w
    ph = 2.0 * beta * lam
    den = 2.0 * math.cos(ph) - math.exp(beta * c) - math.exp(-beta * c)
    L = (
        -0.5 * c * (R + 1.0) * math.sin(ph)
        + lam * ((R - 1.0) * math.cos(ph) + math.exp(beta * c) - R * math.exp(-beta * c))
    ) / (lam * F1 * w * den)
    M = (R + 1.0) * math.sin(ph) / (lam * F1 * den)
    return L, M


def v_minus(s: float, F1: float, L: float, M: float) -> tuple[float, float]:
    """Eq. (5) as printed: the two roots (+, -) for x'_-."""
    r = math.sqrt(L**2 * (1.0 - s**2 / F1**2) + M**2)
    return ((s / F1) * M + r) / (L**2 + M**2), ((s / F1) * M - r) / (L**2 + M**2)


def characteristic_roots(b2: float, b1: float, b0: float) -> tuple[complex, complex]:
    """Eq. (15) exactly as printed: b1 gamma^2 + b1 gamma + b0 = 0 (b2 unused: the typo)."""
    del b2
    return quadratic_roots(b1, b1, b0)
