"""Sweeps on a Dask distributed cluster give the same dataset as the local run."""

from __future__ import annotations

import contextlib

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


@pytest.mark.slow  # a cluster of two worker processes: ~10 s to start
def test_dask_client_identical_to_local(client, local):
    ds = vi.sweep(vi.preset("paper-1dof"), "omega_ratio", VALUES, scheduler=client, **FAST)
    xr.testing.assert_identical(ds, local)


@pytest.mark.slow  # a cluster of two worker processes: ~10 s to start
def test_dask_address_identical_to_local(client, local):
    ds = vi.sweep(
        vi.preset("paper-1dof"), "omega_ratio", VALUES, scheduler=client.scheduler.address, **FAST
    )
    xr.testing.assert_identical(ds, local)


@pytest.mark.slow  # a cluster of two worker processes: ~10 s to start
def test_dask_2d_identical_to_local(client):
    model = vi.preset("paper-1dof")
    args = (model, "omega_ratio", VALUES[:3], "R", [0.6, 0.65])
    xr.testing.assert_identical(
        vi.sweep2d(*args, scheduler=client, **FAST), vi.sweep2d(*args, workers=1, **FAST)
    )


@pytest.mark.slow  # a cluster of two worker processes: ~10 s to start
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


def test_a_lost_scheduler_is_one_error_and_the_sweep_resumes_on_a_new_cluster(local, tmp_path):
    """The scheduler goes away mid-sweep: SchedulerLostError; a new cluster finishes the rest.

    The points finished before are in the store and are not recomputed; the resumed dataset is
    the uninterrupted local one, bit for bit. Fails before the fix: TypeError
    ('FutureCancelledError' object is not subscriptable).
    """
    from vibroimpact.sweep import SchedulerLostError

    out = tmp_path / "s.nc"
    model = vi.preset("paper-1dof")
    kw = dict(processes=False, n_workers=1, threads_per_worker=1, dashboard_address=":0")
    cluster = distributed.LocalCluster(**kw)
    client = distributed.Client(cluster, set_as_default=False)

    def lose_the_scheduler(done, total):
        if done == 3:
            try:
                client.sync(cluster.scheduler.close)
            except RuntimeError:
                # under load distributed's close can race its own connection timeouts
                # ("Cannot change state of expiring Timeout") after it has aborted the clients'
                # comms: stop its listeners on its own loop so it is gone all the same
                cluster.loop.add_callback(cluster.scheduler.stop)

    try:
        with pytest.raises(SchedulerLostError) as exc:
            vi.sweep(
                model,
                "omega_ratio",
                VALUES,
                scheduler=client,
                out=out,
                **{**FAST, "progress": lose_the_scheduler},
            )
    finally:
        client.close()
        with contextlib.suppress(TimeoutError):  # its worker waits for the scheduler
            cluster.close(timeout=2)
    assert isinstance(exc.value, vi.VibroimpactError)
    assert "scheduler" in str(exc.value) and "resume" in str(exc.value)
    stored = len(list((tmp_path / "s.nc.partial").glob("p*.json")))
    assert 3 <= stored < VALUES.size
    seen = []
    with distributed.LocalCluster(**kw) as cluster2, distributed.Client(cluster2) as client2:
        ds = vi.sweep(
            model,
            "omega_ratio",
            VALUES,
            scheduler=client2,
            out=out,
            **{**FAST, "progress": lambda d, n: seen.append(d)},
        )
    assert seen[0] == stored
    xr.testing.assert_identical(ds, local)
