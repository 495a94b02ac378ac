"""Every config in examples/ runs with the real simulator and its results
agree with examples/<name>.expected.json within the tolerances stated there
(how they were chosen is that file's `about`)."""
import json
import math
import subprocess

import numpy as np
import pytest

from conftest import REAL_BINARY, REPO_ROOT

EXAMPLES = REPO_ROOT / "examples"
CONFIGS = sorted(p.stem for p in EXAMPLES.glob("*.toml"))


def profile_quantity(run, name):
    """The profile.csv quantities an expected file may name."""
    table = np.genfromtxt(run / "profile.csv", delimiter=",", names=True)
    if name == "lower_half_shear_rate_ratio":
        return float(table["shear_rate_ratio"][table["y_frac"] < 0.5].mean())
    raise KeyError(f"unknown profile quantity {name!r}")


def check(label, measured, rule):
    """One expected entry: value/tolerance, value/relative or max."""
    assert isinstance(measured, (int, float)) and math.isfinite(measured), (label, measured)
    if "max" in rule:
        assert measured <= rule["max"], f"{label} = {measured} above {rule['max']}"
    elif "relative" in rule:
        assert abs(measured / rule["value"] - 1) <= rule["relative"], \
            f"{label} = {measured}, expected {rule['value']} within {rule['relative']:.0%}"
    else:
        assert abs(measured - rule["value"]) <= rule["tolerance"], \
            f"{label} = {measured}, expected {rule['value']} +- {rule['tolerance']}"


def test_every_example_has_an_expected_file():
    assert len(CONFIGS) >= 2
    expected = sorted(p.name.removesuffix(".expected.json")
                      for p in EXAMPLES.glob("*.expected.json"))
    assert expected == CONFIGS


def test_check_refuses_a_value_outside_its_tolerance():
    with pytest.raises(AssertionError):
        check("phi", 0.60, {"value": 0.595, "tolerance": 0.004})
    with pytest.raises(AssertionError):
        check("mean_sweeps", 90.0, {"value": 71.0, "relative": 0.15})
    with pytest.raises(AssertionError):
        check("max_overlap", 2e-3, {"max": 1e-3})
    with pytest.raises(AssertionError):
        check("phi", float("nan"), {"value": 0.595, "tolerance": 0.004})
    check("phi", 0.598, {"value": 0.595, "tolerance": 0.004})


@pytest.mark.parametrize("name", CONFIGS)
def test_example_runs_and_matches_its_expected_values(name, tmp_path):
    if not REAL_BINARY.is_file():
        pytest.fail(f"the real simulator {REAL_BINARY} is not built: run `make sim` first")
    expected = json.loads((EXAMPLES / f"{name}.expected.json").read_text())
    assert expected["config"] == f"{name}.toml"
    run = tmp_path / name
    result = subprocess.run([str(REAL_BINARY), "--config", str(EXAMPLES / f"{name}.toml"),
                             "--out", str(run), "--quiet"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    summary = json.loads((run / "summary.json").read_text())
    assert expected["summary"], "nothing to compare"
    for key, rule in expected["summary"].items():
        value = summary[key]
        check(key, value["mean"] if isinstance(value, dict) else value, rule)
    for key, rule in expected.get("profile", {}).items():
        check(key, profile_quantity(run, key), rule)
    if "frames" in expected:
        frames = (run / "trajectory.xyz").read_text().count("Lattice=")
        check("frames", frames, expected["frames"])
