"""Yes/no answers that carry their significance.

Every verdict of values.json and of the write-up (order reversed, cos or
cosh, both materials shear, poly vs mono, a slope's sign, a system steady)
is a signed significance z = value/σ in the direction of "yes": the answer
is "yes" at z ≥ RESOLVED_SIGMA, "no" at z ≤ −RESOLVED_SIGMA and "not
resolved" in between, and the text always shows |z|, e.g. "yes (3.1σ)" or
"not resolved (0.9σ)".  The record is what values.json stores.
"""
from __future__ import annotations

import math

RESOLVED_SIGMA = 2.0
NOT_RESOLVED = "not resolved"


def significance(value, err):
    """value/err, or None when either is unknown or err is not positive."""
    try:
        value, err = float(value), float(err)
    except (TypeError, ValueError):
        return None
    if not (math.isfinite(value) and math.isfinite(err)) or err <= 0:
        return None
    return value / err


def verdict(z, yes="yes", no="no"):
    """{"answer", "sigma", "text"} of a signed significance z (None: unknown)."""
    if z is None or not math.isfinite(z):
        return {"answer": NOT_RESOLVED, "sigma": None, "text": f"{NOT_RESOLVED} (no error)"}
    if z >= RESOLVED_SIGMA:
        answer = yes
    elif z <= -RESOLVED_SIGMA:
        answer = no
    else:
        answer = NOT_RESOLVED
    return {"answer": answer, "sigma": abs(z), "text": f"{answer} ({abs(z):.1f}σ)"}


def verdict_of(value, err, yes="yes", no="no"):
    """verdict of value/err: "yes" when value > 0 by RESOLVED_SIGMA."""
    return verdict(significance(value, err), yes, no)
