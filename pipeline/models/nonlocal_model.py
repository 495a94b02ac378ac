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
``pipeline/models/NONLOCAL_MODEL.md``; what the paper's own numbers give is
printed by ``bench/linear_model_paper_numbers.py``.

Contents
--------
* ``solve_analytic``          closed-form ground state (brentq on the matching condition)
* ``discrete_two_material``   finite-volume periodic eigenproblem (cross-check)
* ``lever_rule``              parameter-free ``tau`` from a measured layer profile
* ``calibrate_ell``           ``ell`` from one measured ``mu_eff``
* ``calibrate_ell_global``    one ``ell`` for several systems (least squares)
* ``predict``                 the values stage's API: the systems' records and fits -> dict

Lengths are in the simulation's unit (grain radius); ``DIAMETER = 2.0`` is the
monodisperse diameter used to quote ``ell/d``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import linalg, optimize
from scipy.sparse import linalg as sparse_linalg

from ..analysis.measured import absent, finite, jsonable, measured, record
from . import finite_volume
from .cell import (DEFAULT_SEED, DIAMETER, check_geometry, layer_width, lower_length, mc_stat,
                   measured_pair, minimise_on_grid, overlap, pair)

DEFAULT_SAMPLES = 400       # Monte-Carlo samples for error propagation
PROFILE_POINTS = 241        # points of the predicted profile on [0, Ly]
LOG_ELL_RANGE = (-4.0, 4.0)  # search range of log10(ell/Ly) in calibrations
GLOBAL_SCAN_POINTS = 97     # scan of log10(ell/Ly) before the joint-fit refinement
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


def ground_state_tau(mu_lo, mu_up, y_int, Ly, ell_lo, ell_up):
    """The ground-state tau: the one root of the matching condition below its pole.

    With the soft material s (mu_s < mu_h) the condition, multiplied by
    cos(theta_s) so that it has no pole inside the bracket, is

        G(tau) = ell_s^2 k_s sin(theta_s) - ell_h^2 k_h tanh(theta_h) cos(theta_s)

    with theta = k h / 2, k_s = sqrt(tau - mu_s)/ell_s (cos region),
    k_h = sqrt(mu_h - tau)/ell_h (cosh region).  G < 0 at tau = mu_s, G > 0 at
    the upper end of the bracket, and G increases monotonically in between, so
    the root is unique: it is the ground state (cos stays positive, theta_s <
    pi/2).
    """
    if abs(mu_up - mu_lo) < _FLAT_TOL:
        return mu_lo
    h_lo, h_up = y_int, Ly - y_int
    soft_lo = mu_lo < mu_up
    mu_s, h_s, e_s = (mu_lo, h_lo, ell_lo) if soft_lo else (mu_up, h_up, ell_up)
    mu_h, h_h, e_h = (mu_up, h_up, ell_up) if soft_lo else (mu_lo, h_lo, ell_lo)
    # bracket: the soft mu_crit and the first zero of its cos at the region
    # edge (or the hard mu_crit)
    top = min(mu_h, mu_s + (math.pi * e_s / h_s) ** 2)

    def G(tau):
        ks = math.sqrt(max(tau - mu_s, 0.0)) / e_s
        kh = math.sqrt(max(mu_h - tau, 0.0)) / e_h
        return (e_s ** 2 * ks * math.sin(ks * h_s / 2)
                - e_h ** 2 * kh * math.tanh(kh * h_h / 2) * math.cos(ks * h_s / 2))

    if G(top) <= 0.0:      # only by rounding, when top is within eps of mu_s
        return top
    return optimize.brentq(G, mu_s, top, xtol=1e-16, rtol=4 * np.finfo(float).eps, maxiter=500)


def _tau_or_nan(mu_lo, mu_up, y_int, Ly, ell_lo, ell_up):
    if not (math.isfinite(mu_lo) and math.isfinite(mu_up) and 0 < y_int < Ly
            and ell_lo > 0 and ell_up > 0):
        return math.nan
    return ground_state_tau(mu_lo, mu_up, y_int, Ly, ell_lo, ell_up)


_tau_elementwise = np.vectorize(_tau_or_nan, otypes=[float])


def tau_of_ell(mu_lo, mu_up, y_int, Ly, ell, ell_up=None):
    """Ground-state tau, elementwise over any argument (NaN where undefined)."""
    tau = _tau_elementwise(mu_lo, mu_up, y_int, Ly, ell, ell if ell_up is None else ell_up)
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
    tau = ground_state_tau(mu_lo, mu_up, y_int, Ly, ell_lo, ell_hi)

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
    return -finite_volume.periodic_matrix(-mu_cells, np.asarray(ell2_faces, dtype=float) / h ** 2)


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
        w, v = sparse_linalg.eigsh(M, k=1, sigma=sigma, which="LM", tol=1e-14)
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
    in_lo = np.clip(lower_length(y - width / 2, y + width / 2, y_int, Ly), 0.0, width)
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
        ell = Ly * 10 ** log_ell
        return ground_state_tau(mu_lo, mu_up, y_int, Ly, ell, ell) - mu_eff

    a, b = LOG_ELL_RANGE
    if f(a) >= 0 or f(b) <= 0:
        raise CalibrationError(
            f"mu_eff={mu_eff:.5g} needs ell/Ly outside [1e{a:g}, 1e{b:g}]")
    return float(Ly * 10 ** optimize.brentq(f, a, b, xtol=1e-13))


def calibrate_ell_global(mu_eff, err, mu_lo, mu_up, y_int, Ly):
    """One ell for several systems: minimise sum(((tau_s(ell) - mu_eff_s)/err_s)^2).

    Arguments are sequences over the systems.  A scan over log10(ell/mean Ly)
    refined by a bounded Brent search (``cell.minimise_on_grid``).  Returns
    (ell, chi2, at_bound); ``at_bound`` flags a minimum at the edge of the
    search range (the data want ell -> 0 or ell -> infinity).
    """
    systems = list(zip(*(np.asarray(a, dtype=float) for a in (mu_eff, err, mu_lo, mu_up, y_int, Ly))))
    scale = float(np.mean(Ly))              # reference length of the scan

    def chi2(log_rel):
        ell = scale * 10 ** log_rel
        return sum(((ground_state_tau(lo, up, yi, L, ell, ell) - m) / e) ** 2
                   for m, e, lo, up, yi, L in systems)

    grid = np.linspace(*LOG_ELL_RANGE, GLOBAL_SCAN_POINTS)
    best, value, at_bound = minimise_on_grid(chi2, grid, xatol=1e-12)
    return scale * 10 ** best, value, at_bound


# ---------------------------------------------------------------------------
# predict(): the systems' records and fits -> JSON-ready dict
# ---------------------------------------------------------------------------

def _ratio_stat(a, b, what):
    """(a/b) with first-order error from (mean, err) pairs."""
    if not (finite(a[0]) and finite(b[0]) and b[0] != 0):
        return absent(f"{what}: a value is not finite or the denominator is zero")
    return record(measured(*a) / measured(*b), err_why=f"{what}: an input has no error")


def _system_inputs(system, fit=None):
    """One system's inputs: its record (pipeline/analysis/records.py ``System``:
    geometry, measured μ_eff and profile, its materials' μ_crit) and its
    profile fit (``SystemFit``: the fitted k and amplitude ratio; without
    one, none is compared)."""
    f_lo, f_up, Ly = system.friction_lower, system.friction_upper, system.Ly
    check_geometry(system.interface * Ly, Ly)
    fitted = fit.measured() if fit is not None else dict.fromkeys(
        ("k_lo", "k_up", "A_lo_over_A_up"), measured(math.nan))
    return {"name": system.name, "f_lo": f_lo, "f_up": f_up,
            "mu_lo": measured_pair(system.lower.mu_crit, f"mu_crit of friction {f_lo:g}"),
            "mu_up": measured_pair(system.upper.mu_crit, f"mu_crit of friction {f_up:g}"),
            "Ly": Ly, "y_int": system.interface * Ly,
            "mu_eff": measured_pair(system.mu_eff, f"mu_eff of system {system.name}"),
            "k_lo": pair(fitted["k_lo"]), "k_up": pair(fitted["k_up"]),
            "ratio": pair(fitted["A_lo_over_A_up"]),
            "y": system.profile.y, "r": system.profile.shear_rate_ratio}


def _sample_inputs(parsed, rng, n):
    """Monte-Carlo draws; mu_crit of one material is one draw shared by all systems."""
    mu_crit = {}
    for s in parsed.values():
        mu_crit.setdefault(s["f_lo"], s["mu_lo"])
        mu_crit.setdefault(s["f_up"], s["mu_up"])
    draws = {f: mu_crit[f][0] + mu_crit[f][1] * rng.standard_normal(n) for f in sorted(mu_crit)}
    out = {}
    for name, s in parsed.items():
        m, e = s["mu_eff"]
        out[name] = {"mu_lo": draws[s["f_lo"]], "mu_up": draws[s["f_up"]],
                     "mu_eff": m + e * rng.standard_normal(n)}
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

    def no_prediction(why):
        return {**{k: absent(why) for k in keys},
                "profile": None, "profile_layers": None, "profile_rms_deviation": None}
    if not math.isfinite(ell_nom):
        return no_prediction("no ell from this calibration (its notes say why)")
    mu_lo, mu_up = s["mu_lo"][0], s["mu_up"][0]
    try:
        sol = solve_analytic(mu_lo, mu_up, s["y_int"], s["Ly"], ell_nom)
    except OverflowError:
        # ell so short against the cell that cosh(k h / 2) leaves the double
        # range (calibrations on data that are not physics, e.g. the smoke
        # profile): the model makes no prediction rather than a crash.
        return no_prediction("cosh(k h/2) overflows: ell too short against the cell")
    entry = {}
    mc = _model_outputs(samples["mu_lo"], samples["mu_up"], s["y_int"], s["Ly"], ell_samples)
    for k in ("mu_eff", "k_lo", "k_up", "A_lo_over_A_up"):
        entry[k] = mc_stat(sol["tau"] if k == "mu_eff" else sol[k], mc[k])
    # normalised amplitudes: only the nominal value (their errors follow the ratio's)
    for k in ("A_lo", "A_up"):
        entry[k] = record(sol[k], err_why="nominal only: its error follows A_lo_over_A_up's")
    entry.update({"profile": None, "profile_layers": None, "profile_rms_deviation": None})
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
    why = "; ".join(notes) or "no ell"
    entry = {"ell": mc_stat(ell_nom, ell_samples, why),
             "ell_over_d": mc_stat(ell_nom / DIAMETER, np.asarray(ell_samples) / DIAMETER, why),
             "systems_used": list(used),
             "valid_fraction": float(np.mean(np.isfinite(ell_samples))),
             "notes": "; ".join(notes)}
    if extra:
        entry.update(extra)
    return entry


def _calibrated_or_nan(mu_eff, mu_lo, mu_up, y_int, Ly):
    try:
        return calibrate_ell(mu_eff, mu_lo, mu_up, y_int, Ly)
    except CalibrationError:             # a draw outside the window: dropped
        return math.nan


def _calibration_on_one(s, smp, n):
    """(ell, ell draws, notes) of the calibration on system s alone."""
    notes, ell = [], math.nan
    try:
        ell = calibrate_ell(s["mu_eff"][0], s["mu_lo"][0], s["mu_up"][0], s["y_int"], s["Ly"])
    except CalibrationError as exc:      # a data condition, not a bug
        notes.append(f"nominal calibration failed: {exc}")
    ell_s = np.array([_calibrated_or_nan(m, lo, up, s["y_int"], s["Ly"])
                      for m, lo, up in zip(smp["mu_eff"], smp["mu_lo"], smp["mu_up"])])
    dropped = int(np.sum(~np.isfinite(ell_s)))
    if dropped:
        notes.append(f"{dropped} of {n} Monte-Carlo draws put mu_eff outside the model's "
                     "window and were dropped")
    return ell, ell_s, notes


def _calibration_on_all(parsed, samples, n):
    """(ell, ell draws, chi2, at_bound, notes) of the joint calibration."""
    used = list(parsed)
    notes = []
    errs = [parsed[k]["mu_eff"][1] for k in used]
    geo = [[parsed[k][q] for k in used] for q in ("y_int", "Ly")]
    ell, chi2, at_bound = calibrate_ell_global([parsed[k]["mu_eff"][0] for k in used], errs,
                                               [parsed[k]["mu_lo"][0] for k in used],
                                               [parsed[k]["mu_up"][0] for k in used], *geo)
    ell_s = np.full(n, np.nan)
    for i in range(n):
        draw = [[samples[k][q][i] for k in used] for q in ("mu_eff", "mu_lo", "mu_up")]
        ell_i, _, bound_i = calibrate_ell_global(draw[0], errs, draw[1], draw[2], *geo)
        ell_s[i] = math.nan if bound_i else ell_i
    if at_bound:
        notes.append("best ell at the edge of the search range (ell/Ly in "
                     f"[1e{LOG_ELL_RANGE[0]:g}, 1e{LOG_ELL_RANGE[1]:g}]): the data ask for ell -> 0 "
                     "or infinity; treat it as a bound, not a value")
    dropped = int(np.sum(~np.isfinite(ell_s)))
    if dropped:
        notes.append(f"{dropped} of {n} Monte-Carlo draws had their best ell at the search "
                     "bound and were dropped")
    if len(used) < 2:
        notes.append("only one system: the global fit is the single-system calibration")
    return ell, ell_s, chi2, at_bound, notes


def _system_entry(s, smp, calibrations):
    """The output block of one system: inputs, window, lever rule, predictions."""
    notes = []
    mu_lo, mu_up, m = s["mu_lo"][0], s["mu_up"][0], s["mu_eff"][0]
    window = (min(mu_lo, mu_up), volume_average_mu(mu_lo, mu_up, s["y_int"], s["Ly"]))
    entry = {"friction_lower": s["f_lo"], "friction_upper": s["f_up"],
             "mu_crit_lower": {"mean": mu_lo, "err": s["mu_lo"][1]},
             "mu_crit_upper": {"mean": mu_up, "err": s["mu_up"][1]},
             "interface": s["y_int"] / s["Ly"], "Ly": s["Ly"],
             "measured": {"mu_eff": dict(zip(("mean", "err"), s["mu_eff"])),
                          "k_lo": dict(zip(("mean", "err"), s["k_lo"])),
                          "k_up": dict(zip(("mean", "err"), s["k_up"])),
                          "A_lo_over_A_up": dict(zip(("mean", "err"), s["ratio"]))},
             "lever_rule_mu_eff": None,
             "mu_eff_window": {"lower": window[0], "upper": window[1]},
             "strain_fraction_lower": None}
    if not window[0] < m < window[1]:
        notes.append(f"measured mu_eff {m:.4g} outside the model's window ({window[0]:.4g}, "
                     f"{window[1]:.4g}): inconsistent with any ell")
    if s["y"].size:
        W_lo, W_up = strain_weights(s["y"], s["r"], s["y_int"], s["Ly"])
        if W_lo + W_up > 0:
            entry["lever_rule_mu_eff"] = mc_stat(lever_rule(mu_lo, mu_up, W_lo, W_up),
                                                 lever_rule(smp["mu_lo"], smp["mu_up"], W_lo, W_up))
            entry["strain_fraction_lower"] = W_lo / (W_lo + W_up)
        else:
            notes.append("profile integrates to <= 0: no lever rule")
            entry["lever_rule_mu_eff"] = absent(notes[-1])
    else:
        notes.append("no measured profile: no lever rule")
        entry["lever_rule_mu_eff"] = absent(notes[-1])
    for key, (ell_nom, ell_s) in calibrations.items():
        entry[key] = _prediction_entry(s, ell_nom, ell_s, smp)
    entry["prediction"] = entry["prediction_calib_all"]
    entry["notes"] = "; ".join(notes)
    return entry


def _parameter_free(s, smp):
    """k_lo/k_up = sqrt((mu_eff - mu_lo)/(mu_up - mu_eff)) of the one-length
    model beside the ratio of the fitted wavenumbers."""
    pf = {"k_ratio_model": None, "k_ratio_measured": _ratio_stat(s["k_lo"], s["k_up"], "fitted k_lo/k_up"),
          "notes": ""}
    with np.errstate(all="ignore"):
        kr = np.sqrt(np.abs((smp["mu_eff"] - smp["mu_lo"]) / (smp["mu_up"] - smp["mu_eff"])))
        ok = (smp["mu_eff"] - smp["mu_lo"]) * (smp["mu_up"] - smp["mu_eff"]) > 0
        kr = np.where(ok, kr, np.nan)
    m, mu_lo, mu_up = s["mu_eff"][0], s["mu_lo"][0], s["mu_up"][0]
    if (m - mu_lo) * (mu_up - m) > 0:
        pf["k_ratio_model"] = mc_stat(math.sqrt((m - mu_lo) / (mu_up - m)), kr)
    else:
        pf["notes"] = "mu_eff not between the two mu_crit: no real k ratio"
        pf["k_ratio_model"] = absent(pf["notes"])
    return pf


def predict(systems, fits=None, calibrate_on="A", n_samples=DEFAULT_SAMPLES, seed=DEFAULT_SEED):
    """Model predictions for the two-material systems, with Monte-Carlo errors.

    ``systems``: {name: ``System``} records (pipeline/analysis/records.py),
    each with its materials' μ_crit; ``fits``: {name: ``SystemFit``} of their
    measured profiles (None: no fitted k or amplitude ratio to compare
    with).  A μ_crit or μ_eff without a positive error, or an interface
    outside the cell, raises.

    Two calibrations of the one free length ell: on the system ``calibrate_on``
    alone (exact inversion) and on all systems (least squares weighted by the
    mu_eff errors).  Errors come from ``n_samples`` Gaussian draws of every
    mu_crit (one draw per material, shared by the systems that use it) and
    every measured mu_eff.  A measured mu_eff the model cannot reach (outside
    its window) is a data condition: None entries and a "notes" string that
    says why.  The result is plain JSON.
    """
    rng = np.random.default_rng(seed)
    n = int(n_samples)
    parsed = {name: _system_inputs(systems[name], (fits or {}).get(name)) for name in sorted(systems)}
    if calibrate_on not in parsed:
        raise KeyError(f"calibration system {calibrate_on!r} not among the systems {sorted(parsed)}")
    samples = _sample_inputs(parsed, rng, n)
    ell_one, ell_one_s, one_notes = _calibration_on_one(parsed[calibrate_on], samples[calibrate_on], n)
    ell_all, ell_all_s, chi2, at_bound, all_notes = _calibration_on_all(parsed, samples, n)
    calibrations = {f"prediction_calib_{calibrate_on}": (ell_one, ell_one_s),
                    "prediction_calib_all": (ell_all, ell_all_s)}
    result = {
        "model": "ell^2 g'' = (mu_crit(y) - tau) g, periodic, g and ell^2 g' continuous; "
                 "tau = ground-state eigenvalue",
        "diameter": DIAMETER,
        "monte_carlo": {"samples": n, "seed": seed,
                        "err": "half width of the central 68 % of the draws"},
        "calibrations": {
            calibrate_on: _calibration_entry(ell_one, ell_one_s, [calibrate_on], one_notes),
            "all": _calibration_entry(ell_all, ell_all_s, list(parsed), all_notes,
                                      {"chi2": chi2, "dof": len(parsed) - 1,
                                       "ell_at_search_bound": at_bound})},
        "systems": {name: _system_entry(s, samples[name], calibrations) for name, s in parsed.items()},
        "parameter_free": {name: _parameter_free(s, samples[name]) for name, s in parsed.items()},
        "notes": "",
    }
    return jsonable(result)
