"""pipeline/ reads nothing of the write-up's folder paper/ (issue 28): the
values stage runs from a copy of pipeline/ alone, and the paper's numbers it
compares with live beside the comparison."""
import json
import shutil
import subprocess
import sys

from conftest import REPO_ROOT, run_module
from pipeline.values import paper_comparison


def test_the_paper_numbers_live_beside_the_comparison():
    assert paper_comparison.PAPER_NUMBERS.parent == REPO_ROOT / "pipeline" / "values"
    numbers = paper_comparison.load_paper_numbers()
    assert set(numbers) == set(paper_comparison.OURS)


def test_the_values_stage_runs_without_the_paper_folder(tmp_path):
    from synthetic_tables import write_synthetic_results
    alone = tmp_path / "repo"
    shutil.copytree(REPO_ROOT / "pipeline", alone / "pipeline",
                    ignore=shutil.ignore_patterns("__pycache__"))
    assert not (alone / "paper").exists()
    root = write_synthetic_results(tmp_path / "results")
    proc = subprocess.run([sys.executable, "-m", "pipeline", "values", "--profile", "synthetic",
                           "--results", str(root)], cwd=alone, capture_output=True, text=True,
                          timeout=900)
    assert proc.returncode == 0, proc.stderr
    values = json.loads((root / "synthetic" / "values.json").read_text())
    assert set(values["paper_comparison"]["rows"]) == set(paper_comparison.OURS)


def test_the_write_up_refuses_rows_made_from_other_paper_numbers(synthetic_stage, tmp_path):
    root, values, figs = synthetic_stage
    stale = json.loads(json.dumps(values))
    row = next(r for r in stale["paper_comparison"]["rows"].values() if "value" in r["paper"])
    row["paper"]["value"] += 0.01
    path = tmp_path / "values.json"
    path.write_text(json.dumps(stale))
    proc = run_module("paper.make_variables", "--values", path, "--figures", figs,
                      "--profiles", REPO_ROOT / "pipeline" / "profiles", "--profile", "synthetic",
                      "--build", tmp_path / "build")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "paper_numbers.toml" in lines[0], proc.stderr
