"""I -> 0 extrapolation by weighted straight-line fits."""
import json
import math

import numpy as np
import pytest
from scipy.optimize import curve_fit

from pipeline.analysis.extrapolate import FitError, extrapolate_to_zero, fit_line, select_small_x


def statistical_errors(x, sigma):
    """Intercept and slope errors of a weighted line from the stated errors alone."""
    x, w = np.asarray(x, float), 1.0 / np.asarray(sigma, float) ** 2
    s, sx, sxx = w.sum(), (w * x).sum(), (w * x * x).sum()
    det = s * sxx - sx ** 2
    return math.sqrt(sxx / det), math.sqrt(s / det)


def test_exact_line_keeps_its_statistical_errors():
    """No scatter (χ² = 0): the errors are the stated ones, not shrunk to 0."""
    x = np.array([1e-4, 2e-4, 5e-4, 1e-3])
    fit = fit_line(x, 0.6 - 0.5 * x, np.full(4, 1e-3))
    assert fit.intercept == pytest.approx(0.6, abs=1e-12)
    assert fit.slope == pytest.approx(-0.5, rel=1e-8)
    assert fit.reduced_chi2 == pytest.approx(0.0, abs=1e-12)
    assert (fit.intercept_err, fit.slope_err) == pytest.approx(statistical_errors(x, [1e-3] * 4))


def test_two_points_use_the_given_errors():
    # No degrees of freedom: the errors come from the stated σ alone.
    fit = fit_line([0.0, 1.0], [1.0, 3.0], [0.1, 0.1])
    assert (fit.intercept, fit.slope) == pytest.approx((1.0, 2.0))
    assert fit.intercept_err == pytest.approx(0.1)
    assert fit.slope_err == pytest.approx(math.sqrt(2) * 0.1)
    assert math.isnan(fit.reduced_chi2)


@pytest.mark.parametrize("scatter", [3.0, 0.3])
def test_errors_are_scaled_by_chi2_only_upwards(scatter):
    """Scatter larger than the errors (χ²_red > 1) widens them like
    curve_fit(absolute_sigma=False); smaller scatter leaves the statistical
    errors (curve_fit(absolute_sigma=True))."""
    rng = np.random.default_rng(5)
    x = np.array([1e-3, 2e-3, 3e-3, 5e-3, 8e-3])
    sigma = np.array([1e-3, 2e-3, 1e-3, 3e-3, 2e-3])
    y = 0.314 + 1.2 * x + scatter * rng.normal(0, sigma)
    fit = fit_line(x, y, sigma)
    assert (fit.reduced_chi2 > 1) == (scatter > 1)
    params, covariance = curve_fit(lambda x, a, b: a + b * x, x, y, sigma=sigma,
                                   absolute_sigma=scatter < 1)
    assert (fit.intercept, fit.slope) == pytest.approx(tuple(params), rel=1e-6)
    assert (fit.intercept_err, fit.slope_err) == pytest.approx(
        tuple(np.sqrt(np.diag(covariance))), rel=1e-6)


def test_synthetic_critical_values_within_their_errors():
    """Many noisy series with a known I -> 0 limit: the pulls have unit spread."""
    rng = np.random.default_rng(11)
    inertia = np.array([2e-4, 5e-4, 1e-3, 2e-3, 4e-3, 8e-3, 1.6e-2, 3.2e-2])
    sigma = 2e-3
    pulls = []
    for _ in range(400):
        y = 0.58 - 0.6 * inertia + rng.normal(0, sigma, inertia.size)
        # Curvature beyond the fit range must not matter: only I <= 2e-3 is used.
        y[inertia > 4e-3] += 5.0 * inertia[inertia > 4e-3] ** 2
        fit = extrapolate_to_zero(inertia, y, np.full(inertia.size, sigma), x_max=2e-3)
        assert fit.n_points == 4
        pulls.append((fit.intercept - 0.58) / fit.intercept_err)
    pulls = np.array(pulls)
    assert abs(np.mean(pulls)) < 0.2
    # dof = 2: the pulls are Student-t like, wider than a unit Gaussian.
    assert 0.8 < np.median(np.abs(pulls)) / 0.6745 < 1.5


def test_default_selection_takes_the_four_smallest():
    x = [3e-2, 1e-3, 5e-4, 1e-2, 2e-3, 1e-4]
    assert sorted(x[i] for i in select_small_x(x)) == [1e-4, 5e-4, 1e-3, 2e-3]
    assert sorted(x[i] for i in select_small_x(x, max_points=2)) == [1e-4, 5e-4]
    assert sorted(x[i] for i in select_small_x(x, x_max=1e-2)) == [1e-4, 5e-4, 1e-3, 2e-3, 1e-2]
    assert len(select_small_x([1e-3, 2e-3])) == 2


def test_too_few_points_is_an_error():
    with pytest.raises(FitError):
        select_small_x([1e-3, 2e-3, 5e-3], x_max=1.5e-3)
    with pytest.raises(FitError):
        fit_line([1e-3, 1e-3], [0.5, 0.6], [0.1, 0.1])


@pytest.mark.parametrize("errors", [None, [0.1, None, 0.1], [0.0, 0.1, 0.1],
                                    [0.1, -0.1, 0.1], [0.1, float("nan"), 0.1]])
def test_missing_or_non_positive_errors_are_an_error(errors):
    with pytest.raises(FitError):
        fit_line([1.0, 2.0, 3.0], [1.0, 2.1, 2.9], errors)


def test_analysis_recovers_the_fake_simulators_law(fake_smoke_results):
    """critical.json from the fake's Φ = Φc(μ) − 0.6 I, μ_eff = μc(μ) + 1.5 I."""
    critical = json.loads((fake_smoke_results / "smoke" / "tables" / "critical.json").read_text())
    assert set(critical["materials"]) == {"0.1", "0.2", "0.5"}
    for key, entry in critical["materials"].items():
        friction = float(key)
        phi_crit = 0.64 - 0.08 * friction / (friction + 0.1)
        mu_crit = 0.10 + 0.26 * friction / (friction + 0.05)
        assert entry["n_fit_points"] == 2
        assert entry["phi_crit"]["mean"] == pytest.approx(phi_crit, abs=5 * entry["phi_crit"]["err"])
        assert entry["mu_crit"]["mean"] == pytest.approx(mu_crit, abs=5 * entry["mu_crit"]["err"])
        assert entry["slope_phi"]["mean"] < 0 < entry["slope_mu"]["mean"]
        # 2 points: no degrees of freedom, so no χ²; the points are named
        assert entry["reduced_chi2"] == {k: None for k in
                                         ("phi_crit", "mu_crit", "sxx_syy_crit", "szz_syy_crit")}
        assert len(entry["fit_runs"]) == 2 and all(r.startswith("critical/") for r in entry["fit_runs"])
    sweep = critical["inertia_sweep"]
    assert sweep["friction"] == 0.2 and sweep["dispersity"] == "poly"
    assert sweep["phi_crit"]["mean"] == pytest.approx(0.64 - 0.08 * 2 / 3, abs=0.01)
    assert all(v is None or v >= 0 for v in sweep["reduced_chi2"].values())
