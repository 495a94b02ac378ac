"""Measured values with a standard error: the one `mean ± err` module.

While numbers are combined (differences, ratios, means) they are
``uncertainties`` numbers, which propagate first-order errors, correlations
included (``a - a`` has no error).  In JSON a value with an error is the
record ``{"mean": m, "err": e}``; an unknown mean or error is null (NaN in
Python).  ``jsonable`` turns any result tree into plain JSON.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from uncertainties import UFloat, ufloat

NAN = math.nan


def finite(x) -> bool:
    """True for a real, finite number (bools are not numbers here)."""
    if isinstance(x, (bool, np.bool_)) or x is None:
        return False
    try:
        return math.isfinite(float(x))
    except (TypeError, ValueError):
        return False


def measured(mean, err=NAN) -> UFloat:
    """A number with a standard error; NaN for whatever is unknown."""
    return ufloat(float(mean) if finite(mean) else NAN, float(err) if finite(err) else NAN)


def from_record(rec) -> UFloat:
    """{"mean", "err"} (or a bare number, error unknown) as a measured number."""
    if isinstance(rec, dict):
        return measured(rec.get("mean"), rec.get("err"))
    return measured(rec)


def record(value, err=None) -> dict:
    """JSON record of a measured number, or of (mean, err)."""
    if isinstance(value, UFloat):
        mean, err = value.nominal_value, value.std_dev
    else:
        mean = value
    return {"mean": float(mean) if finite(mean) else None,
            "err": float(err) if finite(err) else None}


def mean_of(values) -> UFloat:
    """Plain mean of measured numbers (errors propagated)."""
    values = list(values)
    if not values:
        return measured(NAN)
    return sum(values[1:], values[0]) / len(values)


def jsonable(obj):
    """Plain-JSON copy: numpy and measured numbers to Python, NaN/inf to null."""
    if isinstance(obj, UFloat):
        return record(obj)
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def combined_err(*errs) -> float:
    """sqrt of the sum of the squared errors, an unknown one counting as zero."""
    return math.sqrt(sum(e ** 2 for e in errs if finite(e)))


def pull(value, reference, *errs):
    """(value − reference)/combined_err(errs): how many σ apart two numbers are
    (a prediction and a measurement, ours and the paper's); None when either
    number is unknown or no error is known."""
    if not (finite(value) and finite(reference)):
        return None
    sigma = combined_err(*errs)
    return (value - reference) / sigma if sigma > 0 else None


def chi2(predicted, measured, err) -> tuple[float, int]:
    """(Σ ((predicted − measured)/err)², number of terms) over the entries where
    all three are finite and err > 0; (NaN, 0) when the lengths differ."""
    p = np.asarray([v if finite(v) else np.nan for v in predicted], dtype=float)
    m = np.asarray([v if finite(v) else np.nan for v in measured], dtype=float)
    e = np.asarray([v if finite(v) else np.nan for v in err], dtype=float)
    if not (p.size == m.size == e.size):
        return NAN, 0
    ok = np.isfinite(p) & np.isfinite(m) & np.isfinite(e) & (e > 0)
    return float(np.sum(((p[ok] - m[ok]) / e[ok]) ** 2)), int(ok.sum())


def mean_and_err(rec) -> tuple[float, float]:
    """(mean, err) of a record as floats, NaN for whatever is unknown."""
    value = from_record(rec)
    return value.nominal_value, value.std_dev
