"""cos / cosh fits of the two-material shear profiles, shape from the data.

The cell is periodic in y with two interfaces, at ``y_int`` and at
``0 ≡ Ly``.  Each material's region is fitted by

    g(y) = A · c(κ, y − y_c),   c = cosh(√κ u) for κ > 0, cos(√−κ u) for κ < 0,

with y_c fixed at the middle of the region (mirror symmetry of the periodic
cell).  κ = g''/g is one signed curvature: the fit decides cos (κ < 0) or
cosh (κ > 0) from the data, and c is smooth in κ through κ = 0 (a flat
profile), so a region that curves the other way than the paper's is found,
not forced to k = 0.  k = √|κ| is reported, with σ_k = σ_κ/(2k) when
|κ| > σ_κ; when κ is compatible with zero σ_k is the one-sigma excursion
√(|κ| + σ_κ) − k (the Gaussian statement is then about κ, not k).  Bounds:
a cos must stay positive over its region (k·half_width < π/2), a cosh
k·half_width < 12.

Layers whose centre lies within ``skip_layers`` layer thicknesses of an
interface are left out: they average over both materials.

Errors.  Every layer has the standard error the simulator measured from
block averages over time (``shear_rate_ratio_err``); a missing or
non-positive error is an error (``FitError``).  Those errors are marginal:
neighbouring layers share grains, and the shear rate is a central difference
of the layer velocities, so the noise of nearby layers is correlated.  The
correlation at lags 1 and 2 is estimated from the normalised residuals of
both regions of the profile (pooled; a moment match that allows for the
part of the noise the fit absorbs), and the fit is a generalised least
squares with the banded covariance C = D R D (D = the layer errors, R the
lag-1/lag-2 correlation matrix).  Parameter errors come from (Jᵀ C⁻¹ J)⁻¹,
scaled by max(1, χ²_red): never below the statistical ones.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solve_triangular
from scipy.optimize import OptimizeWarning, least_squares

from .measured import measured

SHAPES = ("cos", "cosh")
MAX_LAG = 2                # neighbour correlations estimated: lags 1 and 2
MIN_LAG_PAIRS = 4          # fewest residual pairs for a correlation estimate
COSH_LIMIT = 12.0          # largest k·half_width of a cosh
COS_LIMIT = 0.999 * math.pi / 2
# smallest eigenvalue allowed for the estimated correlation matrix
MIN_EIGENVALUE = 1e-3


class FitError(ValueError):
    """A profile cannot be fitted (missing errors, too few layers)."""


def _sinc_like(x, hyperbolic):
    """sinh(x)/x or sin(x)/x, 1 at x = 0."""
    x = np.asarray(x, float)
    small = np.abs(x) < 1e-4
    safe = np.where(small, 1.0, x)
    full = np.sinh(safe) / safe if hyperbolic else np.sin(safe) / safe
    sign = 1.0 if hyperbolic else -1.0
    return np.where(small, 1.0 + sign * x * x / 6.0, full)


def shape_of(kappa, u):
    """c(κ, u): cosh(√κ u), cos(√−κ u), or 1 at κ = 0."""
    s = math.sqrt(abs(kappa))
    u = np.asarray(u, float)
    return np.cosh(s * u) if kappa > 0 else np.cos(s * u)


def _shape_slope(kappa, u):
    """∂c/∂κ = (u²/2) · sinh(x)/x (κ > 0) or sin(x)/x (κ < 0), x = √|κ| u."""
    u = np.asarray(u, float)
    return 0.5 * u * u * _sinc_like(math.sqrt(abs(kappa)) * u, kappa > 0)


def curve(shape, A, k, y_c, y):
    """A cos(k (y − y_c)) or A cosh(k (y − y_c)): the fitted law, to draw it."""
    u = np.asarray(y, float) - y_c
    return A * (np.cos(k * u) if shape == "cos" else np.cosh(k * u))


@dataclass
class RegionFit:
    y_c: float
    half_width: float
    A: float = math.nan
    A_err: float = math.nan
    kappa: float = math.nan
    kappa_err: float = math.nan
    k: float = math.nan
    k_err: float = math.nan
    chi2red: float = math.nan
    r2: float = math.nan
    n_points: int = 0
    at_bound: bool = False
    cov: np.ndarray = field(default_factory=lambda: np.full((2, 2), np.nan))
    # normalised residuals (g − fit)/σ, their layer numbers, and their
    # expected covariance under the assumed correlation (fit removes some)
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))
    index: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    z_cov: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def shape(self):
        """'cos' (κ < 0) or 'cosh' (κ ≥ 0, the flat case included)."""
        return "cos" if self.kappa < 0 else "cosh"

    @property
    def significance(self):
        """|κ|/σ_κ: how many errors the curvature is away from flat."""
        return abs(self.kappa) / self.kappa_err if self.kappa_err > 0 else math.inf


def correlation_matrix(index, rho):
    """Banded R of layers with numbers ``index``: R_ij = rho[|i−j|] for
    0 < |i−j| ≤ MAX_LAG (lag counted in layers), 1 on the diagonal."""
    index = np.asarray(index)
    lag = np.abs(index[:, None] - index[None, :])
    R = np.eye(index.size)
    for k, r in enumerate(rho, start=1):
        R[lag == k] = r
    return R


def positive_definite_rho(rho, n=64):
    """rho shrunk towards 0 until the banded Toeplitz matrix of n layers is
    positive definite (an estimate from few residuals need not be)."""
    rho = np.asarray(rho, float)
    for _ in range(60):
        R = correlation_matrix(np.arange(n), rho)
        if np.linalg.eigvalsh(R)[0] > MIN_EIGENVALUE:
            return rho
        rho = 0.9 * rho
    return np.zeros_like(rho)


def _lag_ratios(products, index):
    """Mean of products[i, j] over layer pairs at lags 1..MAX_LAG, over the
    mean of the diagonal, summed over regions: (ratios, pairs per lag)."""
    num, pairs = np.zeros(MAX_LAG), np.zeros(MAX_LAG, int)
    diag, n = 0.0, 0
    for P, idx in zip(products, index):
        idx = np.asarray(idx)
        lag = idx[None, :] - idx[:, None]
        diag += float(np.trace(P))
        n += idx.size
        for k in range(1, MAX_LAG + 1):
            num[k - 1] += float(np.sum(P[lag == k]))
            pairs[k - 1] += int(np.sum(lag == k))
    if n == 0 or diag <= 0:
        return np.zeros(MAX_LAG), pairs
    return (num / np.maximum(pairs, 1)) / (diag / n), pairs


def neighbour_correlation(fits, rho):
    """Updated lag-1/lag-2 correlation from the regions' normalised residuals.

    Residuals of a fit are less correlated than the noise (the fit absorbs
    part of it), so the estimate is a moment match: the observed lag ratios
    of z zᵀ against those expected for the correlation ``rho`` the fits
    assumed; ``rho`` moves by the difference.  Lags with fewer than
    MIN_LAG_PAIRS pairs stay 0.
    """
    observed, pairs = _lag_ratios([np.outer(f.z, f.z) for f in fits], [f.index for f in fits])
    expected, _ = _lag_ratios([f.z_cov for f in fits], [f.index for f in fits])
    new = np.where(pairs >= MIN_LAG_PAIRS, np.asarray(rho) + observed - expected, 0.0)
    return positive_definite_rho(np.clip(new, -0.95, 0.95))


def _fit_region(y, g, g_err, index, y_c, half_width, rho):
    """GLS fit of A c(κ, y − y_c) with covariance D R(rho) D."""
    res = RegionFit(y_c=float(y_c), half_width=float(half_width), n_points=int(y.size))
    if y.size < 3:
        raise FitError(f"a region needs at least 3 layers, got {y.size}")
    u = y - y_c
    C = np.outer(g_err, g_err) * correlation_matrix(index, rho)
    L = np.linalg.cholesky(C)

    def white(v):
        return solve_triangular(L, v, lower=True)

    def residual(p):
        return white(p[0] * shape_of(p[1], u) - g)

    def jac(p):
        J = np.column_stack([shape_of(p[1], u), p[0] * _shape_slope(p[1], u)])
        return solve_triangular(L, J, lower=True)

    lo, hi = -(COS_LIMIT / half_width) ** 2, (COSH_LIMIT / half_width) ** 2
    A0 = float(np.mean(g)) or 1.0
    best = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OptimizeWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        for c in (-0.7, -0.3, 0.0, 0.3, 0.7, 1.2):
            k0 = min(max(math.copysign((c / half_width) ** 2, c), 0.9 * lo), 0.9 * hi)
            sol = least_squares(residual, [A0, k0], jac=jac, bounds=([-np.inf, lo], [np.inf, hi]),
                                method="trf", x_scale=[abs(A0), 1.0 / half_width ** 2],
                                xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=2000)
            if best is None or sol.cost < best.cost - 1e-12 * max(1.0, best.cost):
                best = sol
    A, kappa = float(best.x[0]), float(best.x[1])
    res.A, res.kappa = A, kappa
    res.k = math.sqrt(abs(kappa))
    res.at_bound = bool(kappa <= lo * (1 - 1e-6) or kappa >= hi * (1 - 1e-6))
    dof = y.size - 2
    chi2 = 2.0 * float(best.cost)
    res.chi2red = chi2 / dof if dof > 0 else math.nan
    resid = g - A * shape_of(kappa, u)
    ss_tot = float(np.sum((g - g.mean()) ** 2))
    res.r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else math.nan
    J = jac(best.x)
    cov = np.linalg.pinv(J.T @ J)
    # whitened residuals: w = (I − H) w_noise with H the hat matrix of Jw
    H = J @ cov @ J.T
    M = L @ (np.eye(y.size) - H) @ np.linalg.inv(L)   # residual = M · noise
    Dinv = np.diag(1.0 / g_err)
    res.z = resid / g_err
    res.index = np.asarray(index)
    res.z_cov = Dinv @ M @ C @ M.T @ Dinv
    if dof > 0:
        cov = cov * max(1.0, res.chi2red)
    res.cov = cov
    res.A_err = math.sqrt(cov[0, 0])
    res.kappa_err = math.sqrt(cov[1, 1])
    if abs(kappa) > res.kappa_err:
        res.k_err = res.kappa_err / (2.0 * res.k)
    else:
        res.k_err = math.sqrt(abs(kappa) + res.kappa_err) - res.k
    return res


def linearised_design(region: RegionFit, y):
    """Columns ∂g/∂A, ∂g/∂κ of the fitted law at its optimum, at y: the smooth
    model of the region, linearised, for layer_errors.py."""
    u = np.asarray(y, float) - region.y_c
    return np.column_stack([shape_of(region.kappa, u),
                            region.A * _shape_slope(region.kappa, u)])


def interface_mask(y_frac, interface, skip_layers, n_layers=None):
    """True for layers at least ``skip_layers`` layer thicknesses (measured
    from the layer centre) away from every interface (0, y_int, 1)."""
    y_frac = np.asarray(y_frac, float)
    n = n_layers or y_frac.size
    dist = np.min(np.abs(y_frac[:, None] - np.array([0.0, interface, 1.0])[None, :]),
                  axis=1) * n
    return dist >= skip_layers - 1e-6 if skip_layers > 0 else np.ones(y_frac.size, bool)


@dataclass
class SystemFit:
    lo: RegionFit
    up: RegionFit
    Ly: float
    interface: float
    skip_layers: int
    used: np.ndarray
    lower: np.ndarray
    rho: np.ndarray

    @property
    def y_int(self):
        return self.interface * self.Ly

    def measured(self) -> dict:
        """A and k of both materials and A_lo/A_up, as measured numbers (the
        fits' errors; the ratio's propagated)."""
        out = {}
        for side, reg in (("lo", self.lo), ("up", self.up)):
            out[f"A_{side}"] = measured(reg.A, reg.A_err)
            out[f"k_{side}"] = measured(reg.k, reg.k_err)
        out["A_lo_over_A_up"] = out["A_lo"] / out["A_up"]
        return out


def fit_system(y, g, g_err, Ly, interface, skip_layers=1, y_frac=None, iterations=4):
    """Fit both regions of one profile; the neighbour correlation is
    re-estimated from the residuals ``iterations`` times (from zero)."""
    y, g, g_err = (np.asarray(a, float) for a in (y, g, g_err))
    y_frac = y / Ly if y_frac is None else np.asarray(y_frac, float)
    if not (np.all(np.isfinite(g_err)) and np.all(g_err > 0)):
        bad = int(np.sum(~(np.isfinite(g_err) & (g_err > 0))))
        raise FitError(f"{bad} layer(s) without a positive standard error")
    n = y.size
    index = np.empty(n, int)
    index[np.argsort(y_frac)] = np.arange(n)
    lower = y_frac < interface
    used = interface_mask(y_frac, interface, skip_layers, n) & np.isfinite(g)
    y_int = interface * Ly
    regions = {"lo": (lower & used, 0.5 * y_int, 0.5 * y_int),
               "up": (~lower & used, 0.5 * (y_int + Ly), 0.5 * (Ly - y_int))}
    rho = np.zeros(MAX_LAG)
    for it in range(iterations):
        fits = {}
        for name, (m, y_c, hw) in regions.items():
            order = np.argsort(y[m])
            fits[name] = (_fit_region(y[m][order], g[m][order], g_err[m][order],
                                      index[m][order], y_c, hw, rho), m, order)
        if it == iterations - 1:
            break
        rho = neighbour_correlation([f for f, _, _ in fits.values()], rho)
    return SystemFit(lo=fits["lo"][0], up=fits["up"][0], Ly=float(Ly),
                     interface=float(interface), skip_layers=int(skip_layers),
                     used=used, lower=lower, rho=rho)
