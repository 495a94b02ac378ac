"""The derived findings of the write-up, from the tables and the fits.

Every function returns a plain dict of numbers, measured numbers
(``uncertainties``; records in values.json) and flags.  The field meanings
are documented in ``pipeline/values/values.schema.json``.
"""
from __future__ import annotations

import numpy as np

from ..analysis import layer_errors
from ..analysis.measured import finite, from_record, mean_of, measured
from ..analysis.profile_fits import SystemFit
from ..analysis.verdicts import significance, verdict, verdict_of
from ..analysis.tables import Table, Tables, material

# frictions at which μ_eff − μ_crit of the friction sweep is measured
EXCESS_FRICTIONS = (0.1, 0.2, 0.5)
CRIT_FIELDS = ("phi_crit", "mu_crit", "sxx_syy_crit", "szz_syy_crit",
               "slope_phi", "slope_mu", "slope_sxx_syy", "slope_szz_syy")
CRIT_FIT_INFO = ("friction", "dispersity", "n_fit_points", "fit_I_max", "fit_inertia",
                 "reduced_chi2", "excluded_ordered", "excluded_near_cut", "slope_signs",
                 "wrong_sign_slopes")


def _cell(table: Table, i: int, name: str):
    return measured(table.get(name)[i], table.err(name)[i])


def critical_entry(entry: dict) -> dict:
    """One critical.json entry: its I → 0 values and how they were fitted."""
    out = {k: from_record(entry[k]) for k in CRIT_FIELDS}
    out.update({k: entry[k] for k in CRIT_FIT_INFO})
    return out


def mu_eff_at(entry: dict, inertia: float):
    """μ_eff(I) of a material from its small-I line: μ_crit + slope_mu · I."""
    return from_record(entry["mu_crit"]) + from_record(entry["slope_mu"]) * inertia


def naive_picture(tables: Tables, system: str) -> dict:
    """What a local μ_eff(I) rheology predicts for a two-material cell.

    τ = σ_xy/σ_yy is uniform.  If only the lower (weaker) material flows it
    carries the whole imposed displacement: γ̇_lo = γ̇_glob · Ly / y_int, i.e.
    I_lo = I_glob / interface, and τ = μ_eff,lo(I_lo).  The upper material
    flows only if τ reaches its μ_crit.
    """
    row = tables.system(system)
    interface = float(row["interface"])
    lo = material(tables.critical, row["friction"])
    up = material(tables.critical, row["friction_upper"])
    I_lo = float(row["inertia"]) / interface
    tau = mu_eff_at(lo, I_lo)
    mu_c_up = from_record(up["mu_crit"])
    return {"system": system, "inertia_global": float(row["inertia"]),
            "inertia_lower": I_lo, "tau": tau,
            "mu_crit_lower": from_record(lo["mu_crit"]), "mu_crit_upper": mu_c_up,
            # τ − μ_crit,up > 0 by 2σ: the upper material flows
            "upper_flows": verdict_of((tau - mu_c_up).nominal_value, (tau - mu_c_up).std_dev,
                                      "upper flows", "upper does not flow"),
            "strain_ratio_lower": 1.0 / interface}


def system_entry(tables: Tables, fit: SystemFit, name: str) -> dict:
    """Geometry, μ_eff and the cos/cosh fit of one two-material system."""
    row = tables.system(name)
    mu_eff = measured(row["mu_eff"], row["mu_eff_err"])
    out = {
        "friction_lower": float(row["friction"]),
        "friction_upper": float(row["friction_upper"]),
        "interface": float(row["interface"]),
        "inertia": float(row["inertia"]),
        "Lx": float(row["Lx"]), "Ly": float(row["Ly"]), "Lz": float(row["Lz"]),
        "mu_eff": mu_eff,
        "phi": measured(row["phi"], row["phi_err"]),
        "skip_layers": fit.skip_layers,
        "layers_used": [bool(u) for u in fit.used],
        "neighbour_correlation": [float(r) for r in fit.rho],
    }
    for side, reg in (("lo", fit.lo), ("up", fit.up)):
        A = measured(reg.A, reg.A_err)
        out[f"A_{side}"] = A
        out[f"k_{side}"] = measured(reg.k, reg.k_err)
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
    out["A_lo_over_A_up"] = out["A_lo"] / out["A_up"]
    # both materials shear: the smaller amplitude (the middle of the strong
    # material for a cosh) above zero
    weaker = min((out["A_lo"], out["A_up"]), key=lambda a: a.nominal_value)
    out["both_materials_shear"] = verdict_of(weaker.nominal_value, weaker.std_dev)
    for side, mu in (("lower", row["friction"]), ("upper", row["friction_upper"])):
        mc = from_record(material(tables.critical, mu)["mu_crit"])
        out[f"mu_crit_{side}"] = mc
        out[f"mu_eff_minus_mu_crit_{side}"] = mu_eff - mc
    return out


def phi_profile(tables: Tables, fit: SystemFit, name: str, error_models: dict) -> dict:
    """Mean Φ(y) of the fitted layers of each material against its Φ_crit;
    error: from the layer error model of that material (``error_models``:
    material -> LayerErrorModel of its Φ; block errors widened to the scatter,
    neighbouring layers correlated; pipeline/analysis/layer_errors.py)."""
    prof = tables.profiles[name]
    row = tables.system(name)
    phi, phi_err = prof.get("phi"), prof.err("phi")
    out = {}
    for side, region, mu in (("lower", fit.lower, row["friction"]),
                             ("upper", ~fit.lower, row["friction_upper"])):
        layers = region & fit.used
        mean = measured(np.mean(phi[layers]),
                        layer_errors.mean_error(phi_err[layers], error_models[side]["phi"]))
        pc = from_record(material(tables.critical, mu)["phi_crit"])
        out[side] = {"friction": float(mu), "phi": mean, "phi_crit": pc,
                     "phi_minus_phi_crit": mean - pc}
    diff = out["lower"]["phi"] - out["upper"]["phi"]
    out["lower_minus_upper"] = diff
    # reversed: the weaker (lower) material the looser one, Φ_lo < Φ_up by 2σ
    out["order_reversed"] = verdict_of(-diff.nominal_value, diff.std_dev)
    return out


def _excess_reference(crit: dict, friction: float, dispersity: str):
    """The I → 0 entry to compare a friction-sweep run with: the material of
    the same friction and dispersity, else the inertia sweep if it matches,
    else the material of the other dispersity."""
    entry = material(crit, friction)
    sweep = crit["inertia_sweep"]
    if entry is not None and entry["dispersity"] == dispersity:
        return entry, f"materials[{friction:g}]"
    if sweep["dispersity"] == dispersity and abs(sweep["friction"] - friction) < 1e-9:
        return sweep, "inertia_sweep"
    if entry is not None:
        return entry, f"materials[{friction:g}] ({entry['dispersity']})"
    return None, None


def friction_sweep(tables: Tables) -> dict:
    """Normal-stress weakening at the ends of the friction sweep, μ_eff − μ_crit
    at the materials' frictions, poly vs mono, and the span of Φ."""
    fr = tables.friction
    disp = np.array([str(d).strip() for d in fr["dispersity"]])
    mu = fr.get("friction")
    crit = tables.critical
    slope_mu = from_record(crit["inertia_sweep"]["slope_mu"])
    normal, excess = {}, {}
    for d in ("poly", "mono"):
        idx = np.nonzero(disp == d)[0]
        if idx.size == 0:
            continue
        rec = {}
        for label, i in (("largest_friction", idx[np.argmax(mu[idx])]),
                         ("smallest_friction", idx[np.argmin(mu[idx])])):
            szz = _cell(fr, i, "szz_syy")
            rec[label] = {"friction": float(mu[i]), "szz_weakening": 1.0 - szz,
                          "sxx_syy": _cell(fr, i, "sxx_syy"), "szz_syy": szz}
        normal[d] = rec
        by_friction = {}
        for m in EXCESS_FRICTIONS:
            hit = idx[np.abs(mu[idx] - m) < 1e-9]
            ref, ref_name = _excess_reference(crit, m, d)
            if hit.size == 0 or ref is None:
                continue
            i = hit[0]
            mu_eff = _cell(fr, i, "mu_eff")
            mc = from_record(ref["mu_crit"])
            by_friction[f"{m:g}"] = {"friction": m, "inertia": float(fr.get("inertia")[i]),
                                     "reference": ref_name, "mu_eff": mu_eff,
                                     "mu_crit": mc, "excess": mu_eff - mc}
        if by_friction:
            I_d = float(np.median(fr.get("inertia")[idx]))
            excess[d] = {"by_friction": by_friction,
                         "mean": mean_of([e["excess"] for e in by_friction.values()]),
                         # the paper's estimate: slope of μ_eff(I) times I
                         "slope_times_inertia": slope_mu * I_d,
                         "inertia": I_d}
    poly_mono = {}
    ip, im = np.nonzero(disp == "poly")[0], np.nonzero(disp == "mono")[0]
    for name in ("phi", "mu_eff", "sxx_syy", "szz_syy"):
        diffs = [_cell(fr, i, name) - _cell(fr, j[0], name) for i in ip
                 for j in [im[np.abs(mu[im] - mu[i]) < 1e-9]] if j.size]
        if diffs:
            mean = mean_of(diffs)
            poly_mono[name] = {"max_abs_difference": float(np.max([abs(d.nominal_value)
                                                                  for d in diffs])),
                               "mean_difference": mean.nominal_value,
                               "mean_difference_measured": mean,
                               # the mean over the shared frictions away from 0 by 2σ
                               "differ": verdict_of(abs(mean.nominal_value), mean.std_dev, "differ"),
                               "n_common": len(diffs)}
    phi = fr.get("phi")
    span = {"phi_min": float(np.min(phi)), "phi_max": float(np.max(phi)),
            "friction_min": float(np.min(mu)), "friction_max": float(np.max(mu))}
    return {"normal": normal, "excess": excess, "poly_vs_mono": poly_mono, "phi_span": span}


def systems_mu_eff(systems: dict) -> dict:
    mus = [s["mu_eff"].nominal_value for s in systems.values() if finite(s["mu_eff"].nominal_value)]
    return {"mean": float(np.mean(mus)), "spread": float(np.ptp(mus)), "n": len(mus)}
