"""Can a system's profiles be trusted?  Steadiness and layer errors.

For each two-material system (the materials are the layers its cos/cosh fit
uses on either side of the interface):

* ``steadiness``: local strain of each material and the drift of its mean Φ
  and γ̇ between the halves of the averaging window, and the named criterion
  on the strong material (pipeline/analysis/steadiness.py);
* ``layer_errors``: χ²/ν of the layers about a smooth fit with the block
  errors, the neighbour correlation, the widening factor and χ²/ν after it,
  for Φ(y) (about a quadratic) and γ̇(y) (about the cos/cosh fit), one
  neighbour correlation per quantity over every system
  (pipeline/analysis/layer_errors.py).
"""
from __future__ import annotations

import numpy as np

from ..analysis import layer_errors, steadiness
from ..analysis.profile_fits import SystemFit, linearised_design
from ..analysis.tables import SYSTEMS, Tables

SIDES = {"lower": "lo", "upper": "up"}


def material_layers(fit: SystemFit) -> dict:
    """{material: bool per layer}: the layers the fit uses on each side."""
    return {"lower": fit.lower & fit.used, "upper": ~fit.lower & fit.used}


def strong_material(row) -> str:
    """The material of the higher contact friction: it shears least."""
    return "upper" if row["friction_upper"] > row["friction"] else "lower"


def system_steadiness(tables: Tables, fit: SystemFit, name: str) -> dict:
    row = tables.system(name)
    histories = tables.layer_histories or {}
    return steadiness.system_steadiness(
        histories.get(name), tables.profiles[name].get("shear_rate_ratio"),
        material_layers(fit), strong_material(row), float(row["transient"]), float(row["strain"]))


def _regions(tables: Tables, fits: dict, quantity: str):
    """[(system, material, (values, errors, design))] of one profile column."""
    out = []
    for s in SYSTEMS:
        prof = tables.profiles[s]
        y = prof.get("y")
        for material, mask in material_layers(fits[s]).items():
            if quantity == "phi":
                design = layer_errors.polynomial_design(y[mask])
            else:
                design = linearised_design(getattr(fits[s], SIDES[material]), y[mask])
            out.append((s, material, (prof.get(quantity)[mask], prof.err(quantity)[mask], design)))
    return out


def layer_error_models(tables: Tables, fits: dict) -> dict:
    """{system: {material: {quantity: LayerErrorModel}}} for Φ and γ̇/γ̇_glob."""
    out = {s: {m: {} for m in SIDES} for s in SYSTEMS}
    for quantity in ("phi", "shear_rate_ratio"):
        regions = _regions(tables, fits, quantity)
        for (s, m, _), model in zip(regions, layer_errors.assess([r for _, _, r in regions])):
            out[s][m][quantity] = model
    return out


def layer_error_records(models: dict) -> dict:
    return {s: {m: {q: model.record() for q, model in by_q.items()}
                for m, by_q in by_m.items()} for s, by_m in models.items()}


def unsteady_systems(systems: dict) -> list:
    """The systems whose steadiness is flagged (drifting or not shown)."""
    return [s for s in SYSTEMS if systems[s]["steadiness"]["flagged"]]


def widened_errors(tables: Tables, fits: dict, models: dict, name: str, quantity: str):
    """The layer errors of one profile column after the error model (each
    material's layers widened by its factor; the others as measured)."""
    err = np.array(tables.profiles[name].err(quantity), float)
    for material, mask in material_layers(fits[name]).items():
        err[mask] *= models[name][material][quantity].scale
    return err
