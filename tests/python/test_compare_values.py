"""`pipeline compare`: a reproduction's values.json against a reference, by pulls."""
import json
import math

import pytest

from pipeline.commands import main as cli, value_commands
from pipeline.values import compare


def values(mu_crit=0.30, err=0.004, version="0.7.3", extra=None):
    v = {"profile": "quick", "runs": {"simulator_version": version, "count": 3},
         "materials": {"0.2": {"mu_crit": {"mean": mu_crit, "err": err},
                               "phi_crit": {"mean": 0.604, "err": 0.0005},
                               "friction": 0.2}},
         "systems": [{"mu_eff": {"mean": 0.275, "err": 0.002}},
                     {"mu_eff": {"mean": 0.270, "err": {"absent": "no blocks"}}}]}
    if extra:
        v["new"] = extra
    return v


def test_the_measured_numbers_are_found_wherever_they_sit():
    found = compare.measured_numbers(values())
    assert set(found) == {"materials.0.2.mu_crit", "materials.0.2.phi_crit",
                          "systems[0].mu_eff", "systems[1].mu_eff"}
    assert found["materials.0.2.mu_crit"] == (0.30, 0.004)


def test_identical_values_agree_and_a_number_moved_by_five_sigma_does_not():
    same = compare.compare(values(), values())
    assert [p.z for p in same.pulls] == [0.0, 0.0, 0.0]  # the absent error is not compared
    assert same.beyond(3.0) == []
    # 0.30 + 5 * sqrt(2) * 0.004: five combined errors away
    moved = compare.compare(values(), values(mu_crit=0.30 + 5 * math.sqrt(2) * 0.004))
    (outlier,) = moved.beyond(3.0)
    assert outlier.path == "materials.0.2.mu_crit"
    assert outlier.z == pytest.approx(5.0)
    assert moved.beyond(6.0) == []
    assert "DISAGREES" in compare.report_lines(moved)[0]
    assert "materials.0.2.mu_crit" in "\n".join(compare.report_lines(moved))


def test_a_difference_without_error_is_beyond_any_threshold():
    moved = compare.compare(values(err=0.0), values(mu_crit=0.31, err=0.0))
    assert [p.path for p in moved.beyond(1e9)] == ["materials.0.2.mu_crit"]


def test_keys_in_one_file_only_and_another_version_are_reported_not_failed():
    result = compare.compare(values(), values(version="0.8.0", extra={"mean": 1.0, "err": 0.1}))
    assert result.only_in_ours == ["new"] and result.only_in_reference == []
    assert result.beyond(3.0) == []
    report = "\n".join(compare.report_lines(result))
    assert "0.7.3" in report and "0.8.0" in report and "only in this reproduction" in report


def test_the_cli_writes_a_reference_and_judges_against_it(tmp_path, capsys):
    ours = tmp_path / "values.json"
    ours.write_text(json.dumps(values()))
    reference = tmp_path / "ref.json"
    assert cli.main(["compare", "--values", str(ours), "--reference", str(reference),
                     "--write-reference", "a test"]) == 0
    written = json.loads(reference.read_text())
    assert written["made_from"] == "a test" and len(written["numbers"]) == 4
    assert cli.main(["compare", "--values", str(ours), "--reference", str(reference)]) == 0
    ours.write_text(json.dumps(values(mu_crit=0.40)))
    assert cli.main(["compare", "--values", str(ours), "--reference", str(reference)]) == 1
    assert "DISAGREES" in capsys.readouterr().out
    assert cli.main(["compare", "--values", str(tmp_path / "none.json"),
                     "--reference", str(reference)]) == 2
    (tmp_path / "bad.json").write_text("{not json")
    assert cli.main(["compare", "--values", str(tmp_path / "bad.json"),
                     "--reference", str(reference)]) == 2
    assert "not JSON" in capsys.readouterr().err


def test_the_committed_reference_is_one_the_tool_reads():
    reference = compare.load(value_commands.REFERENCE_DIR / "quick.json")
    assert reference["reference_of"] == "values.json" and reference["made_from"]
    result = compare.compare(reference, reference)
    assert len(result.pulls) > 300 and result.beyond(0.0) == []
