"""From the two methods' runs to the cross-check table (crosscheck.json).

Per I: ours (summary.json of the simulator) and LAMMPS at each stiffness
(summary.json parsed from its log), the rigid-limit extrapolation of the
soft results (weighted straight line in 1/kappa, kappa = k_n/(p d), through
every stiffness: X(kappa) = X_rigid + a/kappa, pipeline.analysis.extrapolate's
fit and error policy), and the differences soft - ours in units of their
combined error, z = (X_lammps - X_ours) / sqrt(err_lammps^2 + err_ours^2).
Also the cost of each run per unit strain (wall seconds of the simulation
over its total strain, preparation included, both methods alike).
"""
import csv
import json
import math
import pathlib

from ..analysis.extrapolate import FitError, fit_line

QUANTITIES = ("mu_eff", "phi", "szz_syy", "sxx_syy")
LABELS = {"mu_eff": r"$\mu_\mathrm{eff}$", "phi": r"$\Phi$",
          "szz_syy": r"$\sigma_{zz}/\sigma_{yy}$", "sxx_syy": r"$\sigma_{xx}/\sigma_{yy}$"}
AGREE_Z = 2.0
# The friction-sweep offset (values.json friction_sweep: mu_eff - mu_crit at
# I = 5e-3): from each method, a straight line mu_eff = a + b I through the
# cross-check points with I <= OFFSET_FIT_I_MAX; b * OFFSET_AT_I is that
# method's offset, a its I -> 0 estimate.
OFFSET_AT_I = 5e-3
OFFSET_FIT_I_MAX = 2e-2


def _pull(a, b):
    if a is None or b is None:
        return None
    err = math.hypot(a["err"], b["err"])
    if not err > 0 or not math.isfinite(err):
        return None
    return (a["mean"] - b["mean"]) / err


def _value(summary, name):
    entry = summary[name]
    return {"mean": float(entry["mean"]), "err": float(entry["err"])}


def _method_row(summary, wall_seconds, strain, preparation_strain_equivalent=None):
    row = {name: _value(summary, name) for name in QUANTITIES}
    row["syy"] = _value(summary, "syy")
    row["inertia"] = float(summary["inertia"])
    row["wall_seconds"] = float(wall_seconds)
    row["seconds_per_strain"] = float(wall_seconds) / float(strain)
    row["n_samples"] = int(summary["n_samples"])
    return row


def table(plan, ours_summaries, lammps_summaries):
    """The crosscheck.json content. `ours_summaries`: {I: summary.json dict};
    `lammps_summaries`: {(I, stiffness): parsed summary}."""
    stiffnesses = sorted({k for _, k in lammps_summaries})
    rows = []
    for inertia in plan.cell["inertia"]:
        ours = ours_summaries[inertia]
        row = {"inertia_target": inertia,
               "ours": {**_method_row(ours, ours["wall_seconds"], ours["strain"]),
                        "max_overlap": float(ours["max_overlap"]),
                        "mean_sweeps": ours.get("mean_sweeps")},
               "lammps": {}, "rigid_limit": {}, "z": {}}
        here = sorted(k for i, k in lammps_summaries if i == inertia)
        for k in here:
            s = lammps_summaries[(inertia, k)]
            entry = _method_row(s, s["wall_seconds"], s["strain"])
            entry["dt"] = s["dt"]
            if s.get("cpu_seconds") is not None:
                entry["cpu_seconds_per_strain"] = s["cpu_seconds"] / s["strain"]
            row["lammps"][f"{k:g}"] = entry
            row["z"][f"{k:g}"] = {q: _pull(entry[q], row["ours"][q]) for q in QUANTITIES}
        if len(here) >= 2:
            for q in QUANTITIES:
                x = [1.0 / k for k in here]
                y = [row["lammps"][f"{k:g}"][q]["mean"] for k in here]
                e = [row["lammps"][f"{k:g}"][q]["err"] for k in here]
                try:
                    fit = fit_line(x, y, e)
                except FitError as error:
                    row["rigid_limit"][q] = {"absent": str(error)}
                    continue
                row["rigid_limit"][q] = {"mean": fit.intercept, "err": fit.intercept_err,
                                         "slope": fit.slope, "slope_err": fit.slope_err,
                                         "reduced_chi2": None if math.isnan(fit.reduced_chi2)
                                         else fit.reduced_chi2}
            row["z"]["rigid_limit"] = {q: _pull(row["rigid_limit"][q], row["ours"][q])
                                       if "mean" in row["rigid_limit"][q] else None
                                       for q in QUANTITIES}
        rows.append(row)
    return {"profile": plan.name, "description": plan.description, "cell": plan.cell,
            "stiffnesses": stiffnesses, "quantities": list(QUANTITIES),
            "agree_z": AGREE_Z, "rows": rows, "verdicts": verdicts(rows, stiffnesses),
            "offset": offset_fits(rows, stiffnesses)}


def offset_fits(rows, stiffnesses):
    """mu_eff = a + b I over I <= OFFSET_FIT_I_MAX for ours, each stiffness and
    the rigid limit: a, b, the offset b * OFFSET_AT_I, and z of the offsets
    against ours."""
    picked = [r for r in rows if r["inertia_target"] <= OFFSET_FIT_I_MAX * (1 + 1e-9)]
    methods = {"ours": lambda r: r["ours"]}
    methods.update({f"{k:g}": (lambda r, k=f"{k:g}": r["lammps"][k]) for k in stiffnesses
                    if all(f"{k:g}" in r["lammps"] for r in picked)})
    if len(stiffnesses) >= 2:
        methods["rigid_limit"] = lambda r: r["rigid_limit"]
    out = {"at_inertia": OFFSET_AT_I, "fit_I_max": OFFSET_FIT_I_MAX,
           "n_points": len(picked), "fits": {}}
    for name, pick in methods.items():
        try:
            fit = fit_line([r["inertia_target"] for r in picked],
                           [pick(r)["mu_eff"]["mean"] for r in picked],
                           [pick(r)["mu_eff"]["err"] for r in picked])
        except (FitError, KeyError) as error:
            out["fits"][name] = {"absent": str(error)}
            continue
        out["fits"][name] = {
            "intercept": {"mean": fit.intercept, "err": fit.intercept_err},
            "slope": {"mean": fit.slope, "err": fit.slope_err},
            "offset": {"mean": fit.slope * OFFSET_AT_I, "err": fit.slope_err * OFFSET_AT_I},
            "reduced_chi2": None if math.isnan(fit.reduced_chi2) else fit.reduced_chi2}
    ours = out["fits"].get("ours", {})
    for name, fit in out["fits"].items():
        if name != "ours" and "offset" in fit and "offset" in ours:
            fit["z_offset"] = _pull(fit["offset"], ours["offset"])
            fit["z_intercept"] = _pull(fit["intercept"], ours["intercept"])
    return out


def verdicts(rows, stiffnesses):
    """Per quantity: the largest |z| of the rigid limit (or the stiffest run)
    over the I, and whether every I agrees within AGREE_Z."""
    out = {}
    key = "rigid_limit" if len(stiffnesses) >= 2 else (f"{stiffnesses[-1]:g}" if stiffnesses else None)
    for q in QUANTITIES:
        zs = [row["z"].get(key, {}).get(q) for row in rows] if key else []
        zs = [z for z in zs if z is not None]
        out[q] = {"against": key, "max_abs_z": max((abs(z) for z in zs), default=None),
                  "agree": bool(zs) and all(abs(z) <= AGREE_Z for z in zs),
                  "z": zs}
    return out


def write(result, out_dir):
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / "crosscheck.json", out_dir / "crosscheck.csv",
             out_dir / "crosscheck_table.tex", out_dir / "crosscheck_text.tex"]
    paths[0].write_text(json.dumps(result, indent=1, sort_keys=True, allow_nan=False) + "\n")
    with paths[1].open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["inertia_target", "method", "stiffness", "inertia"]
                        + [f"{q}{s}" for q in QUANTITIES for s in ("", "_err", "_z")]
                        + ["seconds_per_strain"])
        for row in result["rows"]:
            entries = [("ours", "", row["ours"])] + [
                ("lammps", k, v) for k, v in row["lammps"].items()]
            if row["rigid_limit"]:
                entries.append(("lammps_rigid_limit", "inf", row["rigid_limit"]))
            for method, k, v in entries:
                zkey = "rigid_limit" if method == "lammps_rigid_limit" else k
                cells = []
                for q in QUANTITIES:
                    value = v.get(q, {})
                    z = row["z"].get(zkey, {}).get(q) if method != "ours" else ""
                    cells += [value.get("mean", ""), value.get("err", ""),
                              "" if z is None else z]
                writer.writerow([row["inertia_target"], method, k, v.get("inertia", "")]
                                + cells + [v.get("seconds_per_strain", "")])
    paths[2].write_text(latex_table(result))
    paths[3].write_text(latex_text(result))
    return paths


def _pm(value, digits):
    if not value or "mean" not in value:
        return "--"
    return f"${value['mean']:.{digits}f}\\pm{value['err']:.{digits}f}$"


def _z(z):
    return "--" if z is None else f"${z:+.1f}$"


def kappa_tex(k):
    k = float(k)
    power = round(math.log10(k))
    return f"10^{{{power}}}" if math.isclose(k, 10.0 ** power) else f"{k:g}"


def latex_table(result):
    """The table of the write-up (paper/sections/crosscheck.tex inputs it)."""
    shown = ("mu_eff", "phi", "szz_syy")
    digits = {"mu_eff": 4, "phi": 4, "szz_syy": 3}
    lines = [r"\begin{table}[htbp]\centering\small",
             r"\caption{The cross-check: our contact dynamics (rigid spheres) against "
             r"LAMMPS' granular DEM at $\kappa = k_n/(p d)$, and the soft results carried to "
             r"$\kappa\to\infty$ by a straight line in $1/\kappa$. $z$: the difference "
             r"LAMMPS $-$ ours in units of the combined error. "
             r"Written by \texttt{pipeline/crosscheck/stage.py} from "
             r"\texttt{results/crosscheck/crosscheck.json}.}\label{tab:crosscheck}",
             r"\begin{tabular}{@{}lllllllll@{}}", r"\toprule",
             r"$I$ & method & " + " & ".join(f"{LABELS[q]} & $z$" for q in shown)
             + r" & wall s per strain \\", r"\midrule"]
    for row in result["rows"]:
        entries = [("ours", row["ours"], None)]
        entries += [(f"LAMMPS $\\kappa={kappa_tex(k)}$", v, row["z"][k])
                    for k, v in row["lammps"].items()]
        if row["rigid_limit"]:
            entries.append((r"LAMMPS $\kappa\to\infty$", row["rigid_limit"],
                            row["z"]["rigid_limit"]))
        for index, (name, values, z) in enumerate(entries):
            first = f"${row['inertia_target']:g}$" if index == 0 else ""
            cells = []
            for q in shown:
                cells.append(_pm(values.get(q), digits[q]))
                cells.append("" if z is None else _z(z.get(q)))
            cost = values.get("seconds_per_strain")
            cells.append("" if cost is None else f"${cost:.3g}$")
            lines.append(f"{first} & {name} & " + " & ".join(cells) + r" \\")
        lines.append(r"\addlinespace")
    lines[-1] = r"\bottomrule"
    lines += [r"\end{tabular}", r"\end{table}"]
    return "\n".join(lines) + "\n"


def summary_lines(result):
    """The table as text, for the terminal."""
    lines = []
    for row in result["rows"]:
        lines.append(f"I = {row['inertia_target']:g}:")
        entries = [("ours", row["ours"], None)] + [
            (f"lammps k={k}", v, row["z"][k]) for k, v in row["lammps"].items()]
        if row["rigid_limit"]:
            entries.append(("lammps k->inf", row["rigid_limit"], row["z"]["rigid_limit"]))
        for name, values, z in entries:
            cells = []
            for q in ("mu_eff", "phi", "szz_syy"):
                v = values.get(q, {})
                if "mean" not in v:
                    cells.append(f"{q} --")
                    continue
                text = f"{q} {v['mean']:.4f}+-{v['err']:.4f}"
                if z and z.get(q) is not None:
                    text += f" (z {z[q]:+.1f})"
                cells.append(text)
            cost = values.get("seconds_per_strain")
            lines.append(f"  {name:14s} " + "  ".join(cells)
                         + (f"  {cost:.3g} s/strain" if cost else ""))
    return lines


NAMES_TEX = {"mu_eff": r"$\mu_\mathrm{eff}$", "phi": r"$\Phi$",
             "szz_syy": r"$\sigma_{zz}/\sigma_{yy}$", "sxx_syy": r"$\sigma_{xx}/\sigma_{yy}$"}


def _num(x, digits=4):
    return f"{x:.{digits}f}"


def _pm_text(value, digits=4):
    return f"${value['mean']:.{digits}f}\\pm{value['err']:.{digits}f}$"


def latex_text(result):
    r"""The sentences of the write-up's cross-check subsection that carry
    numbers (crosscheck_text.tex): every number and every agree/differ here
    comes from crosscheck.json. \CrossCheckStiffnesses and
    \CrossCheckInertias are math content, to be used inside $...$."""
    rows = result["rows"]
    key = "rigid_limit" if len(result["stiffnesses"]) >= 2 else f"{result['stiffnesses'][-1]:g}"
    against = (r"the soft results carried to $\kappa\to\infty$" if key == "rigid_limit"
               else rf"LAMMPS at $\kappa={kappa_tex(key)}$")
    inertias = ", ".join(f"{row['inertia_target']:g}" for row in rows)
    lines = ["% Generated by pipeline/crosscheck/stage.py from crosscheck.json; do not edit.",
             rf"\newcommand{{\CrossCheckStiffnesses}}{{{', '.join(kappa_tex(k) for k in result['stiffnesses'])}}}",
             rf"\newcommand{{\CrossCheckInertias}}{{{inertias}}}",
             rf"\newcommand{{\CrossCheckGrains}}{{{result['cell']['grains']}}}",
             rf"\newcommand{{\CrossCheckStrain}}{{{result['cell']['strain']:g}}}",
             ""]
    sentences = []
    for q in ("mu_eff", "phi", "szz_syy"):
        zs = [(row["inertia_target"], row["z"].get(key, {}).get(q)) for row in rows]
        zs = [(i, z) for i, z in zs if z is not None]
        if not zs:
            continue
        worst_i, worst_z = max(zs, key=lambda item: abs(item[1]))
        n_agree = sum(abs(z) <= AGREE_Z for _, z in zs)
        soft = [row["rigid_limit"] if key == "rigid_limit" else row["lammps"][key] for row in rows]
        deltas = [s[q]["mean"] - row["ours"][q]["mean"] for s, row in zip(soft, rows)
                  if "mean" in s.get(q, {})]
        if n_agree == len(zs):
            verdict = (f"agrees with ours within ${AGREE_Z:g}\\sigma$ at every $I$ "
                       f"(largest $|z| = {abs(worst_z):.1f}$, at $I = {worst_i:g}$)")
        else:
            verdict = (f"agrees with ours within ${AGREE_Z:g}\\sigma$ at {n_agree} of {len(zs)} "
                       f"values of $I$; the largest difference is $z = {worst_z:+.1f}$ "
                       f"at $I = {worst_i:g}$")
        sentences.append(f"{NAMES_TEX[q]} of {against} {verdict}; the differences "
                         f"(LAMMPS $-$ ours) lie between ${min(deltas):+.4f}$ and "
                         f"${max(deltas):+.4f}$.")
    lines.append(r"\newcommand{\CrossCheckVerdicts}{" + " ".join(sentences) + "}")
    chis = [(row["rigid_limit"].get("mu_eff", {}).get("reduced_chi2"), row["inertia_target"])
            for row in rows]
    chis = [(c, i) for c, i in chis if c is not None]
    worst = (f"$\\chi^2_\\nu = {max(chis)[0]:.1f}$ at $I = {max(chis)[1]:g}$" if chis
             else "no $\\chi^2_\\nu$ (two stiffnesses per $I$)")
    lines.append(r"\newcommand{\CrossCheckWorstChi}{" + worst + "}")
    fits = result["offset"]["fits"]
    ours, soft = fits.get("ours", {}), fits.get(key, {})
    if "offset" in ours and "offset" in soft:
        text = (f"A straight line $\\mu_\\mathrm{{eff}} = a + bI$ through the "
                f"{result['offset']['n_points']} points with $I\\le{result['offset']['fit_I_max']:g}$ "
                f"gives, at $I = {result['offset']['at_inertia']:g}$, an offset "
                f"$bI = {_pm_text(ours['offset'])[1:-1]}$ for ours and "
                f"${_pm_text(soft['offset'])[1:-1]}$ for {against} "
                f"($z = {soft['z_offset']:+.1f}$), and intercepts "
                f"$a = {_pm_text(ours['intercept'])[1:-1]}$ and "
                f"${_pm_text(soft['intercept'])[1:-1]}$ ($z = {soft['z_intercept']:+.1f}$).")
    else:
        text = "The offset fits could not be made."
    lines.append(r"\newcommand{\CrossCheckOffset}{" + text + "}")
    costs = []
    for row in rows:
        parts = [f"ours ${row['ours']['seconds_per_strain']:.3g}$ (wall)"]
        parts += [f"$\\kappa={kappa_tex(k)}$: ${v.get('cpu_seconds_per_strain', v['seconds_per_strain']):.3g}$"
                  for k, v in row["lammps"].items()]
        costs.append(f"$I={row['inertia_target']:g}$: " + ", ".join(parts))
    lines.append(r"\newcommand{\CrossCheckCost}{" + "; ".join(costs) + "}")
    return "\n".join(lines) + "\n"
