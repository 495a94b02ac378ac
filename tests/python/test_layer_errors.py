"""The layer error model (pipeline/analysis/layer_errors.py) on correlated
synthetic layers with known errors (issue 30)."""
import math

import numpy as np
import pytest

from pipeline.analysis import layer_errors

N_LAYERS, RHO, SIGMA = 13, 0.5, 0.006
Y = np.arange(N_LAYERS) * 1.4 + 21.4


def correlated_noise(rng, rho, sigma, n=N_LAYERS):
    """Gaussian layers with R_ij = rho^|i−j| and standard deviation sigma."""
    L = np.linalg.cholesky(layer_errors.ar_correlation(n, rho))
    return sigma * (L @ rng.normal(size=n))


REGIONS = 6     # both materials of three systems share one neighbour correlation


def realisations(too_small_by, rho=RHO, count=150, seed=1):
    """(model, estimated mean, its error) per region and realisation of a
    curved Φ(y) with correlated noise whose block errors are SIGMA / too_small_by."""
    rng = np.random.default_rng(seed)
    truth = 0.612 + 2e-5 * (Y - Y.mean()) ** 2
    errors = np.full(N_LAYERS, SIGMA / too_small_by)
    design = layer_errors.polynomial_design(Y)
    out = []
    for _ in range(count):
        phis = [truth + correlated_noise(rng, rho, SIGMA) for _ in range(REGIONS)]
        models = layer_errors.assess([(phi, errors, design) for phi in phis])
        out += [(model, phi.mean() - truth.mean(), layer_errors.mean_error(errors, model))
                for model, phi in zip(models, phis)]
    return out


def test_block_errors_three_times_too_small_are_widened_by_three():
    runs = realisations(too_small_by=3.0)
    scale2 = np.array([m.scale ** 2 for m, _, _ in runs])
    assert np.mean(scale2) == pytest.approx(9.0, rel=0.15)
    assert np.mean([m.rho for m, _, _ in runs]) == pytest.approx(RHO, abs=0.1)
    # "too small" is resolved in nearly every realisation
    assert np.mean([m.record()["block_errors_too_small"]["answer"] == "yes"
                    for m, _, _ in runs]) > 0.9
    assert all(m.chi2red_after <= 1.0 + 1e-12 for m, _, _ in runs)


def test_the_error_of_a_layer_mean_describes_its_scatter_after_widening():
    # pulls of the material mean: 1.3 wide with the model (its scale from 13
    # layers is uncertain itself, see the module), 6 times wider with the
    # block errors as independent layers
    runs = realisations(too_small_by=3.0)
    pulls = np.array([d / e for _, d, e in runs])
    assert 0.9 < np.std(pulls) < 1.45
    naive = np.array([d / (SIGMA / 3.0 / math.sqrt(N_LAYERS)) for _, d, _ in runs])
    assert np.std(naive) > 4.0


def test_right_block_errors_are_rarely_widened_and_never_shrunk():
    runs = realisations(too_small_by=1.0, rho=0.0, seed=2)
    scales = np.array([m.scale for m, _, _ in runs])
    assert np.all(scales >= 1.0)
    assert np.mean(scales > 1.5) < 0.03
    assert np.mean([m.record()["block_errors_too_small"]["answer"] == "yes"
                    for m, _, _ in runs]) < 0.1
    pulls = np.array([d / e for _, d, e in runs])
    assert np.std(pulls) == pytest.approx(1.0, abs=0.15)


def test_white_residuals_give_no_neighbour_correlation():
    rng = np.random.default_rng(4)
    design = layer_errors.polynomial_design(Y)
    rhos = [layer_errors.assess([(rng.normal(size=N_LAYERS), np.ones(N_LAYERS), design)
                                 for _ in range(REGIONS)])[0].rho for _ in range(200)]
    assert np.mean(rhos) < 0.08
