"""cos / cosh fits of the two-material shear profiles.

The cell is periodic in y with two interfaces, at ``y_int`` and at
``0 ≡ Ly``.  The lower material [0, y_int) is fitted by
``A_lo cos(k_lo (y - y_c,lo))`` and the upper one [y_int, Ly) by
``A_up cosh(k_up (y - y_c,up))``, each ``y_c`` fixed at the middle of its
region (mirror symmetry of the periodic cell).  Layers whose centre lies
within ``skip_layers`` layer thicknesses of an interface are left out: they
average over both materials.

The fit parameter is q = k² ≥ 0 rather than k: the model is smooth in q,
including q = 0 (a flat profile), where the derivative with respect to k
vanishes and a fit in k would give no error estimate.  k = √q is reported,
with σ_k = σ_q / (2k) when q > σ_q; when q is compatible with zero, σ_k is
the one-sigma upward excursion √(q + σ_q) − k (at q = 0: √σ_q).  In that
case the Gaussian statement is about q (reported as C = ∓k² in values.json),
not about k.

Errors: if per-layer errors are given they are used as absolute σ.
Otherwise the per-layer noise is estimated from the second differences of
the fit residuals of neighbouring layers (σ² = ⟨(r_{i-1} − 2 r_i + r_{i+1})²⟩/6
for white noise; smooth misfit cancels out), so the reduced χ² measures a
systematic misfit.  Parameter errors are scaled by √max(1, χ²_red).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit

KINDS = ("cos", "cosh")
# fewest neighbouring-layer triples for a residual-noise estimate (and a χ²)
MIN_NOISE_TRIPLES = 3


def _sinhc(x):
    x = np.asarray(x, float)
    small = np.abs(x) < 1e-4
    safe = np.where(small, 1.0, x)
    return np.where(small, 1.0 + x * x / 6.0, np.sinh(safe) / safe)


def shape(kind, u, q):
    """cos(√q u) or cosh(√q u)."""
    s = math.sqrt(max(q, 0.0))
    return np.cos(s * u) if kind == "cos" else np.cosh(s * u)


def model(kind, y, A, k, y_c):
    """A cos(k (y - y_c)) or A cosh(k (y - y_c))."""
    u = np.asarray(y, float) - y_c
    return A * (np.cos(k * u) if kind == "cos" else np.cosh(k * u))


def _funcs(kind, y_c):
    def f(y, A, q):
        return A * shape(kind, y - y_c, q)

    def jac(y, A, q):
        u = y - y_c
        s = math.sqrt(max(q, 0.0))
        if kind == "cos":
            dq = -0.5 * A * u * u * np.sinc(s * u / np.pi)
        else:
            dq = 0.5 * A * u * u * _sinhc(s * u)
        return np.column_stack([shape(kind, u, q), dq])

    return f, jac


@dataclass
class RegionFit:
    kind: str
    y_c: float
    y_range: tuple
    k: float = math.nan
    k_err: float = math.nan
    A: float = math.nan
    A_err: float = math.nan
    q: float = math.nan
    q_err: float = math.nan
    r2: float = math.nan
    chi2red: float = math.nan
    noise: float = math.nan
    noise_source: str = "none"
    n_points: int = 0
    at_bound: bool = False
    used: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))

    def curve(self, y):
        return model(self.kind, y, self.A, self.k, self.y_c)

    @property
    def ok(self):
        return math.isfinite(self.A) and math.isfinite(self.k)


def residual_noise(residuals, consecutive):
    """Per-point white-noise estimate from second differences of residuals.

    ``consecutive[i]`` is True if points i-1, i, i+1 are neighbouring layers.
    Returns NaN if there are fewer than MIN_NOISE_TRIPLES such triples.
    """
    r = np.asarray(residuals, float)
    if r.size < 3:
        return math.nan
    d = r[:-2] - 2.0 * r[1:-1] + r[2:]
    d = d[np.asarray(consecutive, bool)]
    if d.size < MIN_NOISE_TRIPLES:
        return math.nan
    return float(math.sqrt(np.mean(d * d) / 6.0))


def fit_region(kind, y, g, y_c, half_width, g_err=None, index=None):
    """Fit one region; ``index`` (layer numbers) tells which points are
    neighbours, for the residual-noise estimate."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}")
    y = np.asarray(y, float)
    g = np.asarray(g, float)
    ok = np.isfinite(y) & np.isfinite(g)
    if g_err is not None:
        g_err = np.asarray(g_err, float)
        ok &= np.isfinite(g_err) & (g_err > 0)
    y, g = y[ok], g[ok]
    g_err = g_err[ok] if g_err is not None else None
    index = (np.asarray(index)[ok] if index is not None
             else np.arange(y.size))
    res = RegionFit(kind=kind, y_c=float(y_c),
                    y_range=(float(y_c - half_width), float(y_c + half_width)),
                    n_points=int(y.size))
    if y.size < 2 or half_width <= 0:
        return res
    f, jac = _funcs(kind, y_c)
    # cos must stay positive over the region: k·half_width < π/2
    q_max = (0.999 * math.pi / (2 * half_width)) ** 2 if kind == "cos" \
        else (12.0 / half_width) ** 2
    A0 = float(np.mean(g)) if np.mean(g) != 0 else 1.0
    starts = [(1e-3 / half_width) ** 2] + [(c / half_width) ** 2
                                          for c in (0.3, 0.7, 1.2)]
    best = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", OptimizeWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        for q0 in starts:
            q0 = min(q0, 0.9 * q_max)
            try:
                p, cov = curve_fit(f, y, g, p0=[A0, q0], sigma=g_err,
                                   absolute_sigma=g_err is not None, jac=jac,
                                   bounds=([-np.inf, 0.0], [np.inf, q_max]),
                                   method="trf", max_nfev=2000)
            except (RuntimeError, ValueError):
                continue
            r = g - f(y, *p)
            w = r / g_err if g_err is not None else r
            sse = float(np.sum(w * w))
            if best is None or sse < best[0] - 1e-12 * max(1.0, best[0]):
                best = (sse, p, cov)
    if best is None:
        return res
    sse, p, cov = best
    A, q = float(p[0]), float(p[1])
    resid = g - f(y, A, q)
    dof = y.size - 2
    ss_tot = float(np.sum((g - g.mean()) ** 2))
    res.r2 = 1.0 - float(np.sum(resid ** 2)) / ss_tot if ss_tot > 0 else math.nan
    res.A, res.q = A, q
    res.k = math.sqrt(q)
    res.at_bound = bool(q <= 1e-6 * q_max or q >= q_max * (1 - 1e-6))

    # --- errors -------------------------------------------------------------
    J = jac(y, A, q)
    if g_err is not None:
        sigma = g_err
        res.noise = float(np.median(g_err))
        res.noise_source = "layer errors"
    else:
        consecutive = np.diff(index, 2) == 0 if y.size >= 3 else np.zeros(0, bool)
        if y.size >= 3:
            consecutive &= (np.diff(index)[:-1] == 1)
        sig = residual_noise(resid, consecutive)
        if math.isfinite(sig) and sig > 0:
            sigma = np.full(y.size, sig)
            res.noise = sig
            res.noise_source = "residual second differences"
        else:
            sigma = None
    if sigma is not None and dof > 0:
        res.chi2red = float(np.sum((resid / sigma) ** 2) / dof)
        Jw = J / sigma[:, None]
        try:
            cov = np.linalg.pinv(Jw.T @ Jw)
        except np.linalg.LinAlgError:
            cov = np.full((2, 2), np.nan)
        cov = cov * max(1.0, res.chi2red)
    elif dof > 0:
        res.noise_source = "fit residuals (too few layers for a noise estimate)"
        s2 = float(np.sum(resid ** 2) / dof)
        try:
            cov = np.linalg.pinv(J.T @ J) * s2
        except np.linalg.LinAlgError:
            cov = np.full((2, 2), np.nan)
    else:
        cov = np.full((2, 2), np.nan)
    var = np.diag(cov)
    res.A_err = float(math.sqrt(var[0])) if var[0] >= 0 else math.nan
    res.q_err = float(math.sqrt(var[1])) if var[1] >= 0 else math.nan
    if math.isfinite(res.q_err):
        if q > res.q_err:
            res.k_err = res.q_err / (2.0 * res.k)
        else:
            # k compatible with zero: quote the one-sigma upward excursion
            res.k_err = math.sqrt(q + res.q_err) - res.k
    return res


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

    @property
    def y_int(self):
        return self.interface * self.Ly

    @property
    def ratio(self):
        """A_lo/A_up with the errors of both fits propagated."""
        a, b = self.lo.A, self.up.A
        if not (math.isfinite(a) and math.isfinite(b)) or b == 0:
            return math.nan, math.nan
        r = a / b
        ea = self.lo.A_err / a if a else math.nan
        eb = self.up.A_err / b
        return r, abs(r) * math.sqrt(ea ** 2 + eb ** 2) if all(
            math.isfinite(v) for v in (ea, eb)) else math.nan


def fit_system(y, g, Ly, interface, skip_layers=1, g_err=None, y_frac=None):
    """cos fit of the lower, cosh fit of the upper material of one profile."""
    y = np.asarray(y, float)
    g = np.asarray(g, float)
    if y_frac is None or not np.all(np.isfinite(y_frac)):
        y_frac = y / Ly
    y_frac = np.asarray(y_frac, float)
    n = y.size
    order = np.argsort(y_frac)
    index = np.empty(n, int)
    index[order] = np.arange(n)
    lower = y_frac < interface
    used = interface_mask(y_frac, interface, skip_layers, n)
    y_int = interface * Ly
    fits = {}
    for name, kind, region, y_c, hw in (
            ("lo", "cos", lower, 0.5 * y_int, 0.5 * y_int),
            ("up", "cosh", ~lower, 0.5 * (y_int + Ly), 0.5 * (Ly - y_int))):
        m = region & used
        srt = np.argsort(y[m])
        fits[name] = fit_region(kind, y[m][srt], g[m][srt], y_c, hw,
                                None if g_err is None else np.asarray(g_err, float)[m][srt],
                                index=index[m][srt])
        used_here = np.zeros(n, bool)
        used_here[m] = True
        fits[name].used = used_here
    return SystemFit(lo=fits["lo"], up=fits["up"], Ly=float(Ly),
                     interface=float(interface), skip_layers=int(skip_layers),
                     used=used, lower=lower)


def fit_tables(tables, skip_layers=1) -> dict:
    """SystemFit for each of A, B, C from the loaded tables."""
    out = {}
    for s, prof in tables.profiles.items():
        row = tables.system(s)
        g_err = prof.get("shear_rate_ratio_err")
        if not np.any(np.isfinite(g_err) & (g_err > 0)):
            g_err = None
        y_frac = prof.get("y_frac")
        out[s] = fit_system(prof.get("y"), prof.get("shear_rate_ratio"),
                            float(row["Ly"]), float(row["interface"]),
                            skip_layers=skip_layers, g_err=g_err,
                            y_frac=y_frac if np.all(np.isfinite(y_frac)) else None)
    return out
