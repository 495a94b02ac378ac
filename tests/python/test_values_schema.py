"""values.schema.json is what pipeline/values/schema.py builds; no null without a
documented reason; absent values named; the write-up refuses a values.json
that breaks the schema (issue 28)."""
import copy
import json

import jsonschema
import pytest

from conftest import run_module
from pipeline.values import schema
from pipeline.values.stage import ABSENT, name_absent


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


def test_a_measured_mean_is_never_null():
    measured = schema.build()["$defs"]["measured"]
    assert measured["properties"]["mean"]["type"] == "number"
    assert set(measured["required"]) == {"mean", "err"}


def test_required_is_every_key_not_marked_optional():
    tree = schema.outline("""
        box {} a box
            a n first [–]
            ?b s second
            c m? third (null: never known)
        """)
    box, optional = tree["box"]
    assert not optional
    assert box["required"] == ["a", "c"]
    assert box["additionalProperties"] is False
    assert box["properties"]["a"] == {"type": "number", "description": "first [–]"}
    assert box["properties"]["c"]["anyOf"][1] == {"type": "null"}
    assert box["properties"]["c"]["description"] == "third (null: never known)"
    with pytest.raises(ValueError, match="indentation"):
        schema.outline("a {} x\n        b n y\n    c n z\n")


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


def test_name_absent_takes_the_nearest_notes():
    tree = {"notes": "outer reason",
            "a": {"mean": None, "err": 0.1},
            "b": {"notes": "", "c": {"mean": None, "err": None}},
            "d": {"notes": "inner reason", "e": [{"mean": None, "err": None}]},
            "f": {"mean": 1.0, "err": None}}
    assert name_absent(tree) == {
        "notes": "outer reason", "a": {"absent": "outer reason"},
        "b": {"notes": "", "c": {"absent": "outer reason"}},
        "d": {"notes": "inner reason", "e": [{"absent": "inner reason"}]},
        "f": {"mean": 1.0, "err": None}}
    assert name_absent({"x": {"mean": None, "err": None}}) == {"x": {"absent": ABSENT}}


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
