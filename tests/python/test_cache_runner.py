"""The run cache and the runner, with the fake simulator."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from conftest import REPO_ROOT, run_pipeline
from pipeline.run import cache, runsets
from pipeline.run.profile import load_profile
from pipeline.run.progress import RunProgress, WorkTracker, progress_from_log, work_fraction

SMOKE_RUNS = len(runsets.expand(load_profile("smoke")))


def invocations(path):
    return path.read_text().splitlines() if path.exists() else []


def run_fake(fake_binary, results, *args, env=None, profile="smoke"):
    return run_pipeline("run", "--profile", profile, "--binary", fake_binary,
                        "--results", results, "--jobs", "4", *args, env=env)


def test_second_run_computes_nothing(tmp_path, fake_binary):
    record = tmp_path / "invocations.txt"
    env = {"FAKE_GS_INVOCATIONS": str(record)}
    first = run_fake(fake_binary, tmp_path / "results", env=env)
    assert first.returncode == 0, first.stderr
    assert len(invocations(record)) == SMOKE_RUNS
    assert f"{SMOKE_RUNS} runs: 0 cached, {SMOKE_RUNS} computed now, 0 failed" in first.stderr

    record.unlink()
    second = run_fake(fake_binary, tmp_path / "results", env=env)
    assert second.returncode == 0, second.stderr
    assert invocations(record) == []
    assert f"{SMOKE_RUNS} cached, 0 computed now" in second.stderr

    set_dir = tmp_path / "results" / "smoke" / "inertia"
    digests = [p.name for p in set_dir.iterdir() if p.is_dir()]
    assert digests and all(cache.HASH_PATTERN.match(d) for d in digests)
    for digest in digests:
        for suffix in (".toml", ".json", ".log"):
            assert (set_dir / f"{digest}{suffix}").is_file()
        assert (set_dir / digest / "summary.json").is_file()


def test_changing_one_value_reruns_exactly_one_run(tmp_path, fake_binary, smoke_copy):
    results, record = tmp_path / "results", tmp_path / "invocations.txt"
    env = {"FAKE_GS_INVOCATIONS": str(record)}
    assert run_fake(fake_binary, results, env=env).returncode == 0
    record.unlink()

    changed = smoke_copy(("inertia = [5e-3, 1.5e-2, 5e-2]", "inertia = [5e-3, 1.5e-2, 4e-2]"))
    dry = run_pipeline("run", "--dry-run", "--profile", changed, "--binary", fake_binary,
                       "--results", results)
    assert dry.returncode == 0, dry.stderr
    assert invocations(record) == [], "a dry run must not start anything"
    missing = [line for line in dry.stdout.splitlines() if line.strip().startswith("missing")]
    stale = [line for line in dry.stdout.splitlines() if line.strip().startswith("stale")]
    assert len(missing) == 1 and "series I=0.04" in missing[0]
    assert len(stale) == 1 and "drive.inertia 0.05 -> 0.04" in stale[0]

    rerun = run_fake(fake_binary, results, env=env, profile=changed)
    assert rerun.returncode == 0, rerun.stderr
    assert len(invocations(record)) == 1


def test_new_simulator_version_makes_every_run_stale(tmp_path, fake_binary):
    results = tmp_path / "results"
    assert run_fake(fake_binary, results, "--only", "systems").returncode == 0
    status = run_pipeline("status", "--profile", "smoke", "--only", "systems",
                          "--binary", fake_binary, "--results", results,
                          env={"FAKE_GS_VERSION": "9.9.9"})
    lines = status.stdout.splitlines()
    assert sum(line.strip().startswith("missing") for line in lines) == 3
    stale = [line for line in lines if line.strip().startswith("stale")]
    assert len(stale) == 3 and all("simulator version 0.0.0-fake -> 9.9.9" in s for s in stale)


def test_failing_run_is_reported_and_others_finish(tmp_path, fake_binary):
    results = tmp_path / "results"
    env = {"FAKE_GS_FAIL_WHEN": "contact.friction=0.5"}
    result = run_fake(fake_binary, results, "--only", "friction", env=env)
    assert result.returncode == 1
    assert "4 runs: 0 cached, 2 computed now, 2 failed" in result.stderr
    log_lines = [line.split("log:")[1].strip() for line in result.stderr.splitlines()
                 if "log:" in line]
    assert log_lines
    for log in log_lines:
        assert "simulated failure" in pathlib.Path(log).read_text()
    done = [p for p in (results / "smoke" / "friction").iterdir()
            if p.is_dir() and (p / "summary.json").is_file()]
    assert len(done) == 2

    # Fixed: only the two failed runs are started again.
    record = tmp_path / "invocations.txt"
    again = run_fake(fake_binary, results, "--only", "friction",
                     env={"FAKE_GS_INVOCATIONS": str(record)})
    assert again.returncode == 0, again.stderr
    assert len(invocations(record)) == 2


def test_interrupted_batch_resumes_from_checkpoints(tmp_path, fake_binary):
    results = tmp_path / "results"
    record = tmp_path / "invocations.txt"
    env = dict(os.environ, FAKE_GS_SLEEP="0.2", FAKE_GS_INVOCATIONS=str(record))
    process = subprocess.Popen(
        [sys.executable, "-m", "pipeline", "run", "--profile", "smoke", "--only", "systems",
         "--binary", str(fake_binary), "--results", str(results), "--jobs", "3"],
        cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    profile = load_profile("smoke")
    set_dir = results / "smoke" / "systems"
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        checkpoints = list(set_dir.glob("*.partial/checkpoint.bin")) if set_dir.exists() else []
        if len(checkpoints) == 3:
            break
        time.sleep(0.05)
    assert len(checkpoints) == 3, "the fake runs never checkpointed"
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert "interrupted" in stderr

    status = run_pipeline("status", "--profile", "smoke", "--only", "systems",
                          "--binary", fake_binary, "--results", results)
    assert sum(line.strip().startswith("partial ") for line in status.stdout.splitlines()) == 3

    resumed = run_fake(fake_binary, results, "--only", "systems",
                       env={"FAKE_GS_INVOCATIONS": str(record)})
    assert resumed.returncode == 0, resumed.stderr
    starts = invocations(record)[3:]
    assert len(starts) == 3 and all(" resume " in line for line in starts)
    assert all(int(line.split()[-1]) > 0 for line in starts)
    for run_dir in (p for p in set_dir.iterdir() if p.is_dir()):
        rows = (run_dir / "timeseries.csv").read_text().splitlines()
        gammas = [float(row.split(",")[1]) for row in rows[1:]]
        samples = round(profile.sets["systems"]["strain"] / 0.01)   # default sample_strain
        assert gammas == sorted(set(gammas)) and len(gammas) == samples


def test_partial_without_checkpoint_starts_afresh(tmp_path, fake_binary):
    results = tmp_path / "results"
    profile = load_profile("smoke")
    run = runsets.expand(profile, ["systems"])[0]
    paths = cache.run_paths(results, "smoke", run, "0.0.0-fake")
    paths.partial.mkdir(parents=True)
    (paths.partial / "timeseries.csv").write_text("junk\n")
    record = tmp_path / "invocations.txt"
    result = run_fake(fake_binary, results, "--only", "systems",
                      env={"FAKE_GS_INVOCATIONS": str(record)})
    assert result.returncode == 0, result.stderr
    assert all(" fresh " in line for line in invocations(record))
    assert cache.state_of(paths) == cache.DONE


def test_missing_binary_is_a_one_line_error(tmp_path):
    result = run_pipeline("run", "--profile", "smoke", "--binary", tmp_path / "nope",
                          "--results", tmp_path)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0
    assert "not found" in result.stderr


def test_record_beside_each_run_explains_its_hash(tmp_path, fake_binary):
    results = tmp_path / "results"
    assert run_fake(fake_binary, results, "--only", "critical").returncode == 0
    for record_file in (results / "smoke" / "critical").glob("*.json"):
        stored = json.loads(record_file.read_text())
        assert cache.run_hash(stored["config"], stored["simulator_version"]) == record_file.stem


# --- progress helpers ---------------------------------------------------------

def test_progress_is_read_from_the_last_report_of_this_attempt(tmp_path):
    log = tmp_path / "run.log"
    log.write_text("=== pipeline first\n\rpreparing: t = 10 / 100, phi = 0.5\r"
                   "strain 0.250 / 1.000 (25%), 0.1 strain/s, ETA 7s      \r"
                   "strain 0.500 / 1.000 (50%), 0.1 strain/s, ETA 5s      \n"
                   "stopped at strain 0.5; checkpoint written, continue with --resume\n")
    assert progress_from_log(log) == RunProgress("shearing", 0.5, 1.0)
    log.write_text(log.read_text() + "=== pipeline again\n")
    assert progress_from_log(log) is None
    log.write_text(log.read_text() + "\rpreparing: t = 20 / 100, phi = 0.5")
    assert progress_from_log(log) == RunProgress("preparing", 20.0, 100.0)
    assert progress_from_log(tmp_path / "absent.log") is None


def test_eta_counts_only_work_done_in_this_invocation():
    tracker = WorkTracker({"a": 1.0, "b": 3.0})
    tracker.update("a", 0.5)            # resumed half-way: no new work yet
    assert tracker.eta_seconds() is None
    time.sleep(0.01)
    tracker.update("a", 1.0)
    assert tracker.eta_seconds() > 0
    assert work_fraction(None, 0.2) == 0.0
    assert work_fraction(RunProgress("preparing", 50, 100), 0.2) == pytest.approx(0.1)
    assert work_fraction(RunProgress("shearing", 5, 10), 0.2) == pytest.approx(0.6)
