"""The write-up builds from generated inputs, and refuses to build wrongly.

* unit tests of paper/make_variables.py (macro names, number formatting,
  lookups, generic TOML table) -- fast, no LaTeX;
* a full build from a synthetic values.json and blank figure PDFs;
* the build fails (non-zero exit) when a figure is missing and when a \\ref
  is undefined;
* a build from the smoke pipeline: `python3 -m figures` on the
  `smoke_results` fixture (tests/python/conftest.py), then the paper.

The LaTeX builds need latexmk and pdflatex (Debian texlive packages).
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PAPER = REPO / "paper"
PYTHON = "/usr/bin/python3"
sys.path.insert(0, str(PAPER))

import make_variables as mv  # noqa: E402

FIGURE_NAMES = ("fig01_shear_cell", "fig02_phi_inertia", "fig03_mueff_inertia",
                "fig04_normal_stress_inertia", "fig05_phi_friction",
                "fig06_mueff_friction", "fig07_normal_stress_friction",
                "fig08_schematic", "fig09_profiles_AC", "fig10_profiles_AB",
                "fig11_phi_profile_A", "fig12_nonlocal_model")

needs_latex = pytest.mark.skipif(shutil.which("latexmk") is None or shutil.which("pdflatex") is None,
                                 reason="latexmk/pdflatex not installed (make setup)")


# --------------------------------------------------------------------------
# synthetic inputs
# --------------------------------------------------------------------------
def rec(mean, err):
    return {"mean": mean, "err": err}


def synthetic_values(profile="quick") -> dict:
    """A values.json in the layout of figures/values.py, numbers invented."""
    materials = {m: {"phi_crit": rec(p, 0.002), "mu_crit": rec(mc, 0.003),
                     "friction": float(m), "dispersity": "mono"}
                 for m, p, mc in (("0.1", 0.60, 0.266), ("0.2", 0.59, 0.31),
                                  ("0.5", 0.575, 0.35))}
    systems = {}
    for s, up, yi, mu in (("A", 0.2, 0.5, 0.276), ("B", 0.2, 0.7, 0.274), ("C", 0.5, 0.5, 0.279)):
        systems[s] = {"friction_lower": 0.1, "friction_upper": up, "interface": yi,
                      "inertia": 2e-3, "Ly": 60.0,
                      "k_lo": rec(0.051, 0.004), "k_up": rec(0.043, 0.006),
                      "A_lo": rec(1.21, 0.02), "A_up": rec(0.55, 0.03),
                      "A_lo_over_A_up": rec(2.2, 0.13), "mu_eff": rec(mu, 0.002),
                      "r2_lo": 0.991, "r2_up": 0.962, "chi2red_lo": 1.1, "chi2red_up": 1.4,
                      "skip_layers": 1,
                      "mu_eff_minus_mu_crit_lower": rec(mu - 0.266, 0.004),
                      "mu_eff_minus_mu_crit_upper": rec(mu - (0.31 if up == 0.2 else 0.35), 0.004)}
    model_systems = {
        s: {"prediction": {"mu_eff": rec(0.277, 0.003), "k_lo": rec(0.05, 0.01),
                           "k_up": rec(0.045, 0.01), "A_lo_over_A_up": rec(2.0, 0.3)},
            "prediction_calib_A": {"mu_eff": rec(0.276, 0.003), "k_lo": rec(0.05, 0.01),
                                   "k_up": rec(0.045, 0.01), "A_lo_over_A_up": rec(2.0, 0.3)},
            "prediction_calib_all": {"mu_eff": rec(0.277, 0.003), "k_lo": rec(0.05, 0.01),
                                     "k_up": rec(0.045, 0.01), "A_lo_over_A_up": rec(2.0, 0.3)},
            "lever_rule_mu_eff": rec(0.281, 0.002), "strain_fraction_lower": 0.7,
            "mu_eff_window": {"lower": 0.266, "upper": 0.288},
            "notes": ""}
        for s in "ABC"}
    return {
        "profile": profile,
        "generated_from": {"results": "/tmp/results", "profile": profile,
                           "program": "synthetic test values"},
        "skip_layers": 1,
        "systems": systems,
        "systems_mu_eff": {"mean": 0.276, "spread": 0.005, "n": 3},
        "materials": materials,
        "inertia_sweep": {"phi_crit": rec(0.5931, 0.0008), "mu_crit": rec(0.3112, 0.0021),
                          "sxx_syy_crit": rec(1.003, 0.004), "szz_syy_crit": rec(0.905, 0.005),
                          "slope_phi": rec(-1.9, 0.2), "slope_mu": rec(1.15, 0.1)},
        "inertia_runs": {"n_series": 9, "n_random": 6},
        "normal_stress": {
            "inertia_sweep": {"sxx_syy_crit": rec(1.003, 0.004), "szz_syy_crit": rec(0.905, 0.005),
                              "szz_weakening": rec(0.095, 0.005)},
            "friction_sweep": {"poly": {
                "largest_friction": {"friction": 1.0, "szz_weakening": rec(0.137, 0.006)},
                "smallest_friction": {"friction": 0.0, "szz_weakening": rec(0.031, 0.004)}}}},
        "friction_sweep_excess": {"poly": {"mean": rec(0.0058, 0.0011),
                                           "slope_times_inertia": rec(0.0060, 0.0005),
                                           "inertia": 5.2e-3}},
        "poly_vs_mono": {"phi": {"max_abs_difference": 0.0021},
                         "mu_eff": {"max_abs_difference": 0.004}},
        "friction_sweep_phi_span": {"phi_min": 0.557, "phi_max": 0.641,
                                    "friction_min": 0.0, "friction_max": 1.0},
        "phi_profile_A": {"lower": {"phi": rec(0.5952, 0.0004), "phi_crit": rec(0.60, 0.002),
                                    "phi_minus_phi_crit": rec(-0.0048, 0.002)},
                          "upper": {"phi": rec(0.5985, 0.0005), "phi_crit": rec(0.59, 0.002),
                                    "phi_minus_phi_crit": rec(0.0085, 0.002)},
                          "order_reversed": True},
        "naive": {"tau": 0.2701, "inertia_lower": 4e-3, "strain_ratio_lower": 2.0},
        "long_list": list(range(50)),
        "notes": "synthetic: \u03bc_eff \u2264 0.3,\n\n\u03b3\u0307 \u2014 50% & more \u4e2d",
        "model": {"model": "ell^2 g'' = (mu_crit(y) - tau) g", "diameter": 2.0,
                  "monte_carlo": {"samples": 400, "seed": 1},
                  "calibrations": {"A": {"ell": rec(12.0, 3.0), "ell_over_d": rec(6.0, 1.5),
                                         "systems_used": ["A"], "notes": ""},
                                   "all": {"ell": rec(11.0, 2.0), "ell_over_d": rec(5.5, 1.0),
                                           "systems_used": ["A", "B", "C"], "chi2": 2.5,
                                           "dof": 2, "notes": "synthetic"}},
                  "systems": model_systems,
                  "parameter_free": {s: {"k_ratio_model": rec(1.1, 0.2),
                                         "k_ratio_measured": rec(1.2, 0.2)} for s in "ABC"}},
    }


def blank_figures(folder: Path, names=FIGURE_NAMES) -> Path:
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


def build(tmp: Path, values: Path, figures: Path, profile="quick", tex=None,
          results=None) -> subprocess.CompletedProcess:
    cmd = [PYTHON, str(PAPER / "build_paper.py"), "--values", str(values),
           "--figures", str(figures), "--profiles", str(REPO / "pipeline" / "profiles"),
           "--profile", profile, "--build", str(tmp / "build")]
    if results is not None:
        cmd += ["--results", str(results)]
    if tex is not None:
        cmd += ["--tex", str(tex)]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=REPO, timeout=600)


@pytest.fixture(scope="module")
def synthetic_inputs(tmp_path_factory):
    root = tmp_path_factory.mktemp("paper_inputs")
    values = root / "values.json"
    values.write_text(json.dumps(synthetic_values()))
    figs = blank_figures(root / "figs")
    return values, figs


# --------------------------------------------------------------------------
# unit tests (no LaTeX)
# --------------------------------------------------------------------------
def test_macro_names_are_letters_only():
    assert mv.macro_name(("A", "k_lo", "mean")) == "ValAKLoMean"
    assert mv.macro_name(("materials", "0.1", "mu_crit")) == "ValMaterialsZeroPointOneMuCrit"
    assert mv.macro_name(("r2_lo",)) == "ValRTwoLo"
    assert mv.macro_name(("chi2red_up",)) == "ValChiTwoRedUp"
    assert mv.macro_name(("x", 12)) == "ValXItemOneTwo"
    assert mv.macro_name(("mu_crit_0.5",), prefix="Cmp") == "CmpMuCritZeroPointFive"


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
    assert mv.fmt_pm(mean, err)[2] == expect


def test_plain_number_formatting():
    assert mv.fmt_value(0.264) == "0.264"
    assert mv.fmt_value(5e-4) == r"5\times 10^{-4}"
    assert mv.fmt_value(1e-5) == "10^{-5}"
    assert mv.fmt_value(5000) == "5000"
    assert mv.fmt_value(None) == mv.NA
    assert mv.fmt_value(float("nan")) == mv.NA


def test_variables_flatten_and_named_lookups():
    values = synthetic_values()
    macros = mv.variables_tex(values)
    text = macros.text()
    assert r"\newcommand{\ValSystemsAKLoMean}{\ensuremath{0.051}}" in text
    assert r"\newcommand{\ValSystemsAKLo}{\ensuremath{0.051 \pm 0.004}}" in text
    assert r"\ValMaterialsZeroPointOneMuCrit}" in text
    assert r"\newcommand{\MuCritZeroPointTwo}{\ensuremath{0.310 \pm 0.003}}" in text
    assert r"\newcommand{\MuEffC}{\ensuremath{0.2790 \pm 0.0020}}" in text
    assert r"\newcommand{\ModelMuEffA}{\ensuremath{0.277 \pm 0.003}}" in text
    assert r"\ValLongListCount}{50}" in text
    names = re.findall(r"\\newcommand\{\\([^}]*)\}", text)
    assert all(re.fullmatch("[A-Za-z]+", n) for n in names)
    assert len(names) == len(set(names))


def test_missing_values_print_na_and_are_listed():
    macros = mv.variables_tex({"systems": {"A": {"mu_eff": rec(0.27, 0.01)}}})
    text = macros.text()
    assert r"\newcommand{\MuEffB}{\textit{n/a}}" in text
    assert any(m.startswith(r"\MuEffB") for m in macros.missing)
    table = mv.comparison({}, mv.load_paper_numbers(PAPER / "paper_numbers.toml"), "smoke",
                          mv.MacroFile())
    assert "n/a" in table and r"\toprule" in table


def test_comparison_rows_and_verdicts():
    numbers = mv.load_paper_numbers(PAPER / "paper_numbers.toml")
    assert numbers["mu_crit_0.1"]["value"] == pytest.approx(0.264)
    assert numbers["mu_eff_A"]["err"] == pytest.approx(0.003)
    macros = mv.MacroFile()
    table = mv.comparison(synthetic_values(), numbers, "quick", macros)
    text = macros.text()
    assert table.count(r"\\") == len(numbers) + 1        # header + one row each
    assert re.search(r"\\CmpMuEffAVerdict\}\{consistent", text)
    assert re.search(r"\\CmpSzzWeakeningLargeMuOurs\}\{\\ensuremath\{13\.7 \\pm 0\.6\\,\\%\}", text)
    assert re.search(r"\\CmpPhiOrderAVerdict\}\{same sign", text)


def test_text_is_escaped_for_pdflatex():
    out = mv.latex_escape("\u03bc_eff \u2264 1\n\n\u03b3\u0307 & 5% \u4e2d")
    assert out == (r"\ensuremath{\mu}\_eff \ensuremath{\le} 1  \ensuremath{\gamma} \& 5\% [U+4E2D]")
    assert all(ord(c) < 128 for c in out) and "\n" not in out


def test_profiles_table_is_generic(tmp_path):
    (tmp_path / "quick.toml").write_text(
        '[profile]\ndescription = "a_b"\n[sets.inertia]\ngrains = 400\n'
        'inertia = [1e-4, 2e-4]\n[[runs]]\nx = 1\n')
    (tmp_path / "smoke.toml").write_text('[sets.inertia]\ngrains = 8\nextra = true\n')
    tex = mv.profiles_table(tmp_path, "quick")
    assert tex.index(r"\texttt{smoke}") < tex.index(r"\texttt{quick}")   # smoke, quick, paper
    assert r"[sets.inertia]" in tex and r"a\_b" in tex and r"[runs[0]]" in tex
    assert "--" in tex                       # key missing from one profile
    assert r"\label{tab:profiles}" in tex
    empty = mv.profiles_table(tmp_path / "nowhere", "quick")
    assert r"\label{tab:profiles}" in empty


def test_check_log_patterns(tmp_path):
    import build_paper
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
    assert len(list((b / "figures").glob("fig??_*.pdf"))) == len(FIGURE_NAMES)
    listing = (b / "figures_list.tex").read_text()
    assert r"\FigureEntry{12}{fig12_nonlocal_model}" in listing
    prov = (b / "provenance.tex").read_text()
    assert r"\newcommand{\ProfileName}{\texttt{quick}}" in prov
    assert r"\GitDescribe" in prov
    log = (b / "reproduction.log").read_text(errors="replace")
    assert "undefined" not in log.replace("undefined on input line", "")  # belt and braces
    if shutil.which("pdftotext"):
        text = subprocess.run(["pdftotext", str(pdf), "-"], capture_output=True,
                              text=True).stdout
        assert "quick" in text and "fig12_nonlocal_model.py" in text.replace("-\n", "")


def test_values_from_another_profile_are_refused(tmp_path, synthetic_inputs):
    values, figs = synthetic_inputs
    args = mv.parse_args(["--values", str(values), "--figures", str(figs), "--profiles",
                          str(REPO / "pipeline" / "profiles"), "--profile", "paper",
                          "--build", str(tmp_path / "build")])
    assert mv.generate(args) == 2


@needs_latex
def test_build_fails_when_a_figure_is_missing(tmp_path, synthetic_inputs):
    values, figs = synthetic_inputs
    partial = tmp_path / "figs"
    partial.mkdir()
    for f in figs.glob("*.pdf"):
        if not f.name.startswith("fig07_"):
            shutil.copy(f, partial / f.name)
    proc = build(tmp_path, values, partial)
    assert proc.returncode != 0
    assert "fig07" in proc.stderr
    assert not (tmp_path / "build" / "reproduction.pdf").exists()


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
    """End to end: smoke results -> `python3 -m figures` -> the write-up."""
    figs = tmp_path / "figs"
    proc = subprocess.run([PYTHON, "-m", "figures", "--results", str(smoke_results),
                           "--profile", "smoke", "--out", str(figs)],
                          capture_output=True, text=True, cwd=REPO, timeout=900)
    assert proc.returncode == 0, proc.stderr
    assert (figs / "values.json").is_file()
    proc = build(tmp_path, figs / "values.json", figs, profile="smoke", results=smoke_results)
    assert proc.returncode == 0, proc.stderr + proc.stdout
    assert (tmp_path / "build" / "reproduction.pdf").is_file()
    prov = (tmp_path / "build" / "provenance.tex").read_text()
    assert r"\newcommand{\ProfileName}{\texttt{smoke}}" in prov
