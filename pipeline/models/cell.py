"""What both models of the two-material cell share: the cell's geometry
(interface inside (0, Ly)), layer widths and interval overlaps on [0, Ly],
reading numbers and materials out of critical.json-like dicts, and the
Monte-Carlo statistic {mean: nominal, err: half the central 68 % width} of
their predictions.  Used by ``nonlocal_model`` and ``fluidity_model``.
"""
from __future__ import annotations

import math

import numpy as np


def check_geometry(y_int, Ly):
    if not (np.isfinite(Ly) and Ly > 0):
        raise ValueError(f"Ly must be positive, got {Ly!r}")
    if not (0.0 < y_int < Ly):
        raise ValueError(f"interface must lie inside (0, Ly), got y_int={y_int!r}, Ly={Ly!r}")


def overlap(a, b, lo, hi):
    """Length of [a, b] intersected with [lo, hi] (elementwise)."""
    return np.clip(np.minimum(b, hi) - np.maximum(a, lo), 0.0, None)


def layer_width(y, Ly):
    y = np.asarray(y, dtype=float)
    if y.size >= 2:
        d = np.diff(np.sort(y))
        d = d[d > 0]
        if d.size:
            return float(np.median(d))
    return float(Ly) / max(y.size, 1)


def as_number(x):
    """float(x) or NaN for anything that is not a finite-able number."""
    try:
        if isinstance(x, bool):
            return float("nan")
        v = float(x)
    except (TypeError, ValueError):
        return float("nan")
    return v


def mc_stat(nominal, samples, min_valid=10):
    """{'mean': nominal, 'err': half width of the central 68 % of the valid samples}.

    The percentile width is used instead of the standard deviation because
    ell runs away to infinity as mu_eff approaches the upper end of its window,
    which gives long tails; for Gaussian samples both are the same.
    """
    nominal = as_number(nominal)
    s = np.asarray(samples, dtype=float).ravel()
    s = s[np.isfinite(s)]
    err = float("nan")
    if s.size >= min_valid:
        p16, p84 = np.percentile(s, [15.865, 84.135])
        err = float(0.5 * (p84 - p16))
    return {"mean": nominal if math.isfinite(nominal) else None,
            "err": err if math.isfinite(err) else None}


def find_material(materials, friction):
    """The critical.json entry whose friction equals `friction` (numerically)."""
    f = as_number(friction)
    if not math.isfinite(f) or not isinstance(materials, dict):
        return None
    for key, entry in materials.items():
        cand = as_number(entry.get("friction")) if isinstance(entry, dict) else float("nan")
        if not math.isfinite(cand):
            cand = as_number(key)
        if math.isfinite(cand) and abs(cand - f) <= 1e-9 * max(1.0, abs(f)):
            return entry if isinstance(entry, dict) else None
    return None
