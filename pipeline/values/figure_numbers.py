"""The numbers the figures draw besides the data points, made here so that
the figures compute none (issue 28): figure 1's velocity scale v_shear, the
slope-1 guides of the insets of figures 2 and 3, and the median I of the
friction sweep that figures 5 and 6 print in their legends."""
from __future__ import annotations

import math

import numpy as np

from ..analysis.measured import finite
from ..analysis.records import InertiaRuns, Material, Records, Snapshot

# a small-I slope with a relative error below this sets the guide's prefactor
GUIDE_SLOPE_REL_ERR = 0.3
# the insets: (observable, the critical value and slope of the inertia sweep,
# the sign of the deviation drawn on log axes)
GUIDES = (("phi", "phi_crit", "slope_phi", -1.0), ("mu_eff", "mu_crit", "slope_mu", 1.0))


def snapshot_v_shear(snap: Snapshot) -> dict:
    """v_shear of the snapshot run: recorded in snapshot.json, else the mean
    gradient of v_x over the box times Ly (exact for homogeneous shear)."""
    if snap.recorded_v_shear is not None:
        return {"value": snap.recorded_v_shear, "source": "recorded"}
    ok = np.isfinite(snap.y) & np.isfinite(snap.vx)
    if ok.sum() >= 3 and np.ptp(snap.y[ok]) > 0:
        slope = np.polyfit(snap.y[ok], snap.vx[ok], 1)[0]
        if slope != 0 and math.isfinite(slope):
            return {"value": abs(slope * snap.Ly), "source": "estimated"}
    return {"value": None, "source": "unknown"}


def guide(runs: InertiaRuns, sweep: Material, name: str, crit_key: str, slope_key: str,
          sign: float) -> dict:
    """Prefactor c of the slope-1 guide c·I of one inset: the sweep's small-I
    slope if it is well determined (relative error < 30 %), otherwise the
    median of dev/I (exp of the median of its logarithm) over the smaller-I
    half of the significant (dev > 2 err) points of the inset,
    dev = sign·(value − crit) > 0."""
    crit = getattr(sweep, crit_key).nominal_value
    slope = getattr(sweep, slope_key)
    s, s_err = slope.nominal_value, slope.std_dev
    if finite(s) and s != 0 and finite(s_err) and abs(s_err) < GUIDE_SLOPE_REL_ERR * abs(s):
        return {"amplitude": abs(s), "from": "slope"}
    I, dev, err = [], [], []
    for cols in (runs.series, runs.random):
        d = sign * (cols.values[name] - crit) if finite(crit) else np.full(cols.inertia.size, np.nan)
        drawn = np.isfinite(cols.inertia) & (cols.inertia > 0) & np.isfinite(d) & (d > 0)
        I.append(cols.inertia[drawn])
        dev.append(d[drawn])
        err.append(cols.errors[name][drawn])
    I, dev, err = (np.concatenate(a) for a in (I, dev, err))
    if I.size == 0:
        return {"amplitude": None, "from": "none"}
    sig = ~(np.isfinite(err) & (err > 0)) | (dev > 2 * err)
    I, dev = (I[sig], dev[sig]) if sig.any() else (I, dev)
    order = np.argsort(I)
    half = order[: max(1, (len(order) + 1) // 2)]
    return {"amplitude": float(np.exp(np.median(np.log(dev[half] / I[half])))), "from": "points"}


def friction_sweep_inertia(records: Records) -> dict:
    """Median measured I of the friction sweep's runs of each dispersity."""
    out = {}
    for d in ("poly", "mono"):
        I = np.array([r.inertia for r in records.friction_runs if r.dispersity == d], float)
        I = I[np.isfinite(I)]
        if I.size:
            out[d] = float(np.median(I))
    return out


def figure_numbers(records: Records) -> dict:
    return {"snapshot_v_shear": snapshot_v_shear(records.snapshot),
            "inertia_guides": {name: guide(records.inertia_runs, records.inertia_sweep, name,
                                           crit, slope, sign)
                               for name, crit, slope, sign in GUIDES},
            "friction_sweep_inertia": friction_sweep_inertia(records)}
