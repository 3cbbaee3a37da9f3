"""Periodic orbits, Floquet multipliers, continuation and delayed stability of general models.

The analysis of a :class:`~vibroimpact.models.general.GeneralModel` (issue 12), standing on
its own (it does not run the engines): the model's equations are differentiated with sympy
(:mod:`.equations`), the flow between events is integrated with its variational equations by
DOP853 with saltation matrices at the events (:mod:`.flow`), orbits are found by Newton
multiple shooting over the event sequence (:mod:`.orbits`), followed in any parameter with
fold / period-doubling / Neimark-Sacker / grazing detection (:mod:`.continuation`), and their
stability under the delays is the spectrum of the linearised delayed hybrid system by
Chebyshev collocation (:mod:`.delayed`); orbits and multipliers for delays that are not
multiples of the period by piecewise collocation of the delay equation (:mod:`.dde_orbit`);
their files, with the model's equations inside, in :mod:`.files` (read by ``vi.load``).
See docs/general-analysis.md.
"""

from .continuation import GeneralBranch, GeneralSpecialPoint, continue_general_orbit
from .dde_orbit import (
    DDEOrbit,
    DDESpectrum,
    dde_orbit_spectrum,
    find_dde_orbit,
    refine_dde_orbit,
)
from .delayed import general_delayed_spectrum
from .equations import ModelEquations
from .files import (
    load_dde_orbit,
    load_general_branch,
    load_general_orbit,
    save_general_branch_csv,
)
from .flow import GeneralFlow
from .orbits import GeneralOrbit, GeneralShooting, find_general_orbit, general_monodromy

__all__ = [
    "ModelEquations",
    "GeneralFlow",
    "GeneralOrbit",
    "GeneralShooting",
    "find_general_orbit",
    "general_monodromy",
    "GeneralBranch",
    "GeneralSpecialPoint",
    "continue_general_orbit",
    "general_delayed_spectrum",
    "DDEOrbit",
    "DDESpectrum",
    "find_dde_orbit",
    "dde_orbit_spectrum",
    "refine_dde_orbit",
    "load_general_orbit",
    "load_general_branch",
    "load_dde_orbit",
    "save_general_branch_csv",
]
