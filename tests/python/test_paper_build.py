"""The write-up builds from generated inputs, and refuses to build wrongly.

* unit tests of paper/texformat.py and paper/make_variables.py (macro
  names, number formatting, comparison cells, generic TOML table) -- fast,
  no LaTeX;
* a full build from the values.json that `pipeline values` writes for the
  synthetic tables (``synthetic_stage``) and blank figure PDFs named by
  figures.FIGURES;
* the build fails (non-zero exit) when a figure or a value is missing and
  when a \\ref is undefined;
* a build from the smoke pipeline: `pipeline values` and `figures` on the
  `smoke_results` fixture, then the paper.

The LaTeX builds need latexmk and pdflatex (Debian texlive packages).
"""
from __future__ import annotations

import ast
import copy
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import run_module
from figures import FIGURES
from paper import build_paper, make_variables as mv, texformat as tf
from paper.profiles_table import profiles_table

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "paper"

needs_latex = pytest.mark.skipif(shutil.which("latexmk") is None or shutil.which("pdflatex") is None,
                                 reason="latexmk/pdflatex not installed (make setup)")


def blank_figures(folder: Path, names=FIGURES) -> Path:
    """Tiny valid PDFs with the figure file names (matplotlib, Agg)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(4, 3))
    for name in names:
        ax.clear()
        ax.text(0.5, 0.5, name, ha="center", va="center")
        fig.savefig(folder / f"{name}.pdf")
    plt.close(fig)
    return folder


def build(tmp: Path, values: Path, figures: Path, profile="synthetic",
          tex=None) -> subprocess.CompletedProcess:
    args = ["--values", values, "--figures", figures, "--profiles", REPO / "pipeline" / "profiles",
            "--profile", profile, "--build", tmp / "build"]
    return run_module("paper.build_paper", *args, *(["--tex", tex] if tex else []))


@pytest.fixture(scope="module")
def synthetic_inputs(synthetic_stage, tmp_path_factory):
    root, _, _ = synthetic_stage
    figs = blank_figures(tmp_path_factory.mktemp("paper_inputs") / "figs")
    return root / "synthetic" / "values.json", figs


# --------------------------------------------------------------------------
# unit tests (no LaTeX)
# --------------------------------------------------------------------------
def test_macro_names_are_letters_only():
    assert tf.macro_name(("A", "k_lo", "mean")) == "ValAKLoMean"
    assert tf.macro_name(("materials", "0.1", "mu_crit")) == "ValMaterialsZeroPointOneMuCrit"
    assert tf.macro_name(("r2_lo",)) == "ValRTwoLo"
    assert tf.macro_name(("x", 12)) == "ValXItemOneTwo"
    assert tf.macro_name(("mu_crit_0.5",), prefix="Cmp") == "CmpMuCritZeroPointFive"


@pytest.mark.parametrize("mean, err, expect", [
    (0.27512, 0.0021, r"0.2751 \pm 0.0021"),
    (0.27512, 0.0031, r"0.275 \pm 0.003"),
    (0.27512, 0.0061, r"0.275 \pm 0.006"),
    (0.27512, 0.0296, r"0.28 \pm 0.03"),
    (1234.5, 56.0, r"1230 \pm 60"),
    (5.8e-4, 1.1e-4, r"0.00058 \pm 0.00011"),
    (5.8e-5, 1.1e-5, r"(5.8 \pm 1.1)\times 10^{-5}"),
    (-0.00004, 0.002, r"0.0000 \pm 0.0020"),
    (0.5, None, "0.5"),
])
def test_value_with_error_formatting(mean, err, expect):
    assert tf.fmt_pm(mean, err)[2] == expect


def test_plain_number_formatting():
    assert tf.fmt_value(0.264) == "0.264"
    assert tf.fmt_value(5e-4) == r"5\times 10^{-4}"
    assert tf.fmt_value(1e-5) == "10^{-5}"
    assert tf.fmt_value(5000) == "5000"
    assert tf.fmt_value(None) == tf.NA
    assert tf.fmt_value(float("nan")) == tf.NA
    # an error {"absent": why} prints the mean alone, an absent value n/a; a null
    # (which values.json never has: the schema refuses it) is not typeset
    assert tf.value_tex({"mean": 0.31, "err": {"absent": "nominal only"}}) == r"\ensuremath{0.310}"
    assert tf.value_tex({"absent": "no calibration"}) == tf.NA
    with pytest.raises(TypeError):
        tf.value_tex({"mean": 0.31, "err": None})
    assert tf.value_tex(True) == "yes" and tf.value_tex("cos") == "cos"


def test_variables_come_from_plain_key_paths(synthetic_stage):
    _, values, _ = synthetic_stage
    cells = {k: mv.comparison_cells(r) for k, r in values["paper_comparison"]["rows"].items()}
    text = mv.variables_tex(values, cells)
    mu = values["systems"]["C"]["mu_eff"]
    assert (r"\newcommand{\MuEffC}{\ensuremath{" + tf.fmt_pm(mu["mean"], mu["err"])[2] + "}}") in text
    assert r"\newcommand{\ShapeLoA}{cos}" in text
    crit = values["materials"]["0.2"]["mu_crit"]
    assert tf.fmt_pm(crit["mean"], crit["err"])[2] in text.split(r"\MuCritZeroPointTwo}")[1].split("\n")[0]
    names = re.findall(r"\\newcommand\{\\([^}]*)\}", text)
    assert all(re.fullmatch("[A-Za-z]+", n) for n in names)
    assert len(names) == len(set(names))
    used = set(re.findall(r"\\([A-Z][A-Za-z]+)", "".join(
        p.read_text() for p in (PAPER / "sections").glob("*.tex"))))
    generated = set(names) | {"ProfileName", "GitDescribe", "BuildDate", "RunCount", "RunWallHours",
                              "RunMaxOverlap", "RunMeanSweeps", "RunSimulatorVersions",
                              "RunOrderedCount", "RunOrderedQSix", "RunOrderedSystemsCount",
                              "RunBondFactor", "RunNearCutCount", "RunNearCutList",
                              "ValuesOrigin", "ValuesProfile"}
    wanted = {n for n in used if n.startswith(("MuEff", "MuCrit", "Cmp", "Model", "Cfg", "Run",
                                              "Phi", "Naive", "Strain", "Slope"))}
    own = set(re.findall(r"\\(?:newcommand|DeclareRobustCommand)\{?\\([A-Za-z]+)",
                         (PAPER / "reproduction.tex").read_text()))
    assert wanted <= generated | own | {"Phi"}, wanted - generated   # \Phi: LaTeX's Greek


def test_the_run_counts_and_constants_are_typeset_from_values(synthetic_stage):
    """The write-up counts nothing and imports no constant: changing the
    numbers in values.json changes the macros, and paper/ imports of pipeline/
    only the schema check and the paper's numbers."""
    _, values, _ = synthetic_stage
    edited = copy.deepcopy(values)
    edited["runs"].update(n_ordered=7, n_ordered_systems=3, n_near_cut=2, bond_factor=1.5,
                          ordered_q6=0.35)
    edited["runs"]["config_values"]["output.layers"] = [30, 40, 50]
    edited["runs"]["config_span"]["output.layers"] = {"min": 20, "max": 60}
    prov = mv.provenance("synthetic", edited)
    for name, body in (("RunOrderedCount", "7"), ("RunOrderedSystemsCount", "3"),
                       ("RunNearCutCount", "2"), ("RunBondFactor", "1.5"),
                       ("RunOrderedQSix", "0.35")):
        assert rf"\newcommand{{\{name}}}{{{body}}}" in prov
    text = mv.variables_tex(edited, {})
    assert r"\newcommand{\CfgOutputLayers}{\ensuremath{20\ldots 60}}" in text
    imported = set()
    for module in PAPER.glob("*.py"):
        for node in ast.walk(ast.parse(module.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pipeline"):
                imported |= {f"{node.module}.{a.name}" for a in node.names}
    assert imported == {"pipeline.values.schema", "pipeline.values.paper_comparison.PAPER_FIELDS",
                        "pipeline.values.paper_comparison.load_paper_numbers"}


def test_a_missing_key_is_an_error_not_na(synthetic_stage):
    _, values, _ = synthetic_stage
    broken = copy.deepcopy(values)
    del broken["systems"]["B"]["mu_eff"]
    with pytest.raises(KeyError, match="systems/B/mu_eff"):
        mv.variables_tex(broken, {})


def test_comparison_cells_and_verdicts(synthetic_stage):
    _, values, _ = synthetic_stage
    rows = values["paper_comparison"]["rows"]
    cells = {k: mv.comparison_cells(r) for k, r in rows.items()}
    z = rows["mu_eff_A"]["z"]
    assert cells["mu_eff_A"]["sigma"] == f"{z:.1f}"
    assert cells["mu_eff_A"]["verdict"].startswith("consistent" if z <= 2 else "differs")
    assert cells["szz_weakening_large_mu"]["ours"].endswith(r"\,\%}")
    assert cells["phi_order_A"]["verdict"].startswith("same sign")
    assert cells["mu_crit_0.1"]["paper"] == r"\ensuremath{\approx 0.264}"
    table = mv.comparison_table(cells, rows, "synthetic")
    assert table.count(r"\\") == len(rows) + 1        # header + one row each


def test_text_is_escaped_for_pdflatex():
    out = tf.latex_escape("\u03bc_eff \u2264 1\n\n\u03b3\u0307 & 5% \u4e2d")
    assert out == (r"\ensuremath{\mu}\_eff \ensuremath{\le} 1  \ensuremath{\gamma} \& 5\% [U+4E2D]")
    assert all(ord(c) < 128 for c in out) and "\n" not in out


def test_profiles_table_is_generic(tmp_path):
    (tmp_path / "quick.toml").write_text(
        '[profile]\ndescription = "a_b"\n[sets.inertia]\ngrains = 400\n'
        'inertia = [1e-4, 2e-4]\n[[runs]]\nx = 1\n')
    (tmp_path / "smoke.toml").write_text('[sets.inertia]\ngrains = 8\nextra = true\n')
    tex = profiles_table(tmp_path, "quick")
    assert tex.index(r"\texttt{smoke}") < tex.index(r"\texttt{quick}")   # smoke, quick, paper
    assert r"[sets.inertia]" in tex and r"a\_b" in tex and r"[runs[0]]" in tex
    assert "--" in tex                       # key missing from one profile
    assert r"\label{tab:profiles}" in tex
    empty = profiles_table(tmp_path / "nowhere", "quick")
    assert r"\label{tab:profiles}" in empty


def test_check_log_patterns(tmp_path):
    log = tmp_path / "x.log"
    log.write_text("LaTeX Warning: Reference `fig:nothing' on page 3 undefined on input line 7.\n")
    assert build_paper.check_log(log)
    log.write_text("LaTeX Warning: Citation `Nob\nody' on page 1 undefined on input line 2.\n")
    assert build_paper.check_log(log)
    log.write_text("Output written on x.pdf (3 pages).\n")
    assert not build_paper.check_log(log)


# --------------------------------------------------------------------------
# LaTeX builds
# --------------------------------------------------------------------------
@needs_latex
def test_build_from_synthetic_inputs(tmp_path, synthetic_inputs):
    values, figs = synthetic_inputs
    proc = build(tmp_path, values, figs)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    pdf = tmp_path / "build" / "reproduction.pdf"
    assert pdf.is_file() and pdf.stat().st_size > 10_000
    b = tmp_path / "build"
    for name in ("variables.tex", "profiles_table.tex", "comparison_table.tex",
                 "provenance.tex", "figures_list.tex", "fits_table.tex", "model_table.tex"):
        assert (b / name).is_file(), name
    assert sorted(p.stem for p in (b / "figures").glob("fig??_*.pdf")) == sorted(FIGURES)
    listing = (b / "figures_list.tex").read_text()
    for name in FIGURES:
        assert rf"\FigureEntry{{{name[3:5]}}}{{{name}}}" in listing
    prov = (b / "provenance.tex").read_text()
    assert r"\newcommand{\ProfileName}{\texttt{synthetic}}" in prov
    assert r"\GitDescribe" in prov
    log = (b / "reproduction.log").read_text(errors="replace")
    assert "undefined" not in log.replace("undefined on input line", "")  # belt and braces
    if shutil.which("pdftotext"):
        text = subprocess.run(["pdftotext", str(pdf), "-"], capture_output=True,
                              text=True).stdout.replace("-\n", "")
        assert "synthetic" in text and f"{FIGURES[-1]}.py" in text


def test_values_from_another_profile_are_refused(tmp_path, synthetic_inputs):
    values, figs = synthetic_inputs
    args = mv.parse_args(["--values", str(values), "--figures", str(figs), "--profiles",
                          str(REPO / "pipeline" / "profiles"), "--profile", "paper",
                          "--build", str(tmp_path / "build")])
    assert mv.generate(args) == 2


def test_build_fails_when_a_figure_is_missing(tmp_path, synthetic_inputs):
    values, figs = synthetic_inputs
    partial = tmp_path / "figs"
    partial.mkdir()
    for f in figs.glob("*.pdf"):
        if not f.name.startswith("fig07_"):
            shutil.copy(f, partial / f.name)
    proc = build(tmp_path, values, partial)
    assert proc.returncode == 2
    assert "fig07" in proc.stderr
    assert not (tmp_path / "build" / "reproduction.pdf").exists()


def test_build_fails_when_a_value_is_missing(tmp_path, synthetic_inputs):
    values, figs = synthetic_inputs
    broken = json.loads(values.read_text())
    del broken["model"]["calibrations"]["all"]["ell_over_d"]
    path = tmp_path / "values.json"
    path.write_text(json.dumps(broken))
    proc = build(tmp_path, path, figs)
    assert proc.returncode == 2
    # the schema check before typesetting names the object and the key, in one line
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "$.model.calibrations.all" in lines[0] and "'ell_over_d'" in lines[0]


@needs_latex
def test_build_fails_on_an_undefined_reference(tmp_path, synthetic_inputs):
    values, figs = synthetic_inputs
    tex = (PAPER / "reproduction.tex").read_text()
    broken = tmp_path / "src" / "reproduction.tex"
    broken.parent.mkdir()
    broken.write_text(tex.replace(r"\end{document}",
                                  r"See Section~\ref{sec:does-not-exist}." "\n" r"\end{document}"))
    proc = build(tmp_path, values, figs, tex=broken)
    assert proc.returncode == 3, proc.stderr
    assert "sec:does-not-exist" in proc.stderr


@needs_latex
def test_build_from_smoke_pipeline(tmp_path, smoke_results):
    """End to end: smoke results -> values -> figures -> the write-up."""
    proc = run_module("pipeline", "values", "--profile", "smoke", "--results", smoke_results)
    assert proc.returncode == 0, proc.stderr
    figs = tmp_path / "figs"
    proc = run_module("figures", "--results", smoke_results, "--profile", "smoke", "--out", figs)
    assert proc.returncode == 0, proc.stderr
    proc = build(tmp_path, smoke_results / "smoke" / "values.json", figs, profile="smoke")
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert (tmp_path / "build" / "reproduction.pdf").is_file()
    prov = (tmp_path / "build" / "provenance.tex").read_text()
    assert r"\newcommand{\ProfileName}{\texttt{smoke}}" in prov
    assert r"\newcommand{\RunCount}{18}" in prov
