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

Both take the systems' records (analysis/records.py) and their fits.
"""
from __future__ import annotations

from ..analysis import layer_errors, steadiness
from ..analysis.profile_fits import SystemFit, linearised_design
from ..analysis.records import System

SIDES = {"lower": "lo", "upper": "up"}


def material_layers(fit: SystemFit) -> dict:
    """{material: bool per layer}: the layers the fit uses on each side."""
    return {"lower": fit.lower & fit.used, "upper": ~fit.lower & fit.used}


def system_steadiness(system: System, fit: SystemFit) -> dict:
    return steadiness.system_steadiness(
        system.history, system.profile.shear_rate_ratio, material_layers(fit),
        system.strong_material, system.transient, system.strain)


def _regions(systems: dict, fits: dict, quantity: str):
    """[(system, material, (values, errors, design))] of one profile column."""
    out = []
    for s, system in systems.items():
        prof = system.profile
        values, errors = getattr(prof, quantity), getattr(prof, f"{quantity}_err")
        for material, mask in material_layers(fits[s]).items():
            if quantity == "phi":
                design = layer_errors.polynomial_design(prof.y[mask])
            else:
                design = linearised_design(getattr(fits[s], SIDES[material]), prof.y[mask])
            out.append((s, material, (values[mask], errors[mask], design)))
    return out


def layer_error_models(systems: dict, fits: dict) -> dict:
    """{system: {material: {quantity: LayerErrorModel}}} for Φ and γ̇/γ̇_glob."""
    out = {s: {m: {} for m in SIDES} for s in systems}
    for quantity in ("phi", "shear_rate_ratio"):
        regions = _regions(systems, fits, quantity)
        for (s, m, _), model in zip(regions, layer_errors.assess([r for _, _, r in regions])):
            out[s][m][quantity] = model
    return out


def layer_error_records(models: dict) -> dict:
    return {s: {m: {q: model.record() for q, model in by_q.items()}
                for m, by_q in by_m.items()} for s, by_m in models.items()}


def widened_errors(system: System, fit: SystemFit, models: dict, quantity: str):
    """The layer errors of one profile column after the error model: each
    material's layers widened by its factor, the layers no fit uses as
    measured. ``models``: {material: {quantity: LayerErrorModel}} of the system."""
    err = getattr(system.profile, f"{quantity}_err").astype(float).copy()
    for material, mask in material_layers(fit).items():
        err[mask] *= models[material][quantity].scale
    return err


def unsteady_systems(systems: dict) -> list:
    """The systems whose steadiness is flagged (drifting or not shown)."""
    return [s for s, entry in systems.items() if entry["steadiness"]["flagged"]]
