"""Typeset every input of the write-up that depends on results.

    /usr/bin/python3 -m paper.make_variables --values results/quick/values.json \
        --figures figures/out/quick --profiles pipeline/profiles --profile quick \
        --build paper/build

reads values.json (written and schema-checked by ``python3 -m pipeline
values``), checks it against pipeline/values/values.schema.json again (a
violation: one line naming the key, exit status 2), and reads it by plain key
paths into the build folder

    variables.tex         \\newcommand per number the text uses (\\MuEffA, ...)
    profiles_table.tex    every parameter of every run profile (TOML, read
                          generically: tables -> groups, keys -> rows)
    comparison_table.tex  values.json's paper_comparison rows
    fits_table.tex        cos/cosh fit parameters and fit quality, A/B/C
    steadiness_table.tex, layer_errors_table.tex   the systems' profile checks
                          (paper/profile_checks_tables.py)
    model_table.tex, calibration_table.tex   the nonlocal model
    fluidity_table.tex                      both models beside the simulation (pulls)
    provenance.tex        profile, git describe, date, run statistics
    figures_list.tex      \\FigureEntry{NN}{file}{display name} per figure
    figures/              copies of figures/out/<profile>/figNN_*.pdf

It computes nothing: a key that is not in values.json is an error (KeyError,
exit status 2); a null prints as n/a.  Formatting: paper/texformat.py.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

from jsonschema import ValidationError

from figures import FIGURES
from pipeline.values import schema as values_schema
from pipeline.values.paper_comparison import PAPER_FIELDS, load_paper_numbers

from .profile_checks_tables import layer_errors_table, steadiness_table
from .profiles_table import profiles_table
from .texformat import (NA, fmt_value, key_words, latex_escape, macro_name,
                        math_or_text, measured_tex, tabular, value_tex)

PAPER_DIR = Path(__file__).resolve().parent
REPO_ROOT = PAPER_DIR.parent


def at(tree: dict, *path: str) -> Any:
    """values.json node at a key path (KeyError naming the path if absent)."""
    node = tree
    for i, key in enumerate(path):
        if not isinstance(node, dict) or key not in node:
            raise KeyError("values.json has no " + "/".join(path[:i + 1]))
        node = node[key]
    return node


class MacroFile:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.names: set[str] = set()

    def comment(self, text: str) -> None:
        self.lines.append(f"% {text}")

    def add(self, name: str, body: str) -> None:
        if name in self.names:
            raise ValueError(f"macro \\{name} defined twice")
        self.names.add(name)
        self.lines.append(rf"\newcommand{{\{name}}}{{{body}}}")

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


# --------------------------------------------------------------------------
# variables.tex: macro -> key path
# --------------------------------------------------------------------------
SCALARS = {  # macro -> key path in values.json
    "PhiCritSweep": "inertia_sweep/phi_crit",
    "MuCritSweep": "inertia_sweep/mu_crit",
    "SlopePhiSweep": "inertia_sweep/slope_phi",
    "SlopeMuSweep": "inertia_sweep/slope_mu",
    "SxxSyyCritSweep": "inertia_sweep/sxx_syy_crit",
    "SzzSyyCritSweep": "inertia_sweep/szz_syy_crit",
    "InertiaRunsSeries": "inertia_runs/n_series",
    "InertiaRunsRandom": "inertia_runs/n_random",
    "PhiSpanMin": "friction_sweep_phi_span/phi_min",
    "PhiSpanMax": "friction_sweep_phi_span/phi_max",
    "FrictionMin": "friction_sweep_phi_span/friction_min",
    "FrictionMax": "friction_sweep_phi_span/friction_max",
    "MuEffSystemsMean": "systems_mu_eff/mean",
    "MuEffSystemsSpread": "systems_mu_eff/spread",
    "PhiLowerA": "phi_profile_A/lower/phi",
    "PhiUpperA": "phi_profile_A/upper/phi",
    "PhiCritLowerA": "phi_profile_A/lower/phi_crit",
    "PhiCritUpperA": "phi_profile_A/upper/phi_crit",
    "PhiOrderReversedA": "phi_profile_A/order_reversed",
    "PhiLowerMinusUpperA": "phi_profile_A/lower_minus_upper",
    "NaiveUpperFlows": "naive/upper_flows",
    "PolyMonoDifferPhi": "poly_vs_mono/phi/differ",
    "PolyMonoDifferMu": "poly_vs_mono/mu_eff/differ",
    "PolyMonoMeanPhi": "poly_vs_mono/phi/mean_difference_measured",
    "PolyMonoMeanMu": "poly_vs_mono/mu_eff/mean_difference_measured",
    "SteadinessCriterion": "steadiness_criterion",
    "NearCutQSix": "runs/near_cut_q6",
    "NeighbourCorrPhi": "systems/A/layer_errors/lower/phi/neighbour_correlation",
    "NeighbourCorrRate": "systems/A/layer_errors/lower/shear_rate_ratio/neighbour_correlation",
    "NaiveTau": "naive/tau",
    "NaiveInertiaLower": "naive/inertia_lower",
    "NaiveStrainRatioLower": "naive/strain_ratio_lower",
    "SkipLayers": "skip_layers",
    "ModelEllOverD": "model/calibrations/all/ell_over_d",
    "ModelEllOverDCalibA": "model/calibrations/A/ell_over_d",
    "ModelChiTwo": "model/calibrations/all/chi2",
    "ModelMonteCarloSamples": "model/monte_carlo/samples",
    "FluidityACalibA": "fluidity_model/calibrations/A/A",
    "FluidityAAll": "fluidity_model/calibrations/all/A",
    "FluidityChiTwo": "fluidity_model/calibrations/all/chi2",
    "FluidityMonteCarloSamples": "fluidity_model/monte_carlo/samples",
    "FluidityCells": "fluidity_model/n_cells",
    "FluidityInertiaProfile": "fluidity_model/inertia_dependence/inertia/profile",
    "FluidityInertiaPaper": "fluidity_model/inertia_dependence/inertia/paper",
    "FluidityInertiaLimit": "fluidity_model/inertia_dependence/inertia/limit",
    "KamrinKovalA": "fluidity_model/kamrin_koval_variant/A",
    "KamrinKovalReachLower": "fluidity_model/kamrin_koval_variant/reach/lower",
    "KamrinKovalReachUpper": "fluidity_model/kamrin_koval_variant/reach/upper",
    "CmpCountTested": "paper_comparison/n_tested",
    "CmpCountConsistent": "paper_comparison/n_consistent",
}
# per system s: {the node of s: {macro (+ s): key path below that node}}
PER_SYSTEM = {
    "systems": {
        "MuEff": "mu_eff", "KLo": "k_lo", "KUp": "k_up", "ALo": "A_lo", "AUp": "A_up",
        "ALoOverAUp": "A_lo_over_A_up", "CLo": "C_lo", "CUp": "C_up", "ShapeLo": "shape_lo",
        "ShapeUp": "shape_up", "RTwoLo": "r2_lo", "RTwoUp": "r2_up", "ChiTwoRedLo": "chi2red_lo",
        "ChiTwoRedUp": "chi2red_up", "Ly": "Ly", "Interface": "interface", "Inertia": "inertia",
        "MuEffMinusMuCritLower": "mu_eff_minus_mu_crit_lower",
        "MuEffMinusMuCritUpper": "mu_eff_minus_mu_crit_upper",
        "ShapeVerdictLo": "shape_verdict_lo", "ShapeVerdictUp": "shape_verdict_up",
        "BothShear": "both_materials_shear", "SteadyVerdict": "steadiness/verdict",
        "LocalStrainUpper": "steadiness/upper/local_strain/mean",
        "PhiScaleUpper": "layer_errors/upper/phi/scale",
        "PhiChiTwoBlockUpper": "layer_errors/upper/phi/chi2red_block"},
    "model/systems": {
        "ModelMuEff": "prediction/mu_eff", "ModelMuEffCalibA": "prediction_calib_A/mu_eff",
        "ModelKLo": "prediction/k_lo", "ModelKUp": "prediction/k_up",
        "ModelALoOverAUp": "prediction/A_lo_over_A_up", "ModelLeverMuEff": "lever_rule_mu_eff",
        "ModelWindowUpper": "mu_eff_window/upper", "StrainFractionLower": "strain_fraction_lower"},
    # the fluidity model, A calibrated on A unless _all
    "fluidity_model/systems": {
        "FluidityMuEff": "prediction_calib_A/mu_eff", "FluidityKLo": "prediction_calib_A/k_lo",
        "FluidityKUp": "prediction_calib_A/k_up",
        "FluidityALoOverAUp": "prediction_calib_A/A_lo_over_A_up",
        "FluidityProfileChiTwo": "prediction_calib_A/profile_chi2",
        "FluidityMuEffAll": "prediction_calib_all/mu_eff",
        "FluidityInertiaMiddleLower": "prediction_calib_A/inertia_middle_lower",
        "FluidityLeverMuEff": "lever_rule_mu_eff",
        "FluidityInertiaMiddleUpper": "prediction_calib_A/inertia_middle_upper"},
}
# per system s: macro + s -> path below model_comparison/systems/s/models
COMPARISON_FIELDS = {
    "PullLinearMuEff": "linear_calib_A/mu_eff/pull", "PullFluidityMuEff": "fluidity_calib_A/mu_eff/pull",
    "PullLinearRatio": "linear_calib_A/A_lo_over_A_up/pull",
    "PullFluidityRatio": "fluidity_calib_A/A_lo_over_A_up/pull",
    "LinearProfileChiTwo": "linear_calib_A/profile_chi2",
    "ProfileLayers": "fluidity_calib_A/profile_layers",
}
CONFIG_MACROS = ("numerics.dt", "numerics.dt_scale", "numerics.stopping_rule",
                 "numerics.stress_tolerance", "numerics.penetration_tolerance",
                 "numerics.tolerance", "numerics.tolerance_strain_step",
                 "numerics.max_sweeps", "numerics.barostat_mass",
                 "numerics.overlap_correction", "numerics.preparation_time",
                 "output.layers", "output.sample_strain", "drive.pressure")
COMPARISON_PARTS = ("paper", "ours", "delta", "sigma", "verdict")


def variables_tex(values: dict, comparison_rows: dict) -> str:
    out = MacroFile()
    out.comment("Generated by paper/make_variables.py from values.json. Do not edit.")
    for key, entry in at(values, "materials").items():
        word = "".join(key_words(key))
        out.add("MuCrit" + word, value_tex(entry["mu_crit"]))
        out.add("PhiCrit" + word, value_tex(entry["phi_crit"]))
        out.add("SlopeSignPhi" + word, latex_escape(entry["slope_signs"]["slope_phi"]["verdict"]))
        out.add("SlopeSignMu" + word, latex_escape(entry["slope_signs"]["slope_mu"]["verdict"]))
    for name, path in SCALARS.items():
        out.add(name, value_tex(at(values, *path.split("/"))))
    for s in at(values, "systems"):
        for where, fields in PER_SYSTEM.items():
            for name, path in fields.items():     # the whole path, so that a KeyError names it
                out.add(name + s, value_tex(at(values, *where.split("/"), s, *path.split("/"))))
        dep = at(values, "fluidity_model", "inertia_dependence", "mu_eff", s) or {}
        for name, key in (("FluidityMuEffProfile", "profile"), ("FluidityMuEffPaper", "paper"),
                          ("FluidityMuEffLimit", "limit")):
            out.add(name + s, value_tex(dep.get(key), 4))
        out.add("KamrinKovalMuEff" + s,
                value_tex(at(values, "fluidity_model", "kamrin_koval_variant", "mu_eff").get(s), 4))
        cmp_models = at(values, "model_comparison", "systems", s, "models")
        for name, path in COMPARISON_FIELDS.items():
            node = at(cmp_models, *path.split("/"))
            out.add(name + s, pull_tex(node) if name.startswith("Pull") else value_tex(node, 3))
        free = at(values, "model", "parameter_free", s)
        out.add("ModelKRatio" + s, value_tex(free["k_ratio_model"]))
        out.add("KRatio" + s, value_tex(free["k_ratio_measured"]))
    cmp_ = at(values, "model_comparison")
    for s, better in at(cmp_, "better_calib_A").items():
        out.add("BetterPulls" + s, value_tex(better["sum_pull2"]["text"]))
        out.add("BetterProfile" + s, value_tex(better["profile_chi2"]["text"]))
        for model, word in (("linear_calib_A", "Linear"), ("fluidity_calib_A", "Fluidity")):
            score = at(cmp_, "score_calib_A", model).get(s) or {}
            out.add("SumPullTwo" + word + s, value_tex(score.get("sum_pull2"), 2))
    config, span = at(values, "runs", "config_values"), at(values, "runs", "config_span")
    for key in CONFIG_MACROS:
        vals = config.get(key, [])
        if not vals:
            body = NA
        elif len(vals) == 1:
            body = value_tex(vals[0])
        elif key in span:
            body = math_or_text(fmt_value(span[key]["min"]) + r"\ldots " + fmt_value(span[key]["max"]))
        else:
            body = ", ".join(latex_escape(str(v)) for v in vals)
        out.add(macro_name(key.split("."), prefix="Cfg"), body)
    for key, row in comparison_rows.items():
        base = macro_name((key,), prefix="Cmp")
        for part in COMPARISON_PARTS:
            out.add(base + part.capitalize(), row[part])
    return out.text()


# --------------------------------------------------------------------------
# Comparison with the paper
# --------------------------------------------------------------------------
UNIT_TEX = {None: "", "percent": r"\,\%"}


def comparison_cells(row: dict) -> dict:
    """The five typeset cells of one paper_comparison row."""
    unit = UNIT_TEX[row["unit"]]
    paper = row["paper"]
    if "value" in paper:
        body = (value_tex(paper["value"]) if "err" not in paper
                else measured_tex({"mean": paper["value"], "err": paper["err"]}))
        body = body.replace(r"\ensuremath{", r"\ensuremath{\approx " if paper.get("approx") else
                            r"\ensuremath{", 1)
        cells = {"paper": body[:-1] + unit + "}"}
    else:
        cells = {"paper": r"\emph{" + latex_escape(paper["text"]) + "}"}
    if "ours" in row:
        ours = measured_tex(row["ours"])
        cells["ours"] = ours[:-1] + unit + "}" if ours != NA else NA
    else:
        cells["ours"] = latex_escape(row["ours_text"])
    cells["delta"], cells["sigma"], cells["verdict"] = NA, NA, "see the table"
    if row["kind"] == "number":
        delta = measured_tex(row["delta"])
        cells["delta"] = delta[:-1] + unit + "}" if delta != NA else NA
        z = row["z"]
        if z is None:
            cells["verdict"] = "difference without an error bar"
        else:
            cells["sigma"] = f"{z:.1f}"
            cells["verdict"] = (rf"consistent, \ensuremath{{{z:.1f}\,\sigma}} apart"
                                if row["consistent"] else rf"differs by \ensuremath{{{z:.1f}\,\sigma}}")
    elif row["kind"] == "sign":
        answer = row["sign_verdict"]
        cells["sigma"] = ({"same sign as the paper": "sign ok",
                           "opposite sign to the paper": "sign differs"}
                          .get(answer["answer"], "not resolved"))
        cells["verdict"] = value_tex(answer) + " from zero"
    return cells


def comparison_table(cells: dict, rows: dict, profile: str) -> str:
    lines = [
        r"\begin{tabular}{@{}>{\raggedright\arraybackslash}p{0.27\linewidth}"
        r">{\raggedright\arraybackslash}p{0.19\linewidth}"
        r">{\raggedright\arraybackslash}p{0.2\linewidth}"
        r">{\raggedright\arraybackslash}p{0.2\linewidth}r@{}}",
        r"\toprule",
        rf"quantity & paper & ours (\texttt{{{latex_escape(profile)}}}) & ours $-$ paper"
        r" & $|\Delta|/\sigma$ \\",
        r"\midrule"]
    for key, c in cells.items():
        lines.append(rf"{rows[key]['label']} & {c['paper']} & {c['ours']} & {c['delta']} & {c['sigma']} \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Fit and model tables
# --------------------------------------------------------------------------
def fits_table(values: dict) -> str:
    cols = (("k_lo", r"$k_\mathrm{lo}$"), ("shape_lo", "lower"), ("k_up", r"$k_\mathrm{up}$"),
            ("shape_up", "upper"), ("A_lo_over_A_up", r"$A_\mathrm{lo}/A_\mathrm{up}$"),
            ("r2_lo", r"$R^2_\mathrm{lo}$"), ("r2_up", r"$R^2_\mathrm{up}$"),
            ("chi2red_lo", r"$\chi^2_{\nu,\mathrm{lo}}$"),
            ("chi2red_up", r"$\chi^2_{\nu,\mathrm{up}}$"), ("skip_layers", "skip"))
    body = [f"{s} & " + " & ".join(value_tex(v[k]) for k, _ in cols) + r" \\"
            for s, v in at(values, "systems").items()]
    return tabular("@{}l" + "c" * len(cols) + "@{}", ["system"] + [c[1] for c in cols], body)


def model_table(values: dict) -> str:
    cols = (("mu_eff", r"$\mu_\mathrm{eff}$"), ("k_lo", r"$k_\mathrm{lo}$"),
            ("k_up", r"$k_\mathrm{up}$"), ("A_lo_over_A_up", r"$A_\mathrm{lo}/A_\mathrm{up}$"))
    model = at(values, "model")
    body = []
    for s, entry in at(model, "systems").items():
        free = at(model, "parameter_free", s)
        body.append(r"\midrule" if body else "")
        body.append(rf"{s} & simulation & " + " & ".join(value_tex(entry["measured"][k]) for k, _ in cols)
                    + " & " + value_tex(free["k_ratio_measured"]) + r" \\")
        for cal in at(model, "calibrations"):
            label = r"model, $\ell$ from " + ("all" if cal == "all" else latex_escape(cal))
            pred = at(entry, f"prediction_calib_{cal}")
            body.append(rf" & {label} & " + " & ".join(value_tex(pred[k]) for k, _ in cols) + r" & --- \\")
        body.append(r" & lever rule & " + value_tex(entry["lever_rule_mu_eff"]) + r" & --- & --- & --- & --- \\")
        body.append(r" & parameter-free & --- & --- & --- & --- & " + value_tex(free["k_ratio_model"]) + r" \\")
    return tabular("@{}ll" + "c" * (len(cols) + 1) + "@{}",
                  ["system", "source"] + [c[1] for c in cols] + [r"$k_\mathrm{lo}/k_\mathrm{up}$"],
                  [b for b in body if b])


def pull_tex(pull) -> str:
    """A pull to one decimal ('input' where there is none: the calibrating system's mu_eff)."""
    return math_or_text(f"{pull:+.1f}") if isinstance(pull, (int, float)) else "input"


def fluidity_table(values: dict) -> str:
    """Both models (free length from system A) beside the simulation, with pulls."""
    cols = (("mu_eff", r"$\mu_\mathrm{eff}$"), ("k_lo", r"$k_\mathrm{lo}$"),
            ("k_up", r"$k_\mathrm{up}$"), ("A_lo_over_A_up", r"$A_\mathrm{lo}/A_\mathrm{up}$"))
    body = []
    for s, entry in at(values, "model_comparison", "systems").items():
        body.append(r"\midrule" if body else "")
        n = entry["models"]["fluidity_calib_A"]["profile_layers"]
        body.append(rf"{s} & simulation & " + " & ".join(value_tex(entry["measured"][k]) for k, _ in cols)
                    + rf" & {value_tex(n)} layers \\")
        lever = entry["lever_rule"]
        body.append(r" & lever rule & " + value_tex(lever["mu_eff"])
                    + rf" ({pull_tex(lever['pull'])}) & --- & --- & --- & --- \\")
        lever_I = entry["lever_rule_rate"]
        body.append(r" & lever rule, $\mu(I)$ & " + value_tex(lever_I["mu_eff"])
                    + rf" ({pull_tex(lever_I['pull'])}) & --- & --- & --- & --- \\")
        for key, label in (("linear_calib_A", "linear model"), ("fluidity_calib_A", "fluidity model")):
            row = entry["models"][key]
            cells = [value_tex(row[k]["prediction"]) + rf" ({pull_tex(row[k]['pull'])})" for k, _ in cols]
            body.append(rf" & {label} & " + " & ".join(cells) + rf" & {value_tex(row['profile_chi2'], 3)} \\")
    return tabular("@{}ll" + "c" * (len(cols) + 1) + "@{}",
                  ["system", "source"] + [c[1] for c in cols] + [r"profile $\chi^2$"],
                  [b for b in body if b])


def calibration_table(values: dict) -> str:
    body = []
    for name, entry in at(values, "model", "calibrations").items():
        used = ", ".join(entry["systems_used"]) or "--"
        chi = (f"${fmt_value(entry['chi2'], 3)}/{entry['dof']}$"
               if entry.get("chi2") is not None else "--")
        label = "all systems" if name == "all" else f"system {latex_escape(name)}"
        notes = latex_escape(entry["notes"]) or "--"
        body.append(rf"{label} & {value_tex(entry['ell_over_d'])} & {latex_escape(used)} & {chi} & \footnotesize {notes} \\")
    return tabular(r"@{}l c c c >{\raggedright\arraybackslash}p{0.42\linewidth}@{}",
                  ["calibrated on", r"$\ell/d$", "systems", r"$\chi^2$/dof", "notes"], body)


# --------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------
def git_describe(repo: Path) -> str:
    try:
        out = subprocess.run(["git", "-C", str(repo), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"
    if out.returncode != 0 or not out.stdout.strip():
        return "unknown (no commit yet)"
    return out.stdout.strip()


def build_date() -> str:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = (_dt.datetime.fromtimestamp(int(epoch), _dt.timezone.utc) if epoch
            else _dt.datetime.now(_dt.timezone.utc))
    return when.strftime("%Y-%m-%d")




def provenance(profile: str, values: dict) -> str:
    runs = at(values, "runs")
    macros = {
        "ProfileName": rf"\texttt{{{latex_escape(profile)}}}",
        "GitDescribe": rf"\texttt{{{latex_escape(git_describe(REPO_ROOT))}}}",
        "BuildDate": build_date(),
        "ValuesProfile": rf"\texttt{{{latex_escape(at(values, 'profile'))}}}",
        "RunCount": str(runs["count"]),
        "RunWallHours": value_tex(runs["wall_hours"]),
        "RunMaxOverlap": value_tex(runs["max_overlap"], 2),
        "RunMeanSweeps": value_tex(runs["mean_sweeps"]),
        "RunSimulatorVersions": latex_escape(runs["simulator_version"]),
        "RunOrderedCount": str(runs["n_ordered"]),
        "RunOrderedQSix": fmt_value(runs["ordered_q6"]),
        "RunOrderedSystemsCount": str(runs["n_ordered_systems"]),
        "RunBondFactor": fmt_value(runs["bond_factor"]),
        "RunNearCutCount": str(runs["n_near_cut"]),
        "RunNearCutList": (", ".join(rf"\texttt{{{latex_escape(r['run'])}}} ($Q_6={fmt_value(r['q6_max'], 2)}$)"
                                     for r in runs["near_cut_runs"]) or "none"),
        "ValuesOrigin": (r"values.json from the tables in \texttt{" + latex_escape(at(values, "tables"))
                         + "} (profile " + rf"\texttt{{{latex_escape(at(values, 'profile'))}}})"),
    }
    lines = ["% Generated by paper/make_variables.py. Do not edit."]
    lines += [rf"\newcommand{{\{k}}}{{{v}}}" for k, v in macros.items()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------
def collect_figures(fig_dir: Path, build: Path) -> str:
    """Copy every figure of figures.FIGURES into build/figures (emptied
    first, so a figure that disappeared cannot survive) and list them; a
    missing one is an error."""
    dest = build / "figures"
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    missing = [n for n in FIGURES if not (fig_dir / f"{n}.pdf").is_file()]
    if missing:
        raise FileNotFoundError(f"figures missing from {fig_dir}: {', '.join(missing)}")
    lines = ["% Generated by paper/make_variables.py: \\FigureEntry{NN}{file stem}{display}"]
    for name in FIGURES:
        shutil.copy2(fig_dir / f"{name}.pdf", dest / f"{name}.pdf")
        lines.append(rf"\FigureEntry{{{name[3:5]}}}{{{name}}}{{{latex_escape(name)}}}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# The cross-check against LAMMPS (issue 29), when it has been run
# --------------------------------------------------------------------------
CROSSCHECK_FIGURE = "fig14_crosscheck"


def crosscheck_inputs(results_dir: Path, fig_dir: Path, build: Path) -> str:
    r"""crosscheck_inputs.tex: \CrossCheckRantrue and the generated sentences
    when `make crosscheck` has written its table, text and figure (copied to
    build/), else \CrossCheckRanfalse. Call after collect_figures."""
    table, text = results_dir / "crosscheck_table.tex", results_dir / "crosscheck_text.tex"
    figure = fig_dir / f"{CROSSCHECK_FIGURE}.pdf"
    header = "% Generated by paper/make_variables.py from results/crosscheck/ (make crosscheck)"
    if not (table.is_file() and text.is_file() and figure.is_file()):
        return header + "\n\\CrossCheckRanfalse\n"
    shutil.copy2(table, build / "crosscheck_table.tex")
    shutil.copy2(figure, build / "figures" / f"{CROSSCHECK_FIGURE}.pdf")
    return "\n".join([header, "\\CrossCheckRantrue",
                      rf"\FigureEntry{{14}}{{{CROSSCHECK_FIGURE}}}{{{latex_escape(CROSSCHECK_FIGURE)}}}",
                      text.read_text()]) + "\n"


# --------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--values", type=Path, required=True, help="results/<profile>/values.json")
    ap.add_argument("--figures", type=Path, required=True, help="folder with figNN_*.pdf")
    ap.add_argument("--profiles", type=Path, required=True, help="folder with <profile>.toml")
    ap.add_argument("--profile", required=True, help="profile the numbers come from")
    ap.add_argument("--build", type=Path, required=True, help="output folder")
    return ap.parse_args(argv)


def check_paper_numbers(rows: dict) -> None:
    """ValueError unless the comparison rows were made from the paper's numbers
    as pipeline/values/paper_numbers.toml states them now (same tables, order,
    label, place and entries)."""
    numbers = load_paper_numbers()
    stale = list(rows) != list(numbers) or any(
        (row["label"], row["where"], row["paper"])
        != (numbers[key]["label"], numbers[key]["where"],
            {k: numbers[key][k] for k in PAPER_FIELDS if k in numbers[key]})
        for key, row in rows.items())
    if stale:
        raise ValueError("values.json compares with other paper numbers than "
                         "pipeline/values/paper_numbers.toml: rerun `python3 -m pipeline values`")


def generate(args: argparse.Namespace) -> int:
    """Write every generated input; 2 if values.json is unreadable, of
    another profile, or lacks a key the write-up needs, or a figure is missing."""
    build: Path = args.build
    build.mkdir(parents=True, exist_ok=True)
    try:
        values = json.loads(args.values.read_text())
        values_schema.validate(values)
        if values["profile"] != args.profile:
            raise ValueError(f"{args.values} was made from profile {values['profile']!r}, "
                             f"not {args.profile!r}")
        rows = at(values, "paper_comparison", "rows")
        check_paper_numbers(rows)
        cells = {key: comparison_cells(row) for key, row in rows.items()}
        files = {
            "variables.tex": variables_tex(values, cells),
            "comparison_table.tex": comparison_table(cells, rows, args.profile),
            "fits_table.tex": fits_table(values),
            "steadiness_table.tex": steadiness_table(values),
            "layer_errors_table.tex": layer_errors_table(values),
            "model_table.tex": model_table(values),
            "calibration_table.tex": calibration_table(values),
            "fluidity_table.tex": fluidity_table(values),
            "profiles_table.tex": profiles_table(args.profiles, args.profile),
            "provenance.tex": provenance(args.profile, values),
            "figures_list.tex": collect_figures(args.figures, build),
        }
        files["crosscheck_inputs.tex"] = crosscheck_inputs(
            args.values.parent.parent / "crosscheck", args.figures.parent / "crosscheck", build)
    except ValidationError as exc:
        print(f"make_variables: error: {args.values} does not follow "
              f"pipeline/values/values.schema.json at {values_schema.violation(exc)}",
              file=sys.stderr)
        return 2
    except (OSError, ValueError, KeyError) as exc:
        print(f"make_variables: error: {exc}", file=sys.stderr)
        return 2
    for name, text in files.items():
        (build / name).write_text(text)
    return 0


def main(argv: list[str] | None = None) -> int:
    return generate(parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
