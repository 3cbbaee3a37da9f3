"""Bad input: every error names the parameter, its value and the valid range."""

from __future__ import annotations

import pytest

import vibroimpact as vi


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"m": 0.0}, "m"),
        ({"m": -1.0}, "m"),
        ({"k1": -1.0}, "k1"),
        ({"c1": -0.1}, "c1"),
        ({"R": 1.5}, "R"),
        ({"R": -0.1}, "R"),
        ({"k": 0}, "k"),
        ({"k": 1.5}, "k"),
        ({"omega_ratio": -1.0}, "omega_ratio"),
        ({"omega_ratio": float("nan")}, "omega_ratio"),
        ({"q": "abc"}, "q"),
        ({"mu": 0.0}, "mu"),
    ],
)
def test_onedof_rejects_bad_parameters(kwargs, name):
    with pytest.raises(vi.ParameterError) as err:
        vi.preset("paper-1dof", **kwargs)
    assert err.value.name == name
    assert name in str(err.value) and "invalid" in str(err.value)


def test_omega_and_ratio_are_exclusive():
    with pytest.raises(vi.ParameterError, match="exactly one"):
        vi.OneDOF(omega=2.0, omega_ratio=0.9)
    assert vi.preset("paper-1dof", omega=2.0).omega == 2.0  # the override clears omega_ratio


def test_unknown_parameter_lists_valid_names():
    with pytest.raises(vi.ParameterError, match="valid names are: .*omega_ratio"):
        vi.preset("paper-1dof", qq=1.0)
    with pytest.raises(vi.ParameterError, match="paper-1dof"):
        vi.preset("nope")


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"t_end": 0.0}, "t_end"),
        ({"t_end": -5.0}, "t_end"),
        ({"t_end": 10.0, "rtol": 0.0}, "rtol"),
        ({"t_end": 10.0, "rtol": 2.0}, "rtol"),
        ({"t_end": 10.0, "atol": -1.0}, "atol"),
        ({"t_end": 10.0, "x0": [0.01]}, "x0"),  # beyond the stop at s = 0.0005
        ({"t_end": 10.0, "x0": [0.0, 0.0]}, "x0"),
        ({"t_end": 10.0, "loop": "sometimes"}, "loop"),
        ({"t_end": 10.0, "kicks": [vi.Kick(t=20.0)]}, "kick.t"),
    ],
)
def test_simulate_rejects_bad_input(kwargs, name):
    with pytest.raises(vi.ParameterError) as err:
        vi.simulate(vi.preset("paper-1dof"), **kwargs)
    assert err.value.name == name


def test_linear_system_validation():
    with pytest.raises(vi.ParameterError, match="positive definite"):
        vi.LinearSystem(M=[[0.0]], C=[[0]], K=[[1]], f_cos=[0], f_sin=[0], omega=1.0)
    with pytest.raises(vi.ParameterError, match="shape"):
        vi.LinearSystem(M=[[1.0]], C=[[0, 0]], K=[[1]], f_cos=[0], f_sin=[0], omega=1.0)
    with pytest.raises(vi.ParameterError, match="n_dof"):
        vi.LinearSystem(
            M=[[1.0]],
            C=[[0]],
            K=[[1]],
            f_cos=[0],
            f_sin=[0],
            omega=1.0,
            stops=(vi.Stop(3, 0.1),),
        )
    with pytest.raises(vi.ParameterError, match="side"):
        vi.Stop(0, 0.1, side=0)
