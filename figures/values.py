"""Every number the write-up quotes, computed from the tables and the fits
and written to ``values.json`` (nothing typed by hand).

All records with an uncertainty are ``{"mean": m, "err": e}``; values that
cannot be computed from the available tables are ``null``.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .common import SYSTEMS, Table, Tables, finite, material, mean_err, record

CRIT_FIELDS = ("phi_crit", "mu_crit", "sxx_syy_crit", "szz_syy_crit",
               "slope_phi", "slope_mu")
EXCESS_FRICTIONS = (0.1, 0.2, 0.5)


# --------------------------------------------------------------------------
def _crit_entry(entry: dict) -> dict:
    out = {k: record(*mean_err(entry.get(k))) for k in CRIT_FIELDS}
    for k in ("friction", "dispersity", "n_fit_points", "fit_I_max"):
        if k in entry:
            out[k] = entry[k]
    return out


def _diff(a, b):
    """(a - b) with errors added in quadrature; a, b are (mean, err)."""
    m = a[0] - b[0]
    e = math.hypot(a[1], b[1]) if finite(a[1]) and finite(b[1]) else (
        a[1] if finite(a[1]) else b[1])
    return record(m, e)


def _row(table: Table, i: int, name: str):
    return float(table.get(name)[i]), float(table.err(name)[i])


def mu_eff_of_inertia(critical: dict, friction: float, inertia: float):
    """μ_eff(I) of a material from its linear small-I fit in critical.json
    (μ_crit + slope_mu · I); falls back to the inertia sweep's slope."""
    entry = material(critical, friction)
    if entry is None:
        return math.nan
    mu_c = mean_err(entry.get("mu_crit"))[0]
    slope = mean_err(entry.get("slope_mu"))[0]
    if not finite(slope):
        slope = mean_err(critical.get("inertia_sweep", {}).get("slope_mu"))[0]
    return mu_c + slope * inertia if finite(slope) else mu_c


def naive_picture(tables: Tables, system: str = "A") -> dict:
    """The profile a local μ_eff(I) rheology predicts for a two-material cell.

    τ = σ_xy/σ_yy is uniform.  If only the lower (weaker) material flows, it
    carries the whole imposed displacement: γ̇_lo = γ̇_glob · Ly / y_int, i.e.
    I_lo = I_glob / interface, and τ = μ_eff,lo(I_lo).  The upper material
    flows only if τ reaches its μ_crit.
    """
    row = tables.system(system)
    interface = float(row["interface"])
    I_glob = float(row.get("inertia", math.nan))
    crit = tables.critical
    I_lo = I_glob / interface if finite(I_glob) and interface > 0 else math.nan
    tau = mu_eff_of_inertia(crit, row["friction"], I_lo if finite(I_lo) else 0.0)
    up = material(crit, row["friction_upper"])
    mu_c_up = mean_err(up.get("mu_crit"))[0] if up else math.nan
    lo = material(crit, row["friction"])
    mu_c_lo = mean_err(lo.get("mu_crit"))[0] if lo else math.nan
    return {"system": system, "friction_lower": row["friction"],
            "friction_upper": row["friction_upper"], "interface": interface,
            "Ly": float(row["Ly"]), "inertia_global": I_glob,
            "inertia_lower": I_lo, "tau": tau, "mu_crit_lower": mu_c_lo,
            "mu_crit_upper": mu_c_up,
            "upper_flows": bool(finite(tau) and finite(mu_c_up) and tau >= mu_c_up),
            "strain_ratio_lower": 1.0 / interface if interface > 0 else math.nan,
            "mu_eff_observed": record(*mean_err({"mean": row.get("mu_eff"),
                                                 "err": row.get("mu_eff_err")}))}


# --------------------------------------------------------------------------
def system_values(tables: Tables, fits: dict, name: str) -> dict:
    row = tables.system(name)
    f = fits[name]
    crit = tables.critical
    ratio = f.ratio
    lo_mat = material(crit, row["friction"])
    up_mat = material(crit, row["friction_upper"])
    mu_eff = (float(row["mu_eff"]), float(row.get("mu_eff_err", math.nan)))
    out = {
        "friction_lower": float(row["friction"]),
        "friction_upper": float(row["friction_upper"]),
        "interface": float(row["interface"]),
        "inertia": float(row.get("inertia", math.nan)),
        "Lx": float(row.get("Lx", math.nan)), "Ly": float(row["Ly"]),
        "Lz": float(row.get("Lz", math.nan)),
        "k_lo": record(f.lo.k, f.lo.k_err), "k_up": record(f.up.k, f.up.k_err),
        "A_lo": record(f.lo.A, f.lo.A_err), "A_up": record(f.up.A, f.up.A_err),
        "A_lo_over_A_up": record(*ratio),
        "C_lo": record(-f.lo.q, f.lo.q_err), "C_up": record(f.up.q, f.up.q_err),
        "mu_eff": record(*mu_eff),
        "r2_lo": f.lo.r2, "r2_up": f.up.r2,
        "chi2red_lo": f.lo.chi2red, "chi2red_up": f.up.chi2red,
        "skip_layers": f.skip_layers,
        "n_layers": int(f.used.size),
        "n_fit_lo": f.lo.n_points, "n_fit_up": f.up.n_points,
        "k_lo_at_bound": f.lo.at_bound, "k_up_at_bound": f.up.at_bound,
        "noise_lo": f.lo.noise, "noise_up": f.up.noise,
        "error_source": f.lo.noise_source,
        "error_source_up": f.up.noise_source,
    }
    if "phi" in row:
        out["phi"] = record(row["phi"], row.get("phi_err", math.nan))
    for side, mat in (("lower", lo_mat), ("upper", up_mat)):
        if mat is not None:
            mc = mean_err(mat.get("mu_crit"))
            out[f"mu_crit_{side}"] = record(*mc)
            out[f"mu_eff_minus_mu_crit_{side}"] = _diff(mu_eff, mc)
    return out


def phi_profile_values(tables: Tables, fits: dict, name: str = "A") -> dict:
    """Mean Φ(y) away from the interfaces in each material vs its Φ_crit."""
    prof = tables.profiles[name]
    f = fits[name]
    row = tables.system(name)
    phi = prof.get("phi")
    out = {}
    for side, region, mu in (("lower", f.lower, row["friction"]),
                             ("upper", ~f.lower, row["friction_upper"])):
        m = region & f.used & np.isfinite(phi)
        if m.sum() >= 1:
            mean = float(np.mean(phi[m]))
            sem = float(np.std(phi[m], ddof=1) / math.sqrt(m.sum())) if m.sum() > 1 else math.nan
        else:
            mean, sem = math.nan, math.nan
        mat = material(tables.critical, mu)
        pc = mean_err(mat.get("phi_crit")) if mat else (math.nan, math.nan)
        out[side] = {"friction": float(mu), "phi": record(mean, sem),
                     "phi_crit": record(*pc),
                     "phi_minus_phi_crit": _diff((mean, sem), pc)}
    lo, up = out["lower"]["phi"]["mean"], out["upper"]["phi"]["mean"]
    out["order_reversed"] = bool(finite(lo) and finite(up) and up > lo)
    return out


def friction_sweep_values(tables: Tables) -> dict:
    fr = tables.friction
    disp = np.array([str(d).strip() for d in fr["dispersity"]])
    mu = fr.get("friction")
    crit = tables.critical
    sweep = crit.get("inertia_sweep", {})
    normal, excess, poly_mono = {}, {}, {}
    slope_mu = mean_err(sweep.get("slope_mu"))
    for d in ("poly", "mono"):
        idx = np.nonzero((disp == d) & np.isfinite(mu))[0]
        if idx.size == 0:
            continue
        i_max = idx[np.argmax(mu[idx])]
        i_min = idx[np.argmin(mu[idx])]
        rec = {}
        for label, i in (("largest_friction", i_max), ("smallest_friction", i_min)):
            szz = _row(fr, i, "szz_syy")
            rec[label] = {"friction": float(mu[i]),
                          "szz_weakening": record(1.0 - szz[0], szz[1]),
                          "sxx_syy": record(*_row(fr, i, "sxx_syy")),
                          "szz_syy": record(*szz)}
        rec["zero_friction_present"] = bool(abs(mu[i_min]) < 1e-12)
        normal[d] = rec
        # μ_eff − μ_crit at the materials' frictions
        ex = {}
        for m in EXCESS_FRICTIONS:
            hit = idx[np.abs(mu[idx] - m) < 1e-9]
            if hit.size == 0:
                continue
            i = hit[0]
            ref, ref_name = None, None
            entry = material(crit, m)
            if entry is not None and entry.get("dispersity", "mono") == d:
                ref, ref_name = entry, f"materials[{m:g}]"
            elif (d == sweep.get("dispersity", "poly")
                  and finite(sweep.get("friction")) and abs(float(sweep["friction"]) - m) < 1e-9):
                ref, ref_name = sweep, "inertia_sweep"
            elif entry is not None:
                ref, ref_name = entry, f"materials[{m:g}] ({entry.get('dispersity', 'mono')})"
            if ref is None:
                continue
            mu_eff = _row(fr, i, "mu_eff")
            mc = mean_err(ref.get("mu_crit"))
            I = float(fr.get("inertia")[i])
            ex[f"{m:g}"] = {"friction": m, "inertia": I, "reference": ref_name,
                            "mu_eff": record(*mu_eff), "mu_crit": record(*mc),
                            "excess": _diff(mu_eff, mc)}
        if ex:
            vals = [e["excess"]["mean"] for e in ex.values() if finite(e["excess"]["mean"])]
            errs = [e["excess"]["err"] for e in ex.values() if finite(e["excess"]["err"])]
            I_d = float(np.nanmedian(fr.get("inertia")[idx]))
            excess[d] = {"by_friction": ex,
                         "mean": record(np.mean(vals) if vals else math.nan,
                                        math.sqrt(np.sum(np.square(errs))) / len(errs)
                                        if errs else math.nan),
                         # the paper's estimate: slope of μ_eff(I) times I
                         "slope_times_inertia": record(slope_mu[0] * I_d,
                                                       slope_mu[1] * I_d),
                         "inertia": I_d}
    # poly vs mono at common frictions
    ip = np.nonzero(disp == "poly")[0]
    im = np.nonzero(disp == "mono")[0]
    for name in ("phi", "mu_eff", "sxx_syy", "szz_syy"):
        diffs = []
        col = fr.get(name)
        for i in ip:
            j = im[np.abs(mu[im] - mu[i]) < 1e-9]
            if j.size and finite(col[i]) and finite(col[j[0]]):
                diffs.append(col[i] - col[j[0]])
        if diffs:
            poly_mono[name] = {"max_abs_difference": float(np.max(np.abs(diffs))),
                               "mean_difference": float(np.mean(diffs)),
                               "n_common": len(diffs)}
    phi = fr.get("phi")
    ok = np.isfinite(phi)
    span = {"phi_min": float(np.min(phi[ok])) if ok.any() else math.nan,
            "phi_max": float(np.max(phi[ok])) if ok.any() else math.nan}
    mu_ok = np.isfinite(mu)
    span["friction_min"] = float(np.min(mu[mu_ok])) if mu_ok.any() else math.nan
    span["friction_max"] = float(np.max(mu[mu_ok])) if mu_ok.any() else math.nan
    return {"normal": normal, "excess": excess, "poly_vs_mono": poly_mono,
            "phi_span": span}


def build_values(tables: Tables, fits: dict, results, profile, skip_layers) -> dict:
    crit = tables.critical
    sweep = _crit_entry(crit.get("inertia_sweep", {}))
    sxx, szz = mean_err(sweep["sxx_syy_crit"]), mean_err(sweep["szz_syy_crit"])
    materials = {str(k): _crit_entry(v) for k, v in crit.get("materials", {}).items()}
    fs = friction_sweep_values(tables)
    systems = {s: system_values(tables, fits, s) for s in SYSTEMS}
    mus = [systems[s]["mu_eff"]["mean"] for s in SYSTEMS if finite(systems[s]["mu_eff"]["mean"])]
    kinds = tables.inertia["kind"]
    n_series = int(np.sum(np.char.strip(kinds.astype(str)) == "series"))
    values = {
        "profile": profile,
        "generated_from": {
            "results": str(results), "profile": profile,
            "tables": str(Path(results) / profile / "tables"),
            "program": "python3 -m figures",
        },
        "units": {"y": "length unit of the simulation (smallest grain radius)",
                  "k": "1 / length unit", "inertia": "I = gamma_dot d sqrt(rho/p)"},
        "skip_layers": int(skip_layers),
        "systems": systems,
        "systems_mu_eff": {"mean": float(np.mean(mus)) if mus else math.nan,
                           "spread": float(np.ptp(mus)) if mus else math.nan,
                           "n": len(mus)},
        "materials": materials,
        "inertia_sweep": sweep,
        "inertia_runs": {"n_series": n_series,
                         "n_random": int(len(kinds) - n_series)},
        "normal_stress": {
            "inertia_sweep": {"sxx_syy_crit": record(*sxx),
                              "szz_syy_crit": record(*szz),
                              "szz_weakening": record(1.0 - szz[0], szz[1])},
            "friction_sweep": fs["normal"],
        },
        "friction_sweep_excess": fs["excess"],
        "poly_vs_mono": fs["poly_vs_mono"],
        "friction_sweep_phi_span": fs["phi_span"],
        "phi_profile_A": phi_profile_values(tables, fits, "A"),
        "naive": naive_picture(tables, "A"),
        "model": {"status": "not run"},
    }
    return values


# --------------------------------------------------------------------------
def jsonable(obj):
    """Plain-JSON copy: numpy scalars/arrays to Python, NaN/inf to null."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [jsonable(v) for v in obj.tolist()]
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_values(values: dict, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(jsonable(values), indent=2, allow_nan=False) + "\n")
    return path
