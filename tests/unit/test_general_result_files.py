"""A general model's orbits and branches in files: the equations go in, the same result comes out.

``GeneralOrbit``, ``GeneralBranch`` and ``DDEOrbit`` are written to NetCDF with the model's
definition in the provenance attributes (the layout-3 record of the general runs' files), and
``vi.load`` parses the model again and rebuilds the result. The files hold float64 unrounded
and the definition as JSON with every float's repr, so every comparison is exact: anything
short of equality is a lost or altered field. The rebuilt parts that are not data (the
shooting equations behind ``GeneralOrbit.state``, the collocation problem behind
``DDEOrbit.state`` and ``dde_orbit_spectrum``) must evaluate as the originals, bit for bit.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import vibroimpact as vi
from vibroimpact import analysis as an
from vibroimpact.analysis.general import (
    continue_general_orbit,
    dde_orbit_spectrum,
    find_dde_orbit,
    load_general_branch,
    load_general_orbit,
)
from vibroimpact.errors import ParameterError
from vibroimpact.io import model_from_csv, open_result, write_netcdf
from vibroimpact.models.general import load_general_model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

ORBIT_ARRAYS = ("t", "y_minus", "y_plus", "durations", "speeds", "monodromy", "multipliers")
ORBIT_SCALARS = ("period", "k", "events", "event_index", "modes", "margin", "delay_multiples",
                 "residual", "autonomous", "info")  # fmt: skip


def assert_same_orbit(back, orbit):
    """Every field of a GeneralOrbit equal (NaN equal to NaN), its model and its start."""
    assert back.model == orbit.model and back.model.definition() == orbit.model.definition()
    for name in ORBIT_ARRAYS:
        np.testing.assert_array_equal(getattr(back, name), getattr(orbit, name), err_msg=name)
    for name in ORBIT_SCALARS:
        a, b = getattr(back, name), getattr(orbit, name)
        if name == "info":
            a, b = dict(a), dict(b)
            ca, cb = a.pop("closest"), b.pop("closest")
            assert ca[0] == cb[0] and (ca[1] == cb[1] or (math.isnan(ca[1]) and math.isnan(cb[1])))
        assert a == b or (a != a and b != b), name
    assert back.start[0] == orbit.start[0] and back.start[2] == orbit.start[2]
    np.testing.assert_array_equal(back.start[1], orbit.start[1])


@pytest.fixture(scope="module")
def soft_orbit():
    return an.find_general_orbit(load_general_model(EXAMPLES / "soft_stop.toml"))


@pytest.fixture(scope="module")
def paper_orbit():
    return an.find_general_orbit(load_general_model(EXAMPLES / "paper_1dof.toml"))


@pytest.mark.parametrize("which", ["soft", "paper"])
def test_a_general_orbit_round_trips_with_its_model(tmp_path, which, soft_orbit, paper_orbit):
    """soft_stop (two modes, two events, no delays) and paper_1dof (a delay T = P): every
    field equal, the model rebuilt equal, and the rebuilt shooting evaluates the orbit's state
    inside flights and on both sides of an event exactly as the original."""
    orbit = soft_orbit if which == "soft" else paper_orbit
    path = orbit.save(tmp_path / "orbit.nc")
    back = vi.load(path)
    assert type(back).__name__ == "GeneralOrbit"
    assert_same_orbit(back, orbit)
    assert_same_orbit(load_general_orbit(path), orbit)
    t_ev = float(orbit.t[0])
    for t, side in ((t_ev + 0.3 * orbit.period, "right"), (t_ev, "left"), (t_ev, "right")):
        np.testing.assert_array_equal(back.state(t, side), orbit.state(t, side))
    assert back.stable == orbit.stable


@pytest.fixture(scope="module")
def paper_branch(paper_orbit):
    """paper_1dof followed down in P0 from 0.002 to its grazing: a period doubling and the
    grazing that ends it (the tangential orbit's monodromy is NaN); long steps, for speed."""
    orbit = an.find_general_orbit(paper_orbit.model.replace(P0=0.002))
    return continue_general_orbit(orbit, "P0", 0.0, step=0.1, max_step=0.25)


def test_a_general_branch_round_trips_with_its_special_points(tmp_path, paper_branch):
    """Every point's orbit, every special point (kind, value, info, orbit, NaN monodromy of
    the tangential grazing included), status, message and rates come back equal."""
    br = paper_branch
    assert [sp.kind for sp in br.special] == ["period_doubling", "grazing"]
    back = vi.load(br.save(tmp_path / "branch.nc"))
    assert type(back).__name__ == "GeneralBranch"
    assert back.parameter == br.parameter and back.status == br.status
    assert back.message == br.message
    np.testing.assert_array_equal(back.values, br.values)
    np.testing.assert_array_equal(back.rates, br.rates)
    np.testing.assert_array_equal(back.stable, br.stable)
    assert len(back.orbits) == len(br.orbits)
    for a, b in zip(back.orbits, br.orbits, strict=True):
        assert_same_orbit(a, b)
    for a, b in zip(back.special, br.special, strict=True):
        assert (a.kind, a.value, a.info) == (b.kind, b.value, b.info)
        assert_same_orbit(a.orbit, b.orbit)
    assert np.all(np.isnan(back.special[-1].orbit.monodromy))
    assert_same_orbit(load_general_branch(tmp_path / "branch.nc").orbits[3], br.orbits[3])


def test_a_general_branch_csv_has_one_row_per_point_and_rebuilds_the_model(tmp_path, paper_branch):
    """The CSV's first column is the parameter, one row per point, its events' speeds and
    multipliers unrounded; its '#' provenance lines hold the model's definition."""
    import pandas as pd

    br = paper_branch
    path = br.save(tmp_path / "branch.csv")
    df = pd.read_csv(path, comment="#")
    assert list(df.columns[:2]) == ["P0", "t_0"] and len(df) == len(br.values)
    np.testing.assert_array_equal(df["P0"].to_numpy(), br.values)
    np.testing.assert_array_equal(df["speed_0"].to_numpy(), [o.speeds[0] for o in br.orbits])
    np.testing.assert_array_equal(
        df["multiplier_imag_0"].to_numpy(), [o.multipliers[0].imag for o in br.orbits]
    )
    np.testing.assert_array_equal(
        df["y_minus_v_0"].to_numpy(), [o.y_minus[0, 1] for o in br.orbits]
    )
    np.testing.assert_array_equal(df["stable"].to_numpy().astype(bool), br.stable)
    assert model_from_csv(path) == br.orbits[0].model


def test_a_collocated_orbit_round_trips_and_its_spectrum_is_the_same(tmp_path):
    """The rocking block (tau = 0.05, not a multiple of P; three modes): its mesh and node
    values come back equal, the rebuilt collocation evaluates the orbit exactly and gives the
    same multipliers under the delays (the same matrices, built from the same numbers)."""
    model = load_general_model(EXAMPLES / "rocking_block.toml")
    orbit = find_dde_orbit(model, N=12)
    back = vi.load(orbit.save(tmp_path / "dde.nc"))
    assert type(back).__name__ == "DDEOrbit" and back.model == model
    for name in ("t", "y_minus", "y_plus", "bounds", "values"):
        np.testing.assert_array_equal(getattr(back, name), getattr(orbit, name), err_msg=name)
    assert (back.period, back.N, back.events, back.modes) == (
        orbit.period, orbit.N, orbit.events, orbit.modes,
    )  # fmt: skip
    for t in np.linspace(orbit.t[0], orbit.t[0] + orbit.period, 7):
        np.testing.assert_array_equal(back.state(t), orbit.state(t))
    np.testing.assert_array_equal(
        dde_orbit_spectrum(back).multipliers, dde_orbit_spectrum(orbit).multipliers
    )


def _mangled(tmp_path, path, **attrs):
    ds = open_result(path)
    ds.attrs.update(attrs)
    return write_netcdf(ds, tmp_path / f"mangled_{path.name}")


def test_a_mangled_format_attribute_is_a_clear_error(tmp_path, soft_orbit):
    """vi.load names the file, the format it found and the formats it reads; the orbit's own
    loader names the format it expected."""
    path = soft_orbit.save(tmp_path / "orbit.nc")
    bad = _mangled(tmp_path, path, format="vibroimpact.general_orbitt")
    with pytest.raises(ParameterError) as info:
        vi.load(bad)
    msg = str(info.value)
    assert str(bad) in msg and "'vibroimpact.general_orbitt'" in msg
    assert "vibroimpact.general_orbit," in msg and "vibroimpact.general_branch" in msg
    with pytest.raises(
        ParameterError, match="its format attribute is 'vibroimpact.general_orbitt'"
    ):
        load_general_orbit(bad)


def test_a_mangled_model_definition_is_a_clear_error(tmp_path, soft_orbit):
    """A definition that does not parse, or whose states are not the file's: refused, naming
    the file."""
    path = soft_orbit.save(tmp_path / "orbit.nc")
    for attrs in ({"model_definition": '{"model": '}, {"states": '["y", "v"]'}):
        with pytest.raises(ParameterError, match="its model's equations cannot be rebuilt") as info:
            vi.load(_mangled(tmp_path, path, **attrs))
        assert "mangled_orbit.nc" in str(info.value)


def test_vi_save_writes_a_general_result_by_its_own_writer(tmp_path, soft_orbit):
    """vi.save(orbit, path) is orbit.save(path): the same file, read back equal."""
    assert_same_orbit(vi.load(vi.save(soft_orbit, tmp_path / "o.nc")), soft_orbit)
    with pytest.raises(ParameterError, match="must end in .nc"):
        soft_orbit.save(tmp_path / "o.csv")
