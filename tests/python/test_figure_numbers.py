"""The numbers the figures draw besides the data points, made by the values
stage (pipeline/values/figure_numbers.py), on inputs with known answers."""

import numpy as np
import pytest

from pipeline.values.figure_numbers import guide, snapshot_v_shear
from pipeline.analysis.records import InertiaRuns, Material, RunColumns, Snapshot


def sweep(slope, slope_err, phi_crit=0.6):
    entry = {"phi_crit": {"mean": phi_crit, "err": 1e-3}, "slope_phi": {"mean": slope, "err": slope_err}}
    return Material(entry)


def runs(I, phi, err):
    cols = RunColumns(np.asarray(I, float), {"phi": np.asarray(phi, float)},
                      {"phi": np.asarray(err, float)})
    empty = RunColumns(np.zeros(0), {"phi": np.zeros(0)}, {"phi": np.zeros(0)})
    return InertiaRuns(len(I), 0, cols, empty)


def test_a_well_determined_slope_is_the_guide():
    got = guide(runs([1e-3], [0.59], [1e-4]), sweep(-0.5, 0.1), "phi", "phi_crit", "slope_phi", -1.0)
    assert got == {"amplitude": 0.5, "from": "slope"}


def test_otherwise_the_median_of_the_smaller_I_half_of_the_significant_points():
    # dev/I = 1, 2, 3 on the three smallest significant I (median 2), 10 on the
    # two larger ones (the median of all five would be 3); the run at I = 5e-4
    # is not significant (dev < 2 err) and the one at I = 0.1 lies beyond the
    # critical value: neither counts
    I = [5e-4, 1e-3, 2e-3, 4e-3, 8e-3, 1.6e-2, 0.1]
    dev = [1e-4, 1e-3, 4e-3, 1.2e-2, 8e-2, 0.16, -1e-2]
    err = [1e-4] * 7
    phi = [0.6 - d for d in dev]
    got = guide(runs(I, phi, err), sweep(-0.5, 0.4), "phi", "phi_crit", "slope_phi", -1.0)
    assert got["from"] == "points"
    assert got["amplitude"] == pytest.approx(2.0)
    none = guide(runs([1e-3], [0.61], [1e-4]), sweep(-0.5, 0.4), "phi", "phi_crit", "slope_phi", -1.0)
    assert none == {"amplitude": None, "from": "none"}


def test_v_shear_is_the_recorded_one_else_the_gradient_times_Ly():
    y = np.linspace(0.0, 10.0, 50)
    assert snapshot_v_shear(Snapshot(0.3, 10.0, y, 0.02 * y)) == {"value": 0.3, "source": "recorded"}
    got = snapshot_v_shear(Snapshot(None, 10.0, y, 0.02 * y - 0.1))
    assert got["source"] == "estimated" and got["value"] == pytest.approx(0.2)
    flat = snapshot_v_shear(Snapshot(None, 10.0, np.full(5, 1.0), np.zeros(5)))
    assert flat == {"value": None, "source": "unknown"}
