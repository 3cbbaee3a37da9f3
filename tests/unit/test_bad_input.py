"""Bad input, one test per class, through the API and through the CLI.

The API raises :class:`vibroimpact.ParameterError` naming the parameter, its value and the valid
range; the CLI (``vibroimpact.cli.main``) returns 2 and prints exactly one line on stderr that
names the parameter. Singular closed forms raise :class:`vibroimpact.NoOrbitError`, never NaN.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact.analysis import find_periodic_orbit, periodic_orbit_closed_form
from vibroimpact.cli import main
from vibroimpact.config import load_config


def api_error(name, func, *args, **kwargs) -> vi.ParameterError:
    """Call func, expect a ParameterError for ``name`` that states the value and the range."""
    with pytest.raises(vi.ParameterError) as exc:
        func(*args, **kwargs)
    err = exc.value
    assert err.name == name, str(err)
    text = str(err)
    assert f"parameter {name!r} = {err.value!r} is invalid: " in text
    assert err.valid and ("must" in err.valid or "unknown" in err.valid or "violates" in err.valid)
    return err


def cli_error(capsys, *argv: str) -> str:
    """Run the CLI, expect exit code 2 and exactly one error line on stderr."""
    rc = main(list(argv))
    out, err = capsys.readouterr()
    assert rc == 2, (rc, out, err)
    assert out == ""
    lines = err.strip("\n").splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("vibroimpact: error: ") and "Traceback" not in err
    return lines[0]


def cli_names(capsys, name: str, *argv: str) -> str:
    line = cli_error(capsys, *argv)
    assert f"'{name}'" in line, line
    return line


def simulate_1dof(*extra: str) -> tuple[str, ...]:
    return ("simulate", "--preset", "paper-1dof", "--t-end", "2", *extra)


def simulate_2dof(*extra: str) -> tuple[str, ...]:
    return ("simulate", "--preset", "paper-2dof", "--t-end", "2", *extra)


# --- masses and stiffnesses: m, m1, m2, k2 > 0; k1 >= 0 ----------------------------------------
@pytest.mark.parametrize(
    ("preset", "name", "value"),
    [
        ("paper-1dof", "m", 0.0),
        ("paper-1dof", "m", -1.0),
        ("paper-1dof", "k2", 0.0),
        ("paper-1dof", "k1", -1.0),
        ("paper-2dof", "m1", 0.0),
        ("paper-2dof", "m2", -0.36),
        ("paper-2dof", "k2", 0.0),
        ("paper-2dof", "k1", -0.64),
    ],
)
def test_masses_and_stiffnesses_must_be_positive(capsys, preset, name, value):
    err = api_error(name, vi.preset, preset, **{name: value})
    assert err.value == value and ">" in err.valid
    cli_names(capsys, name, "simulate", "--preset", preset, "--set", f"{name}={value}")
    with pytest.raises(vi.ParameterError, match="positive definite"):
        vi.LinearSystem(M=[[-1.0]], C=[[0.0]], K=[[1.0]], f_cos=[0.0], f_sin=[0.0], omega=1.0)


# --- damping: c >= 0 ------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("preset", "name"), [("paper-1dof", "c1"), ("paper-2dof", "c1"), ("paper-2dof", "c2")]
)
def test_damping_must_not_be_negative(capsys, preset, name):
    err = api_error(name, vi.preset, preset, **{name: -0.01})
    assert ">= 0" in err.valid
    cli_names(capsys, name, "simulate", "--preset", preset, "--set", f"{name}=-0.01")
    vi.preset(preset, **{name: 0.0})  # zero damping is allowed


# --- restitution: 0 <= R <= 1 ---------------------------------------------------------------------
@pytest.mark.parametrize("value", [1.5, -0.1, float("nan"), float("inf")])
def test_restitution_must_lie_in_the_unit_interval(capsys, value):
    for preset in ("paper-1dof", "paper-2dof"):
        err = api_error("R", vi.preset, preset, R=value)
        assert ">= 0" in err.valid and "<= 1" in err.valid
    api_error("R", vi.Stop, 0, 0.1, R=value)
    cli_names(capsys, "R", *simulate_1dof("--set", f"R={value}"))
    for edge in (0.0, 1.0):
        assert vi.preset("paper-1dof", R=edge).R == edge


# --- the delay multiple k: a positive integer -----------------------------------------------------
@pytest.mark.parametrize("value", [0, -1, 1.5, "two", True, None])
def test_k_must_be_a_positive_integer(capsys, value):
    for preset in ("paper-1dof", "paper-2dof"):
        err = api_error("k", vi.preset, preset, k=value)
        assert "integer" in err.valid
    if value in (0, -1, 1.5):
        api_error("k", find_periodic_orbit, vi.preset("paper-1dof"), k=value)
        api_error("k", periodic_orbit_closed_form, vi.preset("paper-1dof"), k=value)
    text = {True: "true", None: "none"}.get(value, str(value))
    cli_names(capsys, "k", *simulate_1dof("--set", f"k={text}"))
    assert vi.preset("paper-1dof", k=2.0).k == 2  # an integral float is an integer


# --- frequencies: omega > 0 -----------------------------------------------------------------------
@pytest.mark.parametrize("value", [0.0, -2.8, float("nan")])
def test_frequency_must_be_positive(capsys, value):
    api_error("omega", vi.preset, "paper-1dof", omega=value)
    api_error("omega_ratio", vi.preset, "paper-1dof", omega_ratio=value)
    api_error("omega", vi.preset, "paper-2dof", omega=value)
    api_error(
        "omega",
        vi.LinearSystem,
        M=[[1.0]],
        C=[[0.0]],
        K=[[1.0]],
        f_cos=[1.0],
        f_sin=[0.0],
        omega=value,
    )
    cli_names(capsys, "omega_ratio", *simulate_1dof("--set", f"omega_ratio={value}"))
    cli_names(capsys, "omega", *simulate_2dof("--set", f"omega={value}"))
    # both given at once (OneDOF): exactly one of them
    with pytest.raises(vi.ParameterError, match="exactly one"):
        vi.OneDOF(omega=2.0, omega_ratio=1.0)


# --- the run's end: t_end > t_start ---------------------------------------------------------------
@pytest.mark.parametrize("value", [0.0, -5.0, float("nan"), float("inf")])
def test_t_end_must_be_a_finite_time_after_the_start(capsys, value):
    model = vi.preset("paper-1dof")
    err = api_error("t_end", vi.simulate, model, value)
    assert "> 0" in err.valid
    line = cli_names(capsys, "t_end", "simulate", "--preset", "paper-1dof", "--t-end", str(value))
    assert "> 0" in line
    api_error("t_end", vi.simulate, model, 1.0, t_start=2.0)
    api_error("t_end", vi.simulate, model, "10")


# --- tolerances and solver options ----------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("rtol", 0.0),
        ("rtol", 1.0),
        ("rtol", 2.0),
        ("rtol", 1e-20),
        ("rtol", float("nan")),
        ("atol", 0.0),
        ("atol", -1e-12),
        ("atol", float("inf")),
    ],
)
def test_tolerances_must_be_in_range(capsys, name, value):
    model = vi.preset("paper-1dof")
    err = api_error(name, vi.simulate, model, 1.0, **{name: value})
    assert err.value == value or math.isnan(value)
    api_error(name, vi.SolverOptions, **{name: value})
    cli_names(capsys, name, *simulate_1dof(f"--{name}={value}"))


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("max_steps", 0),
        ("max_steps", 1.5),
        ("max_step", 0.0),
        ("first_step", -1e-3),
        ("breakpoint_depth", -1),
        ("event_samples", 1),
        ("chatter_velocity", -1e-9),
        ("grazing_velocity", -1e-6),
        ("grazing_velocity", "slow"),
        ("accumulation", 1),
        ("accumulation", "yes"),
    ],
)
def test_solver_options_must_be_in_range(name, value):
    api_error(name, vi.SolverOptions, **{name: value})


# --- a start state that violates a stop -----------------------------------------------------------
def test_start_state_beyond_a_stop_is_rejected(capsys):
    one = vi.preset("paper-1dof")  # s = 5e-4: x <= s
    err = api_error("x0", vi.simulate, one, 1.0, x0=[0.01])
    assert "stop 0" in err.valid and "x[0] <= 0.0005" in err.valid
    api_error("x0", vi.simulate, vi.preset("paper-2dof"), 1.0, x0=[0.0, 0.5])
    below = vi.LinearSystem(
        M=[[1.0]],
        C=[[0.0]],
        K=[[1.0]],
        f_cos=[0.0],
        f_sin=[0.0],
        omega=1.0,
        stops=(vi.Stop(0, -0.1, side=-1),),  # x >= -0.1
    )
    err = api_error("x0", vi.simulate, below, 1.0, x0=[-0.2])
    assert ">=" in err.valid
    vi.simulate(below, 0.1, x0=[-0.1])  # on the stop is allowed
    # the CLI starts at rest at x = 0: a stop below zero is violated from the start
    line = cli_names(capsys, "x0", *simulate_1dof("--set", "s=-0.01"))
    assert "stop 0" in line and "-0.01" in line
    cli_names(capsys, "x0", *simulate_2dof("--set", "s=-0.1"))


# --- unknown keys and names -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "name"),
    [
        ('preset = "paper-1dof"\nsolver = "fast"\n', "solver"),
        ('preset = "paper-1dof"\n[parameters]\nqq = 1.0\n', "qq"),
        ('model = "TwoDOF"\n[parameters]\nomega_ratio = 1.0\n', "omega_ratio"),
        ('model = "OneDOF"\n[parameters]\nf = 0.01\n', "f"),
        ('model = "ThreeDOF"\n', "model"),
        ('preset = "paper-9dof"\n', "preset"),
    ],
)
def test_unknown_keys_in_a_config_file_are_named(capsys, tmp_path, text, name):
    path = tmp_path / "c.toml"
    path.write_text(text)
    err = api_error(name, load_config, path)
    assert "unknown" in err.valid or "must be one of" in err.valid
    line = cli_names(capsys, name, "simulate", "--config", str(path), "--t-end", "1")
    assert "valid" in line or "must be one of" in line


def test_unknown_names_in_overrides_are_named(capsys):
    api_error("qq", vi.preset, "paper-1dof", qq=1.0)
    api_error("omega_ratio", vi.preset, "paper-2dof", omega_ratio=1.0)
    line = cli_names(capsys, "qq", *simulate_1dof("--set", "qq=1"))
    assert "omega_ratio" in line  # the valid names are listed


# --- wrong types ----------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "value", "toml"),
    [
        ("m", "heavy", 'm = "heavy"'),
        ("q", "abc", 'q = "abc"'),
        ("s", [0.1], "s = [0.1]"),
        ("R", True, "R = true"),
        ("k", 1.5, "k = 1.5"),
        ("y0", {"a": 1}, "y0 = { a = 1 }"),
    ],
)
def test_wrong_types_are_named(capsys, tmp_path, name, value, toml):
    err = api_error(name, vi.preset, "paper-1dof", **{name: value})
    assert "got type" in err.valid or "integer" in err.valid
    path = tmp_path / "c.toml"
    path.write_text(f'preset = "paper-1dof"\n[parameters]\n{toml}\n')
    api_error(name, load_config, path)
    cli_names(capsys, name, "simulate", "--config", str(path), "--t-end", "1")


def test_wrong_types_of_run_arguments_are_named(capsys):
    model = vi.preset("paper-1dof")
    api_error("model", vi.simulate, None, 1.0)
    api_error("model", vi.simulate, "paper-1dof", 1.0)
    api_error("x0", vi.simulate, model, 1.0, x0="abc")
    api_error("x0", vi.simulate, model, 1.0, x0=[0.0, 0.0])
    api_error("v0", vi.simulate, model, 1.0, v0=[float("nan")])
    api_error("history", vi.simulate, model, 1.0, history=[0.0])
    api_error("options", vi.simulate, model, 1.0, options={"rtol": 1e-8})
    api_error("loop", vi.simulate, model, 1.0, loop=1)
    api_error("kicks", vi.simulate, model, 1.0, kicks=[0.5])
    api_error("engine", vi.simulate, model, 1.0, engine="fast")
    api_error("model", periodic_orbit_closed_form, vi.preset("paper-2dof"))
    api_error("preset", vi.preset, 3)
    cli_error(capsys, *simulate_1dof("--rtol", "tight"))  # argparse: one usage line
    cli_names(capsys, "set", *simulate_1dof("--set", "q"))


def test_run_arguments_of_issue_14_are_refused(capsys):
    """Each of these ran (or failed deep inside) before: a TypeError from ``tuple(0.0)``, a
    'step size underflow at t = 0' for t_end = 1e300, 2M steps without advancing from
    t_start = -1e300, "1.0" and True silently taken as 1.0."""
    model = vi.preset("paper-1dof")
    err = api_error("kicks", vi.simulate, model, 20.0, kicks=0.0)
    assert "Kick" in err.valid
    err = api_error("t_end", vi.simulate, model, 1e300)
    assert "<=" in err.valid
    err = api_error("t_start", vi.simulate, model, 20.0, t_start=-1e300)
    assert ">=" in err.valid
    api_error("t_start", vi.simulate, model, 2e300, t_start=1e300)
    api_error("v0", vi.simulate, model, 20.0, v0="1.0")
    api_error("v0", vi.simulate, model, 20.0, v0=True)
    api_error("x0", vi.simulate, model, 20.0, x0=[np.True_])
    api_error("x0", vi.simulate, model, 20.0, x0=np.array([False]))
    api_error("history", vi.simulate, model, 20.0, history=["0", "0"])
    # a long run is allowed, and so are numpy scalars and integers as a state
    vi.simulate(model, 1e6 + 1.0, t_start=1e6, x0=np.float64(0.0), v0=0)
    line = cli_names(capsys, "t_end", "simulate", "--preset", "paper-1dof", "--t-end", "1e300")
    assert "1e+300" in line


@pytest.mark.parametrize(
    ("preset", "name", "value"),
    [
        ("paper-2dof", "P0", -1e300),
        ("paper-1dof", "y0", 1e300),
        ("paper-1dof", "p", 1e300),
        ("paper-1dof", "q", -1e300),
        ("paper-2dof", "p1", 1e300),
        ("paper-2dof", "q1", 1e300),
        ("paper-1dof", "s", 1e200),
        ("paper-1dof", "k2", 1e300),
        ("paper-1dof", "omega_ratio", 1e300),
    ],
)
def test_model_parameters_near_the_float_range_are_refused(capsys, preset, name, value):
    """P0 = -1e300 gave a 'successful' run with x1 = 2e300: every physical parameter is
    bounded by 1e100 in magnitude (the error norm squares states that scale with them)."""
    err = api_error(name, vi.preset, preset, **{name: value})
    assert "1e+100" in err.valid
    cli_names(capsys, name, "simulate", "--preset", preset, "--set", f"{name}={value}")


# --- singular closed forms: NoOrbitError, never NaN -----------------------------------------------
@pytest.mark.parametrize(
    ("overrides", "match"),
    [
        ({"c1": 0.0, "omega_ratio": 1.0}, "resonance"),  # F1 infinite
        ({"c1": 1e-300, "omega_ratio": 1.0}, "resonance"),  # F1 overflows
        ({"s": 1.0}, "no real"),  # the stop out of reach: negative discriminant
        ({"c1": 0.0, "omega_ratio": 0.5}, "Delta"),  # free motion 2 beta-periodic
        ({"c1": 10.0}, "overdamped"),  # lambda1 not real
        ({"y0": 0.0}, "P0 = 0"),  # no excitation
    ],
)
def test_singular_closed_forms_raise_no_orbit_error(capsys, overrides, match):
    model = vi.preset("paper-1dof", **overrides)
    with pytest.raises(vi.NoOrbitError, match=match):
        periodic_orbit_closed_form(model)


def test_closed_form_is_finite_or_raises_over_a_grid():
    fields = ("v_minus", "v_plus", "theta", "C", "D", "F1", "lambda1", "impact_phase", "period")
    n_orbits = n_errors = 0
    for ratio, c1, s, R, k in itertools.product(
        [0.25, 0.5, 1 / 3, 0.99, 1.0, 1.0 + 1e-15, 2.0, 3.0],
        [0.0, 1e-300, 1e-12, 0.02, 5.6],
        [-0.1, 0.0, 5e-4, 0.06, 1.0],
        [0.0, 0.65, 1.0],
        [1, 2],
    ):
        model = vi.preset("paper-1dof", omega_ratio=ratio, c1=c1, s=s, R=R, k=k)
        try:
            orbits = periodic_orbit_closed_form(model)
        except vi.NoOrbitError:
            n_errors += 1
            continue
        for o in orbits:
            n_orbits += 1
            assert all(math.isfinite(getattr(o, f)) for f in fields), o
            assert not math.isnan(o.gap_margin)
    assert n_orbits > 100 and n_errors > 100


@pytest.mark.parametrize(
    ("overrides", "match"),
    [({"c1": 0.0, "omega_ratio": 1.0}, "singular"), ({"s": 1.0}, "impacts")],
)
def test_find_periodic_orbit_raises_no_orbit_error(capsys, overrides, match):
    model = vi.preset("paper-1dof", **overrides)
    with pytest.raises(vi.NoOrbitError, match=match):
        find_periodic_orbit(model)
    sets = [x for k, v in overrides.items() for x in ("--set", f"{k}={v}")]
    line = cli_error(capsys, "orbit", "--preset", "paper-1dof", *sets)
    assert match in line


def test_find_periodic_orbit_results_are_finite():
    orbit = find_periodic_orbit(vi.preset("paper-1dof"))
    for a in (orbit.t, orbit.y_minus, orbit.y_plus, orbit.v_minus, orbit.durations):
        assert np.all(np.isfinite(a))
    assert math.isfinite(orbit.residual) and orbit.v_minus[0] > 0
