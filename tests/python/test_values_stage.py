"""`python3 -m pipeline values` on synthetic tables with known truth
(synthetic_tables.py): every number it derives, asserted against the truth
within its own error; the schema, and failures that stop the stage."""
import copy
import json

import jsonschema
import numpy as np
import pytest

from conftest import run_module
from pipeline.commands import common, main as cli
from pipeline.models import nonlocal_model
from pipeline.values import model_comparison
from pipeline.values import stage as values_stage
from pipeline.analysis import tables as tables_module
from pipeline.analysis.tables import load_tables
from pipeline.analysis.records import read_records
from synthetic_tables import (FRICTION_SWEEP, FRICTION_SWEEP_INERTIA, SYSTEMS_TRUTH,
                              mu_crit_of, phi_crit_of, true_state, write_synthetic_results)

# how many of its own errors a value may be from the truth
Z_MAX = 3.0


def within_errors(rec, truth, z=Z_MAX):
    assert rec["err"] is not None and rec["err"] > 0, rec
    assert abs(rec["mean"] - truth) < z * rec["err"], (rec, truth)


@pytest.mark.parametrize("system", sorted(SYSTEMS_TRUTH))
def test_profile_fits_recover_k_and_amplitude_ratio(synthetic_stage, system):
    _, values, _ = synthetic_stage
    _, _, _, k_lo, k_up, ratio = SYSTEMS_TRUTH[system]
    v = values["systems"][system]
    within_errors(v["k_lo"], k_lo)
    within_errors(v["k_up"], k_up)
    within_errors(v["A_lo_over_A_up"], ratio)
    assert (v["shape_lo"], v["shape_up"]) == ("cos", "cosh")
    assert v["C_lo"]["mean"] < 0 < v["C_up"]["mean"]
    assert sum(v["layers_used"]) == v["n_fit_lo"] + v["n_fit_up"]


@pytest.mark.parametrize("friction", ["0.1", "0.2", "0.5"])
def test_critical_values_of_the_materials(synthetic_stage, friction):
    _, values, _ = synthetic_stage
    entry = values["materials"][friction]
    within_errors(entry["mu_crit"], mu_crit_of(float(friction)))
    within_errors(entry["phi_crit"], phi_crit_of(float(friction)))


def test_normal_stress_weakening_at_both_ends_of_the_friction_sweep(synthetic_stage):
    _, values, _ = synthetic_stage
    for d, I in FRICTION_SWEEP_INERTIA.items():
        ends = values["normal_stress"]["friction_sweep"][d]
        for where, mu in (("largest_friction", max(FRICTION_SWEEP)),
                          ("smallest_friction", min(FRICTION_SWEEP))):
            assert ends[where]["friction"] == mu
            within_errors(ends[where]["szz_weakening"], 1.0 - true_state(mu, I)["szz_syy"])
    within_errors(values["normal_stress"]["inertia_sweep"]["szz_weakening"],
                  1.0 - true_state(0.2, 0.0)["szz_syy"])


def test_excess_friction_of_the_sweep(synthetic_stage):
    _, values, _ = synthetic_stage
    for d, I in FRICTION_SWEEP_INERTIA.items():
        ex = values["friction_sweep_excess"][d]
        truths = []
        for key, row in ex["by_friction"].items():
            truth = true_state(float(key), I)["mu_eff"] - mu_crit_of(float(key))
            within_errors(row["excess"], truth)
            truths.append(truth)
        assert set(ex["by_friction"]) == {"0.1", "0.2", "0.5"}
        within_errors(ex["mean"], float(np.mean(truths)))


def test_solid_fraction_order_and_naive_picture(synthetic_stage):
    _, values, _ = synthetic_stage
    phi = values["phi_profile_A"]
    # synthetic A: lower 0.006 below its Φ_crit, upper 0.008 above (bulk layers)
    within_errors(phi["lower"]["phi_minus_phi_crit"], -0.006, z=5)
    within_errors(phi["upper"]["phi_minus_phi_crit"], 0.008, z=5)
    assert phi["order_reversed"]["answer"] == "yes"
    assert phi["order_reversed"]["text"].startswith("yes (")
    naive = values["naive"]
    assert naive["inertia_lower"] == pytest.approx(5e-4 / 0.5)
    assert naive["upper_flows"]["answer"] in ("upper does not flow", "not resolved")


def test_steadiness_and_layer_errors_of_the_systems(synthetic_stage):
    # synthetic A has a steady layer history, B and C none: not shown, flagged
    _, values, _ = synthetic_stage
    steady = {s: values["systems"][s]["steadiness"] for s in "ABC"}
    assert steady["A"]["frames"] == 60 and steady["A"]["strong_material"] == "upper"
    assert steady["A"]["upper"]["local_strain"]["mean"] > 0
    assert steady["B"]["state"] == "not_shown" and steady["B"]["flagged"]
    assert set(values["unsteady_systems"]) >= {"B", "C"}
    for s in "ABC":
        for material in ("lower", "upper"):
            for quantity in ("phi", "shear_rate_ratio"):
                model = values["systems"][s]["layer_errors"][material][quantity]
                assert model["scale"] >= 1.0
                assert model["chi2red_after"] <= model["chi2red_block"] + 1e-12


def test_the_models_see_the_widened_layer_errors(synthetic_stage, monkeypatch):
    # the models are compared with gamma_dot(y) under the errors the layer
    # error model gives: block errors times each material's factor
    _, values, _ = synthetic_stage
    records = read_records(load_tables(synthetic_stage[0], "synthetic"))
    fits = values_stage.fit_profiles(records, values_stage.DEFAULT_SKIP_LAYERS)
    models = values_stage.profile_checks.layer_error_models(records.systems, fits)
    widened = {s: values_stage.profile_checks.widened_errors(system, fits[s], models[s],
                                                             "shear_rate_ratio")
               for s, system in records.systems.items()}
    for s, system in records.systems.items():
        block = system.profile.shear_rate_ratio_err
        for material, mask in values_stage.profile_checks.material_layers(fits[s]).items():
            scale = values["systems"][s]["layer_errors"][material]["shear_rate_ratio"]["scale"]
            assert np.allclose(widened[s][mask], scale * block[mask])
    assert any(not np.allclose(widened[s], records.systems[s].profile.shear_rate_ratio_err)
               for s in records.systems), "no material widened: the test would see nothing"
    profiles = values_stage.measured_profiles(records, widened)
    given = {}

    def fluidity_replayed(systems, fits, rate_errors, series, paper_inertia):
        given.update({s: np.asarray(e).tolist() for s, e in rate_errors.items()})
        return values["fluidity_model"]
    monkeypatch.setattr(values_stage.fluidity_model, "predict", fluidity_replayed)
    monkeypatch.setattr(values_stage.nonlocal_model, "predict", lambda *a: values["model"])
    values_stage.build_values(records)
    for s in records.systems:
        assert profiles[s]["err"] == widened[s].tolist()
        assert given[s] == widened[s].tolist()
        # and the stage's own comparison used them
        block = values["model"]["systems"][s]["prediction_calib_A"]
        predicted = block["profile_layers"]["shear_rate_ratio"]
        chi2, _ = model_comparison.layer_chi2(predicted, profiles[s]["shear_rate_ratio"],
                                              profiles[s]["err"])
        reported = values["model_comparison"]["systems"][s]["models"]["linear_calib_A"]
        assert reported["profile_chi2"] == pytest.approx(chi2)


def test_paper_comparison_rows(synthetic_stage):
    _, values, _ = synthetic_stage
    cmp = values["paper_comparison"]
    row = cmp["rows"]["mu_crit_0.1"]
    ours = values["materials"]["0.1"]["mu_crit"]
    assert row["ours"] == ours
    assert row["delta"]["mean"] == pytest.approx(ours["mean"] - 0.264)
    assert row["delta"]["err"] == pytest.approx(np.hypot(ours["err"], 5e-4))
    weak = cmp["rows"]["szz_weakening_large_mu"]        # paper: percent
    frac = values["normal_stress"]["friction_sweep"]["poly"]["largest_friction"]["szz_weakening"]
    assert weak["ours"]["mean"] == pytest.approx(100 * frac["mean"])
    assert cmp["rows"]["phi_order_A"]["sign_agrees"] is True
    tested = [r for r in cmp["rows"].values() if r["kind"] == "number"]
    assert cmp["n_tested"] == len(tested)
    assert cmp["n_consistent"] == sum(r["consistent"] for r in tested)


def test_the_tables_are_read_once_into_records(synthetic_stage, monkeypatch):
    """After read_records no step touches a table: with every way into the
    tables broken, the stage (the models replayed from the synthetic
    values.json, which the same stage wrote) gives the same values.json."""
    root, values, _ = synthetic_stage
    records = read_records(load_tables(root, "synthetic"))

    def reached_back(*args, **kwargs):
        raise AssertionError("a step of the values stage reached back into the tables")
    for name in ("get", "err", "__getitem__", "__contains__", "where", "sorted_by"):
        monkeypatch.setattr(tables_module.Table, name, reached_back)
    monkeypatch.setattr(tables_module.Tables, "system", reached_back)
    monkeypatch.setattr(tables_module, "material", reached_back)
    monkeypatch.setattr(values_stage.nonlocal_model, "predict", lambda *a: values["model"])
    monkeypatch.setattr(values_stage.fluidity_model, "predict", lambda *a: values["fluidity_model"])
    assert values_stage.build_values(records) == values


def test_run_statistics_come_from_the_tables(synthetic_stage):
    root, values, _ = synthetic_stage
    tables = load_tables(root, "synthetic")
    n = sum(len(getattr(tables, t)) for t in values_stage.RUN_TABLES)
    assert values["runs"]["count"] == n
    assert values["runs"]["wall_hours"] == pytest.approx(n * 12.5 / 3600)
    assert values["runs"]["simulator_version"] == "synthetic"


def test_schema_documents_every_field(synthetic_stage):
    _, values, _ = synthetic_stage
    values_stage.validate(values)
    extra = copy.deepcopy(values)
    extra["systems"]["A"]["undocumented"] = 1.0
    with pytest.raises(jsonschema.ValidationError):
        values_stage.validate(extra)
    missing = copy.deepcopy(values)
    del missing["materials"]["0.2"]["mu_crit"]
    with pytest.raises(jsonschema.ValidationError):
        values_stage.validate(missing)

    def descriptions(node):
        if isinstance(node, dict):
            for key, sub in node.get("properties", {}).items():
                assert "description" in sub, key
            for sub in node.values():
                descriptions(sub)
    descriptions(values_stage.schema())


def test_a_model_output_off_the_schema_fails_the_command(tmp_path, monkeypatch, capsys):
    """A model block that breaks the schema stops `pipeline values` with one line
    naming the cause and the key, exit status 1, and writes no values.json."""
    root = write_synthetic_results(tmp_path)
    real = nonlocal_model.predict

    def without_notes(*args, **kwargs):
        out = real(*args, **kwargs)
        del out["notes"]
        return out
    monkeypatch.setattr(nonlocal_model, "predict", without_notes)
    status = cli.main(["values", "--profile", "synthetic", "--results", str(root)])
    assert status == common.EXIT_FAILED
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert "ValidationError" in lines[0] and "$.model" in lines[0] and "'notes'" in lines[0]
    assert not (root / "synthetic" / "values.json").exists()


def _damage_profile(root, column, value):
    path = root / "synthetic" / "tables" / "profile_B.csv"
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    cells = lines[5].split(",")
    cells[header.index(column)] = value
    lines[5] = ",".join(cells)
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("value", ["0", "", "-0.01"])
def test_a_layer_without_error_fails_the_command(tmp_path, value):
    root = write_synthetic_results(tmp_path)
    _damage_profile(root, "shear_rate_ratio_err", value)
    result = run_module("pipeline", "values", "--profile", "synthetic", "--results", root)
    assert result.returncode == 1
    assert "FitError" in result.stderr and "positive standard error" in result.stderr
    assert not (root / "synthetic" / "values.json").exists()


def test_a_system_of_a_material_without_critical_values_is_exit_2(tmp_path):
    """The records give every system both of its materials, or the tables
    are wrong: the models never look a material up themselves."""
    root = write_synthetic_results(tmp_path)
    path = root / "synthetic" / "tables" / "critical.json"
    critical = json.loads(path.read_text())
    del critical["materials"]["0.5"]                     # the upper material of C
    path.write_text(json.dumps(critical))
    result = run_module("pipeline", "values", "--profile", "synthetic", "--results", root)
    assert result.returncode == 2
    assert "critical.json has no material with friction 0.5" in result.stderr


def test_missing_error_column_is_exit_2(tmp_path):
    root = write_synthetic_results(tmp_path)
    path = root / "synthetic" / "tables" / "profile_A.csv"
    rows = [line.split(",") for line in path.read_text().splitlines()]
    drop = rows[0].index("shear_rate_ratio_err")
    path.write_text("\n".join(",".join(r[:drop] + r[drop + 1:]) for r in rows) + "\n")
    result = run_module("pipeline", "values", "--profile", "synthetic", "--results", root)
    assert result.returncode == 2
    assert "profile_A.csv" in result.stderr and "shear_rate_ratio_err" in result.stderr
