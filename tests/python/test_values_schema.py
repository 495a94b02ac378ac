"""values.schema.json is what pipeline/values/schema.py builds from
values_schema.toml; no null without a documented reason; a measured number
is never null (absent values are named where they are made, and a model that
returns a null stops the stage); the write-up refuses a values.json that
breaks the schema (issue 28)."""
import copy
import json
import math
import tomllib

import jsonschema
import pytest
from uncertainties import ufloat

from conftest import run_module
from pipeline.analysis.measured import AbsentError, jsonable, record
from pipeline.analysis.tables import load_tables
from pipeline.models import cell
from pipeline.values import schema
from pipeline.values import stage as values_stage
from pipeline.analysis.records import read_records


def null_nodes(node, path="$"):
    """(path, description) of every schema node that admits null."""
    if isinstance(node, dict):
        types = node.get("type")
        admits = ((isinstance(types, list) and "null" in types)
                  or None in node.get("enum", [1])
                  or {"type": "null"} in node.get("anyOf", []))
        if admits:
            yield path, node.get("description", "")
        for key, sub in node.items():
            if key != "anyOf":
                yield from null_nodes(sub, f"{path}/{key}")
    elif isinstance(node, list):
        for i, sub in enumerate(node):
            yield from null_nodes(sub, f"{path}[{i}]")


def test_the_committed_schema_is_the_builders_output():
    assert schema.SCHEMA_FILE.read_text() == schema.text(), \
        "run /usr/bin/python3 -m pipeline.values.schema and commit values.schema.json"


def test_check_mode_sees_a_hand_edit(tmp_path, monkeypatch, capsys):
    edited = tmp_path / "values.schema.json"
    edited.write_text(schema.text().replace("best estimate", "best guess"))
    monkeypatch.setattr(schema, "SCHEMA_FILE", edited)
    assert schema.main(["--check"]) == 1
    assert "values.schema.json" in capsys.readouterr().err
    edited.write_text(schema.text())
    assert schema.main(["--check"]) == 0


def test_every_null_says_why():
    nodes = list(null_nodes(schema.build()))
    assert len(nodes) > 20
    undocumented = [path for path, desc in nodes if "null: " not in desc]
    assert undocumented == []


def test_a_measured_number_is_never_null():
    measured = schema.build()["$defs"]["measured"]
    assert measured["properties"]["mean"]["type"] == "number"
    assert set(measured["required"]) == {"mean", "err"}
    err = measured["properties"]["err"]
    assert err["oneOf"] == [{"type": "number", "minimum": 0}, {"$ref": "#/$defs/absent"}]
    for rec in ({"mean": 1.0, "err": None}, {"mean": None, "err": 0.1}):
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate(rec, {**schema.build(), "$ref": "#/$defs/measured"},
                                cls=jsonschema.Draft202012Validator)


def test_an_edit_of_the_field_list_is_seen(tmp_path, monkeypatch, capsys):
    """The committed schema no longer matches once a description in
    values_schema.toml changes, and the check says which file to rebuild."""
    edited = tmp_path / "values_schema.toml"
    original = schema.FIELDS_FILE.read_text()
    assert '"n best estimate"' in original
    edited.write_text(original.replace('"n best estimate"', '"n best guess"'))
    monkeypatch.setattr(schema, "FIELDS_FILE", edited)
    assert schema.build()["$defs"]["measured"]["properties"]["mean"]["description"] == "best guess"
    assert schema.main(["--check"]) == 1
    assert "values_schema.toml" in capsys.readouterr().err


def test_required_is_every_key_not_marked_optional():
    box = tomllib.loads("""
        [box]
        _ = "{} a box"
        a = "n first [–]"
        "?b" = "s second"
        c = "m? third (null: never known)"
        d._ = "*n keyed by name :: one count [L]"
        "<side lo>" = "lower"
        [sides.side]
        "k_{side}" = "n k of the {where} material [1/L]"
        """)
    fields = schema.fields({"box": box["box"]}, {"side": box["sides"]["side"]})
    box_schema, optional = fields["box"]
    assert not optional
    assert box_schema["required"] == ["a", "c", "d", "k_lo"]
    assert box_schema["additionalProperties"] is False
    props = box_schema["properties"]
    assert props["a"] == {"type": "number", "description": "first [–]"}
    assert props["c"]["anyOf"][1] == {"type": "null"}
    assert props["c"]["description"] == "third (null: never known)"
    assert props["d"]["additionalProperties"]["description"] == f"one count [{schema.LEN}]"
    assert props["k_lo"]["description"] == f"k of the lower material [1/{schema.LEN}]"


def test_the_schema_checks_values(synthetic_stage):
    _, values, _ = synthetic_stage
    schema.validate(values)
    null_mean = copy.deepcopy(values)
    null_mean["systems"]["A"]["mu_eff"]["mean"] = None
    absent_measurement = copy.deepcopy(values)
    absent_measurement["systems"]["A"]["mu_eff"] = {"absent": "no reason"}
    for broken in (null_mean, absent_measurement):
        with pytest.raises(jsonschema.ValidationError):
            schema.validate(broken)
    absent_prediction = copy.deepcopy(values)
    absent_prediction["model"]["systems"]["B"]["prediction_calib_A"]["mu_eff"] = {"absent": "x"}
    schema.validate(absent_prediction)


def test_a_nan_is_named_where_it_is_made_or_raises():
    """A measured number without a mean, or an error without a reason, raises
    with its path; the models' statistic names an absent value or raises."""
    with pytest.raises(AbsentError, match=r"\$\.a\.b\[1\]"):
        jsonable({"a": {"b": [ufloat(1.0, 0.1), ufloat(math.nan, 0.1)]}})
    with pytest.raises(AbsentError, match="without an error"):
        jsonable({"a": ufloat(1.0, math.nan)})
    assert record(2.0, err_why="nominal only") == {"mean": 2.0, "err": {"absent": "nominal only"}}
    with pytest.raises(AbsentError):
        cell.mc_stat(math.nan, [1.0] * 20)
    assert cell.mc_stat(math.nan, [], "no ell") == {"absent": "no ell"}
    assert cell.mc_stat(1.0, [1.0] * 3)["err"] == {
        "absent": "3 valid Monte-Carlo draws, fewer than 10"}


@pytest.mark.parametrize("model", ["model", "fluidity_model"])
@pytest.mark.parametrize("null", ["mean", "err"])
def test_a_model_that_returns_a_null_stops_the_stage(synthetic_stage, monkeypatch, model, null):
    """Each model's output, replayed from the synthetic values.json, with one
    predicted number made null: the stage must not write or name it, but fail."""
    root, values, _ = synthetic_stage
    outputs = {"model": values["model"], "fluidity_model": values["fluidity_model"]}
    broken = copy.deepcopy(outputs[model])
    broken["systems"]["B"]["prediction_calib_A"]["mu_eff"][null] = None
    outputs[model] = broken
    monkeypatch.setattr(values_stage.nonlocal_model, "predict", lambda *a: outputs["model"])
    monkeypatch.setattr(values_stage.fluidity_model, "predict", lambda *a: outputs["fluidity_model"])
    records = read_records(load_tables(root, "synthetic"))
    with pytest.raises((jsonschema.ValidationError, AbsentError)):
        values_stage.validate(values_stage.build_values(records))
    outputs[model] = values[model]        # the same models' output unbroken: it validates
    values_stage.validate(values_stage.build_values(records))


def test_the_write_up_refuses_a_values_file_that_breaks_the_schema(synthetic_stage, tmp_path):
    root, values, figs = synthetic_stage
    broken = copy.deepcopy(values)
    del broken["naive"]["tau"]
    path = tmp_path / "values.json"
    path.write_text(json.dumps(broken))
    proc = run_module("paper.make_variables", "--values", path, "--figures", figs,
                      "--profiles", root / "synthetic", "--profile", "synthetic",
                      "--build", tmp_path / "build")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "values.schema.json" in lines[0] and "$.naive" in lines[0] and "tau" in lines[0]
    assert not (tmp_path / "build" / "variables.tex").exists()
