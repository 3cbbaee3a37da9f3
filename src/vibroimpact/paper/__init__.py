"""The paper's two case studies as presets, and its published values.

Awrejcewicz and Tomczak, "One- and two-degree-of-freedom vibro-impact dynamics control":
section 3.2 (1-DOF) and section 4 (2-DOF).
"""

from __future__ import annotations

from typing import Any

from ..errors import ParameterError
from ..models import OneDOF, TwoDOF

__all__ = ["PRESETS", "PUBLISHED", "preset"]

PRESETS: dict[str, Any] = {
    # section 3.2: m = 1, c1 = 0.02, k1 = 7, k2 = 1, omega/alpha = 0.99, y0 = 0.01, R = 0.65,
    # s = 0.0005, p = 0, q = -0.01 (with the loop), mu = 1e-6
    "paper-1dof": OneDOF(
        m=1.0,
        c1=0.02,
        k1=7.0,
        k2=1.0,
        y0=0.01,
        omega_ratio=0.99,
        R=0.65,
        s=0.0005,
        p=0.0,
        q=0.0,
        k=1,
        mu=1e-6,
    ),
    # section 4: m1 = 1, m2 = 0.36, c1 = c2 = 0.05, f = 0, k1 = 0.64, k2 = 0.36, P0 = 0.1,
    # omega = 0.8, R = 0.65, s = 0.28, p = 0, q = -0.05 (with the loop), mu = 1e-3
    "paper-2dof": TwoDOF(
        m1=1.0,
        m2=0.36,
        c1=0.05,
        c2=0.05,
        f=0.0,
        k1=0.64,
        k2=0.36,
        P0=0.1,
        omega=0.8,
        R=0.65,
        s=0.28,
        p=0.0,
        q=0.0,
        k=1,
        mu=1e-3,
    ),
}

#: The paper's published numbers (the only literals copied from it), with where they stand.
PUBLISHED: dict[str, dict[str, Any]] = {
    "1dof.q_loop": {"value": -0.01, "where": "section 3.2"},
    "1dof.settling_time.no_loop": {"value": 42.5, "where": "section 3.2, fig. 3a"},
    "1dof.settling_time.loop": {"value": 38.0, "where": "section 3.2, fig. 3b"},
    "1dof.abs_gamma.no_loop": {"value": 0.635, "where": "section 3.2"},
    "1dof.abs_gamma.loop": {"value": 0.574, "where": "section 3.2"},
    "2dof.q_loop": {"value": -0.05, "where": "section 4"},
    "2dof.settling_time.no_loop.m2": {"value": 85.5, "where": "section 4, fig. 8a"},
    "2dof.settling_time.no_loop.m1": {"value": 77.5, "where": "section 4, fig. 8a"},
    "2dof.settling_time.loop.m2": {"value": 70.8, "where": "section 4, fig. 8b"},
    "2dof.settling_time.loop.m1": {"value": 68.5, "where": "section 4, fig. 8b"},
}


def preset(name: str, **overrides: Any):
    """A preset model with parameters overridden by name.

    >>> preset("paper-1dof", q=-0.01).q
    -0.01
    """
    if name not in PRESETS:
        raise ParameterError("preset", name, "must be one of: " + ", ".join(sorted(PRESETS)))
    return PRESETS[name].replace(**overrides) if overrides else PRESETS[name]
