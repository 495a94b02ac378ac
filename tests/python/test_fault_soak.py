"""The short fault soak of `make test` (the full one: `make soak`, N = 20).

Three SIGKILLs at random moments while the pipeline computes the `critical`
run set (the other sets are copied from the uninterrupted smoke run of this
session, which is also the reference the tables are compared with).
"""
import re
import subprocess
import sys

from conftest import REAL_BINARY, REPO_ROOT

SOAK = REPO_ROOT / "tests" / "fault_soak.py"


def test_short_fault_soak(smoke_results, tmp_path):
    result = subprocess.run(
        [sys.executable, str(SOAK), "--binary", str(REAL_BINARY), "--kills", "3",
         "--work", str(tmp_path / "soak"), "--reference", str(smoke_results),
         "--sets", "critical", "--max-delay", "2.5"],
        capture_output=True, text=True, timeout=600)
    print(result.stdout)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = result.stdout.strip().splitlines()[-1]
    kills = int(re.search(r"fault soak: (\d+) SIGKILLs", summary).group(1))
    # The kill moments are seeded, but whether the last comes before the set
    # is finished depends on the machine's speed: at least two must land.
    assert kills >= 2, result.stdout
    assert "no run wrongly taken as done" in summary
