"""The cos/cosh fits of pipeline/analysis/profile_fits.py: known profiles, the shape
found from the data, and errors that hold under neighbour-correlated noise."""
import math

import numpy as np
import pytest

from pipeline.analysis.profile_fits import FitError, fit_system, interface_mask
from synthetic_tables import correlated_noise, two_material_profile

LY = 85.0
TRUE = dict(k_lo=0.030, k_up=0.035, ratio=1.2)
NOISE = 0.02
# pull spreads that count as calibrated errors (the acceptance band)
PULL_SPREAD = (0.8, 1.25)


def profile(interface=0.5, noise=0.0, seed=0, n_layers=40, **kw):
    p = dict(TRUE, **kw)
    y, yf, g, a_lo, a_up = two_material_profile(n_layers, LY, interface, p["k_lo"],
                                                p["k_up"], p["ratio"])
    if noise:
        g = g + correlated_noise(np.random.default_rng(seed), n_layers, noise)
    return y, yf, g, a_lo, a_up


def fit(interface=0.5, noise=0.0, seed=0, n_layers=40, skip=1, **kw):
    y, yf, g, a_lo, a_up = profile(interface, noise, seed, n_layers, **kw)
    err = np.full(g.size, noise or 1e-3)
    return fit_system(y, g, err, LY, interface, skip_layers=skip, y_frac=yf), a_lo, a_up


@pytest.mark.parametrize("interface", [0.5, 0.7, 0.33])
def test_noiseless_profile_is_recovered_exactly(interface):
    f, a_lo, a_up = fit(interface)
    assert f.lo.k == pytest.approx(TRUE["k_lo"], rel=1e-6)
    assert f.up.k == pytest.approx(TRUE["k_up"], rel=1e-6)
    assert f.lo.A == pytest.approx(a_lo, rel=1e-8)
    assert f.up.A == pytest.approx(a_up, rel=1e-8)
    assert (f.lo.shape, f.up.shape) == ("cos", "cosh")
    y_int = interface * LY
    assert f.lo.y_c == pytest.approx(0.5 * y_int)
    assert f.up.y_c == pytest.approx(0.5 * (y_int + LY))


def test_pull_spreads_with_neighbour_correlated_noise():
    """Noise correlated between neighbouring layers (lag-1 2/3, lag-2 1/3),
    each layer's error its true marginal σ: over many realisations the pulls
    (fit − truth)/err of k_lo, k_up and A_lo/A_up have unit spread."""
    pulls = {"k_lo": [], "k_up": [], "A_lo/A_up": []}
    for seed in range(150):
        f, a_lo, a_up = fit(noise=NOISE, seed=seed)
        pulls["k_lo"].append((f.lo.k - TRUE["k_lo"]) / f.lo.k_err)
        pulls["k_up"].append((f.up.k - TRUE["k_up"]) / f.up.k_err)
        r = f.lo.A / f.up.A
        r_err = r * math.hypot(f.lo.A_err / f.lo.A, f.up.A_err / f.up.A)
        pulls["A_lo/A_up"].append((r - TRUE["ratio"]) / r_err)
    for name, p in pulls.items():
        spread = float(np.std(p))
        print(f"pull spread {name}: {spread:.2f} (mean {np.mean(p):+.2f})")
        assert PULL_SPREAD[0] < spread < PULL_SPREAD[1], (name, spread)
        assert abs(np.mean(p)) < 0.3, name


def test_neighbour_correlation_is_estimated():
    """True lag-1/lag-2 correlations 2/3 and 1/3; from 32 residuals of a fit
    the estimate comes out lower (measured mean ≈ 0.55 and 0.25), white
    noise gives ≈ 0."""
    rho = np.mean([fit(noise=NOISE, seed=s)[0].rho for s in range(40)], axis=0)
    assert 0.45 < rho[0] < 0.75 and 0.15 < rho[1] < 0.45
    white = []
    for s in range(40):
        y, yf, g, _, _ = profile()
        g = g + np.random.default_rng(s).normal(0.0, NOISE, g.size)
        white.append(fit_system(y, g, np.full(g.size, NOISE), LY, 0.5, y_frac=yf).rho)
    assert np.all(np.abs(np.mean(white, axis=0)) < 0.1)


def test_shape_is_found_from_the_data():
    """A lower region that curves upwards (cosh) is found as a cosh, with a
    positive curvature, instead of a cos stuck at k = 0."""
    y = (np.arange(40) + 0.5) * LY / 40
    g = np.where(y < LY / 2, np.cosh(0.04 * (y - LY / 4)), np.cos(0.03 * (y - 3 * LY / 4)))
    f = fit_system(y, g, np.full(40, 1e-3), LY, 0.5)
    assert (f.lo.shape, f.up.shape) == ("cosh", "cos")
    assert f.lo.kappa == pytest.approx(0.04 ** 2, rel=1e-6) and not f.lo.at_bound
    assert f.up.kappa == pytest.approx(-0.03 ** 2, rel=1e-6)
    assert f.lo.significance > 100


def test_flat_region_gives_curvature_compatible_with_zero():
    f, _, _ = fit(noise=NOISE, seed=5, k_lo=0.0, k_up=0.0, ratio=1.0)
    for reg in (f.lo, f.up):
        assert abs(reg.kappa) < 3 * reg.kappa_err
        assert math.isfinite(reg.k_err) and reg.k_err > 0
        assert reg.A == pytest.approx(1.0, abs=0.05)


def test_missing_or_zero_errors_are_an_error():
    y, yf, g, _, _ = profile()
    err = np.full(g.size, 0.02)
    err[7] = 0.0
    with pytest.raises(FitError, match="positive standard error"):
        fit_system(y, g, err, LY, 0.5, y_frac=yf)
    err[7] = np.nan
    with pytest.raises(FitError):
        fit_system(y, g, err, LY, 0.5, y_frac=yf)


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
    assert interface_mask(y_frac, interface, 0, n_layers).all()


def test_skip_layers_recorded_and_respected():
    f, _, _ = fit(noise=NOISE, skip=2)
    assert f.skip_layers == 2
    assert f.lo.n_points == 20 - 4 and f.up.n_points == 20 - 4
