"""The cos/cosh fits of figures/fits.py recover known profiles."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from synthetic_tables import two_material_profile  # noqa: E402
from figures.fits import fit_region, fit_system, interface_mask  # noqa: E402

LY = 85.0
TRUE = dict(k_lo=0.022, k_up=0.035, ratio=1.2)


def _fit(interface, noise, seed=0, n_layers=40, skip=1, with_err=False, **kw):
    p = dict(TRUE, **kw)
    rng = np.random.default_rng(seed)
    y, yf, g, a_lo, a_up = two_material_profile(n_layers, LY, interface, p["k_lo"],
                                                p["k_up"], p["ratio"], noise, rng)
    err = np.full(g.size, noise) if with_err else None
    return fit_system(y, g, LY, interface, skip_layers=skip, g_err=err, y_frac=yf), a_lo, a_up


@pytest.mark.parametrize("interface", [0.5, 0.7, 0.33])
def test_noiseless_profile_is_recovered_exactly(interface):
    f, a_lo, a_up = _fit(interface, 0.0)
    assert f.lo.k == pytest.approx(TRUE["k_lo"], rel=1e-6)
    assert f.up.k == pytest.approx(TRUE["k_up"], rel=1e-6)
    assert f.lo.A == pytest.approx(a_lo, rel=1e-8)
    assert f.up.A == pytest.approx(a_up, rel=1e-8)
    assert f.ratio[0] == pytest.approx(TRUE["ratio"], rel=1e-8)
    assert f.lo.r2 == pytest.approx(1.0) and f.up.r2 == pytest.approx(1.0)


@pytest.mark.parametrize("interface", [0.5, 0.7])
@pytest.mark.parametrize("with_err", [False, True])
def test_noisy_profile_recovered_within_errors(interface, with_err):
    f, a_lo, a_up = _fit(interface, 0.02, seed=11, with_err=with_err)
    for reg, k, a in ((f.lo, TRUE["k_lo"], a_lo), (f.up, TRUE["k_up"], a_up)):
        assert math.isfinite(reg.k_err) and reg.k_err > 0
        assert abs(reg.k - k) < 4 * reg.k_err
        assert abs(reg.A - a) < 4 * reg.A_err
        assert 0.2 < reg.chi2red < 3.0
    r, re = f.ratio
    assert abs(r - TRUE["ratio"]) < 4 * re
    assert f.lo.kind == "cos" and f.up.kind == "cosh"
    # y_c fixed at the middle of each region
    y_int = interface * LY
    assert f.lo.y_c == pytest.approx(0.5 * y_int)
    assert f.up.y_c == pytest.approx(0.5 * (y_int + LY))


def test_error_estimate_is_calibrated():
    """Over many noise realisations the pulls (fit − truth)/err have ~unit spread."""
    pulls = {"k_lo": [], "k_up": [], "A_lo": []}
    for seed in range(40):
        f, a_lo, _ = _fit(0.5, 0.02, seed=100 + seed)
        pulls["k_lo"].append((f.lo.k - TRUE["k_lo"]) / f.lo.k_err)
        pulls["k_up"].append((f.up.k - TRUE["k_up"]) / f.up.k_err)
        pulls["A_lo"].append((f.lo.A - a_lo) / f.lo.A_err)
    for name, p in pulls.items():
        p = np.asarray(p)
        assert abs(np.mean(p)) < 0.6, name
        assert 0.5 < np.std(p) < 1.7, name


@pytest.mark.parametrize("interface, n_layers, expected_dropped", [
    (0.5, 40, 4), (0.7, 40, 4), (0.7, 10, 4), (0.33, 40, 4)])
def test_layers_touching_an_interface_are_left_out(interface, n_layers, expected_dropped):
    y_frac = (np.arange(n_layers) + 0.5) / n_layers
    used = interface_mask(y_frac, interface, 1, n_layers)
    assert (~used).sum() == expected_dropped
    assert not used[0] and not used[-1]
    below = np.nonzero(y_frac < interface)[0]
    above = np.nonzero(y_frac >= interface)[0]
    assert not used[below[-1]] and not used[above[0]]
    assert used[below[-2]] or below.size < 3
    used2 = interface_mask(y_frac, interface, 2, n_layers)
    if n_layers >= 20:  # regions wide enough that the two margins do not overlap
        assert (~used2).sum() == 2 * expected_dropped
    assert interface_mask(y_frac, interface, 0, n_layers).all()


def test_skip_layers_recorded_and_respected():
    f, _, _ = _fit(0.5, 0.02, skip=2)
    assert f.skip_layers == 2
    assert f.lo.n_points == 20 - 4 and f.up.n_points == 20 - 4


def test_flat_region_gives_k_near_zero_without_failing():
    f, _, _ = _fit(0.5, 0.02, seed=5, k_lo=0.0, k_up=0.0, ratio=1.0)
    for reg in (f.lo, f.up):
        assert reg.ok
        assert reg.k >= 0.0
        assert math.isfinite(reg.k_err) and reg.k_err > 0
        # near k = 0 the natural parameter is q = k² (Gaussian there, k is not)
        assert reg.q < 3 * reg.q_err
        assert reg.A == pytest.approx(1.0, abs=0.05)


def test_profile_curving_the_wrong_way_hits_the_bound():
    """A cos fit to data with positive curvature ends at k = 0, not NaN."""
    y = np.linspace(1, 41, 20)
    g = np.cosh(0.05 * (y - 21.0))
    r = fit_region("cos", y, g, 21.0, 21.0)
    assert r.ok and r.k == pytest.approx(0.0, abs=1e-5) and r.at_bound


def test_cos_stays_positive_over_the_region():
    y = np.linspace(1, 41, 20)
    g = np.maximum(np.cos(0.2 * (y - 21.0)), 0.0) + 0.01
    r = fit_region("cos", y, g, 21.0, 21.0)
    assert r.k * 21.0 < math.pi / 2


def test_too_few_points_give_nan_not_an_exception():
    r = fit_region("cosh", np.array([1.0]), np.array([1.0]), 0.0, 5.0)
    assert not r.ok and r.n_points == 1
    r = fit_region("cos", np.array([1.0, 2.0]), np.array([1.0, np.nan]), 0.0, 5.0)
    assert not r.ok
    # too few neighbouring layers for a noise estimate: no χ², errors from the scatter
    r = fit_region("cos", np.array([-1.0, 1.0, 2.0, 3.0]), np.array([1.0, 1.0, 0.9, 0.8]),
                   0.0, 5.0)
    assert r.ok and not math.isfinite(r.chi2red) and math.isfinite(r.A_err)
