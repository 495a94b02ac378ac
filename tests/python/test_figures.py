"""`python3 -m figures` writes every figure and every value, on synthetic
tables, on damaged tables, and on the smoke profile's real tables."""
import csv
import json
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(REPO))

from synthetic_tables import write_synthetic_results  # noqa: E402
from figures import FIGURES  # noqa: E402

EXPECTED_FILES = [f"{name}.{ext}" for name in FIGURES for ext in ("pdf", "png")]
SYSTEM_RECORDS = ("k_lo", "k_up", "A_lo", "A_up", "A_lo_over_A_up", "mu_eff")
SYSTEM_QUALITY = ("r2_lo", "r2_up", "chi2red_lo", "chi2red_up", "skip_layers")
MATERIAL_RECORDS = ("phi_crit", "mu_crit")
TOP_KEYS = ("profile", "generated_from", "systems", "materials", "inertia_sweep",
            "normal_stress", "friction_sweep_excess", "model")


def run_figures(results, profile, out, *extra):
    return subprocess.run([sys.executable, "-m", "figures", "--results", str(results),
                           "--profile", profile, "--out", str(out), *extra],
                          cwd=REPO, capture_output=True, text=True, timeout=600)


def check_outputs(out: Path, profile: str, results: Path, finite_fits=True):
    assert len(EXPECTED_FILES) == 22
    for name in EXPECTED_FILES:
        path = out / name
        assert path.is_file(), f"{name} not written"
        assert path.stat().st_size > 1000, f"{name} is (nearly) empty"
    values = json.loads((out / "values.json").read_text())
    for key in TOP_KEYS:
        assert key in values, key
    assert values["profile"] == profile
    assert values["generated_from"]["profile"] == profile
    assert values["generated_from"]["results"] == str(results)
    for s in ("A", "B", "C"):
        sv = values["systems"][s]
        for key in SYSTEM_RECORDS:
            assert set(sv[key]) == {"mean", "err"}, (s, key)
        for key in SYSTEM_QUALITY:
            assert key in sv, (s, key)
        assert sv["skip_layers"] == values["skip_layers"]
        if finite_fits:
            for key in SYSTEM_RECORDS:
                assert sv[key]["mean"] is not None, (s, key)
    assert values["materials"], "no materials"
    for entry in values["materials"].values():
        for key in MATERIAL_RECORDS:
            assert set(entry[key]) == {"mean", "err"}
    ns = values["normal_stress"]
    for key in ("sxx_syy_crit", "szz_syy_crit"):
        assert set(ns["inertia_sweep"][key]) == {"mean", "err"}
    for d, rec in ns["friction_sweep"].items():
        assert d in ("poly", "mono")
        for where in ("largest_friction", "smallest_friction"):
            assert set(rec[where]["szz_weakening"]) == {"mean", "err"}
    return values


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory):
    root = write_synthetic_results(tmp_path_factory.mktemp("synthetic-results"))
    out = tmp_path_factory.mktemp("synthetic-figures")
    result = run_figures(root, "synthetic", out)
    assert result.returncode == 0, result.stderr
    return root, out, result


def test_every_figure_and_value_on_synthetic_tables(synthetic_run):
    root, out, _ = synthetic_run
    values = check_outputs(out, "synthetic", root)
    # numbers that the synthetic tables fix
    a = values["systems"]["A"]
    assert 0.005 < a["k_lo"]["mean"] < 0.04
    assert values["phi_profile_A"]["order_reversed"] is True
    assert values["naive"]["upper_flows"] is False
    assert set(values["friction_sweep_excess"]["mono"]["by_friction"]) == {"0.1", "0.2", "0.5"}
    # the file is plain JSON (no NaN tokens)
    assert "NaN" not in (out / "values.json").read_text()


def test_model_hook_result_is_recorded(synthetic_run):
    _, out, result = synthetic_run
    values = json.loads((out / "values.json").read_text())
    model = values["model"]
    assert isinstance(model, dict) and model
    if model.get("status") == "unavailable":
        assert "model prediction skipped" in result.stdout


def test_skip_layers_option_is_recorded(tmp_path):
    root = write_synthetic_results(tmp_path / "res", n_layers=30, with_profile_errors=True)
    result = run_figures(root, "synthetic", tmp_path / "out", "--skip-layers", "2",
                         "--no-model", "--only", "fig09", "--only", "fig10")
    assert result.returncode == 0, result.stderr
    values = json.loads((tmp_path / "out" / "values.json").read_text())
    assert values["skip_layers"] == 2
    assert values["systems"]["B"]["skip_layers"] == 2
    assert values["systems"]["A"]["error_source"] == "layer errors"
    assert (tmp_path / "out" / "fig09_shear_profile_AC.png").stat().st_size > 1000


@pytest.mark.parametrize("victim", ["inertia.csv", "profile_B.csv", "critical.json",
                                    "snapshot.json", "contacts.csv"])
def test_missing_table_is_one_line_and_exit_2(tmp_path, victim):
    root = write_synthetic_results(tmp_path / "res")
    (root / "synthetic" / "tables" / victim).unlink()
    result = run_figures(root, "synthetic", tmp_path / "out")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and victim in lines[0]
    assert not (tmp_path / "out" / "values.json").exists()


def test_missing_column_is_one_line_and_exit_2(tmp_path):
    root = write_synthetic_results(tmp_path / "res")
    path = root / "synthetic" / "tables" / "friction.csv"
    rows = list(csv.reader(path.open()))
    drop = rows[0].index("mu_eff")
    path.write_text("\n".join(",".join(r[:drop] + r[drop + 1:]) for r in rows) + "\n")
    result = run_figures(root, "synthetic", tmp_path / "out")
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert "friction.csv" in result.stderr and "mu_eff" in result.stderr


def _edit_csv(path, edit):
    rows = list(csv.DictReader(path.open()))
    header = list(rows[0].keys())
    rows, header = edit(rows, header)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=header)
        w.writeheader()
        w.writerows(rows)


def test_damaged_tables_still_give_every_figure(tmp_path):
    """NaN values, missing error columns, deviations of the wrong sign, a
    profile too short to fit, unknown slopes: no crash, all files written."""
    root = write_synthetic_results(tmp_path / "res", n_layers=8)
    t = root / "synthetic" / "tables"

    def inertia(rows, header):
        rows[0]["phi"] = "nan"
        rows[1]["mu_eff"] = "0.0"  # far below mu_crit: negative deviation
        rows[2]["inertia"] = "-1"  # non-positive I on a log axis
        header = [h for h in header if h != "szz_syy_err"]
        for r in rows:
            r.pop("szz_syy_err", None)
        return rows, header

    def profile(rows, header):
        rows[3]["shear_rate_ratio"] = "nan"
        rows[5]["phi"] = ""
        return rows, header

    _edit_csv(t / "inertia.csv", inertia)
    _edit_csv(t / "profile_B.csv", profile)
    crit = json.loads((t / "critical.json").read_text())
    crit["inertia_sweep"]["slope_phi"] = {"mean": None, "err": None}
    crit["inertia_sweep"]["mu_crit"] = {"mean": float("nan"), "err": None}
    del crit["materials"]["0.5"]
    (t / "critical.json").write_text(json.dumps(crit))
    out = tmp_path / "out"
    result = run_figures(root, "synthetic", out, "--no-model")
    assert result.returncode == 0, result.stderr
    check_outputs(out, "synthetic", root, finite_fits=False)


def test_smoke_profile(smoke_results, tmp_path):
    """The same check on the real (tiny) smoke-profile tables."""
    out = tmp_path / "smoke-figures"
    result = run_figures(smoke_results, "smoke", out)
    assert result.returncode == 0, result.stderr
    check_outputs(out, "smoke", smoke_results, finite_fits=False)
