"""Layer errors that describe the data: block errors against the scatter.

Each layer of profile.csv carries the standard error of its time average,
from blocks of the averaging window.  Two things make it too small for the
profile's scatter: neighbouring layers share grains (Φ spreads each sphere
over two or three layers, γ̇ is a central difference), and fluctuations
slower than the window (a strong material whose packing has moved a strain
of order one keeps much of its prepared structure) never show up in the
blocks.  The scatter of the layers about a smooth fit does show them.

For one material of one profile, with layer values v, block errors σ and a
smooth model v ≈ X β (a quadratic in y for Φ; the cos/cosh fit, linearised
at its optimum, for γ̇):

* z = (v − X β̂)/σ from the weighted fit, χ² = Σ z², ν = n − p;
* the neighbour correlation ρ of the noise (R_ij = ρ^|i−j|, layers in
  order) from the lag-1 correlation of z, by moment matching: residuals are
  less correlated than the noise (the fit absorbs part of it), so ρ solves
  ratio[(I − H) R(ρ) (I − H)] = the observed ratio, H the hat matrix.  One
  ρ is pooled over every region of the same quantity (both materials of
  the three systems: the layers have the same thickness against the grain
  size everywhere): from the 13 layers of one region it scatters so much
  that χ²/tr M below runs away (measured: a mean s² of 32 for a true 9);
* if the block errors were right, E[χ²] = tr M and Var[χ²] = 2 tr M², with
  M = (I − H) R (I − H) (Gaussian noise).  The excess
  (χ² − tr M)/sqrt(2 tr M²) is the significance of "the block errors are
  too small" (verdicts.py);
* the rule: every layer error of the material is widened by
  s = sqrt(max(1, χ²/tr M)) — the scatter decides when it is larger than
  the block errors, which are never shrunk (the rule of the straight-line
  fits, extrapolate.py) — and a mean over the material's layers (weights w)
  gets σ_mean = s sqrt(wᵀ D R D w), D = diag(σ), neighbours correlated.

tests/python/test_layer_errors.py checks it on correlated synthetic layers
with known errors (6 regions of 13 layers, ρ = 0.5, block errors 3 times
too small): the mean s² comes out 9.7 (truth 9), ρ 0.46, and the pulls of
the layer means are 1.3 wide, not 1: s from 13 layers is itself uncertain
(χ² of about tr(M)²/tr(M²) ≈ 6 effective degrees of freedom), so a mean's
2σ is a confidence of about 92 %, not 95 %.  With the block errors as
independent layers those pulls are 6 wide.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import verdicts

# Above ~0.7 the lag-1 ratio of a 13-layer region's residuals hardly moves
# with ρ (a quadratic absorbs the slow part of strongly correlated noise:
# 0.13 at ρ = 0.7, 0.17 at 0.95) while tr M falls to zero, so an estimate
# there would blow the widening up (measured: a mean s² of 19 for a true 9
# with no cap, 9.7 with this one).
MAX_RHO = 0.7


@dataclass
class LayerErrorModel:
    n_layers: int
    dof: int
    chi2red_block: float        # χ²/ν with the block errors
    rho: float                  # neighbour (lag-1) correlation of the noise
    expected_chi2: float        # tr M: E[χ²] if the block errors were right
    excess_sigma: float         # (χ² − tr M)/sqrt(2 tr M²)
    scale: float                # the widening factor s ≥ 1
    chi2red_after: float        # χ²/ν with the widened errors

    def record(self):
        return {"n_layers": self.n_layers, "dof": self.dof,
                "chi2red_block": self.chi2red_block, "neighbour_correlation": self.rho,
                "expected_chi2red": self.expected_chi2 / self.dof,
                "scale": self.scale, "widened": bool(self.scale > 1.0),
                "chi2red_after": self.chi2red_after,
                "block_errors_too_small": verdicts.verdict(self.excess_sigma)}


def ar_correlation(n, rho):
    """R_ij = rho^|i − j| for n layers in order."""
    lag = np.abs(np.arange(n)[:, None] - np.arange(n)[None, :])
    return rho ** lag


def _lag_one_sums(z, residual_maker, rho):
    """(observed, expected) lag-1 and diagonal sums of one region's residuals."""
    P = residual_maker @ ar_correlation(z.size, rho) @ residual_maker.T
    return (float(np.sum(z[1:] * z[:-1])), float(z @ z),
            float(np.sum(np.diag(P, 1))), float(np.trace(P)))


def neighbour_correlation(regions):
    """ρ whose residual covariances (I − H) R(ρ) (I − H), summed over the
    regions [(z, I − H)], have the observed lag-1 ratio of their z
    (bisection; 0 when z is less correlated than white noise's residuals,
    MAX_RHO at most)."""
    def ratios(rho):
        sums = np.sum([_lag_one_sums(z, m, rho) for z, m in regions], axis=0)
        return sums[0] / sums[1], sums[2] / sums[3]

    observed = ratios(0.0)[0]
    if observed <= ratios(0.0)[1]:
        return 0.0
    if observed >= ratios(MAX_RHO)[1]:
        return MAX_RHO
    lo, hi = 0.0, MAX_RHO
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ratios(mid)[1] < observed else (lo, mid)
    return 0.5 * (lo + hi)


def _normalised_fit(values, errors, design):
    """(z, I − H) of the fit weighted by the block errors."""
    v, sigma = np.asarray(values, float), np.asarray(errors, float)
    X = np.asarray(design, float) / sigma[:, None]
    n, p = X.shape
    if n <= p:
        raise ValueError(f"{n} layers cannot test a model of {p} parameters")
    I_H = np.eye(n) - X @ np.linalg.pinv(X.T @ X) @ X.T
    return I_H @ (v / sigma), I_H


def assess(regions):
    """LayerErrorModel of each region [(values, errors, design)] (layers in
    order of y, design n x p), with one neighbour correlation for all."""
    fits = [_normalised_fit(*region) for region in regions]
    rho = neighbour_correlation(fits)
    models = []
    for (z, I_H), (_, _, design) in zip(fits, regions):
        n, p = np.shape(design)
        chi2 = float(z @ z)
        M = I_H @ ar_correlation(n, rho) @ I_H
        expected = float(np.trace(M))
        excess = (chi2 - expected) / math.sqrt(2.0 * float(np.sum(M * M)))
        scale = math.sqrt(max(1.0, chi2 / expected))
        models.append(LayerErrorModel(n_layers=n, dof=n - p, chi2red_block=chi2 / (n - p),
                                      rho=rho, expected_chi2=expected, excess_sigma=excess,
                                      scale=scale, chi2red_after=chi2 / (n - p) / scale ** 2))
    return models


def polynomial_design(y, degree=2):
    """Columns 1, u, u², ... of u = y − mean(y): the smooth model of Φ(y)."""
    u = np.asarray(y, float) - np.mean(y)
    return np.column_stack([u ** k for k in range(degree + 1)])


def mean_error(errors, model: LayerErrorModel, weights=None):
    """Standard error of Σ w_i v_i (default: the plain mean) under the model:
    widened errors, neighbours correlated."""
    sigma = np.asarray(errors, float) * model.scale
    w = np.full(sigma.size, 1.0 / sigma.size) if weights is None else np.asarray(weights, float)
    C = np.outer(sigma, sigma) * ar_correlation(sigma.size, model.rho)
    return float(math.sqrt(w @ C @ w))
