"""Synthetic stand-ins for the pipeline's analysis tables.

The figure code is developed and tested against these before (and besides)
real simulation output.  The numbers are plausible, not physical results:
Φ and μ_eff depend linearly on I at small I, the two-material shear profiles
follow cos / cosh laws with noise, and so on.  Every column the pipeline
writes (see the figure brief) is present, so a figure that runs here runs on
real tables too.

``write_synthetic_results(root)`` writes ``root/<profile>/tables/*`` and
returns ``root``; ``two_material_profile`` is the profile generator shared
with ``test_fits.py``.
"""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from pipeline.analysis import stage as analysis

VALUES = ("phi", "mu_eff", "sxx_syy", "szz_syy", "syy")

# Anchor points of the synthetic critical state as a function of contact
# friction (monodisperse).  Chosen to look like dense frictional spheres.
_MU_ANCHORS = np.array([0.0, 0.1, 0.2, 0.5, 1.0])
_MUC_ANCHORS = np.array([0.105, 0.264, 0.314, 0.356, 0.37])
_PHIC_ANCHORS = np.array([0.638, 0.600, 0.590, 0.575, 0.568])


def mu_crit_of(mu):
    return np.interp(mu, _MU_ANCHORS, _MUC_ANCHORS)


def phi_crit_of(mu):
    return np.interp(mu, _MU_ANCHORS, _PHIC_ANCHORS)


def szz_weakening_of(mu):
    return 0.03 + 0.11 * (1.0 - np.exp(-np.asarray(mu) / 0.2))


# Inertia dependence (same shape for every material): linear at small I.
SLOPE_PHI = -0.5
SLOPE_MU = 1.0


def true_state(mu, inertia):
    """The noiseless Φ, μ_eff, σxx/σyy, σzz/σyy, σyy/p for friction mu at I."""
    # saturating forms whose small-I slopes are SLOPE_PHI and SLOPE_MU
    return {"phi": phi_crit_of(mu) + SLOPE_PHI * inertia / (1.0 + 2.0 * inertia),
            "mu_eff": mu_crit_of(mu) + SLOPE_MU * inertia / (1.0 + 2.5 * inertia),
            "sxx_syy": 1.0 + 0.4 * inertia,
            "szz_syy": 1.0 - szz_weakening_of(mu) + 0.2 * inertia,
            "syy": 1.0}


def state(mu, inertia, rng, rel_noise=1.0):
    """Φ, μ_eff, σxx/σyy, σzz/σyy, σyy/p with errors, for friction mu at I."""
    inertia = float(inertia)
    # smaller I: shorter strain in practice, so larger errors
    scale = rel_noise * (1.0 + 0.3 * math.log10(1e-1 / max(inertia, 1e-6)))
    errs = {"phi": 4e-5 * scale, "mu_eff": 1.5e-3 * scale,
            "sxx_syy": 3e-3 * scale, "szz_syy": 3e-3 * scale,
            "syy": 2e-3 * scale}
    means = true_state(mu, inertia)
    row = {}
    for name in VALUES:
        row[name] = means[name] + rng.normal(0.0, errs[name])
        row[name + "_err"] = errs[name]
    row.update(RUN_COST)
    return row


def two_material_profile(n_layers, Ly, interface, k_lo, k_up, ratio,
                         noise=0.0, rng=None):
    """Layer centres and γ̇(y)/γ̇_glob of a periodic two-material cell.

    Lower material [0, y_int): A_lo cos(k_lo (y - y_int/2));
    upper material [y_int, Ly): A_up cosh(k_up (y - (y_int+Ly)/2));
    A_lo/A_up = ratio, normalised so that the layer mean is 1 before noise.
    Returns (y, y_frac, g, A_lo, A_up).
    """
    y_frac = (np.arange(n_layers) + 0.5) / n_layers
    y = y_frac * Ly
    y_int = interface * Ly
    lower = y < y_int
    shape = np.where(lower,
                     ratio * np.cos(k_lo * (y - 0.5 * y_int)),
                     np.cosh(k_up * (y - 0.5 * (y_int + Ly))))
    a_up = 1.0 / shape.mean()
    g = shape * a_up
    if noise > 0.0:
        rng = rng if rng is not None else np.random.default_rng(0)
        g = g + rng.normal(0.0, noise, size=g.shape)
    return y, y_frac, g, ratio * a_up, a_up


def _write_csv(path: Path, header, rows):
    with path.open("w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        for row in rows:
            writer.writerow([row[h] if h in row else "" for h in header])


def _value_header():
    out = []
    for name in VALUES:
        out += [name, name + "_err"]
    return out + list(RUN_COST)


def _critical_entry(mu, dispersity, inertia, rows):
    """critical.json entry made by the pipeline's own I -> 0 fit."""
    for i, (r, I) in enumerate(zip(rows, inertia)):
        r.setdefault("run_dir", f"synthetic/{dispersity}-{mu:g}-{i}")
        r["inertia_target"] = I
    entry = analysis.critical_entry(rows, {"fit_points": len(rows)})
    return {"friction": float(mu), "dispersity": dispersity, **entry}


RUN_COST = {"wall_seconds": 12.5, "max_overlap": 0.004, "mean_sweeps": 40.0}


def _snapshot(rng, Lx=20.0, Ly=40.0, Lz=20.0):
    """Jittered lattice of unit spheres with a linear shear velocity."""
    spacing = 2.06
    nx, ny, nz = (int(L // spacing) for L in (Lx, Ly, Lz))
    rows = []
    for i in range(nx):
        for j in range(ny):
            for k in range(nz):
                x = (i + 0.5) * Lx / nx + rng.normal(0, 0.02)
                y = (j + 0.5) * Ly / ny + rng.normal(0, 0.02)
                z = (k + 0.5) * Lz / nz + rng.normal(0, 0.02)
                rows.append({"x": x % Lx, "y": y % Ly, "z": z % Lz,
                             "radius": 1.0,
                             "vx": 0.01 * (y / Ly - 0.5) + rng.normal(0, 1e-3)})
    return rows, [Lx, Ly, Lz]


def _contacts(rng, grains, box, reach=2.2):
    """Lattice neighbours with exponentially distributed normal forces; only
    x and z images (the lattice does not follow the Lees–Edwards offset)."""
    x = np.array([[g["x"], g["y"], g["z"]] for g in grains])
    L = np.array(box)
    rows = []
    for i in range(len(x)):
        d = x[i] - x[i + 1:]
        k = np.round(d / L)
        near = np.nonzero((np.linalg.norm(d - k * L, axis=1) < reach) & (k[:, 1] == 0))[0]
        for j in near:
            kx, ky, kz = (int(v) for v in k[j])
            rows.append({"frame": 0, "i": i, "j": i + 1 + j, "kx": kx, "ky": ky, "kz": kz,
                         "fn": rng.exponential(1.0)})
    return rows


# Two-material systems: lower/upper friction, interface, k_lo, k_up, A_lo/A_up.
SYSTEMS_TRUTH = {"A": (0.1, 0.2, 0.5, 0.020, 0.030, 1.15),
                 "B": (0.1, 0.2, 0.7, 0.016, 0.045, 1.10),
                 "C": (0.1, 0.5, 0.5, 0.028, 0.020, 1.60)}
# Friction sweep: its inertia number per dispersity and its frictions.
FRICTION_SWEEP_INERTIA = {"poly": 5.2e-3, "mono": 4.5e-3}
FRICTION_SWEEP = (0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0)
# The noise of the synthetic shear profiles: marginal standard deviation per
# layer, correlated between neighbouring layers (correlated_noise).
PROFILE_NOISE = 0.03


def _steady_history(rng, y_frac, phi, g, frames=np.arange(2.0, 8.0, 0.1)):
    """Rows of a layer history without drift: the profile plus frame noise."""
    return [{"strain": s, "layer": l, "y_frac": y_frac[l],
             "phi": phi[l] + rng.normal(0, 0.005), "shear_rate_ratio": g[l] + rng.normal(0, 0.3)}
            for s in frames for l in range(len(y_frac))]


def write_synthetic_results(root, profile="synthetic", seed=1, n_layers=40):
    """Write a complete synthetic ``root/<profile>/tables/`` and return root."""
    root = Path(root)
    tables = root / profile / "tables"
    tables.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    vh = _value_header()

    # --- inertia sweep (poly, μ = 0.2): series + random combinations -----
    rows = []
    series_I = np.logspace(-4, -0.7, 12)
    fit_rows, fit_I = [], []
    for I in series_I:
        r = {"kind": "series", "friction": 0.2, "density": 1.0,
             "pressure": 1.0, "dt": 0.05, "inertia": I}
        r.update(state(0.2, I, rng))
        rows.append(r)
        if I <= 3e-3:
            fit_rows.append(r)
            fit_I.append(I)
    for _ in range(8):
        I = 10 ** rng.uniform(-3.7, -1.0)
        r = {"kind": "random", "friction": 0.2,
             "density": 10 ** rng.uniform(-1.5, 1.5),
             "pressure": 10 ** rng.uniform(-1.5, 1.5),
             "dt": 10 ** rng.uniform(-2.5, -0.8), "inertia": I}
        r.update(state(0.2, I, rng))
        rows.append(r)
    # one run whose error is unknown (NaN) to exercise the plotting guards
    rows[-1]["phi_err"] = float("nan")
    _write_csv(tables / "inertia.csv",
               ["kind", "friction", "density", "pressure", "dt", "inertia"] + vh,
               rows)
    critical = {"materials": {},
                "inertia_sweep": _critical_entry(0.2, "poly", fit_I, fit_rows)}

    # --- friction sweep ----------------------------------------------------
    rows = []
    for dispersity, I in FRICTION_SWEEP_INERTIA.items():
        for mu in FRICTION_SWEEP:
            r = {"dispersity": dispersity, "friction": mu, "inertia": I}
            r.update(state(mu, I, rng, rel_noise=0.7))
            rows.append(r)
    _write_csv(tables / "friction.csv", ["dispersity", "friction", "inertia"] + vh,
               rows)

    # --- short monodisperse inertia series per material -------------------
    rows = []
    for mu in (0.1, 0.2, 0.5):
        mrows, mI = [], []
        for I in (5e-4, 1e-3, 2e-3, 4e-3):
            r = {"friction": mu, "inertia": I}
            r.update(state(mu, I, rng, rel_noise=0.6))
            rows.append(r)
            mrows.append(r)
            mI.append(I)
        critical["materials"][f"{mu:g}"] = _critical_entry(mu, "mono", mI, mrows)
    _write_csv(tables / "critical_runs.csv", ["friction", "inertia"] + vh, rows)
    (tables / "critical.json").write_text(json.dumps(critical, indent=2))

    # --- two-material systems ---------------------------------------------
    Lx = Lz = 20.0
    Ly = 85.0
    rows = []
    for name, (mlo, mup, interface, k_lo, k_up, ratio) in SYSTEMS_TRUTH.items():
        mu_eff = 0.275 + rng.normal(0, 0.002)
        rows.append({"system": name, "friction": mlo, "friction_upper": mup,
                     "interface": interface, "inertia": 5e-4, "Lx": Lx,
                     "Ly": Ly, "Lz": Lz, "phi": 0.59, "phi_err": 2e-4,
                     "mu_eff": mu_eff, "mu_eff_err": 0.003, "sxx_syy": 1.0,
                     "sxx_syy_err": 0.004, "szz_syy": 0.9, "szz_syy_err": 0.004,
                     "syy": 1.0, "syy_err": 0.002, "strain": 8.0, "transient": 2.0,
                     **RUN_COST})
        y, y_frac, g, _, _ = two_material_profile(n_layers, Ly, interface, k_lo,
                                                  k_up, ratio)
        g = g + correlated_noise(rng, n_layers, PROFILE_NOISE)
        y_int = interface * Ly
        lower = y < y_int
        # smear the ratio across the two interfaces like real layer averages
        vx = np.cumsum(g) * (Ly / n_layers) / Ly
        vx = vx - vx.mean()
        dist = np.minimum.reduce([np.abs(y - y_int), y, Ly - y])
        phi_bulk = np.where(lower, phi_crit_of(mlo) - 0.006,
                            phi_crit_of(mup) + 0.008)
        phi_err = 8e-4
        phi = phi_bulk - 0.01 * np.exp(-dist / 2.0) + rng.normal(0, phi_err, y.size)
        prow = []
        for i in range(n_layers):
            r = {"y": y[i], "y_frac": y_frac[i], "vx": vx[i],
                 "shear_rate_ratio": g[i], "phi": phi[i],
                 "tau": mu_eff + rng.normal(0, 0.01),
                 "syy": 1.0 + rng.normal(0, 0.02),
                 "friction": mlo if lower[i] else mup,
                 "shear_rate_ratio_err": PROFILE_NOISE, "phi_err": phi_err}
            prow.append(r)
        header = ["y", "y_frac", "vx", "shear_rate_ratio", "phi", "tau", "syy",
                  "friction", "shear_rate_ratio_err", "phi_err"]
        _write_csv(tables / f"profile_{name}.csv", header, prow)
        if name == "A":   # frames through the window for A only: B, C are not shown steady
            _write_csv(tables / "layer_history_A.csv",
                       ["strain", "layer", "y_frac", "phi", "shear_rate_ratio"],
                       _steady_history(rng, y_frac, phi, g))
    _write_csv(tables / "systems.csv",
               ["system", "friction", "friction_upper", "interface", "inertia",
                "Lx", "Ly", "Lz", "strain", "transient"] + vh, rows)

    # --- snapshot -------------------------------------------------------------
    snap, box = _snapshot(rng)
    _write_csv(tables / "snapshot.csv", ["x", "y", "z", "radius", "vx"], snap)
    _write_csv(tables / "contacts.csv", ["frame", "i", "j", "kx", "ky", "kz", "fn"],
               _contacts(rng, snap, box))
    (tables / "snapshot.json").write_text(
        json.dumps({"final_box": box, "shear_offset": 7.3}))
    (tables / "provenance.json").write_text(json.dumps({
        "profile": profile, "simulator_version": "synthetic", "missing_runs": 0,
        "runs": [], "config_values": {"numerics.tolerance": [0.001],
                                      "output.layers": [n_layers]}}))
    return root


if __name__ == "__main__":  # pragma: no cover - manual use
    import sys
    out = write_synthetic_results(sys.argv[1] if len(sys.argv) > 1 else "synthetic_results")
    print(out)


def correlated_noise(rng, n_layers, sigma, kernel=(1.0, 1.0, 1.0)):
    """Noise of marginal standard deviation ``sigma`` on a periodic column of
    layers, correlated between neighbours: a moving average of white noise
    with ``kernel`` (three equal weights: lag-1 correlation 2/3, lag-2 1/3),
    like layers thinner than a grain that share grains."""
    kernel = np.asarray(kernel, float)
    white = rng.normal(0.0, 1.0, n_layers + kernel.size - 1)
    smooth = np.convolve(white, kernel, mode="valid")
    return sigma * smooth / math.sqrt(np.sum(kernel ** 2))
