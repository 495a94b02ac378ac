"""What both models of the two-material cell share: the grain diameter and
the Monte-Carlo seed, the cell's geometry (interface inside (0, Ly)), layer
widths and interval overlaps on [0, Ly], a measured input as (mean, err),
the Monte-Carlo statistic {mean: nominal, err: half the central 68 % width}
of their predictions, and the scan-then-refine minimisation of their joint
calibrations.  Used by ``nonlocal_model`` and ``fluidity_model``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from ..analysis.measured import AbsentError, absent, finite, record

DIAMETER = 2.0              # monodisperse grains of radius 1: lengths over d use d = 2
DEFAULT_SEED = 20110606     # fixed: the models' Monte Carlo is reproducible bit for bit
ROUNDING_TIE = 1e-12        # costs closer than this (relative) are equal to rounding


def check_geometry(y_int, Ly):
    if not (np.isfinite(Ly) and Ly > 0):
        raise ValueError(f"Ly must be positive, got {Ly!r}")
    if not (0.0 < y_int < Ly):
        raise ValueError(f"interface must lie inside (0, Ly), got y_int={y_int!r}, Ly={Ly!r}")


def overlap(a, b, lo, hi):
    """Length of [a, b] intersected with [lo, hi] (elementwise)."""
    return np.clip(np.minimum(b, hi) - np.maximum(a, lo), 0.0, None)


def lower_length(a, b, y_int, Ly):
    """Length of the layer [a, b] inside the lower material [0, y_int), with the
    periodic images of the lower material below 0 and above Ly."""
    return (overlap(a, b, 0.0, y_int) + overlap(a, b, Ly, Ly + y_int)
            + overlap(a, b, -Ly, -Ly + y_int))


def layer_width(y, Ly):
    y = np.asarray(y, dtype=float)
    if y.size >= 2:
        d = np.diff(np.sort(y))
        d = d[d > 0]
        if d.size:
            return float(np.median(d))
    return float(Ly) / max(y.size, 1)


def mc_stat(nominal, samples, why=None, min_valid=10):
    """{'mean': nominal, 'err': half width of the central 68 % of the valid samples}.

    The percentile width is used instead of the standard deviation because
    ell runs away to infinity as mu_eff approaches the upper end of its window,
    which gives long tails; for Gaussian samples both are the same.  A
    nominal value that is not finite is ``absent(why)``, and raises without
    a reason (a model never returns a silent null); fewer than ``min_valid``
    valid draws give an absent error that says so.
    """
    if not finite(nominal):
        if why is None:
            raise AbsentError(f"a model prediction is {nominal!r} and the model gave no reason")
        return absent(why)
    s = np.asarray(samples, dtype=float).ravel()
    s = s[np.isfinite(s)]
    if s.size < min_valid:
        return record(nominal, err_why=f"{s.size} valid Monte-Carlo draws, fewer than {min_valid}")
    p16, p84 = np.percentile(s, [15.865, 84.135])
    return record(nominal, float(0.5 * (p84 - p16)))


def pair(value) -> tuple[float, float]:
    """(mean, err) of a measured number (an ``uncertainties`` number)."""
    return value.nominal_value, value.std_dev


def measured_pair(value, what) -> tuple[float, float]:
    """(mean, err) of a measured number; ValueError unless both are finite
    and err > 0 (the Monte Carlo draws from it)."""
    mean, err = pair(value)
    if not (math.isfinite(mean) and math.isfinite(err) and err > 0):
        raise ValueError(f"{what} needs a finite mean and a positive error, got {value!r}")
    return mean, err


def minimise_on_grid(cost, grid, xatol):
    """(x, cost(x), at_bound) of the smallest cost: the best point of a scan
    over `grid`, refined by a bounded Brent search between its two neighbours.
    ``at_bound`` flags a minimum the scan cannot tell from an end of the grid
    (the best point, or a cost equal to the best to rounding, at either end):
    the minimum may lie outside the grid.  Where the cost flattens out towards
    an end, which grid point is lowest is decided by rounding alone."""
    values = np.array([cost(x) for x in grid])
    i = int(np.argmin(values))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    best = optimize.minimize_scalar(cost, bounds=(lo, hi), method="bounded",
                                    options={"xatol": xatol})
    tie = values[i] + ROUNDING_TIE * abs(values[i])
    return float(best.x), float(best.fun), bool(min(values[0], values[-1]) <= tie)
