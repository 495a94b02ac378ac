"""The derived findings of the write-up, from the records (analysis/records.py) and the fits.

Every function returns a plain dict of numbers, measured numbers
(``uncertainties``; records in values.json) and flags.  The field meanings
are documented in ``pipeline/values/values.schema.json``.
"""
from __future__ import annotations

import numpy as np

from ..analysis import layer_errors
from ..analysis.measured import finite, mean_of, measured
from ..analysis.profile_fits import SystemFit
from ..analysis.verdicts import significance, verdict, verdict_of
from ..analysis.records import Records, SWEEP_OBSERVABLES, System

# frictions at which μ_eff − μ_crit of the friction sweep is measured
EXCESS_FRICTIONS = (0.1, 0.2, 0.5)


def naive_picture(system: System) -> dict:
    """What a local μ_eff(I) rheology predicts for a two-material cell.

    τ = σ_xy/σ_yy is uniform.  If only the lower (weaker) material flows it
    carries the whole imposed displacement: γ̇_lo = γ̇_glob · Ly / y_int, i.e.
    I_lo = I_glob / interface, and τ = μ_eff,lo(I_lo).  The upper material
    flows only if τ reaches its μ_crit.
    """
    I_lo = system.inertia / system.interface
    tau = system.lower.mu_eff_at(I_lo)
    mu_c_up = system.upper.mu_crit
    return {"system": system.name, "inertia_global": system.inertia,
            "inertia_lower": I_lo, "tau": tau,
            "mu_crit_lower": system.lower.mu_crit, "mu_crit_upper": mu_c_up,
            # τ − μ_crit,up > 0 by 2σ: the upper material flows
            "upper_flows": verdict_of((tau - mu_c_up).nominal_value, (tau - mu_c_up).std_dev,
                                      "upper flows", "upper does not flow"),
            "strain_ratio_lower": 1.0 / system.interface}


def system_entry(system: System, fit: SystemFit) -> dict:
    """Geometry, μ_eff and the cos/cosh fit of one two-material system."""
    mu_eff = system.mu_eff
    out = {
        "friction_lower": system.friction_lower,
        "friction_upper": system.friction_upper,
        "interface": system.interface,
        "inertia": system.inertia,
        "Lx": system.Lx, "Ly": system.Ly, "Lz": system.Lz,
        "mu_eff": mu_eff,
        "phi": system.phi,
        "skip_layers": fit.skip_layers,
        "layers_used": [bool(u) for u in fit.used],
        "neighbour_correlation": [float(r) for r in fit.rho],
    }
    fitted = fit.measured()
    for side, reg in (("lo", fit.lo), ("up", fit.up)):
        out[f"A_{side}"] = fitted[f"A_{side}"]
        out[f"k_{side}"] = fitted[f"k_{side}"]
        out[f"C_{side}"] = measured(reg.kappa, reg.kappa_err)
        out[f"shape_{side}"] = reg.shape
        out[f"curvature_significance_{side}"] = reg.significance
        # cos (κ < 0) or cosh (κ > 0), resolved only at 2σ from flat
        out[f"shape_verdict_{side}"] = verdict(significance(-reg.kappa, reg.kappa_err),
                                               "cos", "cosh")
        out[f"y_c_{side}"] = reg.y_c
        out[f"half_width_{side}"] = reg.half_width
        out[f"r2_{side}"] = reg.r2
        out[f"chi2red_{side}"] = reg.chi2red
        out[f"n_fit_{side}"] = reg.n_points
        out[f"at_bound_{side}"] = reg.at_bound
    out["A_lo_over_A_up"] = fitted["A_lo_over_A_up"]
    # both materials shear: the smaller amplitude (the middle of the strong
    # material for a cosh) above zero
    weaker = min((out["A_lo"], out["A_up"]), key=lambda a: a.nominal_value)
    out["both_materials_shear"] = verdict_of(weaker.nominal_value, weaker.std_dev)
    for side, mat in (("lower", system.lower), ("upper", system.upper)):
        mc = mat.mu_crit
        out[f"mu_crit_{side}"] = mc
        out[f"mu_eff_minus_mu_crit_{side}"] = mu_eff - mc
    return out


def phi_profile(system: System, fit: SystemFit, error_models: dict) -> dict:
    """Mean Φ(y) of the fitted layers of each material against its Φ_crit;
    error: from the layer error model of that material (``error_models``:
    material -> LayerErrorModel of its Φ; block errors widened to the scatter,
    neighbouring layers correlated; pipeline/analysis/layer_errors.py)."""
    phi, phi_err = system.profile.phi, system.profile.phi_err
    out = {}
    for side, region, mat, mu in (("lower", fit.lower, system.lower, system.friction_lower),
                                  ("upper", ~fit.lower, system.upper, system.friction_upper)):
        layers = region & fit.used
        mean = measured(np.mean(phi[layers]),
                        layer_errors.mean_error(phi_err[layers], error_models[side]["phi"]))
        pc = mat.phi_crit
        out[side] = {"friction": mu, "phi": mean, "phi_crit": pc,
                     "phi_minus_phi_crit": mean - pc}
    diff = out["lower"]["phi"] - out["upper"]["phi"]
    out["lower_minus_upper"] = diff
    # reversed: the weaker (lower) material the looser one, Φ_lo < Φ_up by 2σ
    out["order_reversed"] = verdict_of(-diff.nominal_value, diff.std_dev)
    return out


def _excess_reference(records: Records, friction: float, dispersity: str):
    """The I → 0 entry to compare a friction-sweep run with: the material of
    the same friction and dispersity, else the inertia sweep if it matches,
    else the material of the other dispersity."""
    entry = records.material(friction)
    sweep = records.inertia_sweep
    if entry is not None and entry.dispersity == dispersity:
        return entry, f"materials[{friction:g}]"
    if sweep.dispersity == dispersity and abs(sweep.friction - friction) < 1e-9:
        return sweep, "inertia_sweep"
    if entry is not None:
        return entry, f"materials[{friction:g}] ({entry.dispersity})"
    return None, None


def friction_sweep(records: Records) -> dict:
    """Normal-stress weakening at the ends of the friction sweep, μ_eff − μ_crit
    at the materials' frictions, poly vs mono, and the span of Φ."""
    runs = records.friction_runs
    slope_mu = records.inertia_sweep.slope_mu
    normal, excess = {}, {}
    for d in ("poly", "mono"):
        of_d = [r for r in runs if r.dispersity == d]
        if not of_d:
            continue
        rec = {}
        mus = [r.friction for r in of_d]
        for label, r in (("largest_friction", of_d[int(np.argmax(mus))]),
                         ("smallest_friction", of_d[int(np.argmin(mus))])):
            rec[label] = {"friction": r.friction, "szz_weakening": 1.0 - r.szz_syy,
                          "sxx_syy": r.sxx_syy, "szz_syy": r.szz_syy}
        normal[d] = rec
        by_friction = {}
        for m in EXCESS_FRICTIONS:
            hit = [r for r in of_d if abs(r.friction - m) < 1e-9]
            ref, ref_name = _excess_reference(records, m, d)
            if not hit or ref is None:
                continue
            r = hit[0]
            mc = ref.mu_crit
            by_friction[f"{m:g}"] = {"friction": m, "inertia": r.inertia,
                                     "reference": ref_name, "mu_eff": r.mu_eff,
                                     "mu_crit": mc, "excess": r.mu_eff - mc}
        if by_friction:
            I_d = float(np.median([r.inertia for r in of_d]))
            excess[d] = {"by_friction": by_friction,
                         "mean": mean_of([e["excess"] for e in by_friction.values()]),
                         # the paper's estimate: slope of μ_eff(I) times I
                         "slope_times_inertia": slope_mu * I_d,
                         "inertia": I_d}
    poly_mono = {}
    poly = [r for r in runs if r.dispersity == "poly"]
    mono = [r for r in runs if r.dispersity == "mono"]
    for name in SWEEP_OBSERVABLES:
        diffs = [getattr(p, name) - getattr(same[0], name) for p in poly
                 for same in [[q for q in mono if abs(q.friction - p.friction) < 1e-9]] if same]
        if diffs:
            mean = mean_of(diffs)
            poly_mono[name] = {"max_abs_difference": float(np.max([abs(d.nominal_value)
                                                                  for d in diffs])),
                               "mean_difference": mean.nominal_value,
                               "mean_difference_measured": mean,
                               # the mean over the shared frictions away from 0 by 2σ
                               "differ": verdict_of(abs(mean.nominal_value), mean.std_dev, "differ"),
                               "n_common": len(diffs)}
    phi = [r.phi.nominal_value for r in runs]
    mus = [r.friction for r in runs]
    span = {"phi_min": float(np.min(phi)), "phi_max": float(np.max(phi)),
            "friction_min": float(np.min(mus)), "friction_max": float(np.max(mus))}
    return {"normal": normal, "excess": excess, "poly_vs_mono": poly_mono, "phi_span": span}


def systems_mu_eff(systems: dict) -> dict:
    mus = [s["mu_eff"].nominal_value for s in systems.values() if finite(s["mu_eff"].nominal_value)]
    return {"mean": float(np.mean(mus)), "spread": float(np.ptp(mus)), "n": len(mus)}
