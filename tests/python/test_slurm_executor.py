"""The Slurm executor against a real one-node Slurm cluster started for this module.

tests/slurm/one_node_cluster.sh starts munged, slurmctld and slurmd with
everything in a temporary folder; the module's fixture stops them again,
also when a test fails.  The tests skip only where that cannot work: not
root (slurmd must run as root) or not Debian (the packages come from
`make setup`).  Where it can work, a missing package is a failure.
"""
import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import time

import pytest

from conftest import REAL_BINARY, REPO_ROOT, run_pipeline
from pipeline.run import cache, runsets
from pipeline.run.profile import load_profile
from pipeline.executors.slurm_state import SlurmState

CLUSTER_SCRIPT = REPO_ROOT / "tests" / "slurm" / "one_node_cluster.sh"
# Wall-clock figures: they differ between any two runs, local or not.
TIMING_KEYS = {"wall_seconds", "solver_seconds", "search_seconds"}
SMOKE = load_profile("smoke")


@pytest.fixture(scope="module")
def slurm_cluster(tmp_path_factory):
    if os.geteuid() != 0:
        pytest.skip("the one-node Slurm fixture needs root (slurmd and slurmctld run as root)")
    if not pathlib.Path("/etc/debian_version").is_file():
        pytest.skip("the one-node Slurm fixture needs Debian (packages slurm-wlm and munge)")
    folder = tmp_path_factory.mktemp("slurm")
    started = subprocess.run(["bash", str(CLUSTER_SCRIPT), "start", str(folder)],
                             capture_output=True, text=True, timeout=180)
    try:
        assert started.returncode == 0, f"Slurm did not start:\n{started.stderr}"
        previous = os.environ.get("SLURM_CONF")
        os.environ["SLURM_CONF"] = str(folder / "slurm.conf")
        yield folder
    finally:
        subprocess.run(["bash", str(CLUSTER_SCRIPT), "stop", str(folder)], timeout=120)
        if started.returncode == 0:
            if previous is None:
                os.environ.pop("SLURM_CONF", None)
            else:
                os.environ["SLURM_CONF"] = previous


def slurm(*args):
    return subprocess.run(list(args), capture_output=True, text=True, check=True,
                          timeout=60).stdout


def slurm_run(binary, results, *args, env=None, profile="smoke", timeout=900):
    return run_pipeline("run", "--profile", profile, "--executor", "slurm", "--binary", binary,
                        "--results", results, *args, env=env, timeout=timeout)


def our_tasks(results, profile="smoke"):
    """Task ids ("12_3") of every submission recorded in the state file."""
    state = SlurmState(pathlib.Path(results) / profile)
    return [f"{entry['job_id']}_{i}" for entry in state.submissions
            for i in range(len(entry["tasks"]))]


def wait_for(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.5)
    pytest.fail(f"timed out after {timeout}s waiting for {what}")


def run_dirs(results, profile="smoke"):
    return sorted(p for p in (pathlib.Path(results) / profile).glob("*/*")
                  if p.is_dir() and cache.HASH_PATTERN.match(p.name))


def test_smoke_profile_through_slurm_matches_the_local_run(slurm_cluster, smoke_results,
                                                           tmp_path):
    results = tmp_path / "results"
    done = slurm_run(REAL_BINARY, results, "--wait")
    assert done.returncode == 0, done.stderr
    runs = runsets.expand(SMOKE)
    assert f"{len(runs)} runs: 0 cached, {len(runs)} computed now, {len(runs)} submitted" \
        in done.stderr
    ours = run_dirs(results)
    assert len(ours) == len(runs)
    for run_dir in ours:
        local = smoke_results / "smoke" / run_dir.parent.name / run_dir.name
        mine, theirs = (json.loads((d / "summary.json").read_text()) for d in (run_dir, local))
        assert set(mine) == set(theirs)
        for key in set(mine) - TIMING_KEYS:
            assert mine[key] == theirs[key], f"{run_dir.name}: {key} differs"
        for name in ("timeseries.csv", "profile.csv", "snapshot.csv", "config.toml"):
            assert (run_dir / name).read_bytes() == (local / name).read_bytes(), name
        executor = json.loads((run_dir / "manifest.json").read_text())["executor"]
        assert executor["name"] == "slurm" and executor["node"]
        assert executor["array_job_id"] and executor["array_task_id"].isdigit()
        assert json.loads((local / "manifest.json").read_text())["executor"] == {"name": "local"}

    # Afterwards the rest of the pipeline works as after a local run; through
    # make, a second `simulate` finds everything done and submits nothing.
    env = {key: value for key, value in os.environ.items()
           if key not in ("MAKEFLAGS", "MAKELEVEL", "MFLAGS")}
    again = subprocess.run(
        ["make", "--no-print-directory", "simulate", "PROFILE=smoke", "EXECUTOR=slurm",
         "SLURM_ARGS=--threads 1", f"RESULTS={results}"],
        cwd=REPO_ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stdout + again.stderr
    assert f"{len(runs)} cached, 0 computed now, 0 submitted" in again.stderr
    analysed = run_pipeline("analyse", "--profile", "smoke", "--binary", REAL_BINARY,
                            "--results", results)
    assert analysed.returncode == 0, analysed.stderr
    assert (results / "smoke" / "tables" / "critical.json").is_file()


SHEAR_STRAIN = 20


def test_cancelled_task_resumes_from_its_checkpoint(slurm_cluster, tmp_path, smoke_copy):
    # Longer two-material runs, so that one can be cancelled mid-shear
    # (simulator 0.3 runs the smoke systems at about a strain per second).
    profile = smoke_copy(("strain = 0.3\naspect", f"strain = {SHEAR_STRAIN}\naspect"))
    results = tmp_path / "results"
    submitted = slurm_run(REAL_BINARY, results, "--only", "systems", profile=profile)
    assert submitted.returncode == 0, submitted.stderr
    hashes = SlurmState(results / "smoke").submissions[0]["tasks"]
    assert len(hashes) == 3
    logs = [results / "smoke" / "systems" / f"{digest}.log" for digest in hashes]

    def shearing_log():
        """A log whose run is past strain 0.1 and not yet near its end."""
        for log in logs:
            if not log.is_file():
                continue
            for done, total in re.findall(r"strain ([0-9.]+) / ([0-9.]+)", log.read_text()):
                if 0.1 <= float(done) <= 0.6 * float(total):
                    return log
        return None
    log = wait_for(shearing_log, 240, "a Slurm task to start shearing")
    digest = log.stem
    state = SlurmState(results / "smoke")
    entry, index = state.latest_tasks()[digest]
    slurm("scancel", f"{entry['job_id']}_{index}")
    paths = cache.RunPaths(log.parent, digest)
    wait_for(lambda: "exit status" in log.read_text().splitlines()[-1], 120,
             "the cancelled task to end")
    assert cache.state_of(paths) == cache.PARTIAL, log.read_text()[-500:]
    status = run_pipeline("status", "--profile", profile, "--only", "systems",
                          "--binary", REAL_BINARY, "--results", results)
    line = next(line for line in status.stdout.splitlines() if digest in line)
    assert line.split()[0] == "partial" and "CANCELLED" in line, line

    # Running the command again resubmits only the cancelled run, which
    # resumes, and waits for it and for the two still going.
    resumed = slurm_run(REAL_BINARY, results, "--only", "systems", "--wait", profile=profile)
    assert resumed.returncode == 0, resumed.stderr
    assert "resuming systems/" in resumed.stderr and "1 submitted to slurm now" in resumed.stderr
    headers = [line for line in log.read_text().splitlines() if line.startswith("=== pipeline")
               and "exit status" not in line]
    assert len(headers) == 2 and headers[-1].endswith("--resume")
    assert cache.state_of(paths) == cache.DONE


def test_second_invocation_while_queued_submits_nothing(slurm_cluster, tmp_path, fake_binary):
    results = tmp_path / "results"
    first = slurm_run(fake_binary, results, "--only", "friction", "--sbatch-arg=--hold")
    assert first.returncode == 0, first.stderr
    tasks = our_tasks(results)
    assert len(tasks) == 4
    queued = slurm("squeue", "--noheader", "--array", "--format=%i %T")
    assert all(f"{task} PENDING" in queued for task in tasks), queued

    second = slurm_run(fake_binary, results, "--only", "friction", "--sbatch-arg=--hold")
    assert second.returncode == 0, second.stderr
    assert "0 submitted to slurm now, 4 already queued or running" in second.stderr
    assert our_tasks(results) == tasks

    status = run_pipeline("status", "--profile", "smoke", "--only", "friction",
                          "--binary", fake_binary, "--results", results)
    assert sum(line.strip().startswith("queued") for line in status.stdout.splitlines()) == 4

    # --wait on them; Ctrl-C stops the waiting, not the tasks.
    waiting = subprocess.Popen(
        [sys.executable, "-m", "pipeline", "run", "--profile", "smoke", "--only", "friction",
         "--executor", "slurm", "--wait", "--binary", str(fake_binary), "--results", str(results)],
        cwd=REPO_ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: (results / "smoke" / "run.lock").read_text().strip() == str(waiting.pid),
             30, "the waiting run to take the lock")
    waiting.send_signal(signal.SIGINT)
    _, stderr = waiting.communicate(timeout=60)
    assert waiting.returncode == 130, stderr
    assert "stopped waiting; 4 run(s) go on under slurm" in stderr
    queued = slurm("squeue", "--noheader", "--array", "--format=%i %T")
    assert all(f"{task} PENDING" in queued for task in tasks), queued
    cancelled = run_pipeline("cancel", "--profile", "smoke", "--only", "friction",
                             "--binary", fake_binary, "--results", results)
    assert cancelled.returncode == 0 and "cancelled 4 Slurm task(s)" in cancelled.stdout
    wait_for(lambda: "PENDING" not in slurm("squeue", "--noheader", "--array", "--format=%T"),
             60, "the held tasks to be cancelled")


def test_a_local_run_refuses_runs_that_are_still_with_slurm(slurm_cluster, tmp_path,
                                                            fake_binary):
    """Slurm then local: the local runner must not start (and resume the
    .partial folder of) a run whose Slurm task is queued or running."""
    results = tmp_path / "results"
    submitted = slurm_run(fake_binary, results, "--only", "friction", "--sbatch-arg=--hold")
    assert submitted.returncode == 0, submitted.stderr
    tasks = our_tasks(results)
    before = run_dirs(results)
    local = run_pipeline("run", "--profile", "smoke", "--only", "friction", "--executor",
                         "local", "--binary", fake_binary, "--results", results)
    assert local.returncode == 3, local.stderr
    assert "4 run(s) of profile smoke are still with Slurm" in local.stderr
    assert "pipeline cancel" in local.stderr
    assert run_dirs(results) == before  # nothing started here
    # Another set has no Slurm task: it runs locally.
    other = run_pipeline("run", "--profile", "smoke", "--only", "critical", "--executor",
                         "local", "--binary", fake_binary, "--results", results)
    assert other.returncode == 0, other.stderr
    cancelled = run_pipeline("cancel", "--profile", "smoke", "--only", "friction",
                             "--binary", fake_binary, "--results", results)
    assert cancelled.returncode == 0, cancelled.stderr
    wait_for(lambda: not any(task.split("_")[0] in slurm("squeue", "--noheader", "--array",
                                                         "--format=%F")
                             for task in tasks), 60, "the held tasks to leave the queue")
    # Once Slurm has them as ended (cancelled), the local run takes them.
    again = run_pipeline("run", "--profile", "smoke", "--only", "friction", "--executor",
                         "local", "--binary", fake_binary, "--results", results)
    assert again.returncode == 0, again.stderr


def test_sbatch_refusal_is_reported_and_nothing_is_recorded(slurm_cluster, tmp_path,
                                                            fake_binary):
    results = tmp_path / "results"
    refused = slurm_run(fake_binary, results, "--only", "systems", "--partition", "nosuch")
    assert refused.returncode == 1
    assert "invalid partition" in refused.stderr.lower(), refused.stderr
    assert SlurmState(results / "smoke").submissions == []
    bad_time = slurm_run(fake_binary, results, "--time", "90 minutes")
    assert bad_time.returncode == 2 and bad_time.stderr.count("\n") == 1
    assert "--time '90 minutes' is not HH:MM:SS" in bad_time.stderr


def test_failed_task_is_reported_with_its_log(slurm_cluster, tmp_path, fake_binary):
    results = tmp_path / "results"
    env = {"FAKE_GS_FAIL_WHEN": "contact.friction=0.5"}    # sbatch passes the environment on
    result = slurm_run(fake_binary, results, "--only", "friction", "--wait", env=env)
    assert result.returncode == 1, result.stderr
    failed = [line for line in result.stderr.splitlines() if line.startswith("FAILED")]
    assert len(failed) == 2 and all("exit status 1" in line for line in failed), result.stderr
    logs = [line.split("log:")[1].strip() for line in result.stderr.splitlines() if "log:" in line]
    assert logs and all("simulated failure" in pathlib.Path(log).read_text() for log in logs)

    status = run_pipeline("status", "--profile", "smoke", "--only", "friction",
                          "--binary", fake_binary, "--results", results)
    failed_lines = [line for line in status.stdout.splitlines()
                    if line.strip().startswith("failed")]
    assert len(failed_lines) == 2
    assert all("simulated failure" in line and "log: " in line for line in failed_lines)
    assert "2 done, 2 failed" in status.stdout


def test_time_limit_warning_checkpoints_and_the_requeued_task_resumes(slurm_cluster, tmp_path,
                                                                      fake_binary):
    # scancel --signal=TERM signals the job step as --signal=TERM@120 does
    # before the time limit, without cancelling the job.
    results = tmp_path / "results"
    env = {"FAKE_GS_SLEEP": "0.2"}
    submitted = slurm_run(fake_binary, results, "--only", "systems", "--threads", "2", env=env)
    assert submitted.returncode == 0, submitted.stderr
    task = our_tasks(results)[0]
    state = SlurmState(results / "smoke")
    digest = state.submissions[0]["tasks"][0]
    assert "--cpus-per-task=2" in state.submissions[0]["sbatch"]
    log = results / "smoke" / "systems" / f"{digest}.log"
    wait_for(lambda: log.is_file() and "strain 0.0" in log.read_text(), 120,
             "the task to start shearing")
    # scancel retries its signal while the job is being requeued ("Job can
    # not be altered now"), so it is not waited for: the requeue is.
    signaller = subprocess.Popen(["scancel", "--signal=TERM", task])
    try:
        wait_for(lambda: "requeueing" in next((results / "smoke" / "slurm" / "logs").glob(
            f"{task}.out")).read_text(), 120, "the task to requeue itself")
    finally:
        signaller.kill()
        signaller.wait()
    # Slurm makes a requeued job eligible only 2 minutes later; start it now.
    array_id = task.split("_")[0]
    job_id = wait_for(lambda: slurm("squeue", "--noheader", "--array", "--states=PENDING",
                                    f"--jobs={array_id}", "--format=%A").split()[0:1],
                      60, "the requeued task")
    subprocess.run(["scontrol", "update", f"JobId={job_id[0]}", "StartTime=now"], check=True)
    waited = slurm_run(fake_binary, results, "--only", "systems", "--wait", env=env)
    assert waited.returncode == 0, waited.stderr
    headers = [line for line in log.read_text().splitlines()
               if line.startswith("=== pipeline") and "exit status" not in line]
    assert len(headers) == 2 and headers[-1].endswith("--threads=2 --resume")
    assert "exit status 3" in log.read_text()
    assert cache.state_of(cache.RunPaths(log.parent, digest)) == cache.DONE


def test_a_task_that_reaches_its_time_limit_requeues_and_resumes(slurm_cluster, tmp_path,
                                                                 fake_binary, smoke_copy):
    """A real one-minute limit. The fake sleeps through the warning (its first
    SIGTERM) and needs two minutes, so the task runs into the limit: Slurm
    signals the step and the batch script, the fake checkpoints, and the task
    requeues itself. One system only, to keep the test short."""
    profile = smoke_copy(("[sets.systems.B]\nfriction = 0.1\nfriction_upper = 0.2\n"
                          "interface = 0.7\n\n[sets.systems.C]\nfriction = 0.1\n"
                          "friction_upper = 0.5\ninterface = 0.5\n", ""))
    results = tmp_path / "results"
    env = {"FAKE_GS_SLEEP": "4.0", "FAKE_GS_IGNORE_TERMS": "1"}
    submitted = slurm_run(fake_binary, results, "--only", "systems", "--time", "00:01:00",
                          env=env, profile=profile)
    assert submitted.returncode == 0, submitted.stderr
    state = SlurmState(results / "smoke")
    assert "--signal=TERM@15" in state.submissions[0]["sbatch"]  # a quarter of the minute
    task = our_tasks(results)[0]
    array_id = task.split("_")[0]
    task_log = results / "smoke" / "slurm" / "logs" / f"{task}.out"
    wait_for(lambda: task_log.is_file() and "time limit reached: requeueing" in
             task_log.read_text(), 200, "the task to reach its limit and requeue itself")
    # Slurm makes a requeued job eligible only later; start every one now, and
    # again whenever another slice is requeued, until the runs are done.
    digests = state.submissions[0]["tasks"]

    def all_done():
        for job in slurm("squeue", "--noheader", "--array", "--states=PENDING",
                         f"--jobs={array_id}", "--format=%A").split():
            subprocess.run(["scontrol", "update", f"JobId={job}", "StartTime=now"])
        return all(cache.state_of(cache.RunPaths(results / "smoke" / "systems", d)) == cache.DONE
                   for d in digests)

    wait_for(all_done, 300, "the requeued task to finish")
    log = results / "smoke" / "systems" / f"{digests[0]}.log"
    assert "--resume" in log.read_text() and "exit status 3" in log.read_text()
