"""Analyses of the paper's models.

Closed-form orbits (eqs. 3-6), equivalent linearisation (eq. 8), stability (eqs. 15-16, the
exact impact map, the delayed spectrum), numerical orbits by shooting, continuation, grazing,
settling times and loop design; and of a user's own model (:mod:`.general`: orbits,
multipliers, continuation and delayed stability of a GeneralModel, loaded on first use).
"""

from typing import TYPE_CHECKING, Any

from .characteristic import (
    ImpactMapStability,
    PaperStability,
    exact_impact_map,
    impact_map_jacobian,
    impact_map_multipliers_closed_form,
    paper_characteristic,
    paper_characteristic_from_orbit,
)
from .closed_form import (
    ClosedFormOrbit,
    OscillatorCoefficients,
    periodic_orbit_closed_form,
    periodic_orbit_from_coefficients,
)
from .continuation import (
    Branch,
    BranchStatus,
    ContinuationOptions,
    SpecialCurve,
    SpecialPoint,
    continue_orbit,
    continue_period_doubled,
    continue_special_point,
    load_branch,
    load_curve,
)
from .delayed import DelayedSpectrum, delayed_spectrum, linearised_response
from .design import (
    LoopDesign,
    LoopOptimum,
    StabilityChart,
    contraction_rate,
    design_loop,
    load_chart,
    optimal_loop,
    paper_loop_coefficients,
    rate_with_error,
    stability_chart,
)
from .flow import LinearFlow
from .grazing import Approach, closest_approach, find_grazing
from .linearisation import (
    EquivalentLinear,
    dde_root_near_resonance,
    equivalent_linearisation,
    periodic_orbit_linearised,
)
from .measure import measured_contraction, measured_multipliers, measured_rate
from .orbits import (
    PeriodicOrbit,
    find_periodic_orbit,
    floquet_multipliers,
    gap_margin,
    monodromy,
    orbit_from_shooting,
    saltation_matrix,
    section_map_jacobian,
)
from .settling import SettlingTime, settling_time

if TYPE_CHECKING:
    from .general import (
        GeneralBranch,
        GeneralOrbit,
        GeneralSpecialPoint,
        continue_general_orbit,
        find_general_orbit,
        general_delayed_spectrum,
        general_monodromy,
    )

#: Names of analysis.general, imported on first use: it needs sympy, which the rest does not.
_GENERAL = (
    "GeneralOrbit",
    "find_general_orbit",
    "general_monodromy",
    "GeneralBranch",
    "GeneralSpecialPoint",
    "continue_general_orbit",
    "general_delayed_spectrum",
    "DDEOrbit",
    "find_dde_orbit",
    "refine_dde_orbit",
    "dde_orbit_spectrum",
)


def __getattr__(name: str) -> Any:
    if name in _GENERAL:
        from . import general

        return getattr(general, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "Branch",
    "BranchStatus",
    "SpecialCurve",
    "SpecialPoint",
    "continue_orbit",
    "continue_period_doubled",
    "continue_special_point",
    "load_branch",
    "load_curve",
    "ContinuationOptions",
    "StabilityChart",
    "LoopDesign",
    "stability_chart",
    "load_chart",
    "optimal_loop",
    "paper_loop_coefficients",
    "contraction_rate",
    "rate_with_error",
    "design_loop",
    "LoopOptimum",
    "SettlingTime",
    "settling_time",
    "LinearFlow",
    "GeneralOrbit",
    "find_general_orbit",
    "general_monodromy",
    "GeneralBranch",
    "GeneralSpecialPoint",
    "continue_general_orbit",
    "general_delayed_spectrum",
    "find_grazing",
    "closest_approach",
    "Approach",
    "PeriodicOrbit",
    "find_periodic_orbit",
    "floquet_multipliers",
    "monodromy",
    "orbit_from_shooting",
    "saltation_matrix",
    "section_map_jacobian",
    "gap_margin",
    "DelayedSpectrum",
    "delayed_spectrum",
    "linearised_response",
    "measured_contraction",
    "measured_multipliers",
    "measured_rate",
    "ClosedFormOrbit",
    "OscillatorCoefficients",
    "periodic_orbit_closed_form",
    "periodic_orbit_from_coefficients",
    "EquivalentLinear",
    "equivalent_linearisation",
    "dde_root_near_resonance",
    "periodic_orbit_linearised",
    "PaperStability",
    "ImpactMapStability",
    "paper_characteristic",
    "paper_characteristic_from_orbit",
    "impact_map_multipliers_closed_form",
    "exact_impact_map",
    "impact_map_jacobian",
]
