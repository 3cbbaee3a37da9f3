"""The sweep's dataset made as the results arrive (``dataset.Assembly``), in any order.

A pooled sweep's parent makes the dataset's arrays and the dataset around them at the first
result and writes each result in as it comes; the per-point values and the grazing transitions
after the last. These tests hold that dataset to the results themselves, whatever the order of
arrival, and to the dataset made at the end from the same arrays (the way taken where the
dataset would not hold the arrays).
"""

from __future__ import annotations

import random

import numpy as np
import pytest
import xarray as xr

import vibroimpact as vi
from vibroimpact.sweep import DEFAULT_OPTIONS, SweepSettings
from vibroimpact.sweep import dataset as sweep_dataset
from vibroimpact.sweep.point import compute_point

SETTINGS = SweepSettings(transient_periods=52, periods_kept=8, keep=8)


@pytest.fixture(scope="module")
def case():
    model = vi.preset("paper-1dof")
    values = np.linspace(0.6, 1.4, 9)
    results = [
        compute_point(i, model.replace(omega_ratio=float(v)), SETTINGS, DEFAULT_OPTIONS)
        for i, v in enumerate(values)
    ]
    # a point with fewer impacts than kept (padding) and one that failed (NaN, 'failed')
    short = dict(results[3], index=3)
    for key in ("v_minus", "phase", "impact_dof", "impact_stop"):
        short[key] = short[key][:3]
    results[3] = short
    failed = dict(results[5], index=5, classification="failed", status="error", grazing=False)
    failed.update(v_minus=[], phase=[], impact_dof=[], impact_stop=[], n_impacts=0)
    failed.update(settling_time=[np.nan], min_gap=np.nan, period_n=-1, message="it raised")
    results[5] = failed
    return model, [("omega_ratio", values)], results


def made(case, order, holds=True, monkeypatch=None):
    model, axes, results = case
    if not holds:
        monkeypatch.setattr(sweep_dataset, "_holds", lambda data, array: False)
    built = sweep_dataset.Assembly(model, axes, SETTINGS, DEFAULT_OPTIONS, len(results))
    for p in order:
        built.put(p, results[p])
    return built, built.dataset()


def test_the_dataset_holds_each_result_in_its_place_whatever_the_order(case):
    """Results put in a shuffled order: every variable of every point is that point's result
    (impacts padded with NaN / -1, strings, counts per period, settling times, the per-point
    measures). Fails with a result written at another point's row, a column left unwritten
    (e.g. the strings' or the counts' write removed from ``dataset``), or a dataset that does
    not see the arrays it was made around."""
    _, _, results = case
    order = list(range(len(results)))
    random.Random(7).shuffle(order)
    built, ds = made(case, order)
    assert built.ds is not None  # this xarray holds the arrays: the dataset made at the start
    for p, r in enumerate(results):
        m = len(r["v_minus"])
        vm = ds.v_minus.values[p]
        assert vm[:m].tolist() == r["v_minus"] and np.isnan(vm[m:]).all()
        assert ds.phase.values[p, :m].tolist() == r["phase"]
        assert ds.impact_dof.values[p].tolist() == r["impact_dof"] + [-1] * (SETTINGS.keep - m)
        assert ds.impact_stop.values[p].tolist() == r["impact_stop"] + [-1] * (SETTINGS.keep - m)
        assert ds.n_impacts.values[p] == r["n_impacts"]
        assert ds.n_impacts_per_period.values[p] == r["n_impacts"] / SETTINGS.window
        assert ds.period_n.values[p] == r["period_n"]
        np.testing.assert_array_equal(ds.settling_time.values[p], r["settling_time"])
        for key in ("classification", "status", "message", "engine"):
            assert ds[key].values[p] == r[key]
        for key in ("min_v_minus", "min_gap", "amplitude", "peak_speed", "stick_fraction"):
            np.testing.assert_array_equal(ds[key].values[p], r[key])
        assert bool(ds.grazing.values[p]) is bool(r["grazing"])
    assert {"transition", "grazing_transition", "grazing_parameter"} <= set(ds.data_vars)


def test_the_dataset_made_at_the_end_is_the_same(case, monkeypatch):
    """Where the dataset would not hold the arrays, it is made after the last result from the
    same arrays: identical, variables in the same order; so is :func:`assemble`'s. Fails if the
    two ways differ in a variable, its order, its attributes or the dataset's."""
    order = list(range(len(case[2])))[::-1]
    _, early = made(case, order)
    model, axes, results = case
    at_once = sweep_dataset.assemble(model, axes, SETTINGS, DEFAULT_OPTIONS, results)
    built, late = made(case, order, holds=False, monkeypatch=monkeypatch)
    assert built.ds is None
    for ds in (late, at_once):
        xr.testing.assert_identical(ds, early)
        assert list(ds.variables) == list(early.variables)
        assert list(ds.attrs) == list(early.attrs)


def test_a_missing_result_is_an_error(case):
    """The dataset of a sweep with a point not put raises instead of keeping placeholders."""
    model, axes, results = case
    built = sweep_dataset.Assembly(model, axes, SETTINGS, DEFAULT_OPTIONS, len(results))
    for p in range(len(results) - 1):
        built.put(p, results[p])
    with pytest.raises(ValueError, match="point 8"):
        built.dataset()
