"""Steady state shown, not assumed: local strain and the drift between halves.

A two-material system is averaged over the window from the end of its
transient to its end.  Two measures per material (the layers its profile
fit uses):

* the local strain accumulated in the window, γ_local = (γ̇/γ̇_glob) ×
  (window strain), for the material's mean shear-rate ratio (profile.csv)
  and for its least-sheared layer: the strong material of a system moves
  little, and a packing that has hardly been sheared need not have forgotten
  its preparation;
* the drift between the window's halves of the material's mean Φ and mean
  γ̇/γ̇_glob, per frame of the layer history (layer_history.py): Δ = second
  half − first half, σ_Δ from the standard errors of the two halves' means,
  and its significance Δ/σ_Δ.  The noise of each half is its scatter about a
  straight line in strain (so that a drift inside a half is not counted as
  noise, which would hide it); successive frames are correlated, so each
  standard error is the plain one times sqrt((1 + ρ)/(1 − ρ)), the AR(1)
  factor, with ρ the lag-1 autocorrelation of those residuals pooled over
  both halves and corrected for the bias of a short series about a fitted
  line, ρ + (2 + 6ρ)/n.  Measured on AR(1) noise of 120 frames
  (tests/python/test_steadiness.py): a drift is called at 2σ in 3, 6, 7 and
  14 % of steady series for ρ = 0, 0.5, 0.8, 0.9, and a real drift does not
  widen the errors; the simulator's blocking with at least 8 blocks called
  one in 23 % at ρ = 0.8 (too few frames per block).  A mean over the
  material's layers in each frame carries the correlation of neighbouring
  layers into its error.

The criterion (STEADY_CRITERION): a system is steady when its strong
material (the higher friction) shows no drift resolved at
verdicts.RESOLVED_SIGMA, neither in Φ nor in γ̇.  A system that fails it is
flagged, and so is one where it cannot be tested: too few frames, or frames
of the strong material so correlated that a half of the window holds fewer
than MIN_EFFECTIVE_FRAMES independent ones, n (1 − ρ)/(1 + ρ), which happens
when the strong material has moved too little local strain; an error from
such a half would make any drift look unresolved.  The effective count, not
ρ, decides: it hardly depends on how densely the frames are written.
"""
from __future__ import annotations

import math

import numpy as np

from . import verdicts

STEADY, DRIFTING, NOT_SHOWN = "steady", "drifting", "not_shown"
MIN_FRAMES_PER_HALF = 4     # fewer: no drift is measured (the half has no error)
MIN_EFFECTIVE_FRAMES = 4.0  # fewer independent frames in a half: the drift is not tested
MAX_RHO = 0.99              # a larger lag-1 correlation: the frames are too few to tell
STEADY_CRITERION = (f"no drift of the strong material's mean Φ or mean shear-rate ratio "
                    f"between the averaging window's halves resolved at "
                    f"{verdicts.RESOLVED_SIGMA:g}σ")


def detrended(strain, series):
    """Residuals of a series about its least-squares line in strain."""
    return series - np.polyval(np.polyfit(strain, series, 1), strain)


def lag_one_correlation(*residuals):
    """Lag-1 autocorrelation pooled over residual series about fitted lines,
    bias-corrected (+ (2 + 6ρ)/n, n the shortest), in [0, MAX_RHO]."""
    num = sum(float(np.sum(r[1:] * r[:-1])) for r in residuals)
    den = sum(float(np.sum(r * r)) for r in residuals)
    if den <= 0:
        return 0.0
    rho = num / den
    rho += (2.0 + 6.0 * rho) / min(r.size for r in residuals)
    return min(max(rho, 0.0), MAX_RHO)


def mean_error(residuals, rho):
    """Standard error of the mean of an AR(1)-correlated series, from its
    residuals about a line (two parameters fitted)."""
    n = residuals.size
    return float(math.sqrt(np.sum(residuals ** 2) / (n - 2)) / math.sqrt(n)
                 * math.sqrt((1.0 + rho) / (1.0 - rho)))


def half_drift(strain, series, start, end):
    """Drift of a per-frame series between the halves of the window
    [start, end]: {first, second, drift, drift_err, z, verdict, frames}."""
    strain, series = np.asarray(strain, float), np.asarray(series, float)
    middle = 0.5 * (start + end)
    halves = [strain < middle, strain >= middle]
    if min(int(np.sum(h)) for h in halves) < MIN_FRAMES_PER_HALF:
        return None
    first, second = (series[h] for h in halves)
    m1, m2 = float(first.mean()), float(second.mean())
    residuals = [detrended(strain[h], series[h]) for h in halves]
    rho = lag_one_correlation(*residuals)
    err = math.hypot(*(mean_error(r, rho) for r in residuals))
    z = verdicts.significance(m2 - m1, err)
    return {"first_half": m1, "second_half": m2, "drift": m2 - m1, "drift_err": err,
            "z": z, "verdict": verdicts.verdict(z, "rises", "falls")["text"],
            "lag_one_correlation": rho,
            "effective_frames": min(first.size, second.size) * (1.0 - rho) / (1.0 + rho),
            "frames": [int(first.size), int(second.size)]}


def local_strain(shear_rate_ratio, layers, window_strain):
    """{mean, least}: the local strain of the material's mean and of its
    least-sheared layer over the window."""
    ratio = np.asarray(shear_rate_ratio, float)[np.asarray(layers, bool)]
    return {"mean": float(np.mean(ratio)) * window_strain,
            "least": float(np.min(ratio)) * window_strain}


def absent_drift():
    return {"absent": f"fewer than {MIN_FRAMES_PER_HALF} frames in a half of the averaging "
                      f"window (the run wrote none there: output.snapshot_strain)"}


def material_steadiness(history, profile_ratio, layers, start, end):
    """Local strain and drifts of one material. ``history``: the layer history
    table (strain, layer, phi, shear_rate_ratio); ``layers``: the material's
    layers (bool per layer of the profile)."""
    layers = np.asarray(layers, bool)
    out = {"local_strain": local_strain(profile_ratio, layers, end - start)}
    if history is None:
        return dict(out, drift_phi=absent_drift(), drift_shear_rate_ratio=absent_drift())
    strain = history.get("strain")
    index = history.get("layer").astype(int)
    frames = np.unique(strain)
    pick = layers[index]
    for name in ("phi", "shear_rate_ratio"):
        values = history.get(name)
        per_frame = np.array([np.mean(values[(strain == s) & pick]) for s in frames])
        out[f"drift_{name}"] = half_drift(frames, per_frame, start, end) or absent_drift()
    return out


def system_steadiness(history, profile_ratio, materials, strong, start, end):
    """Per material (``materials``: name -> layer mask) the measures above,
    and the criterion on the ``strong`` one: {state (STATES), verdict, flagged}."""
    out = {"window": [float(start), float(end)], "criterion": STEADY_CRITERION,
           "strong_material": strong,
           "frames": int(np.unique(history.get("strain")).size) if history is not None else 0}
    for name, mask in materials.items():
        out[name] = material_steadiness(history, profile_ratio, mask, start, end)
    drifts = [out[strong].get(f"drift_{n}") for n in ("phi", "shear_rate_ratio")]
    if any("absent" in d for d in drifts):
        out["state"] = NOT_SHOWN
        out["verdict"] = (f"not shown: fewer than {MIN_FRAMES_PER_HALF} frames in a half "
                          f"of the window (output.snapshot_strain)")
    elif min(d["effective_frames"] for d in drifts) < MIN_EFFECTIVE_FRAMES:
        out["state"] = NOT_SHOWN
        out["verdict"] = (f"not shown: {min(d['effective_frames'] for d in drifts):.1f} "
                          f"independent frames of the strong material in a half of the "
                          f"window (at least {MIN_EFFECTIVE_FRAMES:g} needed; local strain "
                          f"{out[strong]['local_strain']['mean']:.2g})")
    else:
        worst = max(abs(d["z"]) if d["z"] is not None else math.inf for d in drifts)
        out["state"] = STEADY if worst < verdicts.RESOLVED_SIGMA else DRIFTING
        out["verdict"] = f"{out['state']}: largest drift of the strong material {worst:.1f}σ"
    out["flagged"] = out["state"] != STEADY
    return out
