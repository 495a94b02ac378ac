"""`python3 -m figures` draws fig01–fig13 from the tables and values.json
(synthetic and smoke), and stops with one line when an input is missing; what
the figures draw: the plotted points are the rows of the tables, the guide
lines the numbers of values.json (in-process, synthetic tables)."""
import csv
import importlib
import json

import numpy as np
import pytest

from conftest import run_module
from figures import FIGURES
from figures.common import Context
from pipeline.analysis.tables import load_tables
from synthetic_tables import write_synthetic_results

EXPECTED_FILES = [f"{name}.{ext}" for name in FIGURES for ext in ("pdf", "png")]


def run_figures(results, profile, out, *extra):
    return run_module("figures", "--results", results, "--profile", profile, "--out", out, *extra)


def check_outputs(out):
    assert [n[:5] for n in FIGURES] == [f"fig{i:02d}" for i in range(1, 14)]
    for name in EXPECTED_FILES:
        path = out / name
        assert path.is_file(), f"{name} not written"
        assert path.stat().st_size > 1000, f"{name} is (nearly) empty"
    assert not (out / "values.json").exists()     # figures only draw


def test_every_figure_from_synthetic_tables(synthetic_stage):
    _, _, figs = synthetic_stage
    check_outputs(figs)


def test_pdfs_are_reproducible(synthetic_stage, tmp_path):
    """No time stamp in any PDF (fig12 included), and fig09 drawn twice gives
    the same bytes. fig12's bytes are not compared: in one of about eight
    full test runs (2026-12-22) its second drawing differed from the first in
    one byte of a compressed stream, for a cause not yet found (the same
    tables drawn seven more times, under four hash seeds, all or only fig09
    and fig12, gave identical files)."""
    root, _, figs = synthetic_stage
    result = run_figures(root, "synthetic", tmp_path, "--only", "fig09", "--only", "fig12")
    assert result.returncode == 0, result.stderr
    name = "fig09_shear_profile_AC.pdf"
    assert (tmp_path / name).read_bytes() == (figs / name).read_bytes(), name
    for name in ("fig09_shear_profile_AC.pdf", "fig12_model_vs_simulation.pdf"):
        assert b"CreationDate" not in (tmp_path / name).read_bytes()


def test_fig01_draws_the_force_network_from_contacts_csv(synthetic_stage, tmp_path):
    """fig01 (b) draws the contacts of tables/contacts.csv near the cut plane."""
    root, _, _ = synthetic_stage
    result = run_figures(root, "synthetic", tmp_path, "--only", "fig01")
    assert result.returncode == 0, result.stderr
    notes = [line for line in result.stdout.splitlines() if "contacts drawn" in line]
    assert len(notes) == 1, result.stdout
    drawn, _, total = notes[0].split("fig01: ")[1].split()[:3]
    with (root / "synthetic" / "tables" / "contacts.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    assert int(total) == len(rows) and 0 < int(drawn) < len(rows)


def test_missing_values_json_is_one_line_and_exit_2(tmp_path):
    root = write_synthetic_results(tmp_path / "res")
    result = run_figures(root, "synthetic", tmp_path / "out")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "values.json" in lines[0] and "pipeline values" in lines[0]


@pytest.mark.parametrize("victim", ["inertia.csv", "profile_B.csv", "critical.json",
                                    "snapshot.json", "provenance.json", "contacts.csv"])
def test_missing_table_is_one_line_and_exit_2(tmp_path, synthetic_stage, victim):
    root, values, _ = synthetic_stage
    copy = write_synthetic_results(tmp_path / "res")
    (copy / "synthetic" / "values.json").write_text(json.dumps(values))
    (copy / "synthetic" / "tables" / victim).unlink()
    result = run_figures(copy, "synthetic", tmp_path / "out")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and victim in lines[0]


def test_missing_column_is_one_line_and_exit_2(tmp_path, synthetic_stage):
    _, values, _ = synthetic_stage
    root = write_synthetic_results(tmp_path / "res")
    (root / "synthetic" / "values.json").write_text(json.dumps(values))
    path = root / "synthetic" / "tables" / "friction.csv"
    rows = list(csv.reader(path.open()))
    drop = rows[0].index("mu_eff")
    path.write_text("\n".join(",".join(r[:drop] + r[drop + 1:]) for r in rows) + "\n")
    result = run_figures(root, "synthetic", tmp_path / "out")
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert "friction.csv" in result.stderr and "mu_eff" in result.stderr


def test_smoke_profile(smoke_results, tmp_path):
    """The values stage and the figures on the real (tiny) smoke-profile tables."""
    result = run_module("pipeline", "values", "--profile", "smoke", "--results", smoke_results)
    assert result.returncode == 0, result.stderr
    result = run_figures(smoke_results, "smoke", tmp_path / "smoke-figures")
    assert result.returncode == 0, result.stderr
    check_outputs(tmp_path / "smoke-figures")


# ------------------------------------------------------------ what is drawn
def drawn(monkeypatch, root, values, name):
    """The matplotlib figure `figures.<name>.plot` makes (captured instead of saved)."""
    module = importlib.import_module(f"figures.{name}")
    captured = []
    monkeypatch.setattr(module, "save", lambda fig, out, nm: captured.append(fig) or [])
    module.plot(Context(tables=load_tables(root, "synthetic"), values=values), None)
    assert len(captured) == 1
    return captured[0]


def marker_points(ax):
    """[(label, (x, y))] of the errorbar series of an axes."""
    return [(str(c.get_label()), (np.asarray(c.lines[0].get_xdata(), float),
                                  np.asarray(c.lines[0].get_ydata(), float)))
            for c in ax.containers]


@pytest.mark.parametrize("name, column, crit", [
    ("fig02_solid_fraction_vs_inertia", "phi", "phi_crit"),
    ("fig03_effective_friction_vs_inertia", "mu_eff", "mu_crit")])
def test_inertia_figures_plot_every_run_and_the_limit(synthetic_stage, monkeypatch,
                                                      name, column, crit):
    root, values, _ = synthetic_stage
    fig = drawn(monkeypatch, root, values, name)
    ax = fig.axes[0]
    table = load_tables(root, "synthetic").inertia
    kinds = np.char.strip(table["kind"].astype(str))
    points = dict(marker_points(ax))
    for label, kind in (("shear-rate series", kinds == "series"),
                        (r"random $\rho$, $p$, $\Delta t$", kinds != "series")):
        x, y = points[label]
        assert sorted(x) == pytest.approx(sorted(table.get("inertia")[kind]))
        assert sorted(y) == pytest.approx(sorted(table.get(column)[kind]))
    limit = values["inertia_sweep"][crit]["mean"]
    flat = [line for line in ax.get_lines()
            if len(set(line.get_ydata())) == 1 and line.get_ydata()[0] == pytest.approx(limit)]
    assert len(flat) == 1, f"no horizontal line at {crit} = {limit}"


def test_friction_figure_plots_every_run_and_the_limits(synthetic_stage, monkeypatch):
    root, values, _ = synthetic_stage
    fig = drawn(monkeypatch, root, values, "fig06_effective_friction_vs_friction")
    friction = load_tables(root, "synthetic").friction
    dispersity = np.char.strip(friction["dispersity"].astype(str))
    points = marker_points(fig.axes[0])
    for d, word in (("poly", "polydisperse"), ("mono", "monodisperse")):
        (x, y), = [xy for label, xy in points if label.startswith(word)]
        assert sorted(x) == pytest.approx(sorted(friction.get("friction")[dispersity == d]))
        assert sorted(y) == pytest.approx(sorted(friction.get("mu_eff")[dispersity == d]))
    limits = {(e["friction"], e["mu_crit"]["mean"])
              for e in [*values["materials"].values(), values["inertia_sweep"]]}
    crosses = [(float(x[0]), float(y[0])) for label, (x, y) in points
               if not label.startswith(("polydisperse", "monodisperse"))]
    assert len(crosses) >= len(values["materials"])
    for cross in crosses:
        assert any(cross == pytest.approx(limit) for limit in limits), cross
