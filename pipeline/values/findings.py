"""The derived findings of the write-up, from the tables and the fits.

Every function returns a plain dict of numbers, measured numbers
(``uncertainties``; records in values.json) and flags.  The field meanings
are documented in ``pipeline/values/values.schema.json``.
"""
from __future__ import annotations

import numpy as np

from ..analysis.measured import finite, from_record, mean_of, measured
from ..analysis.profile_fits import SystemFit
from ..analysis.tables import Table, Tables, material

# frictions at which μ_eff − μ_crit of the friction sweep is measured
EXCESS_FRICTIONS = (0.1, 0.2, 0.5)
CRIT_FIELDS = ("phi_crit", "mu_crit", "sxx_syy_crit", "szz_syy_crit",
               "slope_phi", "slope_mu", "slope_sxx_syy", "slope_szz_syy")
CRIT_FIT_INFO = ("friction", "dispersity", "n_fit_points", "fit_I_max", "fit_inertia",
                 "reduced_chi2", "excluded_ordered")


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
            "upper_flows": bool(tau.nominal_value >= mu_c_up.nominal_value),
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
        out[f"y_c_{side}"] = reg.y_c
        out[f"half_width_{side}"] = reg.half_width
        out[f"r2_{side}"] = reg.r2
        out[f"chi2red_{side}"] = reg.chi2red
        out[f"n_fit_{side}"] = reg.n_points
        out[f"at_bound_{side}"] = reg.at_bound
    out["A_lo_over_A_up"] = out["A_lo"] / out["A_up"]
    for side, mu in (("lower", row["friction"]), ("upper", row["friction_upper"])):
        mc = from_record(material(tables.critical, mu)["mu_crit"])
        out[f"mu_crit_{side}"] = mc
        out[f"mu_eff_minus_mu_crit_{side}"] = mu_eff - mc
    return out


def phi_profile(tables: Tables, fit: SystemFit, name: str) -> dict:
    """Mean Φ(y) of the fitted layers of each material against its Φ_crit;
    error: the standard error of that mean from the scatter of the layers."""
    prof = tables.profiles[name]
    row = tables.system(name)
    phi = prof.get("phi")
    out = {}
    for side, region, mu in (("lower", fit.lower, row["friction"]),
                             ("upper", ~fit.lower, row["friction_upper"])):
        layers = phi[region & fit.used]
        mean = measured(np.mean(layers), np.std(layers, ddof=1) / np.sqrt(layers.size))
        pc = from_record(material(tables.critical, mu)["phi_crit"])
        out[side] = {"friction": float(mu), "phi": mean, "phi_crit": pc,
                     "phi_minus_phi_crit": mean - pc}
    out["lower_minus_upper"] = out["lower"]["phi"] - out["upper"]["phi"]
    out["order_reversed"] = bool(out["lower_minus_upper"].nominal_value < 0)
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
        col = fr.get(name)
        diffs = [col[i] - col[j[0]] for i in ip
                 for j in [im[np.abs(mu[im] - mu[i]) < 1e-9]] if j.size]
        if diffs:
            poly_mono[name] = {"max_abs_difference": float(np.max(np.abs(diffs))),
                               "mean_difference": float(np.mean(diffs)),
                               "n_common": len(diffs)}
    phi = fr.get("phi")
    span = {"phi_min": float(np.min(phi)), "phi_max": float(np.max(phi)),
            "friction_min": float(np.min(mu)), "friction_max": float(np.max(mu))}
    return {"normal": normal, "excess": excess, "poly_vs_mono": poly_mono, "phi_span": span}


def systems_mu_eff(systems: dict) -> dict:
    mus = [s["mu_eff"].nominal_value for s in systems.values() if finite(s["mu_eff"].nominal_value)]
    return {"mean": float(np.mean(mus)), "spread": float(np.ptp(mus)), "n": len(mus)}
