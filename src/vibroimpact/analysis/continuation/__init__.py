"""Pseudo-arclength continuation of periodic impact orbits: branches, bifurcations, grazing.

A periodic impact orbit solves the multiple-shooting equations F(z; p) = 0 of
:func:`~vibroimpact.analysis.find_periodic_orbit` (z = impact times and states just before
the impacts; F = the stop surfaces and the exact linear flights). Along a branch the unknowns are
x = (z, p), and a step of arclength ds solves

    F(z; p) = 0,   tau_a . (x - x_a) = ds          (pseudo-arclength condition)

from the tangent predictor x_a + ds tau_a (tau the unit null vector of [F_z, F_p]), by Newton's
method with F_z exact (matrix exponentials) and F_p by central differences. Unknowns are scaled
(times by the period, each state component by its amplitude on the orbit, the parameter by the
range asked for), so ``ds`` is in units of the parameter. The step size adapts to the Newton
iterations and to the turning of the tangent.

Special points along a branch are located between two accepted points by Brent's method on the
arclength within the step, each intermediate point being corrected onto the branch:

* fold: a real multiplier through +1, test det(M - I), together with the turning of the parameter
  (the parameter component of the tangent changes sign); a zero of det(M - I) without a turning
  point is reported as a 'branch_point';
* period doubling: a real multiplier through -1, test det(M + I);
* Neimark-Sacker: a complex pair through |mu| = 1, test prod_{i<j} (mu_i mu_j - 1) (the
  bialternate product), accepted only where a complex pair has |mu| = 1. It cannot happen for
  one degree of freedom: there det M = R^2 exp(-c P) < 1;
* grazing (the branch stops there): an interior local minimum of a gap touches its stop
  (:func:`~vibroimpact.analysis.gap_margin` = 0) or an incoming velocity v_minus = 0.

M is the saltation monodromy without the loop (:func:`~vibroimpact.analysis.monodromy`): the
folds, period doublings and grazings are those of the orbit family, which is the same with and
without the delay loop when T = P. With a loop and ``delayed=True`` the branch also records the
delayed spectrum (:func:`~vibroimpact.analysis.delayed_spectrum`: rate, spectral radii), and its
stability flags follow the rate; changes of that stability are reported as 'delayed_stability'
points, placed by linear interpolation of the rate (the rate comes from an iteration and is only
accurate to about 1e-4).

Layout: :mod:`.options` (:class:`ContinuationOptions`), :mod:`.corrector` (Newton, the
bordered tangent, the pseudo-arclength frame), :mod:`.family` (the shooting equations as a
function of parameters, the one-parameter problem), :mod:`.detection` (test functions and the
location of special points), :mod:`.results` (Branch, SpecialPoint, SpecialCurve and their
files), :mod:`.one_parameter` (:func:`continue_orbit`, :func:`continue_period_doubled`),
:mod:`.curves` (:func:`continue_special_point`).

:func:`continue_period_doubled` switches at a period doubling to the orbit with twice the period,
:func:`continue_special_point` follows a grazing, fold, period-doubling or Neimark-Sacker point in
two parameters.
"""

from .curves import continue_special_point
from .one_parameter import continue_orbit, continue_period_doubled
from .options import ContinuationOptions
from .results import (
    BRANCH_FORMAT,
    CURVE_FORMAT,
    Branch,
    BranchStatus,
    SpecialCurve,
    SpecialPoint,
    load_branch,
    load_curve,
)

__all__ = [
    "BRANCH_FORMAT",
    "CURVE_FORMAT",
    "BranchStatus",
    "SpecialPoint",
    "Branch",
    "SpecialCurve",
    "ContinuationOptions",
    "continue_orbit",
    "continue_period_doubled",
    "continue_special_point",
    "load_branch",
    "load_curve",
]
