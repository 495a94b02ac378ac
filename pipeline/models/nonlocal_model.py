"""Nonlocal quasi-static rheology for the two-material shear cell (issue 6).

The paper fits the shear-rate profiles of systems A, B and C with
``A_lo cos`` / ``A_up cosh`` laws and leaves the wavenumbers and the amplitude
ratio as free parameters.  This module *predicts* them from homogeneous data
(the critical friction ``mu_crit`` of each material) and one length ``ell``:

    ell**2 * g''(y) = (mu_crit(y) - tau) * g(y),    g = local shear rate,

with ``tau = sigma_xy/sigma_yy`` uniform, ``mu_crit`` piecewise constant
(lower material on ``[0, y_int)``, upper on ``[y_int, Ly)``), ``g`` and
``ell**2 g'`` continuous at both interfaces (``y_int`` and ``0 == Ly``) and
``g`` periodic.  ``tau`` is the ground-state eigenvalue: the only one with a
positive periodic ``g``.  The derivation and its checks are written up in
``pipeline/models/NONLOCAL_MODEL.md``.

Contents
--------
* ``solve_analytic``          closed-form ground state (brentq on the matching condition)
* ``discrete_two_material``   finite-volume periodic eigenproblem (cross-check)
* ``lever_rule``              parameter-free ``tau`` from a measured layer profile
* ``calibrate_ell``           ``ell`` from one measured ``mu_eff``
* ``calibrate_ell_global``    one ``ell`` for several systems (least squares)
* ``predict``                 the API used by the figures: critical.json + systems -> dict

Lengths are in the simulation's unit (grain radius); ``DIAMETER = 2.0`` is the
monodisperse diameter used to quote ``ell/d``.  Only numpy and scipy are used.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy import linalg, optimize, sparse
from scipy.sparse import linalg as sparse_linalg

from ..analysis.measured import jsonable, mean_and_err, measured, record
from .cell import as_number, check_geometry, find_material, layer_width, mc_stat, overlap

DIAMETER = 2.0              # monodisperse grains of radius 1
DEFAULT_SAMPLES = 400       # Monte-Carlo samples for error propagation
DEFAULT_SEED = 20110606     # fixed: the output is reproducible bit for bit
PROFILE_POINTS = 241        # points of the predicted profile on [0, Ly]
LOG_ELL_RANGE = (-4.0, 4.0)  # search range of log10(ell/Ly) in calibrations
_FLAT_TOL = 1e-14           # |mu_up - mu_lo| below this: one material


class CalibrationError(ValueError):
    """No ell reproduces the requested mu_eff (reason in the message)."""


# ---------------------------------------------------------------------------
# Analytic ground state
# ---------------------------------------------------------------------------

def volume_average_mu(mu_lo, mu_up, y_int, Ly):
    """Thickness-weighted mean of mu_crit: the ell -> infinity limit of tau.

    Testing with g = const in the Rayleigh quotient shows tau(ell) is always
    below it, so a two-material system can never resist more than this.
    """
    return (mu_lo * y_int + mu_up * (Ly - y_int)) / Ly


def _ground_tau_vec(mu_s, mu_h, h_s, h_h, ell_s, ell_h, iterations=64):
    """Vectorised bisection for tau with mu_s < mu_h (soft / hard material).

    Solves the matching condition multiplied by cos(theta_s) so that it has no
    pole inside the bracket:

        G(tau) = ell_s^2 k_s sin(theta_s) - ell_h^2 k_h tanh(theta_h) cos(theta_s)

    with theta = k h / 2, k_s = sqrt(tau - mu_s)/ell_s (cos region),
    k_h = sqrt(mu_h - tau)/ell_h (cosh region).  G < 0 at tau = mu_s, G > 0 at
    the upper end of the bracket, and G increases monotonically in between, so
    the root is unique: it is the ground state (cos stays positive, theta_s <
    pi/2).
    """
    mu_s, mu_h, h_s, h_h, ell_s, ell_h = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (mu_s, mu_h, h_s, h_h, ell_s, ell_h)))
    lo = mu_s.copy()
    hi = np.minimum(mu_h, mu_s + (math.pi * ell_s / h_s) ** 2)

    def G(tau):
        ks = np.sqrt(np.maximum(tau - mu_s, 0.0)) / ell_s
        kh = np.sqrt(np.maximum(mu_h - tau, 0.0)) / ell_h
        ts = ks * h_s / 2
        return ell_s ** 2 * ks * np.sin(ts) - ell_h ** 2 * kh * np.tanh(kh * h_h / 2) * np.cos(ts)

    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        pos = G(mid) > 0
        hi = np.where(pos, mid, hi)
        lo = np.where(pos, lo, mid)
    return 0.5 * (lo + hi)


def tau_of_ell(mu_lo, mu_up, y_int, Ly, ell, ell_up=None, iterations=64):
    """Ground-state tau (vectorised over any argument; NaN where undefined).

    Bisection: 64 halvings of a bracket narrower than |mu_up - mu_lo| reach
    the float64 resolution of tau; fewer are enough for coarse scans.
    """
    ell_lo = np.asarray(ell, dtype=float)
    ell_hi = ell_lo if ell_up is None else np.asarray(ell_up, dtype=float)
    mu_lo, mu_up, y_int, Ly = (np.asarray(a, dtype=float) for a in (mu_lo, mu_up, y_int, Ly))
    h_lo, h_up = y_int, Ly - y_int
    lower_soft = mu_lo <= mu_up
    mu_s = np.where(lower_soft, mu_lo, mu_up)
    mu_h = np.where(lower_soft, mu_up, mu_lo)
    h_s = np.where(lower_soft, h_lo, h_up)
    h_h = np.where(lower_soft, h_up, h_lo)
    e_s = np.where(lower_soft, ell_lo, ell_hi)
    e_h = np.where(lower_soft, ell_hi, ell_lo)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        tau = _ground_tau_vec(mu_s, mu_h, h_s, h_h, e_s, e_h, iterations)
        flat = np.abs(mu_h - mu_s) < _FLAT_TOL
        tau = np.where(flat, mu_s, tau)
        bad = ~(np.isfinite(mu_s) & np.isfinite(mu_h) & (h_s > 0) & (h_h > 0) & (e_s > 0) & (e_h > 0))
        tau = np.where(bad, np.nan, tau)
    return tau if tau.ndim else float(tau)


def _region_shape(mu, tau, ell):
    """(k, kind): kind 'cos' if tau > mu, 'cosh' if tau < mu, 'flat' if equal."""
    d = tau - mu
    if abs(d) <= 1e-15 * max(1.0, abs(mu)):
        return 0.0, "flat"
    return math.sqrt(abs(d)) / ell, ("cos" if d > 0 else "cosh")


def _c(kind, x):
    """Even solution of g'' = -+k^2 g evaluated at k*(y - y_c) = x."""
    if kind == "cos":
        return np.cos(x)
    if kind == "cosh":
        return np.cosh(x)
    return np.ones_like(np.asarray(x, dtype=float))


def _c_slope(kind, x):
    """d/dx of _c: the derivative g'/(A k)."""
    if kind == "cos":
        return -np.sin(x)
    if kind == "cosh":
        return np.sinh(x)
    return np.zeros_like(np.asarray(x, dtype=float))


def _c_integral(kind, k, h):
    """Integral of _c(kind, k (y - y_c)) over a region of width h centred on y_c."""
    if kind == "flat" or k * h < 1e-12:
        return h
    half = k * h / 2
    return 2 * (math.sin(half) if kind == "cos" else math.sinh(half)) / k


def matching_residual(tau, mu_lo, mu_up, y_int, Ly, ell, ell_up=None):
    """Flux mismatch at an interface for the symmetric ansatz (zero at the solution).

    Returns  ell_lo^2 g_lo'(y_int)/g_lo(y_int) - ell_up^2 g_up'(y_int)/g_up(y_int)
    for g_lo even about y_int/2 and g_up even about (y_int+Ly)/2.  With cos
    below and cosh above and one ell this is
    -k_lo tan(k_lo h_lo/2) + k_up tanh(k_up h_up/2) (times ell^2).
    """
    ell_lo = float(ell)
    ell_hi = ell_lo if ell_up is None else float(ell_up)
    h_lo, h_up = y_int, Ly - y_int
    k_lo, kind_lo = _region_shape(mu_lo, tau, ell_lo)
    k_up, kind_up = _region_shape(mu_up, tau, ell_hi)
    # g_lo is evaluated at y - y_c = +h_lo/2, g_up at y - y_c = -h_up/2
    x_lo, x_up = k_lo * h_lo / 2, -k_up * h_up / 2
    log_d_lo = k_lo * _c_slope(kind_lo, x_lo) / _c(kind_lo, x_lo)
    log_d_up = k_up * _c_slope(kind_up, x_up) / _c(kind_up, x_up)
    return float(ell_lo ** 2 * log_d_lo - ell_hi ** 2 * log_d_up)


def solve_analytic(mu_lo, mu_up, y_int, Ly, ell, ell_up=None, n_grid=PROFILE_POINTS):
    """Closed-form ground state of the two-material periodic cell.

    Parameters: critical frictions of the lower/upper material, interface
    height ``y_int`` and period ``Ly`` (length units), nonlocal length ``ell``
    (``ell_up`` for a different length in the upper material).

    Returns a dict with ``tau`` (= predicted mu_eff), ``k_lo``, ``k_up``,
    ``shape_lo``/``shape_up`` ('cos', 'cosh' or 'flat'), amplitudes ``A_lo``,
    ``A_up`` of g/<g> (so the profile averages to one, like the measured
    ``shear_rate_ratio``), ``A_lo_over_A_up``, the strain weights ``W_lo``,
    ``W_up`` (integral of g/<g> over each material, divided by Ly), and the
    profile ``y``, ``shear_rate_ratio`` on ``n_grid`` points of [0, Ly] (plus
    the interface itself).
    """
    mu_lo, mu_up, y_int, Ly, ell = (float(a) for a in (mu_lo, mu_up, y_int, Ly, ell))
    ell_lo = ell
    ell_hi = ell if ell_up is None else float(ell_up)
    check_geometry(y_int, Ly)
    if not (ell_lo > 0 and ell_hi > 0):
        raise ValueError(f"ell must be positive, got {ell_lo!r}, {ell_hi!r}")
    if not (math.isfinite(mu_lo) and math.isfinite(mu_up)):
        raise ValueError("mu_crit must be finite")
    h_lo, h_up = y_int, Ly - y_int

    if abs(mu_up - mu_lo) < _FLAT_TOL:
        tau = mu_lo
    else:
        # bracket of the ground state between the soft material's mu_crit and
        # the first zero of its cos at the region edge (or the hard mu_crit)
        soft_lo = mu_lo < mu_up
        mu_s, h_s, e_s = (mu_lo, h_lo, ell_lo) if soft_lo else (mu_up, h_up, ell_hi)
        mu_h, h_h, e_h = (mu_up, h_up, ell_hi) if soft_lo else (mu_lo, h_lo, ell_lo)
        top = min(mu_h, mu_s + (math.pi * e_s / h_s) ** 2)

        def G(tau):  # pole-free form of the matching condition, see _ground_tau_vec
            ks = math.sqrt(max(tau - mu_s, 0.0)) / e_s
            kh = math.sqrt(max(mu_h - tau, 0.0)) / e_h
            return (e_s ** 2 * ks * math.sin(ks * h_s / 2)
                    - e_h ** 2 * kh * math.tanh(kh * h_h / 2) * math.cos(ks * h_s / 2))

        if G(top) <= 0.0:      # only by rounding, when top is within eps of mu_s
            tau = top
        else:
            tau = optimize.brentq(G, mu_s, top, xtol=1e-16, rtol=4 * np.finfo(float).eps,
                                  maxiter=500)

    k_lo, kind_lo = _region_shape(mu_lo, tau, ell_lo)
    k_up, kind_up = _region_shape(mu_up, tau, ell_hi)
    # continuity of g at y_int: A_lo c_lo(k_lo h_lo/2) = A_up c_up(k_up h_up/2)
    c_lo_edge = float(_c(kind_lo, k_lo * h_lo / 2))
    c_up_edge = float(_c(kind_up, k_up * h_up / 2))
    ratio = c_up_edge / c_lo_edge
    I_lo = _c_integral(kind_lo, k_lo, h_lo)
    I_up = _c_integral(kind_up, k_up, h_up)
    A_up = Ly / (ratio * I_lo + I_up)       # normalisation: mean of g over [0, Ly] is 1
    A_lo = ratio * A_up
    sol = {
        "tau": float(tau), "mu_lo": mu_lo, "mu_up": mu_up, "y_int": y_int, "Ly": Ly,
        "ell": ell_lo, "ell_up": ell_hi,
        "k_lo": float(k_lo), "k_up": float(k_up), "shape_lo": kind_lo, "shape_up": kind_up,
        "A_lo": float(A_lo), "A_up": float(A_up), "A_lo_over_A_up": float(ratio),
        "W_lo": float(A_lo * I_lo / Ly), "W_up": float(A_up * I_up / Ly),
    }
    y = np.union1d(np.linspace(0.0, Ly, int(n_grid)), [y_int])
    sol["y"] = y
    sol["shear_rate_ratio"] = analytic_profile(sol, y)
    return sol


def analytic_profile(sol, y):
    """g(y)/<g> of a ``solve_analytic`` result at arbitrary y (periodic in Ly)."""
    Ly, y_int = sol["Ly"], sol["y_int"]
    y = np.mod(np.asarray(y, dtype=float), Ly)
    # y == Ly (the interface 0 = Ly) maps to 0 and belongs to the lower material; both
    # sides agree there because g is continuous.
    lower = y < y_int
    g_lo = sol["A_lo"] * _c(sol["shape_lo"], sol["k_lo"] * (y - y_int / 2))
    g_up = sol["A_up"] * _c(sol["shape_up"], sol["k_up"] * (y - (y_int + Ly) / 2))
    return np.where(lower, g_lo, g_up)


def _antiderivative(kind, A, k, x):
    """Integral of A c(kind, k s) ds from s = 0 to s = x."""
    if kind == "flat" or k == 0.0:
        return A * x
    return A * (np.sin(k * x) if kind == "cos" else np.sinh(k * x)) / k


def analytic_cumulative(sol, y):
    """Integral of g/<g> from 0 to y (any real y; g is periodic, its mean is one)."""
    Ly, y_int = sol["Ly"], sol["y_int"]
    y = np.asarray(y, dtype=float)
    periods = np.floor(y / Ly)
    r = y - periods * Ly
    c_lo, c_up = y_int / 2, (y_int + Ly) / 2
    lo = sol["A_lo"], sol["k_lo"]
    up = sol["A_up"], sol["k_up"]
    F_lo = (_antiderivative(sol["shape_lo"], *lo, np.minimum(r, y_int) - c_lo)
            - _antiderivative(sol["shape_lo"], *lo, -c_lo))
    F_up = (_antiderivative(sol["shape_up"], *up, np.maximum(r, y_int) - c_up)
            - _antiderivative(sol["shape_up"], *up, y_int - c_up))
    return periods * Ly + F_lo + F_up


def layer_average_profile(sol, y_centres, width=None):
    """Exact average of the analytic profile over layers centred on y_centres."""
    y_centres = np.asarray(y_centres, dtype=float)
    if width is None:
        width = layer_width(y_centres, sol["Ly"])
    return (analytic_cumulative(sol, y_centres + width / 2)
            - analytic_cumulative(sol, y_centres - width / 2)) / width


# ---------------------------------------------------------------------------
# Discretised (finite-volume) ground state
# ---------------------------------------------------------------------------

def periodic_operator(mu_cells, ell2_faces, h):
    """Sparse matrix of  mu_crit - d/dy (ell^2 d/dy)  on a periodic cell grid.

    ``mu_cells[i]`` is the cell average of mu_crit over cell i, ``ell2_faces[i]``
    the value of ell^2 on the face between cells i and i+1 (face n-1 joins the
    last cell to the first).  The flux form keeps ell^2 g' continuous across a
    jump of ell, and the matrix is symmetric with non-positive off-diagonals, so
    its lowest eigenvector is the positive (Perron-Frobenius) ground state.
    """
    mu_cells = np.asarray(mu_cells, dtype=float)
    e = np.asarray(ell2_faces, dtype=float) / h ** 2
    n = mu_cells.size
    if n < 3:
        raise ValueError("need at least 3 cells")
    e_left = np.roll(e, 1)                   # face i-1/2 of cell i
    diag = mu_cells + e + e_left
    rows = np.concatenate([np.arange(n), np.arange(n), (np.arange(n) + 1) % n])
    cols = np.concatenate([np.arange(n), (np.arange(n) + 1) % n, np.arange(n)])
    vals = np.concatenate([diag, -e, -e])
    return sparse.csr_matrix((vals, (rows, cols)), shape=(n, n))


def discrete_ground_state(mu_cells, ell2_faces, h, dense_max=1500):
    """Lowest eigenpair of ``periodic_operator``: (tau, g) with g > 0, mean(g) = 1."""
    M = periodic_operator(mu_cells, ell2_faces, h)
    n = M.shape[0]
    if n <= dense_max:
        w, v = linalg.eigh(M.toarray(), subset_by_index=[0, 0])
        tau, g = float(w[0]), v[:, 0]
    else:
        # every eigenvalue is >= min(mu) (the -d/dy ell^2 d/dy part is positive
        # semi-definite): a shift below min(mu) makes the ground state the one
        # nearest to sigma.
        mu = np.asarray(mu_cells, dtype=float)
        sigma = mu.min() - 1e-3 * (mu.max() - mu.min()) - 1e-9
        w, v = sparse_linalg.eigsh(M.tocsc(), k=1, sigma=sigma, which="LM", tol=1e-14)
        tau, g = float(w[0]), v[:, 0]
    g = g * np.sign(g.sum())
    return tau, g / g.mean()


def discrete_two_material(mu_lo, mu_up, y_int, Ly, ell, n, ell_up=None):
    """Finite-volume ground state on n equal cells of [0, Ly].

    mu_crit is averaged exactly over each cell (a cell cut by the interface gets
    the length-weighted mean); ell^2 on a face is the harmonic mean of ell^2 over
    the stretch between the two neighbouring cell centres (exact flux
    continuity for piecewise-constant ell).  Returns (tau, y_centres, g/<g>).
    """
    check_geometry(y_int, Ly)
    ell_lo = float(ell)
    ell_hi = ell_lo if ell_up is None else float(ell_up)
    h = Ly / n
    edges = np.arange(n + 1) * h
    a, b = edges[:-1], edges[1:]
    f_lo = overlap(a, b, 0.0, y_int) / h
    mu_cells = mu_lo * f_lo + mu_up * (1 - f_lo)
    centres = (a + b) / 2
    # stretch [c_i, c_i + h] around face i (wrapping through Ly = 0)
    s0, s1 = centres, centres + h
    len_lo = overlap(s0, s1, 0.0, y_int) + overlap(s0, s1, Ly, Ly + y_int)
    inv = (len_lo / ell_lo ** 2 + (h - len_lo) / ell_hi ** 2) / h
    tau, g = discrete_ground_state(mu_cells, 1.0 / inv, h)
    return tau, centres, g


# ---------------------------------------------------------------------------
# Lever rule (parameter free)
# ---------------------------------------------------------------------------

def strain_weights(y, shear_rate_ratio, y_int, Ly, width=None):
    """(W_lo, W_up): integral of the layer profile over each material.

    Layers have the given width (default: the spacing of the centres); a layer
    cut by an interface (y_int, or 0 = Ly) contributes to both materials in
    proportion to the length it has on each side.
    """
    y = np.asarray(y, dtype=float)
    r = np.asarray(shear_rate_ratio, dtype=float)
    if width is None:
        width = layer_width(y, Ly)
    a, b = y - width / 2, y + width / 2
    in_lo = (overlap(a, b, 0.0, y_int) + overlap(a, b, Ly, Ly + y_int)
             + overlap(a, b, -Ly, -Ly + y_int))
    in_lo = np.clip(in_lo, 0.0, width)
    ok = np.isfinite(r) & np.isfinite(y)
    W_lo = float(np.sum((r * in_lo)[ok]))
    W_up = float(np.sum((r * (width - in_lo))[ok]))
    return W_lo, W_up


def lever_rule(mu_lo, mu_up, W_lo, W_up):
    """tau = (mu_lo W_lo + mu_up W_up)/(W_lo + W_up); vectorised over mu."""
    W = W_lo + W_up
    return (np.asarray(mu_lo) * W_lo + np.asarray(mu_up) * W_up) / W


# ---------------------------------------------------------------------------
# Calibration of ell
# ---------------------------------------------------------------------------

def _calibrate_vec(mu_eff, mu_lo, mu_up, y_int, Ly, iterations=70):
    """Vectorised inverse of tau(ell): NaN where mu_eff is out of reach."""
    mu_eff, mu_lo, mu_up, y_int, Ly = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (mu_eff, mu_lo, mu_up, y_int, Ly)))
    lo = np.full(mu_eff.shape, LOG_ELL_RANGE[0])
    hi = np.full(mu_eff.shape, LOG_ELL_RANGE[1])
    t_lo = tau_of_ell(mu_lo, mu_up, y_int, Ly, Ly * 10 ** lo)
    t_hi = tau_of_ell(mu_lo, mu_up, y_int, Ly, Ly * 10 ** hi)
    increasing = t_hi > t_lo
    reach = np.where(increasing, (mu_eff > t_lo) & (mu_eff < t_hi),
                     (mu_eff < t_lo) & (mu_eff > t_hi))
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        t = tau_of_ell(mu_lo, mu_up, y_int, Ly, Ly * 10 ** mid)
        up = np.where(increasing, t > mu_eff, t < mu_eff)
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
    ell = Ly * 10 ** (0.5 * (lo + hi))
    return np.where(reach, ell, np.nan)


def calibrate_ell(mu_eff_measured, mu_lo, mu_up, y_int, Ly):
    """The ell for which the ground state has tau = mu_eff_measured (brentq in log ell).

    tau(ell) grows monotonically from min(mu_lo, mu_up) (ell -> 0, flow confined
    to the soft material) to the thickness-weighted mean of mu_crit (ell -> oo,
    uniform flow), so a solution exists, and is unique, only strictly inside that
    window.  Raises ``CalibrationError`` otherwise.
    """
    mu_eff, mu_lo, mu_up, y_int, Ly = (float(a) for a in (mu_eff_measured, mu_lo, mu_up, y_int, Ly))
    check_geometry(y_int, Ly)
    if not all(math.isfinite(v) for v in (mu_eff, mu_lo, mu_up)):
        raise CalibrationError("mu_eff or mu_crit is not a finite number")
    if abs(mu_up - mu_lo) < _FLAT_TOL:
        raise CalibrationError("both materials have the same mu_crit: tau does not depend on ell")
    lo_bound = min(mu_lo, mu_up)
    hi_bound = volume_average_mu(mu_lo, mu_up, y_int, Ly)
    if not (lo_bound < mu_eff < hi_bound):
        raise CalibrationError(
            f"mu_eff={mu_eff:.5g} outside the model's window ({lo_bound:.5g}, {hi_bound:.5g}) "
            "= (softer mu_crit, thickness-weighted mean mu_crit): no ell reproduces it")
    def f(log_ell):          # increasing in ell whichever material is the softer one
        return tau_of_ell(mu_lo, mu_up, y_int, Ly, Ly * 10 ** log_ell) - mu_eff

    a, b = LOG_ELL_RANGE
    if f(a) >= 0 or f(b) <= 0:
        raise CalibrationError(
            f"mu_eff={mu_eff:.5g} needs ell/Ly outside [1e{a:g}, 1e{b:g}]")
    return float(Ly * 10 ** optimize.brentq(f, a, b, xtol=1e-13))


def _minimise_vec(fun, a, b, iterations=50):
    """Vectorised golden-section search (fun: array of log ell -> array of cost)."""
    invphi = (math.sqrt(5) - 1) / 2
    a = np.asarray(a, dtype=float).copy()
    b = np.asarray(b, dtype=float).copy()
    c = b - invphi * (b - a)
    d = a + invphi * (b - a)
    fc, fd = fun(c), fun(d)
    for _ in range(iterations):
        left = fc < fd                       # minimum in [a, d]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        # on 'left': new d = old c (cost known), new c is fresh; else mirror
        new_c = np.where(left, b - invphi * (b - a), d)
        new_d = np.where(left, c, a + invphi * (b - a))
        fresh = fun(np.where(left, new_c, new_d))
        fc, fd = np.where(left, fresh, fd), np.where(left, fc, fresh)
        c, d = new_c, new_d
    return 0.5 * (a + b)


def calibrate_ell_global(mu_eff, err, mu_lo, mu_up, y_int, Ly, grid=97):
    """One ell for several systems: minimise sum(((tau_s(ell) - mu_eff_s)/err_s)^2).

    Arguments are arrays with the systems along the last axis (leading axes are
    Monte-Carlo samples).  A coarse scan over log10(ell/Ly_mean) followed by a
    golden-section refinement around the best grid point.  Returns (ell, chi2,
    at_bound) arrays over the leading axes; ``at_bound`` flags minima at the
    edge of the search range (the data want ell -> 0 or ell -> infinity).
    """
    mu_eff, err, mu_lo, mu_up, y_int, Ly = (
        np.atleast_2d(a) for a in np.broadcast_arrays(
            *(np.asarray(v, dtype=float) for v in (mu_eff, err, mu_lo, mu_up, y_int, Ly))))
    scale = np.mean(Ly, axis=-1)            # reference length, one per sample
    logs = np.linspace(LOG_ELL_RANGE[0], LOG_ELL_RANGE[1], grid)

    def chi2(log_rel, iterations=64):        # log_rel: (N,) or (N, G) -> same shape
        lr = np.asarray(log_rel, dtype=float)
        extra = (1,) * (lr.ndim - 1)
        ell = (scale.reshape(-1, *extra) * 10 ** lr)[..., None]

        def ex(a):                           # (N, S) -> (N, [1,] S)
            return a.reshape(a.shape[0], *extra, a.shape[-1])

        t = tau_of_ell(ex(mu_lo), ex(mu_up), ex(y_int), ex(Ly), ell, iterations=iterations)
        return np.sum(((t - ex(mu_eff)) / ex(err)) ** 2, axis=-1)

    grid_vals = np.broadcast_to(logs, scale.shape + logs.shape)
    c = chi2(grid_vals, iterations=36)     # tau to ~1e-12: enough to rank grid points
    i = np.argmin(c, axis=-1)
    lo = logs[np.clip(i - 1, 0, grid - 1)]
    hi = logs[np.clip(i + 1, 0, grid - 1)]
    best = _minimise_vec(chi2, lo, hi)
    at_bound = (i == 0) | (i == grid - 1)
    return scale * 10 ** best, chi2(best), at_bound


# ---------------------------------------------------------------------------
# predict(): critical.json + systems -> JSON-ready dict
# ---------------------------------------------------------------------------

def _null_stat():
    return {"mean": None, "err": None}


def _ratio_stat(a, b):
    """(a/b) with first-order error from (mean, err) pairs; NaNs propagate."""
    return record(measured(*a) / measured(*b)) if b[0] != 0 else {"mean": None, "err": None}


def _parse_system(name, spec, materials):
    """Collect one system's inputs; `problems` lists what makes it unusable."""
    sysd = {"name": name, "problems": [], "notes": []}
    if not isinstance(spec, dict):
        sysd["problems"].append("system entry is not a dict")
        spec = {}
    f_lo, f_up = as_number(spec.get("friction_lower")), as_number(spec.get("friction_upper"))
    frac = as_number(spec.get("interface"))
    Ly = as_number(spec.get("Ly"))
    prof = spec.get("profile") if isinstance(spec.get("profile"), dict) else {}
    y = np.asarray([as_number(v) for v in (prof.get("y") or [])], dtype=float)
    r = np.asarray([as_number(v) for v in (prof.get("shear_rate_ratio") or [])], dtype=float)
    if y.size != r.size:
        sysd["notes"].append("profile y and shear_rate_ratio differ in length: profile ignored")
        y, r = np.array([]), np.array([])
    if not (math.isfinite(Ly) and Ly > 0):
        if y.size >= 2 and np.all(np.isfinite(y)):
            width = layer_width(y, 1.0)
            Ly = float(np.max(y) + width / 2)
            sysd["notes"].append(f"Ly missing: taken as {Ly:.4g} from the profile's layers")
        else:
            sysd["problems"].append("Ly missing or not positive")
    if not (math.isfinite(frac) and 0 < frac < 1):
        sysd["problems"].append(f"interface fraction {spec.get('interface')!r} not in (0, 1)")
    mats = {}
    for side, f in (("lo", f_lo), ("up", f_up)):
        entry = find_material(materials, f)
        m, e = mean_and_err(entry.get("mu_crit")) if entry else (float("nan"), float("nan"))
        if not math.isfinite(f):
            sysd["problems"].append(f"friction_{'lower' if side == 'lo' else 'upper'} missing")
        elif entry is None:
            sysd["problems"].append(f"no critical.json material with friction {f!r}")
        elif not math.isfinite(m):
            sysd["problems"].append(f"mu_crit of friction {f:g} is missing")
        if math.isfinite(m) and not (math.isfinite(e) and e >= 0):
            sysd["notes"].append(f"mu_crit error of friction {f:g} unknown: treated as exact")
            e = 0.0
        mats[side] = (f, m, e)
    mu_eff = mean_and_err(spec.get("mu_eff"))
    if not math.isfinite(mu_eff[0]):
        sysd["notes"].append("measured mu_eff missing")
    fit = spec.get("fit") if isinstance(spec.get("fit"), dict) else {}
    k_lo, k_up = mean_and_err(fit.get("k_lo")), mean_and_err(fit.get("k_up"))
    ratio = mean_and_err(fit.get("A_lo_over_A_up"))
    if not math.isfinite(ratio[0]):
        ratio = mean_and_err(_ratio_stat(mean_and_err(fit.get("A_lo")), mean_and_err(fit.get("A_up"))))
    sysd.update(f_lo=mats["lo"][0], f_up=mats["up"][0],
                mu_lo=mats["lo"][1:], mu_up=mats["up"][1:],
                Ly=Ly, y_int=frac * Ly if math.isfinite(frac) else float("nan"),
                mu_eff=mu_eff, k_lo=k_lo, k_up=k_up, ratio=ratio, y=y, r=r)
    return sysd


def _sample_inputs(parsed, rng, n):
    """Monte-Carlo draws; mu_crit of one material is one draw shared by all systems."""
    frictions = sorted({s[k] for s in parsed.values() if not s["problems"] for k in ("f_lo", "f_up")})
    draws = {}
    for f in frictions:
        src = next(s for s in parsed.values() if not s["problems"]
                   and (s["f_lo"] == f or s["f_up"] == f))
        m, e = src["mu_lo"] if src["f_lo"] == f else src["mu_up"]
        draws[f] = m + e * rng.standard_normal(n)
    out = {}
    for name, s in parsed.items():
        z = rng.standard_normal(n)           # drawn for every system: stable streams
        if s["problems"]:
            continue
        m, e = s["mu_eff"]
        e = e if math.isfinite(e) and e >= 0 else 0.0
        out[name] = {"mu_lo": draws[s["f_lo"]], "mu_up": draws[s["f_up"]],
                     "mu_eff": m + e * z if math.isfinite(m) else np.full(n, np.nan)}
    return out


def _model_outputs(mu_lo, mu_up, y_int, Ly, ell):
    """Vectorised predictions (tau, k_lo, k_up, A_lo/A_up) for arrays of inputs."""
    with np.errstate(all="ignore"):
        tau = tau_of_ell(mu_lo, mu_up, y_int, Ly, ell)
        k_lo = np.sqrt(np.abs(tau - mu_lo)) / ell
        k_up = np.sqrt(np.abs(tau - mu_up)) / ell
        c_lo = np.where(tau >= mu_lo, np.cos(k_lo * y_int / 2), np.cosh(k_lo * y_int / 2))
        c_up = np.where(tau >= mu_up, np.cos(k_up * (Ly - y_int) / 2),
                        np.cosh(k_up * (Ly - y_int) / 2))
        ratio = c_up / c_lo
    return {"mu_eff": tau, "k_lo": k_lo, "k_up": k_up, "A_lo_over_A_up": ratio}


def _prediction_entry(s, ell_nom, ell_samples, samples):
    """Prediction block of one system for one calibration."""
    keys = ("mu_eff", "k_lo", "k_up", "A_lo_over_A_up", "A_lo", "A_up")
    entry = {k: _null_stat() for k in keys}
    entry.update({"profile": None, "profile_layers": None, "profile_rms_deviation": None})
    if not math.isfinite(ell_nom):
        return entry
    mu_lo, mu_up = s["mu_lo"][0], s["mu_up"][0]
    try:
        sol = solve_analytic(mu_lo, mu_up, s["y_int"], s["Ly"], ell_nom)
    except OverflowError:
        # ell so short against the cell that cosh(k h / 2) leaves the double
        # range (calibrations on data that are not physics, e.g. the smoke
        # profile): the model makes no prediction rather than a crash.
        return entry
    mc = _model_outputs(samples["mu_lo"], samples["mu_up"], s["y_int"], s["Ly"], ell_samples)
    for k in ("mu_eff", "k_lo", "k_up", "A_lo_over_A_up"):
        entry[k] = mc_stat(sol["tau"] if k == "mu_eff" else sol[k], mc[k])
    # normalised amplitudes: only the nominal value (their errors follow the ratio's)
    entry["A_lo"] = {"mean": sol["A_lo"], "err": None}
    entry["A_up"] = {"mean": sol["A_up"], "err": None}
    entry["shape_lo"], entry["shape_up"] = sol["shape_lo"], sol["shape_up"]
    entry["profile"] = {"y": sol["y"], "shear_rate_ratio": sol["shear_rate_ratio"]}
    if s["y"].size:
        layers = layer_average_profile(sol, s["y"])
        entry["profile_layers"] = {"y": s["y"], "shear_rate_ratio": layers}
        ok = np.isfinite(s["r"])
        if ok.any():
            entry["profile_rms_deviation"] = float(np.sqrt(np.mean((layers[ok] - s["r"][ok]) ** 2)))
    return entry


def _calibration_entry(ell_nom, ell_samples, used, notes, extra=None):
    entry = {"ell": mc_stat(ell_nom, ell_samples),
             "ell_over_d": mc_stat(ell_nom / DIAMETER, np.asarray(ell_samples) / DIAMETER),
             "systems_used": list(used),
             "valid_fraction": float(np.mean(np.isfinite(ell_samples))) if np.size(ell_samples) else 0.0,
             "notes": "; ".join(notes)}
    if extra:
        entry.update(extra)
    return entry


def predict(critical, systems, calibrate_on="A", n_samples=DEFAULT_SAMPLES, seed=DEFAULT_SEED):
    """Model predictions for the two-material systems, with Monte-Carlo errors.

    ``critical``: the pipeline's critical.json (``materials`` keyed by friction).
    ``systems``: {"A": {"friction_lower", "friction_upper", "interface" (fraction
    of Ly), "Ly", "mu_eff": {"mean","err"}, "profile": {"y", "shear_rate_ratio"},
    "fit": {"k_lo","k_up","A_lo","A_up","A_lo_over_A_up"}}, ...}.

    Two calibrations of the one free length ell: on the system ``calibrate_on``
    alone (exact inversion) and on all systems with a measured mu_eff (least
    squares weighted by the mu_eff errors).  Errors come from ``n_samples``
    Gaussian draws of every mu_crit (one draw per material, shared by the systems
    that use it) and every measured mu_eff.  Data the model cannot use (a
    missing material, mu_eff outside the model's window) give None entries and
    a "notes" string says why; anything else that fails raises.  The result is
    plain JSON.
    """
    notes_top = []
    materials = critical.get("materials", {}) if isinstance(critical, dict) else {}
    if not materials:
        notes_top.append("critical.json has no materials")
    if not isinstance(systems, dict):
        notes_top.append("systems is not a dict")
        systems = {}
    rng = np.random.default_rng(seed)
    n = int(max(n_samples, 1))
    parsed = {name: _parse_system(name, systems[name], materials) for name in sorted(systems)}
    samples = _sample_inputs(parsed, rng, n)
    usable = [k for k, s in parsed.items() if not s["problems"]]
    tag = f"calib_{calibrate_on}"

    # -- calibration on one system ---------------------------------------------
    cal_notes = []
    ell_one, ell_one_s = float("nan"), np.full(n, np.nan)
    if calibrate_on not in parsed:
        cal_notes.append(f"system {calibrate_on} not given")
    elif parsed[calibrate_on]["problems"]:
        cal_notes.append(f"system {calibrate_on} unusable: " + "; ".join(parsed[calibrate_on]["problems"]))
    else:
        s = parsed[calibrate_on]
        try:
            ell_one = calibrate_ell(s["mu_eff"][0], s["mu_lo"][0], s["mu_up"][0], s["y_int"], s["Ly"])
        except CalibrationError as exc:      # a data condition, not a bug
            cal_notes.append(f"nominal calibration failed: {exc}")
        smp = samples[calibrate_on]
        ell_one_s = _calibrate_vec(smp["mu_eff"], smp["mu_lo"], smp["mu_up"], s["y_int"], s["Ly"])
        dropped = int(np.sum(~np.isfinite(ell_one_s)))
        if dropped:
            cal_notes.append(f"{dropped} of {n} Monte-Carlo draws put mu_eff outside the model's "
                             "window and were dropped")
    cal_one = _calibration_entry(ell_one, ell_one_s, [calibrate_on] if calibrate_on in usable else [],
                                 cal_notes)

    # -- global calibration ------------------------------------------------------
    g_notes = []
    used = [k for k in usable if math.isfinite(parsed[k]["mu_eff"][0])]
    ell_all, ell_all_s, chi2_nom = float("nan"), np.full(n, np.nan), float("nan")
    at_bound = False
    if not used:
        g_notes.append("no usable system with a measured mu_eff")
    else:
        errs = np.array([parsed[k]["mu_eff"][1] for k in used])
        good = np.isfinite(errs) & (errs > 0)
        if not good.any():
            errs = np.ones_like(errs)
            g_notes.append("no valid mu_eff errors: unweighted least squares")
        elif not good.all():
            errs = np.where(good, errs, errs[good].max())
            g_notes.append("missing mu_eff errors replaced by the largest given one")
        geo = {k: np.array([parsed[u][k] for u in used]) for k in ("y_int", "Ly")}
        nom = {k: np.array([parsed[u][k][0] for u in used]) for k in ("mu_eff", "mu_lo", "mu_up")}
        ell_v, chi_v, bound_v = calibrate_ell_global(nom["mu_eff"][None], errs[None], nom["mu_lo"][None],
                                                     nom["mu_up"][None], geo["y_int"][None], geo["Ly"][None])
        ell_all, chi2_nom, at_bound = float(ell_v[0]), float(chi_v[0]), bool(bound_v[0])
        smp = {k: np.stack([samples[u][k] for u in used], axis=-1) for k in ("mu_eff", "mu_lo", "mu_up")}
        ell_all_s, _, bound_s = calibrate_ell_global(smp["mu_eff"], errs[None], smp["mu_lo"], smp["mu_up"],
                                                     geo["y_int"][None], geo["Ly"][None])
        if at_bound:
            g_notes.append("best ell at the edge of the search range (ell/Ly in "
                           f"[1e{LOG_ELL_RANGE[0]:g}, 1e{LOG_ELL_RANGE[1]:g}]): the data ask for ell -> 0 "
                           "or infinity; treat it as a bound, not a value")
        ell_all_s = np.where(bound_s, np.nan, ell_all_s)
        dropped = int(np.sum(bound_s))
        if dropped:
            g_notes.append(f"{dropped} of {n} Monte-Carlo draws had their best ell at the search "
                           "bound and were dropped")
        if len(used) < 2:
            g_notes.append("only one system: the global fit is the single-system calibration")
    cal_all = _calibration_entry(ell_all, ell_all_s, used, g_notes,
                                 {"chi2": chi2_nom, "dof": max(len(used) - 1, 0),
                                  "ell_at_search_bound": at_bound})

    # -- per system ----------------------------------------------------------------
    out_systems, param_free = {}, {}
    for name, s in parsed.items():
        notes = list(s["problems"]) + list(s["notes"])
        entry = {"friction_lower": s.get("f_lo"), "friction_upper": s.get("f_up"),
                 "mu_crit_lower": {"mean": s["mu_lo"][0], "err": s["mu_lo"][1]},
                 "mu_crit_upper": {"mean": s["mu_up"][0], "err": s["mu_up"][1]},
                 "interface": s["y_int"] / s["Ly"] if s["Ly"] else None, "Ly": s["Ly"],
                 "measured": {"mu_eff": dict(zip(("mean", "err"), s["mu_eff"])),
                              "k_lo": dict(zip(("mean", "err"), s["k_lo"])),
                              "k_up": dict(zip(("mean", "err"), s["k_up"])),
                              "A_lo_over_A_up": dict(zip(("mean", "err"), s["ratio"]))},
                 "lever_rule_mu_eff": _null_stat(),
                 "mu_eff_window": {"lower": None, "upper": None},
                 "strain_fraction_lower": None}
        pf = {"k_ratio_model": _null_stat(), "k_ratio_measured": _null_stat(), "notes": ""}
        blank = _prediction_entry(s, float("nan"), None, None)
        entry[f"prediction_{tag}"] = blank
        entry["prediction_calib_all"] = blank
        if not s["problems"]:
            smp = samples[name]
            lo_b, hi_b = min(s["mu_lo"][0], s["mu_up"][0]), volume_average_mu(
                s["mu_lo"][0], s["mu_up"][0], s["y_int"], s["Ly"])
            entry["mu_eff_window"] = {"lower": lo_b, "upper": hi_b}
            m = s["mu_eff"][0]
            if math.isfinite(m) and not (lo_b < m < hi_b):
                notes.append(f"measured mu_eff {m:.4g} outside the model's window ({lo_b:.4g}, {hi_b:.4g}): "
                             "inconsistent with any ell")
            # lever rule
            if s["y"].size:
                W_lo, W_up = strain_weights(s["y"], s["r"], s["y_int"], s["Ly"])
                if W_lo + W_up > 0:
                    entry["lever_rule_mu_eff"] = mc_stat(lever_rule(s["mu_lo"][0], s["mu_up"][0], W_lo, W_up),
                                                       lever_rule(smp["mu_lo"], smp["mu_up"], W_lo, W_up))
                    entry["strain_fraction_lower"] = W_lo / (W_lo + W_up)
                else:
                    notes.append("profile integrates to <= 0: no lever rule")
            else:
                notes.append("no measured profile: no lever rule")
            # predictions
            for key, ell_nom, ell_s in ((f"prediction_{tag}", ell_one, ell_one_s),
                                        ("prediction_calib_all", ell_all, ell_all_s)):
                entry[key] = _prediction_entry(s, ell_nom, ell_s, smp)
            # parameter-free wavenumber ratio
            with np.errstate(all="ignore"):
                kr = np.sqrt(np.abs((smp["mu_eff"] - smp["mu_lo"]) / (smp["mu_up"] - smp["mu_eff"])))
                ok = (smp["mu_eff"] - smp["mu_lo"]) * (smp["mu_up"] - smp["mu_eff"]) > 0
                kr = np.where(ok, kr, np.nan)
            mu_lo, mu_up = s["mu_lo"][0], s["mu_up"][0]
            if not math.isfinite(m):
                pf["notes"] = "no measured mu_eff"
            elif (m - mu_lo) * (mu_up - m) > 0:
                pf["k_ratio_model"] = mc_stat(math.sqrt((m - mu_lo) / (mu_up - m)), kr)
            else:
                pf["notes"] = "mu_eff not between the two mu_crit: no real k ratio"
            pf["k_ratio_measured"] = _ratio_stat(s["k_lo"], s["k_up"])
        else:
            pf["notes"] = "system unusable: " + "; ".join(s["problems"])
        entry["prediction"] = entry["prediction_calib_all"]
        entry["notes"] = "; ".join(notes)
        out_systems[name] = entry
        param_free[name] = pf

    result = {
        "model": "ell^2 g'' = (mu_crit(y) - tau) g, periodic, g and ell^2 g' continuous; "
                 "tau = ground-state eigenvalue",
        "diameter": DIAMETER,
        "monte_carlo": {"samples": n, "seed": seed,
                        "err": "half width of the central 68 % of the draws"},
        "calibrations": {calibrate_on: cal_one, "all": cal_all},
        "systems": out_systems,
        "parameter_free": param_free,
        "notes": "; ".join(notes_top),
    }
    return jsonable(result)


# ---------------------------------------------------------------------------
# Inputs from the paper's quoted numbers (no profiles): for the note and tests
# ---------------------------------------------------------------------------

def paper_inputs(Ly=32.7):
    """critical/systems dicts with the paper's quoted mu_crit and mu_eff values.

    The paper gives no error for mu_crit and no box height; mu_crit errors are
    set to 0.002 here (an assumption) and Ly to a cube of 5000 grains at Phi ~
    0.6.  Predicted mu_eff of B, C from a calibration on A depend only on ell/Ly,
    so this choice does not change them.
    """
    critical = {"materials": {
        "0.1": {"friction": 0.1, "mu_crit": {"mean": 0.264, "err": 0.002}},
        "0.2": {"friction": 0.2, "mu_crit": {"mean": 0.314, "err": 0.002}},
        "0.5": {"friction": 0.5, "mu_crit": {"mean": 0.356, "err": 0.002}}}}
    mu = {"mean": 0.275, "err": 0.003}
    systems = {"A": {"friction_lower": 0.1, "friction_upper": 0.2, "interface": 0.5, "Ly": Ly, "mu_eff": mu},
               "B": {"friction_lower": 0.1, "friction_upper": 0.2, "interface": 0.7, "Ly": Ly, "mu_eff": mu},
               "C": {"friction_lower": 0.1, "friction_upper": 0.5, "interface": 0.5, "Ly": Ly, "mu_eff": mu}}
    return critical, systems


def synthetic_inputs(ell=6.0, Ly=32.7, n_layers=40, noise=0.0, mu_eff_err=0.002, seed=1,
                     mu_crit=None):
    """critical/systems dicts generated by the model itself with a known ell.

    The three systems have the paper's frictions and interfaces; mu_eff is the
    model's tau, the profile its layer average (plus Gaussian noise of relative
    size ``noise``), the "fit" its exact k and amplitudes.  For tests and demos.
    """
    rng = np.random.default_rng(seed)
    mu_crit = mu_crit or {0.1: 0.264, 0.2: 0.314, 0.5: 0.356}
    critical = {"materials": {f"{f:g}": {"friction": f, "mu_crit": {"mean": m, "err": 0.002},
                                         "phi_crit": {"mean": 0.6, "err": 0.001}}
                              for f, m in mu_crit.items()}}
    systems = {}
    for name, (f_lo, f_up, frac) in {"A": (0.1, 0.2, 0.5), "B": (0.1, 0.2, 0.7),
                                     "C": (0.1, 0.5, 0.5)}.items():
        sol = solve_analytic(mu_crit[f_lo], mu_crit[f_up], frac * Ly, Ly, ell)
        y = (np.arange(n_layers) + 0.5) * Ly / n_layers
        r = layer_average_profile(sol, y, Ly / n_layers)
        r = r * (1 + noise * rng.standard_normal(n_layers))
        systems[name] = {
            "friction_lower": f_lo, "friction_upper": f_up, "interface": frac, "Ly": Ly,
            "mu_eff": {"mean": sol["tau"], "err": mu_eff_err},
            "profile": {"y": y.tolist(), "shear_rate_ratio": r.tolist()},
            "fit": {"k_lo": {"mean": sol["k_lo"], "err": 0.05 * sol["k_lo"]},
                    "k_up": {"mean": sol["k_up"], "err": 0.05 * sol["k_up"]},
                    "A_lo": {"mean": sol["A_lo"], "err": 0.02 * sol["A_lo"]},
                    "A_up": {"mean": sol["A_up"], "err": 0.02 * sol["A_up"]},
                    "A_lo_over_A_up": {"mean": sol["A_lo_over_A_up"],
                                       "err": 0.03 * sol["A_lo_over_A_up"]}}}
    return critical, systems


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--critical", type=Path, help="critical.json of the pipeline")
    ap.add_argument("--systems", type=Path, help="JSON with systems A, B, C (see predict)")
    ap.add_argument("--paper", action="store_true", help="use the paper's quoted numbers instead")
    ap.add_argument("--out", type=Path, help="write the result here (default: stdout)")
    ap.add_argument("--samples", type=int, default=DEFAULT_SAMPLES)
    args = ap.parse_args(argv)
    if args.paper:
        critical, systems = paper_inputs()
    elif args.critical and args.systems:
        critical = json.loads(args.critical.read_text())
        systems = json.loads(args.systems.read_text())
    else:
        ap.error("give --critical and --systems, or --paper")
    result = predict(critical, systems, n_samples=args.samples)
    text = json.dumps(result, indent=1, allow_nan=False)
    if args.out:
        args.out.write_text(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
