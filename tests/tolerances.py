"""The tolerances of the engine tests, named and justified in one place.

Where a tolerance comes from the integrator it is given as a factor in units of the requested
``rtol`` (the tests multiply it by the rtol they ask for), so it scales with what was asked and
the reason for its size is the factor's. The others are absolute or relative bounds of rounding
and of the event location, each with its reason.
"""

from __future__ import annotations

# --- the engine against the solve_ivp reference (vibroimpact.engine.reference) -----------------

#: The tolerances both integrators are asked for in the comparisons.
REFERENCE_RTOL = 1e-11
REFERENCE_ATOL = 1e-14

#: Impact times agree to ``IMPACT_TIME * rtol`` seconds. Both methods keep their local error
#: below rtol |y| per step; over the tens of impacts and ~1e3 steps of a 60-120 s run the
#: errors add to ~10 rtol in the impact times (the reference's own spread between rtol 1e-11 and
#: 1e-12 is ~20 rtol). 100 leaves a margin of five; a wrong side of a jump in the history, an
#: ignored kick or loop gain gives errors of 1e-4 s or more, 1e7 times this bound at 1e-11.
IMPACT_TIME = 100.0

#: Impact velocities v_minus agree relatively to ``IMPACT_VELOCITY_REL * rtol`` and absolutely to
#: ``IMPACT_VELOCITY_ABS * rtol``: an error dt in the impact time moves v_minus by a dt (the
#: acceleration a ~ 1e-1 .. 1 at the paper's parameters), and slow impacts (v_minus ~ 1e-3)
#: amplify the relative error: 1e4 rtol relative covers the slowest impacts of these runs.
IMPACT_VELOCITY_REL = 1e4
IMPACT_VELOCITY_ABS = 10.0

#: Dense states agree to ``STATE_X * rtol`` in x and ``STATE_V * rtol`` in v (absolute, for
#: responses of amplitude <= 1): the impact-time error of IMPACT_TIME rtol shifts x by
#: v dt (|v| < 1) and v by the restitution jump (1 + R) v_minus over a window dt, whose effect
#: on samples next to an impact is up to ten times that of x.
STATE_X = 100.0
STATE_V = 1000.0

#: A change of the model (a kick, a loop gain on one mass) is called visible when it moves the
#: reference's impact times or states by at least ``VISIBLE`` times the comparison bound above:
#: a test that compares a run with its reference can then fail if the engine ignores it.
VISIBLE = 1e3

# --- the engine against closed forms (tests/analytic/test_engine_closed_forms.py) -------------

#: Free flight of the 1-DOF model over ~18 periods against the matrix exponential, in units of
#: rtol (absolute, response of amplitude ~0.06): observed 0.42 rtol at rtol 1e-11.
FREE_FLIGHT_1DOF = 1.0

#: The same for the 2-DOF model over 60 s (amplitudes ~0.1-1, two modes): observed 2.9 rtol.
FREE_FLIGHT_2DOF = 10.0

#: The first delay interval (an ODE with the constant history's extra force) over one period T
#: (amplitude ~0.01): observed 0.032 rtol at rtol 1e-12.
FIRST_DELAY = 0.1

#: Convergence: the impact-time error at the tighter rtol stays below this many rtol (1: the
#: tolerance is honoured in the impact times over 20 s of the paper's 1-DOF run).
IMPACT_TIME_PER_RTOL = 1.0

# --- properties of every run (tests/property) --------------------------------------------------

#: How far a mass may be found past its stop at dense samples (absolute, in length units). At
#: rtol 1e-9 .. 1e-10 the interpolant's error is below 1e-12 for the amplitudes drawn
#: (<= 1); an impact located on the wrong side of a step leaves penetrations of v h ~ 1e-4.
PENETRATION = 1e-10

#: Relative rounding of v_plus = -R v_minus (one multiplication: a few ulps; 1e-12 is 1e4 ulps).
RESTITUTION = 1e-12

#: Relative growth of the kinetic energy of the impacting DOF across an impact that is allowed,
#: from the left and right limits of the dense output (rounding of v^2 and the lookup: 1e-9 is
#: far above it, far below the R^2 <= 1 loss an extra impact or a wrong side would break).
ENERGY_GAIN = 1e-9

#: While a friction element sticks, its relative velocity is held at zero by the constrained
#: update; what remains is rounding of velocities of size <= 1: 1e-12 absolute.
STICK_VELOCITY = 1e-12

#: While a 1-DOF mass rests on its stop, the net force must press it there to within this
#: fraction of the force scale (the release is located to ~1e-12 s, rounding is 1e-16).
PRESSED_FORCE = 1e-9

#: A run that does not reach t_end is tolerated only if it covered this fraction of its span ...
MIN_COVERED = 0.9
#: ... and in at most this fraction of the examples drawn (observed: 0 of 240 runs at these
#: settings and tolerances; a regression that stalls runs early makes many fail at once).
MAX_EARLY_FRACTION = 0.01

#: The compiled engine may hand a run back to the Python engine only for the rare numerical
#: reasons left in ``codes.REASONS``; observed 0 of 50 fuzz cases. At most this fraction of
#: the examples, so that the bit-identity test cannot become vacuous unnoticed.
MAX_HANDBACK_FRACTION = 0.1

# --- friction --------------------------------------------------------------------------------

#: The slip phase holds the equations of motion with the force -f sgn(v_rel): per step, the
#: change of velocity from the dense output minus the Gauss integral of the model's acceleration
#: along the dense output, divided by (step length * rtol * the largest acceleration of the run),
#: stays below this factor. Observed at rtol 1e-10: 2e-3 without the delay loop (rounding), up to
#: 7e2 with it (the delayed state is read from the order-7 dense output, whose error the step
#: size control does not bound). A missing or reversed friction force gives 2e9.
SLIP_EQUATION = 1e4

#: The same, for a step whose delayed window [t - T] holds a stick or slip transition: there the
#: acceleration jumps, the delayed velocity has a kink inside the step (such transitions are not
#: breakpoints: only jumps of the state are, docs/engine.md) and the method's order drops.
#: Observed up to 1.7e4 (the run's global error is then ~1e2 rtol instead of ~1 rtol without the
#: loop); 3e5 still separates it from a wrong friction law by 1e4.
SLIP_EQUATION_AT_KINK = 3e5
