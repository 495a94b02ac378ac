"""Steady fluidity model of the two-material cell with the measured local rheology (issue 13).

The linear model of ``nonlocal_model.py`` (``ell^2 g'' = (mu_crit - tau) g``)
knows only the critical friction of each material.  At the simulated
``I_glob`` the soft material flows at a finite inertia number where its
measured ``mu(I)`` lies above ``mu_crit``; this module adds that local rate
dependence while keeping the linear model as its exact ``I_glob -> 0`` limit.

Working variable: the local inertia number ``I(y) = gamma_dot(y) d sqrt(rho/p)``.
With ``tau`` and ``p = sigma_yy`` uniform (momentum balance) the fluidity
``g = gamma_dot/tau`` is proportional to ``I``, so the shape of ``I(y)`` is the
shear-rate profile.  Two closures are implemented (derivation and the reason
for the default in ``pipeline/models/NONLOCAL_MODEL.md`` section 11):

* ``"unified"`` (default)   ``(A d)^2 I'' = (mu_i(I) - tau) I``
* ``"kamrin_koval"``        ``(A d)^2 I'' = |tau - mu_crit,i| (I - I_loc,i(tau))``,
  i.e. ``xi^2 I'' = I - I_loc`` with ``xi = A d / sqrt|tau - mu_crit,i|``

``mu_i(I)`` is material i's measured local rheology (``LocalRheology``),
``I_loc,i(tau)`` its inverse (0 for ``tau <= mu_crit,i``).  Both closures agree
to first order about the local solution ``I = I_loc`` (there both have the
Kamrin-Koval length ``xi``) and in the creeping material.  Only the unified one
reduces to the linear model (with ``ell = A d``) when ``I -> 0``; the
Kamrin-Koval form instead sends ``tau`` to the softer ``mu_crit`` in that limit.

``tau`` is not an eigenvalue any more: it is fixed by the imposed mean rate,
``mean_y I(y) = I_glob`` (``I_glob`` as the simulator defines it: imposed
``gamma_dot``, mean diameter, mean ``sigma_yy``).  ``I`` and the flux
``(A d)^2 I'`` are continuous at both interfaces.

Contents
--------
* ``LocalRheology`` / ``local_rheology``   mu(I) of one material from the critical series
* ``solve_cell``                           finite-volume steady state for given A and I_glob
* ``calibrate_A`` / ``calibrate_A_global`` the one free constant
* ``lever_rule``                           parameter-free tau from a measured profile and mu(I)
* ``predict``                              the values stage's API (bad inputs raise)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from ..analysis.extrapolate import fit_line
from ..analysis.measured import absent, chi2, jsonable
from ..analysis.profile_fits import FitError, fit_system
from . import cell, finite_volume, nonlocal_model
from .cell import DEFAULT_SEED, DIAMETER, mc_stat

try:                                    # SciPy >= 1.12
    from scipy.optimize import isotonic_regression as _scipy_isotonic_regression
except ImportError:                     # Debian 12's SciPy 1.10: the pooling below
    _scipy_isotonic_regression = None

# finite-volume cells over Ly: a multiple of the 30 (quick) and 40 (paper)
# layers, and of 10, so interfaces at 0.5 Ly and 0.7 Ly fall on cell faces;
# h = Ly/480 ~ 0.14 grain radii in the quick box resolves the shortest decay
# length ell/sqrt(mu_up - tau) down to A ~ 0.05
N_CELLS = 480
DEFAULT_SAMPLES = 100                   # Monte-Carlo draws (each re-calibrates A twice)
# search range of log10(A) in the calibrations: the linear model's sub-grain
# ell/d (NONLOCAL_MODEL.md section 8, values.json model.calibrations) sits well
# inside; below ~0.03 the grid no longer resolves ell
LOG_A_RANGE = (-1.5, 1.5)
GLOBAL_SCAN_POINTS = 31                 # coarse scan of log10(A) before the joint-fit refinement
NEWTON_TOL = 1e-11                      # max |cell residual| at convergence, relative to the largest term
MEAN_TOL = 1e-13                        # max |mean(I)/I_glob - 1| at convergence
NEWTON_MAX_STEPS = 60
CONTINUATION_STEPS = 12                 # geometric ramp of I_glob when Newton fails from the linear guess
LIMIT_INERTIA_FACTOR = 1e-6             # "I_glob -> 0": this fraction of the profile's I_glob
CLOSURES = ("unified", "kamrin_koval")
QUANTITIES = ("mu_eff", "k_lo", "k_up", "A_lo_over_A_up")


class CalibrationError(ValueError):
    """No A reproduces the requested mu_eff (reason in the message)."""


class SolveError(RuntimeError):
    """The steady state was not found (Newton and continuation failed)."""


# ---------------------------------------------------------------------------
# Local rheology of one material
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class LocalRheology:
    """Piecewise-linear mu(I) through nodes (0, mu_crit), (I_1, mu_1), ...

    Below the first measured point this is the straight line from the fitted
    ``mu_crit`` (the I -> 0 extrapolation of the critical series) to that point;
    above the last point the last segment is continued.  Negative I (only seen
    by Newton iterates) continues the first segment.  Both node sequences must
    increase strictly (every segment has a finite, positive slope).
    """
    inertia: np.ndarray
    mu: np.ndarray

    def __post_init__(self):
        if self.inertia.size < 2 or self.inertia.size != self.mu.size:
            raise ValueError("mu(I) needs at least two nodes, as many I as mu")
        if not (np.all(np.diff(self.inertia) > 0) and np.all(np.diff(self.mu) > 0)):
            raise ValueError(f"mu(I) nodes must increase strictly: I={self.inertia}, mu={self.mu}")

    @property
    def mu_crit(self) -> float:
        return float(self.mu[0])

    def _segment(self, I):
        j = np.searchsorted(self.inertia, I, side="right") - 1
        return np.clip(j, 0, self.inertia.size - 2)

    def slope(self, I):
        j = self._segment(np.asarray(I, dtype=float))
        return (self.mu[j + 1] - self.mu[j]) / (self.inertia[j + 1] - self.inertia[j])

    def value(self, I):
        I = np.asarray(I, dtype=float)
        j = self._segment(I)
        return self.mu[j] + self.slope(I) * (I - self.inertia[j])

    def inertia_at(self, tau):
        """Local inverse I_loc(tau): 0 at or below mu_crit (no local flow)."""
        tau = np.asarray(tau, dtype=float)
        j = np.clip(np.searchsorted(self.mu, tau, side="right") - 1, 0, self.mu.size - 2)
        s = (self.mu[j + 1] - self.mu[j]) / (self.inertia[j + 1] - self.inertia[j])
        return np.where(tau > self.mu[0], self.inertia[j] + (tau - self.mu[j]) / s, 0.0)


def _pool_adjacent_violators(y, w):
    """Weighted least-squares non-decreasing fit by pooling adjacent violators."""
    blocks = [[float(v), float(wt), 1] for v, wt in zip(y, w)]
    i = 0
    while i < len(blocks) - 1:
        if blocks[i][0] > blocks[i + 1][0]:
            a, b = blocks[i], blocks[i + 1]
            wt = a[1] + b[1]
            blocks[i] = [(a[0] * a[1] + b[0] * b[1]) / wt, wt, a[2] + b[2]]
            del blocks[i + 1]
            i = max(i - 1, 0)
        else:
            i += 1
    return np.concatenate([np.full(n, v) for v, _, n in blocks])


def isotonic_fit(y, w):
    """Weighted least-squares non-decreasing fit of y (mu(I) must be invertible)."""
    if _scipy_isotonic_regression is not None:
        return _scipy_isotonic_regression(y, weights=w, increasing=True).x
    return _pool_adjacent_violators(y, w)


def _merge_repeated_inertia(I, mu, w):
    """Points at the same I (repeated runs) as one: the weighted mean of their mu."""
    I_unique, index = np.unique(I, return_inverse=True)
    w_sum = np.bincount(index, weights=w)
    return I_unique, np.bincount(index, weights=w * mu) / w_sum, w_sum


def _line(mu_crit, slope):
    if slope is None or not (math.isfinite(slope) and slope > 0):
        raise ValueError(f"no measured mu(I) point above mu_crit and no positive slope (slope {slope!r})")
    return LocalRheology(np.array([0.0, 1.0]), np.array([mu_crit, mu_crit + slope]))


def local_rheology(mu_crit, points=None, slope=None):
    """(LocalRheology, notes) from mu_crit and the measured (I, mu, err) points.

    Without points the line mu_crit + slope I is used (two nodes).  Points at
    the same I are merged; points that make mu(I) decrease are pooled
    (weighted by 1/err^2) so that the inverse I_loc(tau) exists; points not
    above mu_crit are dropped.
    """
    notes = []
    pts = sorted((float(I), float(m), float(e)) for I, m, e in (points or [])
                 if all(math.isfinite(v) for v in (I, m)) and I > 0)
    if not pts:
        notes.append("no measured mu(I) points: mu_crit + slope_mu I")
        return _line(mu_crit, slope), notes
    I = np.array([p[0] for p in pts])
    mu = np.array([p[1] for p in pts])
    err = np.array([p[2] if math.isfinite(p[2]) and p[2] > 0 else np.nan for p in pts])
    w = 1.0 / np.where(np.isfinite(err), err, np.nanmax(err) if np.isfinite(err).any() else 1.0) ** 2
    if np.unique(I).size < I.size:
        notes.append("repeated I: their mu averaged")
        I, mu, w = _merge_repeated_inertia(I, mu, w)
    pooled = isotonic_fit(mu, w)
    if np.any(np.abs(pooled - mu) > 0):
        notes.append("measured mu(I) not increasing: adjacent points pooled")
    # a pooled block becomes one node at the weighted mean of its I (a flat
    # segment would make I_loc(tau) ill-defined)
    starts = np.flatnonzero(np.concatenate([[True], np.diff(pooled) != 0]))
    blocks = np.split(np.arange(I.size), starts[1:])
    I = np.array([np.average(I[b], weights=w[b]) for b in blocks])
    pooled = np.array([pooled[b[0]] for b in blocks])
    keep = pooled > mu_crit
    if not keep.all():
        notes.append(f"{int(np.sum(~keep))} point(s) not above mu_crit dropped")
    I, pooled = I[keep], pooled[keep]
    if I.size == 0:
        notes.append("no point above mu_crit: mu_crit + slope_mu I")
        return _line(mu_crit, slope), notes
    return LocalRheology(np.concatenate([[0.0], I]), np.concatenate([[mu_crit], pooled])), notes


# ---------------------------------------------------------------------------
# Finite-volume steady state
# ---------------------------------------------------------------------------

def cell_grid(y_int, Ly, n_cells=N_CELLS):
    """Cell centres and a lower-material mask (a cut cell goes by its centre)."""
    cell.check_geometry(y_int, Ly)
    h = Ly / n_cells
    centres = (np.arange(n_cells) + 0.5) * h
    return h, centres, centres < y_int


def _kamrin_koval_state(rheo, lower, faces, I_glob):
    """(u, tau) of the Kamrin-Koval closure.

    For fixed tau the equation is linear, Lap I - |tau - mu_c| I = -|tau - mu_c| I_loc,
    with an M-matrix (so I >= 0, and I lies between the smallest and largest
    I_loc).  Its mean rises from 0 at tau = softer mu_crit (no local flow) to at
    least I_glob at tau = max_i mu_i(I_glob) (every I_loc >= I_glob): brentq between.
    """
    def state(tau):
        d = np.where(lower, tau - rheo[0].mu_crit, tau - rheo[1].mu_crit)
        I_loc = np.where(lower, rheo[0].inertia_at(tau), rheo[1].inertia_at(tau))
        return finite_volume.solve_periodic(-np.abs(d), faces, -np.abs(d) * I_loc)

    lo = min(r.mu_crit for r in rheo)
    hi = max(float(r.value(2 * I_glob)) for r in rheo)    # 2 I_glob: strictly above the root
    try:
        tau = optimize.brentq(lambda t: state(t).mean() - I_glob, lo, hi, xtol=1e-15, rtol=1e-14)
    except ValueError as exc:
        raise SolveError(f"Kamrin-Koval closure: no tau in ({lo:.4g}, {hi:.4g}): {exc}") from None
    return state(tau) / I_glob, tau


def _production(rheo, lower, I_glob, u, tau):
    """F, dF/du, dF/dtau of the scaled unified equation  Lap u = F(u, tau)  (u = I / I_glob)."""
    F = np.empty_like(u)
    dFu = np.empty_like(u)
    for mask, r in ((lower, rheo[0]), (~lower, rheo[1])):
        I = I_glob * u[mask]
        excess = r.value(I) - tau
        F[mask] = excess * u[mask]
        dFu[mask] = excess + r.slope(I) * I
    return F, dFu, -u


def _newton(rheo, lower, faces, I_glob, u, tau):
    """Bordered Newton for (u, tau): Lap u - F(u, tau) = 0 and mean(u) = 1."""
    n = u.size

    def residual(u, tau):
        F, _, _ = _production(rheo, lower, I_glob, u, tau)
        return np.concatenate([finite_volume.apply_laplacian(faces, u) - F, [u.mean() - 1.0]])

    # the cell equations have terms of size 4 faces (Laplacian) and 1: rounding
    # makes an absolute tolerance unreachable for large A; the mean row has
    # terms of size one at any A and gets its own tolerance
    tol = np.append(np.full(n, NEWTON_TOL * (1.0 + 4.0 * faces)), MEAN_TOL)

    def size(res):                           # the residual in units of its tolerance
        return float(np.max(np.abs(res) / tol))

    res = residual(u, tau)
    for step in range(NEWTON_MAX_STEPS):
        norm = size(res)
        if norm < 1.0:
            return u, tau, step
        _, dFu, dFt = _production(rheo, lower, I_glob, u, tau)
        try:
            delta = finite_volume.solve_bordered(-dFu, faces, -dFt, -res)
        except RuntimeError:                 # an exactly singular matrix
            break
        if not np.all(np.isfinite(delta)):
            break
        lam = 1.0
        for _ in range(30):                  # halve the step until the residual drops
            u_new, tau_new = u + lam * delta[:n], tau + lam * delta[n]
            res_new = residual(u_new, tau_new)
            if size(res_new) < norm:
                break
            lam /= 2
        else:
            break
        u, tau, res = u_new, tau_new, res_new
    raise SolveError(f"Newton did not converge (I_glob={I_glob:.3g})")


def _linear_start(rheo_lo, rheo_up, y_int, Ly, A, centres, lower, h):
    """(tau, u) of the linear model's ground state on the cells: the exact
    solution of the unified closure as I_glob -> 0."""
    try:
        # the closed form averaged over the cells (cheaper than the discrete
        # eigenproblem and as good a start for Newton)
        lin = nonlocal_model.solve_analytic(rheo_lo.mu_crit, rheo_up.mu_crit, y_int, Ly, A * DIAMETER)
        return lin["tau"], nonlocal_model.layer_average_profile(lin, centres, h)
    except (OverflowError, ValueError):   # cosh overflow at tiny A: the discrete eigenproblem
        mu_cells = np.where(lower, rheo_lo.mu_crit, rheo_up.mu_crit)
        return nonlocal_model.discrete_ground_state(mu_cells, np.full(centres.size, (A * DIAMETER) ** 2), h)


def solve_cell(rheo_lo, rheo_up, y_int, Ly, A, inertia_global, n_cells=N_CELLS,
               closure="unified", guess=None):
    """Steady state of the periodic two-material cell for amplitude A and mean I.

    Returns {"tau", "y" (cell centres), "inertia" (I per cell), "shear_rate_ratio"
    (I/I_glob, mean 1), "h", "Ly", "y_int", "A", "inertia_global", "newton_steps"}.
    ``guess`` = (tau, shear_rate_ratio) of a nearby solution on the same grid
    (unified closure only).  The default start is the linear model's ground
    state on the same grid.  Raises SolveError if no positive solution is found.
    """
    if closure not in CLOSURES:
        raise ValueError(f"closure must be one of {CLOSURES}, got {closure!r}")
    if not (A > 0 and inertia_global > 0):
        raise ValueError(f"A and I_glob must be positive, got {A!r}, {inertia_global!r}")
    h, centres, lower = cell_grid(y_int, Ly, n_cells)
    rheo = (rheo_lo, rheo_up)
    faces = (A * DIAMETER) ** 2 / h ** 2      # one A for both materials: one ell^2/h^2 on every face
    steps = 0
    if closure == "kamrin_koval":
        u, tau = _kamrin_koval_state(rheo, lower, faces, inertia_global)
    else:
        if guess is None:
            tau0, u0 = _linear_start(rheo_lo, rheo_up, y_int, Ly, A, centres, lower, h)
        else:
            tau0, u0 = float(guess[0]), np.asarray(guess[1], dtype=float)
        try:
            u, tau, steps = _newton(rheo, lower, faces, inertia_global, u0, tau0)
        except SolveError:
            # continuation: ramp I_glob up from nearly zero, where the start is exact
            u, tau = u0, tau0
            for I in np.geomspace(inertia_global * 1e-4, inertia_global, CONTINUATION_STEPS):
                u, tau, s = _newton(rheo, lower, faces, I, u, tau)
                steps += s
        if np.min(u) <= 0:
            raise SolveError("steady state not positive everywhere")
    return {"tau": float(tau), "y": centres, "inertia": inertia_global * u, "shear_rate_ratio": u,
            "h": h, "Ly": float(Ly), "y_int": float(y_int), "A": float(A),
            "inertia_global": float(inertia_global), "newton_steps": int(steps), "closure": closure}


def layer_average(sol, y_layers, width=None):
    """Exact average of the piecewise-constant cell profile over layers (periodic)."""
    y_layers = np.asarray(y_layers, dtype=float)
    Ly, h, u = sol["Ly"], sol["h"], sol["shear_rate_ratio"]
    if width is None:
        width = cell.layer_width(y_layers, Ly)
    edges = np.arange(u.size + 1) * h
    cum = np.concatenate([[0.0], np.cumsum(u) * h])

    def F(y):                                # integral of u from 0 to y, any real y
        periods = np.floor(y / Ly)
        return periods * cum[-1] + np.interp(y - periods * Ly, edges, cum)

    return (F(y_layers + width / 2) - F(y_layers - width / 2)) / width


def region_middle_inertia(sol):
    """Local I at the middle of the lower and the upper material."""
    y_int, Ly = sol["y_int"], sol["Ly"]
    return (float(np.interp(y_int / 2, sol["y"], sol["inertia"])),
            float(np.interp((y_int + Ly) / 2, sol["y"], sol["inertia"])))


# ---------------------------------------------------------------------------
# Calibration of A
# ---------------------------------------------------------------------------

def _tau_of_log_A(system, rheo, closure, cache):
    """tau(log10 A) for one system, warm-starting from the nearest solved A."""
    def f(logA):
        guess = None
        if cache:
            near = min(cache, key=lambda k: abs(k - logA))
            guess = cache[near]
        try:
            sol = solve_cell(rheo[system["f_lo"]], rheo[system["f_up"]], system["y_int"], system["Ly"],
                             10 ** logA, system["inertia"], closure=closure, guess=guess)
        except SolveError:
            sol = solve_cell(rheo[system["f_lo"]], rheo[system["f_up"]], system["y_int"], system["Ly"],
                             10 ** logA, system["inertia"], closure=closure)
        cache[logA] = (sol["tau"], sol["shear_rate_ratio"])
        return sol["tau"]
    return f


def calibrate_A(mu_eff, system, rheo, closure="unified"):
    """The A whose steady state has tau = mu_eff (brentq in log10 A); CalibrationError if none."""
    if not math.isfinite(mu_eff):
        raise CalibrationError("mu_eff is not a finite number")
    f = _tau_of_log_A(system, rheo, closure, {})
    a, b = LOG_A_RANGE
    try:
        fa, fb = f(a) - mu_eff, f(b) - mu_eff
    except SolveError as exc:
        raise CalibrationError(f"no steady state at the ends of the A range: {exc}") from None
    if fa * fb > 0:
        raise CalibrationError(
            f"mu_eff={mu_eff:.5g} outside the reach ({f(a):.5g}, {f(b):.5g}) of A in "
            f"[1e{a:g}, 1e{b:g}]")
    return float(10 ** optimize.brentq(lambda x: f(x) - mu_eff, a, b, xtol=1e-10))


def calibrate_A_global(systems, rheo, closure="unified"):
    """One A for several systems: minimise sum(((tau_s - mu_eff_s)/err_s)^2).

    ``systems``: list of parsed systems with "mu_eff" = (mean, err).  Returns
    (A, chi2, at_bound).  Coarse scan in log10 A, then a bounded refinement.
    """
    funcs = [_tau_of_log_A(s, rheo, closure, {}) for s in systems]
    mu = np.array([s["mu_eff"][0] for s in systems])
    err = np.array([s["mu_eff"][1] for s in systems])

    def chi2(logA):
        t = np.array([f(logA) for f in funcs])
        return float(np.sum(((t - mu) / err) ** 2))

    best, value, at_bound = cell.minimise_on_grid(chi2, np.linspace(*LOG_A_RANGE, GLOBAL_SCAN_POINTS),
                                                  xatol=1e-6)
    return float(10 ** best), value, at_bound


# ---------------------------------------------------------------------------
# predict(): the systems' records and fits -> JSON-ready dict
# ---------------------------------------------------------------------------

def _series_points(series, friction):
    """(I, mu, err) of the critical series of one friction (``SeriesRun`` records)."""
    return [(r.inertia, r.mu_eff, r.mu_eff_err) for r in series
            if abs(r.friction - friction) <= 1e-9 * max(1.0, friction)]


def _material_inputs(systems, series):
    """Per friction of the systems' materials, in increasing friction: mu_crit
    (mean, err), slope_mu, the measured points, the fit's points."""
    materials = {}
    for system in systems.values():
        materials.setdefault(system.friction_lower, system.lower)
        materials.setdefault(system.friction_upper, system.upper)
    return {f: {"mu_crit": cell.measured_pair(m.mu_crit, f"mu_crit of friction {f:g}"),
                "slope": m.slope_mu.nominal_value, "points": _series_points(series, f),
                "fit_inertia": m.fit_inertia}
            for f, m in sorted(materials.items())}


def _draw_rheologies(mats, rng, n):
    """n Monte-Carlo LocalRheology per friction (None where a draw has none).

    Each measured point is drawn from its error; mu_crit moves with them by the
    same weighted straight-line fit that produced it (over the fit's points),
    so the intercept and the points stay correlated as in the data.  Without
    points, mu_crit is drawn from its own error.
    """
    draws = {f: [] for f in mats}
    for f, m in mats.items():
        pts = [p for p in m["points"] if all(math.isfinite(v) for v in p[:2])]
        I = np.array([p[0] for p in pts])
        mu = np.array([p[1] for p in pts])
        err = np.array([p[2] if math.isfinite(p[2]) and p[2] > 0 else 0.0 for p in pts])
        in_fit = np.array([any(abs(i - j) <= 1e-9 * max(abs(j), 1e-12) for j in m["fit_inertia"])
                           for i in I], dtype=bool)
        refit = in_fit.sum() >= 2 and np.all(err[in_fit] > 0)
        for _ in range(n):
            delta = err * rng.standard_normal(I.size)
            if refit:
                mu_c = m["mu_crit"][0] + fit_line(I[in_fit], delta[in_fit], err[in_fit]).intercept
            else:
                mu_c = m["mu_crit"][0] + m["mu_crit"][1] * rng.standard_normal()
            try:
                r, _ = local_rheology(mu_c, list(zip(I, mu + delta, err)), m["slope"])
            except ValueError:           # a draw with no usable point: no rheology
                r = None
            draws[f].append(r)
    return draws


def _system_inputs(system, fit, rate_err):
    """One system's inputs: its record (pipeline/analysis/records.py ``System``),
    its profile fit (``SystemFit``: the fitted k and amplitude ratio, the
    layers left out) and the errors of its γ̇(y) layers (``rate_err``, after
    the layer error model).  A non-positive I_glob, errors for other layers
    or a μ_eff without a positive error raise."""
    name, frac, Ly, I = system.name, system.interface, system.Ly, system.inertia
    cell.check_geometry(frac * Ly, Ly)
    if not I > 0:
        raise ValueError(f"system {name}: I_glob must be positive, got {I!r}")
    prof = system.profile
    e = np.asarray(rate_err, dtype=float)
    if e.shape != prof.y.shape or e.size == 0:
        raise ValueError(f"system {name}: {e.size} layer errors for {prof.y.size} layers")
    mu_eff = cell.measured_pair(system.mu_eff, f"mu_eff of system {name}")
    fitted = fit.measured()
    measured = {k: cell.pair(fitted[k]) for k in ("k_lo", "k_up", "A_lo_over_A_up")}
    measured["mu_eff"] = mu_eff
    return {"name": name, "f_lo": system.friction_lower, "f_up": system.friction_upper,
            "interface": frac, "Ly": Ly, "y_int": frac * Ly, "inertia": I, "mu_eff": mu_eff,
            "y": prof.y, "r": prof.shear_rate_ratio, "r_err": e, "y_frac": prof.y_frac,
            "measured": measured, "skip_layers": fit.skip_layers}


SHAPE_KEYS = ("k_lo", "k_up", "A_lo_over_A_up")
SHAPE_FIT_FAILED = ("the profile fit failed on the predicted layer profile (or the measured "
                    "layer errors are not all positive)")


def _fitted_shape(s, layers):
    """k_lo, k_up, A_lo/A_up of a predicted layer profile, by the fit applied to
    the measured one (same layers left out, same layer errors; no noise, so the
    neighbour correlation is not re-estimated)."""
    nan = {k: float("nan") for k in SHAPE_KEYS}
    if not np.all(np.isfinite(s["r_err"])) or not np.all(s["r_err"] > 0):
        return nan
    try:
        fit = fit_system(s["y"], layers, s["r_err"], s["Ly"], s["interface"],
                         skip_layers=s["skip_layers"], y_frac=s["y_frac"], iterations=1)
    except (FitError, ValueError, np.linalg.LinAlgError):
        return nan
    return {"k_lo": fit.lo.k, "k_up": fit.up.k,
            "A_lo_over_A_up": fit.lo.A / fit.up.A if fit.up.A else float("nan")}


def lever_rule(s, rheo):
    """Parameter-free tau from the measured profile: the rate-weighted mean of
    the local friction, tau = sum_j r_j mu(I_glob r_j) / sum_j r_j (section 11.3).

    A layer cut by an interface counts for each material in proportion to its
    length on each side, as in nonlocal_model.strain_weights.
    """
    y, r = s["y"], s["r"]
    ok = np.isfinite(y) & np.isfinite(r)
    y, r = y[ok], r[ok]
    width = cell.layer_width(s["y"], s["Ly"])
    in_lo = np.clip(cell.lower_length(y - width / 2, y + width / 2, s["y_int"], s["Ly"]) / width, 0.0, 1.0)
    I = s["inertia"] * r
    mu = in_lo * rheo[s["f_lo"]].value(I) + (1 - in_lo) * rheo[s["f_up"]].value(I)
    return float(np.sum(mu * r) / np.sum(r))


def _outputs(s, rheo, A, closure="unified", inertia=None, with_profile=True):
    """Everything the model predicts for one system at one A (dict of floats)."""
    I_glob = s["inertia"] if inertia is None else inertia
    sol = solve_cell(rheo[s["f_lo"]], rheo[s["f_up"]], s["y_int"], s["Ly"], A, I_glob, closure=closure)
    out = {"mu_eff": sol["tau"], "sol": sol}
    if with_profile:
        layers = layer_average(sol, s["y"])
        out.update(_fitted_shape(s, layers))
        out["profile_chi2"], out["profile_layers_n"] = chi2(layers, s["r"], s["r_err"])
        out["layers"] = layers
    return out


def _prediction_block(s, rheo, A_nom, A_samples, rheo_samples):
    keys = QUANTITIES + ("profile_chi2",)

    def skeleton(value, notes):
        return {**{k: value for k in keys},
                "profile": None, "profile_layers": None, "profile_layers_n": None,
                "inertia_middle_lower": None, "inertia_middle_upper": None,
                "local_inertia_lower": None, "local_inertia_upper": None, "notes": notes}

    def no_prediction(why):
        return skeleton(absent(why), why)
    if not math.isfinite(A_nom):
        return no_prediction("no calibrated A")
    try:
        nom = _outputs(s, rheo, A_nom)
    except SolveError as exc:
        return no_prediction(f"no steady state: {exc}")
    block = skeleton(None, "")
    mc = {k: [] for k in keys}
    for A, rh in zip(A_samples, rheo_samples):
        if not (math.isfinite(A) and _has_rheologies(rh, s)):
            continue
        try:
            o = _outputs(s, rh, A)
        except SolveError:
            continue
        for k in keys:
            mc[k].append(o[k])
    for k in keys:
        # k_lo, k_up, A_lo/A_up are NaN when the profile fit fails on the predicted
        # profile (_fitted_shape); any other NaN is a bug and raises
        block[k] = mc_stat(nom[k], mc[k], SHAPE_FIT_FAILED if k in SHAPE_KEYS else None)
    sol = nom["sol"]
    block["profile"] = {"y": sol["y"], "shear_rate_ratio": sol["shear_rate_ratio"]}
    block["profile_layers"] = {"y": s["y"], "shear_rate_ratio": nom["layers"]}
    block["profile_layers_n"] = nom["profile_layers_n"]
    block["inertia_middle_lower"], block["inertia_middle_upper"] = region_middle_inertia(sol)
    block["local_inertia_lower"] = float(rheo[s["f_lo"]].inertia_at(sol["tau"]))
    block["local_inertia_upper"] = float(rheo[s["f_up"]].inertia_at(sol["tau"]))
    return block


def _has_rheologies(rheo, s):
    """Whether a Monte-Carlo draw of the rheologies has both of system s's materials."""
    return rheo[s["f_lo"]] is not None and rheo[s["f_up"]] is not None


def _missing_rheology(s, rheo):
    """Why system s cannot be modelled ("" if it can): a material whose data give no
    increasing mu(I) (a data condition, e.g. the tiny smoke profile)."""
    missing = [f for f in (s["f_lo"], s["f_up"]) if f not in rheo]
    return f"no local rheology for friction {missing[0]:g}" if missing else ""


def _limit_predictions(parsed, rheo, A, inertias):
    """mu_eff of every system at each named I_glob (same A), and the linear model at ell = A d."""
    out = {}
    for name, s in parsed.items():
        if not math.isfinite(A) or _missing_rheology(s, rheo):
            out[name] = None
            continue
        row = {}
        for label, I in inertias.items():
            try:
                row[label] = _outputs(s, rheo, A, inertia=I, with_profile=False)["mu_eff"]
            except SolveError:
                row[label] = None
        row["linear_model_ell_A_d"] = nonlocal_model.tau_of_ell(
            rheo[s["f_lo"]].mu_crit, rheo[s["f_up"]].mu_crit, s["y_int"], s["Ly"], A * DIAMETER)
        out[name] = row
    return out


def _kamrin_koval_variant(parsed, rheo, calibrate_on):
    """Nominal-only K-K closure: A from the calibration system, mu_eff of all systems."""
    out = {"A": None, "mu_eff": {}, "reach": {"lower": None, "upper": None}, "notes": ""}
    s = parsed[calibrate_on]
    if _missing_rheology(s, rheo):
        out["notes"] = f"system {calibrate_on} unusable: {_missing_rheology(s, rheo)}"
        return out
    # the mu_eff this closure can give the calibration system over the whole A range
    try:
        ends = [solve_cell(rheo[s["f_lo"]], rheo[s["f_up"]], s["y_int"], s["Ly"], 10 ** a, s["inertia"],
                           closure="kamrin_koval")["tau"] for a in LOG_A_RANGE]
        out["reach"] = {"lower": min(ends), "upper": max(ends)}
    except SolveError:
        pass
    try:
        A = calibrate_A(s["mu_eff"][0], s, rheo, closure="kamrin_koval")
    except (CalibrationError, SolveError) as exc:
        out["notes"] = f"calibration failed: {exc}"
        A = None
    out["A"] = A
    for name, p in parsed.items():
        val = None
        if A is not None and not _missing_rheology(p, rheo):
            try:
                val = solve_cell(rheo[p["f_lo"]], rheo[p["f_up"]], p["y_int"], p["Ly"], A,
                                 p["inertia"], closure="kamrin_koval")["tau"]
            except SolveError:
                val = None
        out["mu_eff"][name] = val
    return out


def _calibration_on_one(target, rheo, rheo_samples, mu_draws, n):
    """(A, A draws, notes) of the calibration on one system."""
    notes, A = [], float("nan")
    try:
        A = calibrate_A(target["mu_eff"][0], target, rheo)
    except (CalibrationError, SolveError) as exc:
        notes.append(f"nominal calibration failed: {exc}")
    A_s = np.full(n, np.nan)
    for i in range(n):
        if not _has_rheologies(rheo_samples[i], target):
            continue
        try:
            A_s[i] = calibrate_A(mu_draws[i], target, rheo_samples[i])
        except (CalibrationError, SolveError):
            pass
    dropped = int(np.sum(~np.isfinite(A_s)))
    if dropped:
        notes.append(f"{dropped} of {n} Monte-Carlo draws could not be calibrated and were dropped")
    return A, A_s, notes


def _calibration_on_all(systems, rheo, rheo_samples, mu_draws, n):
    """(A, A draws, chi2, at_bound, notes) of the joint calibration on the systems."""
    notes, A, chi2_value, at_bound = [], float("nan"), float("nan"), False
    A_s = np.full(n, np.nan)
    if not systems:
        return A, A_s, chi2_value, at_bound, ["no usable system"]
    try:
        A, chi2_value, at_bound = calibrate_A_global(systems, rheo)
    except SolveError as exc:
        notes.append(f"joint fit failed: {exc}")
    if at_bound:
        notes.append("best A at the edge of the search range: a bound, not a value")
    for i in range(n):
        if not all(_has_rheologies(rheo_samples[i], s) for s in systems):
            continue
        drawn = [{**s, "mu_eff": (mu_draws[s["name"]][i], s["mu_eff"][1])} for s in systems]
        try:
            a, _, bound = calibrate_A_global(drawn, rheo_samples[i])
            A_s[i] = np.nan if bound else a
        except SolveError:
            pass
    return A, A_s, chi2_value, at_bound, notes


def _calibration_entry(A, A_s, used, notes, extra=None):
    return {"A": mc_stat(A, A_s, "; ".join(notes) or "no calibration"), "systems_used": list(used),
            "valid_fraction": float(np.mean(np.isfinite(A_s))), "notes": "; ".join(notes), **(extra or {})}


def _system_entry(s, rheo, rheo_samples, calibrations):
    """The output block of one system: its lever rule and both predictions."""
    missing = _missing_rheology(s, rheo)
    lever = absent(missing) if missing else None
    if not missing:
        lever = mc_stat(lever_rule(s, rheo), [lever_rule(s, rh) if _has_rheologies(rh, s) else float("nan")
                                              for rh in rheo_samples])
    entry = {"inertia_global": s["inertia"], "lever_rule_mu_eff": lever,
             "measured": {k: dict(zip(("mean", "err"), s["measured"][k])) for k in QUANTITIES},
             "notes": missing}
    for key, (A, A_s) in calibrations.items():
        entry[key] = (_prediction_block(s, rheo, float("nan"), [], []) if missing
                      else _prediction_block(s, rheo, A, A_s, rheo_samples))
    return entry


def predict(systems, fits, rate_errors, series, paper_inertia, calibrate_on="A",
            n_samples=DEFAULT_SAMPLES, seed=DEFAULT_SEED):
    """Fluidity-model predictions for the two-material systems, with Monte-Carlo errors.

    ``systems``: {name: ``System``} records (pipeline/analysis/records.py),
    with their materials' μ_crit, slope_mu and fitted I; ``fits``: {name:
    ``SystemFit``}; ``rate_errors``: {name: errors of the γ̇(y) layers after the
    layer error model}; ``series``: the ``SeriesRun`` records of the critical
    series (the measured μ(I)).
    ``paper_inertia``: the paper's I_glob, one of the I_glob at which the
    calibrated model is evaluated.  A is calibrated on ``calibrate_on`` alone
    and on all systems jointly.  Data conditions give null entries and a
    note: a measured mu_eff out of the model's reach, a material whose
    critical series gives no increasing mu(I).  The result is plain JSON.
    """
    parsed = {name: _system_inputs(systems[name], fits[name], rate_errors[name])
              for name in sorted(systems)}
    if calibrate_on not in parsed:
        raise KeyError(f"calibration system {calibrate_on!r} not among the systems {sorted(parsed)}")
    mats = _material_inputs(systems, series)
    rheo, rheo_notes, notes = {}, {}, []
    for f, m in mats.items():
        try:
            rheo[f], rheo_notes[f] = local_rheology(m["mu_crit"][0], m["points"], m["slope"])
        except ValueError as exc:            # the data give no increasing mu(I): a data condition
            notes.append(f"friction {f:g}: {exc}")
    usable = [p for p in parsed.values() if not _missing_rheology(p, rheo)]
    n = int(n_samples)
    rng = np.random.default_rng(seed)
    rheo_draws = _draw_rheologies({f: mats[f] for f in rheo}, rng, n)
    rheo_samples = [{f: rheo_draws[f][i] for f in rheo} for i in range(n)]
    mu_draws = {name: p["mu_eff"][0] + p["mu_eff"][1] * rng.standard_normal(n) for name, p in parsed.items()}

    target = parsed[calibrate_on]
    target_missing = _missing_rheology(target, rheo)
    if target_missing:
        A_one, A_one_s = float("nan"), np.full(n, np.nan)
        one_notes = [f"system {calibrate_on} unusable: {target_missing}"]
    else:
        A_one, A_one_s, one_notes = _calibration_on_one(target, rheo, rheo_samples, mu_draws[calibrate_on], n)
    A_all, A_all_s, chi2_all, at_bound, all_notes = _calibration_on_all(usable, rheo, rheo_samples,
                                                                        mu_draws, n)
    used = [p["name"] for p in usable]
    calibrations = {
        calibrate_on: _calibration_entry(A_one, A_one_s, [] if target_missing else [calibrate_on], one_notes),
        "all": _calibration_entry(A_all, A_all_s, used, all_notes,
                                  {"chi2": chi2_all, "dof": max(len(used) - 1, 0), "A_at_search_bound": at_bound}),
    }
    predictions = {f"prediction_calib_{calibrate_on}": (A_one, A_one_s),
                   "prediction_calib_all": (A_all, A_all_s)}
    out_systems = {name: _system_entry(p, rheo, rheo_samples, predictions) for name, p in parsed.items()}

    # -- the I -> 0 side: the same A at other I_glob ---------------------------------------
    I_profile = target["inertia"]
    inertias = {"profile": I_profile,
                "paper": float(paper_inertia),
                "limit": I_profile * LIMIT_INERTIA_FACTOR}
    limits = {"inertia": inertias, "A": A_one if math.isfinite(A_one) else None,
              "mu_eff": _limit_predictions(parsed, rheo, A_one, inertias)}

    result = {
        "model": "(A d)^2 I'' = (mu_i(I) - tau) I, periodic, I and (A d)^2 I' continuous, mean(I) = I_glob",
        "closure": "unified",
        "diameter": DIAMETER,
        "n_cells": N_CELLS,
        "monte_carlo": {"samples": n, "seed": seed, "err": "half width of the central 68 % of the draws"},
        "local_rheology": {f"{f:g}": {"inertia": r.inertia, "mu": r.mu, "notes": "; ".join(rheo_notes[f])}
                           for f, r in rheo.items()},
        "calibrations": calibrations,
        "systems": out_systems,
        "inertia_dependence": limits,
        "kamrin_koval_variant": _kamrin_koval_variant(parsed, rheo, calibrate_on),
        "notes": "; ".join(notes),
    }
    return jsonable(result)
