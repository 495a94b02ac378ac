"""The steadiness measures (pipeline/analysis/steadiness.py, layer_history.py)
on synthetic profiles and histories with known answers (issue 30)."""
import math

import numpy as np
import pytest

from pipeline.analysis import layer_history, steadiness
from pipeline.analysis.frames import Frame
from pipeline.analysis.tables import Table


def ar1(rng, n, rho, sigma):
    """A stationary AR(1) series of n samples, standard deviation sigma."""
    x = np.empty(n)
    x[0] = rng.normal(0, sigma)
    for i in range(1, n):
        x[i] = rho * x[i - 1] + rng.normal(0, sigma * math.sqrt(1 - rho * rho))
    return x


def test_local_strain_is_the_shear_rate_ratio_times_the_window():
    ratio = np.array([1.8, 1.6, 1.5, 1.6, 1.8, 0.4, 0.2, 0.1, 0.2, 0.4])
    upper = np.arange(10) >= 5
    got = steadiness.local_strain(ratio, upper, window_strain=6.0)
    assert got["mean"] == pytest.approx(0.26 * 6.0)
    assert got["least"] == pytest.approx(0.1 * 6.0)


def test_a_linear_drift_is_measured_with_its_known_size():
    # Φ rises by 0.004 per unit strain over a window from 2 to 8: the halves'
    # means (centres 3.5 and 6.5) differ by 0.012, on correlated noise.
    rng = np.random.default_rng(3)
    strain = np.arange(2.0, 8.0, 0.05)
    found = []
    for _ in range(50):
        series = 0.61 + 0.004 * (strain - 2.0) + ar1(rng, strain.size, 0.8, 0.004)
        found.append(steadiness.half_drift(strain, series, 2.0, 8.0))
    drift = np.array([d["drift"] for d in found])
    err = np.array([d["drift_err"] for d in found])
    assert np.mean(drift) == pytest.approx(0.012, abs=3 * np.std(drift) / math.sqrt(50))
    assert all(d["verdict"].startswith("rises") for d in found)
    # the errors describe the spread: a drift inside the halves does not widen them
    assert np.mean(err) == pytest.approx(np.std(drift), rel=0.3)


def test_a_steady_correlated_series_rarely_shows_a_resolved_drift():
    # Neighbouring frames correlated at 0.8: a plain standard error would call
    # a drift in about a third of the runs, blocks of too few frames in a
    # fifth; the AR(1) error with the corrected correlation in about 7 %.
    rng = np.random.default_rng(11)
    strain = np.arange(2.0, 8.0, 0.05)
    z = np.array([steadiness.half_drift(strain, ar1(rng, strain.size, 0.8, 0.004), 2.0, 8.0)["z"]
                  for _ in range(400)])
    assert np.mean(np.abs(z) >= 2.0) < 0.11
    assert np.std(z) == pytest.approx(1.0, abs=0.3)
    # and enough independent frames per half to test: 60 (1 − 0.8)/(1 + 0.8) ≈ 6.7
    strain_half = strain[: strain.size // 2]
    got = steadiness.half_drift(strain, ar1(rng, strain.size, 0.8, 0.004), 2.0, 8.0)
    assert got["effective_frames"] == pytest.approx(strain_half.size * 0.2 / 1.8, rel=0.5)


def test_too_few_frames_give_no_drift():
    assert steadiness.half_drift([2.0, 3.0, 6.0, 7.0], [0.6] * 4, 2.0, 8.0) is None
    masks = {"lower": np.arange(10) < 5, "upper": np.arange(10) >= 5}
    got = steadiness.system_steadiness(None, np.ones(10), masks, "upper", 2.0, 8.0)
    assert "absent" in got["upper"]["drift_phi"]


def _frame(positions, velocities, radius, box):
    data = np.column_stack([np.full(len(positions), np.nan), positions,
                            np.full(len(positions), radius), velocities])
    columns = {"species": (0, 1, "S"), "pos": (1, 3, "R"), "radius": (4, 1, "R"),
               "velo": (5, 3, "R")}
    return Frame(lattice=np.diag(box).astype(float), strain=3.0, columns=columns, data=data)


def test_a_frame_in_affine_shear_has_the_shear_rate_ratio_one_and_its_volume():
    # grains on a grid, v_x = 2 γ̇ (y − Ly/2): u = y/Ly − 1/2 in every layer,
    # so γ̇(y)/γ̇ = 1, across the periodic boundary as well.
    box, rate, layers = (12.0, 24.0, 12.0), 1e-3, 8
    g = np.arange(1.5, 12.0, 3.0)
    pos = np.array([(x, y, z) for x in g for y in np.arange(1.5, 24.0, 3.0) for z in g])
    vel = np.zeros_like(pos)
    vel[:, 0] = 2 * rate * (pos[:, 1] - box[1] / 2)
    phi, ratio = layer_history.frame_layers(_frame(pos, vel, 1.0, box), layers, rate)
    assert ratio == pytest.approx(np.ones(layers))
    layer_volume = box[0] * box[2] * box[1] / layers
    assert np.sum(phi) * layer_volume == pytest.approx(len(pos) * 4 / 3 * math.pi)


def _history(drift_upper):
    """A layer history of 10 layers, frames every 0.05 from 2 to 8: the upper
    five layers' Φ drifts by ``drift_upper`` per unit strain."""
    rng = np.random.default_rng(5)
    rows = {"strain": [], "layer": [], "phi": [], "shear_rate_ratio": []}
    for s in np.arange(2.0, 8.0, 0.05):
        for l in range(10):
            rows["strain"].append(s)
            rows["layer"].append(l)
            rows["phi"].append(0.61 + (drift_upper * (s - 2) if l >= 5 else 0.0)
                               + rng.normal(0, 0.002))
            rows["shear_rate_ratio"].append((1.7 if l < 5 else 0.3) + rng.normal(0, 0.05))
    return Table({k: np.array(v, float) for k, v in rows.items()})


def test_a_system_whose_strong_material_drifts_is_flagged():
    ratio = np.array([1.7] * 5 + [0.3] * 5)
    masks = {"lower": np.arange(10) < 5, "upper": np.arange(10) >= 5}
    steady = steadiness.system_steadiness(_history(0.0), ratio, masks, "upper", 2.0, 8.0)
    assert steady["state"] == steadiness.STEADY and steady["flagged"] is False
    assert steady["upper"]["local_strain"]["mean"] == pytest.approx(0.3 * 6.0)
    drifting = steadiness.system_steadiness(_history(0.002), ratio, masks, "upper", 2.0, 8.0)
    assert drifting["state"] == steadiness.DRIFTING and drifting["flagged"] is True
    assert drifting["upper"]["drift_phi"]["drift"] == pytest.approx(0.006, abs=0.001)
    assert abs(drifting["lower"]["drift_phi"]["z"]) < 3
    unmeasured = steadiness.system_steadiness(None, ratio, masks, "upper", 2.0, 8.0)
    assert unmeasured["state"] == steadiness.NOT_SHOWN and unmeasured["flagged"] is True


def test_a_strong_material_frozen_over_the_window_is_not_shown_steady():
    # Φ of the upper layers follows a random walk barely moving between
    # frames: no drift is resolved against its huge error, but the window
    # holds hardly one independent sample, so the system is not called steady.
    history = _history(0.0)
    rng = np.random.default_rng(8)
    strain = history.get("strain")
    walk = np.cumsum(rng.normal(0, 1e-4, np.unique(strain).size))
    upper = history.get("layer") >= 5
    frame = np.searchsorted(np.unique(strain), strain)
    history.columns["phi"] = np.where(upper, 0.61 + walk[frame], history.get("phi"))
    ratio = np.array([1.7] * 5 + [0.3] * 5)
    masks = {"lower": np.arange(10) < 5, "upper": np.arange(10) >= 5}
    got = steadiness.system_steadiness(history, ratio, masks, "upper", 2.0, 8.0)
    assert got["upper"]["drift_phi"]["effective_frames"] < steadiness.MIN_EFFECTIVE_FRAMES
    assert got["state"] == steadiness.NOT_SHOWN and got["flagged"] is True
    assert got["verdict"].startswith("not shown")
