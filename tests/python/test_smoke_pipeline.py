"""The smoke profile end to end with the real simulator (via `smoke_results`)."""
import csv
import json
import math

import pytest

from conftest import REAL_BINARY, run_pipeline
from pipeline.analysis import stage as analysis
from pipeline.run import runsets
from pipeline.run.profile import load_profile

PROFILE = load_profile("smoke")
RUNS = runsets.expand(PROFILE)


def read_table(tables, name):
    with open(tables / name, newline="") as stream:
        return list(csv.DictReader(stream))


@pytest.fixture(scope="module")
def tables(smoke_results):
    return smoke_results / "smoke" / "tables"


@pytest.mark.parametrize("set_name", sorted(analysis.TABLE_NAMES))
def test_one_row_per_run_with_inputs_and_measured_values(tables, set_name):
    rows = read_table(tables, analysis.TABLE_NAMES[set_name])
    assert len(rows) == sum(run.set_name == set_name for run in RUNS)
    expected = set(analysis.INPUT_COLUMNS[set_name]) | {"run_dir"} | set(analysis.summary_columns())
    assert expected <= set(rows[0])
    for row in rows:
        phi, mu = float(row["phi"]), float(row["mu_eff"])
        assert 0.4 < phi < 0.75, row["run_dir"]
        assert 0.0 < mu < 1.5, row["run_dir"]
        for name in analysis.MEASURED_WITH_ERRORS:
            assert math.isfinite(float(row[name])) and float(row[f"{name}_err"]) >= 0
        assert float(row["inertia"]) == pytest.approx(float(row["inertia_target"]), rel=0.2)
        assert float(row["Lx"]) > 0 and float(row["Ly"]) > 0 and float(row["Lz"]) > 0
        assert (tables.parent / row["run_dir"] / "summary.json").is_file()


def test_inertia_table_has_series_and_random_combos(tables):
    kinds = [row["kind"] for row in read_table(tables, "inertia.csv")]
    assert kinds.count("series") == 3 and kinds.count("random") == 2


def test_system_profiles_and_snapshot(tables):
    for system in "ABC":
        rows = read_table(tables, f"profile_{system}.csv")
        assert len(rows) == PROFILE.sets["systems"]["layers"]
        assert {"y", "y_frac", "vx", "shear_rate_ratio", "phi", "tau", "syy", "friction"} <= set(rows[0])
        # per-layer standard errors from block averages over time
        for name in ("vx", "shear_rate_ratio", "phi", "tau", "syy"):
            errs = [float(row[f"{name}_err"]) for row in rows]
            assert all(math.isfinite(e) and e > 0 for e in errs), (system, name)
        assert {float(row["friction"]) for row in rows} == {
            PROFILE.sets["systems"]["variants"][system]["friction"],
            PROFILE.sets["systems"]["variants"][system]["friction_upper"]}
    info = json.loads((tables / "snapshot.json").read_text())
    assert len(info["final_box"]) == 3 and math.isfinite(info["shear_offset"])
    grains = read_table(tables, "snapshot.csv")
    assert len(grains) == info["n_grains"]
    assert {"x", "y", "z", "radius", "vx"} <= set(grains[0])
    # the contacts of the snapshot's frame (the run's final frame)
    contacts = read_table(tables, "contacts.csv")
    assert len(contacts) > info["n_grains"]  # ~ 2 force-carrying contacts per grain at least
    assert {row["frame"] for row in contacts} == {str(info["contacts_frame"])}
    run_dir = tables.parent / info["run_dir"]
    frames = (run_dir / "trajectory.xyz").read_text().count("Lattice=")
    assert info["contacts_frame"] == frames - 1
    assert all(0 <= int(row["i"]) < info["n_grains"] and float(row["fn"]) > 0 for row in contacts)


def test_critical_json(tables):
    critical = json.loads((tables / "critical.json").read_text())
    assert set(critical["materials"]) == {"0.1", "0.2", "0.5"}
    entries = list(critical["materials"].values()) + [critical["inertia_sweep"]]
    for entry in entries:
        for name in ("phi_crit", "mu_crit", "sxx_syy_crit", "szz_syy_crit", "slope_phi", "slope_mu"):
            assert math.isfinite(entry[name]["mean"]) and entry[name]["err"] >= 0, name
        assert 0.4 < entry["phi_crit"]["mean"] < 0.75
        assert entry["n_fit_points"] >= 2 and entry["fit_I_max"] > 0
        assert len(entry["fit_runs"]) == entry["n_fit_points"]
        assert set(entry["reduced_chi2"]) == {"phi_crit", "mu_crit", "sxx_syy_crit", "szz_syy_crit"}
    assert critical["materials"]["0.5"]["dispersity"] == "mono"
    assert critical["inertia_sweep"]["friction"] == 0.2


def test_provenance_lists_the_runs_and_their_numerics(tables):
    prov = json.loads((tables / "provenance.json").read_text())
    assert len(prov["runs"]) == len(RUNS) and prov["missing_runs"] == 0
    assert PROFILE.sets["systems"]["layers"] in prov["config_values"]["output.layers"]
    assert all(isinstance(v, list) and v for v in prov["config_values"].values())


def test_second_invocation_is_cached(smoke_results):
    status = run_pipeline("status", "--profile", "smoke", "--binary", REAL_BINARY,
                          "--results", smoke_results)
    assert status.returncode == 0, status.stderr
    assert f"{len(RUNS)} runs of profile smoke" in status.stdout
    assert f"{len(RUNS)} done" in status.stdout and "missing" not in status.stdout
