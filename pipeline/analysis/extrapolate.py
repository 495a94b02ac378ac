"""The I -> 0 limit: weighted straight-line fits over the smallest-I points.

The paper finds Φ − Φ_crit and μ_eff − μ_crit proportional to I at small I,
so the critical values are the intercepts of y = y0 + s·I fitted to the
low-I end of a series.
"""
import dataclasses
import math

import numpy as np

DEFAULT_MAX_POINTS = 4
MIN_POINTS = 2


class FitError(ValueError):
    pass


@dataclasses.dataclass
class LinearFit:
    intercept: float
    intercept_err: float
    slope: float
    slope_err: float
    n_points: int
    x_max: float
    reduced_chi2: float   # nan when there are no degrees of freedom

    def intercept_dict(self):
        return {"mean": self.intercept, "err": self.intercept_err}

    def slope_dict(self):
        return {"mean": self.slope, "err": self.slope_err}


def fit_line(x, y, y_err):
    """Weighted least squares y = y0 + s·x, weights 1/err².

    Error policy (the one for every weighted straight-line fit here): the
    covariance of the weighted fit is scaled by max(1, χ²_red) when there
    are degrees of freedom.  A scatter larger than the stated errors widens
    the errors; a smaller one (likely with 2 degrees of freedom) never
    shrinks them below the statistical ones.  Every point needs a finite,
    positive error: anything else is a FitError, not equal weights.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < MIN_POINTS:
        raise FitError(f"a line needs at least {MIN_POINTS} points, got {x.size}")
    if np.unique(x).size < 2:
        raise FitError("a line needs at least two distinct x values")
    if y_err is None or any(e is None for e in y_err):
        raise FitError("every point of a weighted line needs an error")
    sigma = np.asarray(y_err, dtype=float)
    if sigma.shape != y.shape or not np.all(np.isfinite(sigma) & (sigma > 0)):
        raise FitError(f"errors must be finite and positive, got {sigma.tolist()}")
    weights = 1.0 / sigma**2
    design = np.column_stack([np.ones_like(x), x])
    normal = design.T @ (weights[:, None] * design)
    covariance = np.linalg.inv(normal)
    intercept, slope = covariance @ (design.T @ (weights * y))
    residuals = y - (intercept + slope * x)
    dof = x.size - 2
    chi2 = float(np.sum(weights * residuals**2))
    reduced = chi2 / dof if dof > 0 else math.nan
    if dof > 0:
        covariance = covariance * max(1.0, reduced)
    return LinearFit(float(intercept), float(math.sqrt(covariance[0, 0])),
                     float(slope), float(math.sqrt(covariance[1, 1])),
                     int(x.size), float(np.max(x)), reduced)


def select_small_x(x, x_max=None, max_points=None):
    """Indices of the points to fit: x <= x_max if given, else the smallest ones.

    The default takes the `max_points` (4) smallest x, or all points if there
    are fewer; at least MIN_POINTS are required either way.
    """
    x = np.asarray(x, dtype=float)
    order = np.argsort(x, kind="stable")
    if x_max is not None:
        chosen = [i for i in order if x[i] <= x_max]
    else:
        chosen = list(order[:max_points or DEFAULT_MAX_POINTS])
    if len(chosen) < MIN_POINTS:
        limit = f"I <= {x_max:g}" if x_max is not None else "the series"
        raise FitError(f"only {len(chosen)} point(s) in {limit}; need {MIN_POINTS}")
    return chosen


def extrapolate_to_zero(x, y, y_err, x_max=None, max_points=None):
    """Fit the small-x end of (x, y) and return the LinearFit (intercept = y(0))."""
    chosen = select_small_x(x, x_max, max_points)
    x = np.asarray(x, dtype=float)[chosen]
    y = np.asarray(y, dtype=float)[chosen]
    err = np.asarray(y_err, dtype=float)[chosen]
    return fit_line(x, y, err)
