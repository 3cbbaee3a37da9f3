"""Sweeps on a Dask distributed cluster give the same dataset as the local run."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.sweep import SweepSettings

distributed = pytest.importorskip("distributed")
dask = pytest.importorskip("dask")

FAST = dict(settings=SweepSettings(transient_periods=52, periods_kept=8, keep=8), progress=False)
VALUES = np.linspace(0.95, 1.03, 8)


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster, set_as_default=False)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def local():
    return vi.sweep(vi.preset("paper-1dof"), "omega_ratio", VALUES, workers=1, **FAST)


def test_dask_client_identical_to_local(client, local):
    ds = vi.sweep(vi.preset("paper-1dof"), "omega_ratio", VALUES, scheduler=client, **FAST)
    xr.testing.assert_identical(ds, local)


def test_dask_address_identical_to_local(client, local):
    ds = vi.sweep(
        vi.preset("paper-1dof"), "omega_ratio", VALUES, scheduler=client.scheduler.address, **FAST
    )
    xr.testing.assert_identical(ds, local)


def test_dask_2d_identical_to_local(client):
    model = vi.preset("paper-1dof")
    args = (model, "omega_ratio", VALUES[:3], "R", [0.6, 0.65])
    xr.testing.assert_identical(
        vi.sweep2d(*args, scheduler=client, **FAST), vi.sweep2d(*args, workers=1, **FAST)
    )


def test_dask_resume_from_local_partial(client, local, tmp_path):
    class Stop(Exception):
        pass

    def stop_after_3(done, total):
        if done >= 3:
            raise Stop

    out = tmp_path / "s.nc"
    with pytest.raises(Stop):
        vi.sweep(
            vi.preset("paper-1dof"),
            "omega_ratio",
            VALUES,
            workers=1,
            out=out,
            **{**FAST, "progress": stop_after_3},
        )
    ds = vi.sweep(vi.preset("paper-1dof"), "omega_ratio", VALUES, scheduler=client, out=out, **FAST)
    xr.testing.assert_identical(ds, local)
    assert not (tmp_path / "s.nc.partial").exists()


def test_bad_scheduler(tmp_path):
    with pytest.raises(vi.ParameterError) as exc:
        vi.sweep(vi.preset("paper-1dof"), "omega_ratio", [0.99], scheduler=42, **FAST)
    assert exc.value.name == "scheduler"
    out = tmp_path / "s.nc"
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        with pytest.raises(vi.ParameterError) as exc:
            vi.sweep(
                vi.preset("paper-1dof"),
                "omega_ratio",
                [0.99],
                out=out,
                scheduler="tcp://127.0.0.1:1",
                **FAST,
            )
    assert exc.value.name == "scheduler" and "cannot connect" in str(exc.value)
    assert list(tmp_path.iterdir()) == []  # nothing started
