"""No simulator outlives a local batch: Ctrl-C, SIGTERM, a failed start, an exception."""
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import REPO_ROOT
from pipeline.run import runner, runsets
from pipeline.executors.local_executor import LocalExecutor
from pipeline.run.profile import load_profile
from pipeline.run.progress import StatusLine

SYSTEMS = runsets.expand(load_profile("smoke"), ["systems"])


def simulators_writing_to(results):
    """Pids of live processes whose command line mentions the results folder."""
    pids = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as stream:
                command = stream.read().decode(errors="replace")
            with open(f"/proc/{entry}/stat") as stream:
                zombie = stream.read().rsplit(")", 1)[1].split()[0] == "Z"
        except OSError:
            continue
        if str(results) in command and "pipeline" not in command.split("\0")[1:3] and not zombie:
            pids.append(int(entry))
    return pids


class RecordingPopen:
    """subprocess.Popen that remembers its processes, with an optional fault."""

    def __init__(self, fault=None):
        self.processes = []
        self.calls = 0
        self.fault = fault

    def __call__(self, *args, **kwargs):
        self.calls += 1
        if self.fault:
            self.fault(self, "before")
        process = subprocess.Popen(*args, **kwargs)
        self.processes.append(process)
        if self.fault:
            self.fault(self, "after")
        return process


def batch(executor, results):
    return runner.run_batch(SYSTEMS, executor=executor, version="0.0.0-fake",
                            results_root=results, profile_name="smoke",
                            status=StatusLine(stream=open(os.devnull, "w")), poll_interval=0.05)


def start_pipeline_with_three_simulators(results, fake_binary, sleep_per_sample):
    """`pipeline run` of the smoke systems in the background, once its three
    (fake) simulators are running."""
    process = subprocess.Popen(
        [sys.executable, "-m", "pipeline", "run", "--profile", "smoke", "--only", "systems",
         "--binary", str(fake_binary), "--results", str(results), "--jobs", "3"],
        cwd=REPO_ROOT, env=dict(os.environ, FAKE_GS_SLEEP=sleep_per_sample),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while len(simulators_writing_to(results)) < 3 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert len(simulators_writing_to(results)) >= 3, "the simulators never started"
    return process


@pytest.fixture
def slow_fake(monkeypatch):
    monkeypatch.setenv("FAKE_GS_SLEEP", "0.2")


def test_sigterm_stops_and_reaps_every_child(tmp_path, fake_binary):
    results = tmp_path / "results"
    process = start_pipeline_with_three_simulators(results, fake_binary, "0.2")
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    assert simulators_writing_to(results) == []


def test_interrupt_right_after_a_start_still_stops_that_child(tmp_path, fake_binary, slow_fake):
    # The Ctrl-C lands between Popen returning and the executor recording the
    # child: the window in which the old runner orphaned a simulator.
    def interrupt_after_first(popen, when):
        if when == "after" and len(popen.processes) == 1:
            os.kill(os.getpid(), signal.SIGINT)
    popen = RecordingPopen(interrupt_after_first)
    result = batch(LocalExecutor(fake_binary, 3, popen=popen), tmp_path)
    assert result.interrupted
    assert popen.processes and all(p.returncode is not None for p in popen.processes)
    assert simulators_writing_to(tmp_path) == []


def test_failed_start_is_a_failed_run_and_the_others_finish(tmp_path, fake_binary):
    def no_more_processes(popen, when):
        if when == "before" and popen.calls == 2:
            raise OSError(24, "Too many open files")
    popen = RecordingPopen(no_more_processes)
    result = batch(LocalExecutor(fake_binary, 1, popen=popen), tmp_path)
    assert len(result.computed) == 2 and len(result.failed) == 1
    job, reason = result.failed[0]
    assert "cannot start" in reason and "Too many open files" in reason
    assert "Too many open files" in job.paths.log_file.read_text()
    assert simulators_writing_to(tmp_path) == []


def test_exception_in_the_batch_stops_and_reaps_the_children(tmp_path, fake_binary, slow_fake,
                                                            monkeypatch):
    calls = []

    def broken_progress(*args):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("bug in the progress line")
        return ""
    monkeypatch.setattr(runner, "_progress_text", broken_progress)
    popen = RecordingPopen()
    with pytest.raises(RuntimeError, match="bug in the progress line"):
        batch(LocalExecutor(fake_binary, 3, popen=popen), tmp_path)
    assert len(popen.processes) == 3 and all(p.returncode is not None for p in popen.processes)
    assert simulators_writing_to(tmp_path) == []


def test_sigkill_of_the_pipeline_still_stops_its_simulators(tmp_path, fake_binary):
    # SIGKILL cannot be caught: the children are asked (PR_SET_PDEATHSIG) to
    # get SIGTERM from the kernel when the pipeline dies.
    results = tmp_path / "results"
    process = start_pipeline_with_three_simulators(results, fake_binary, "5")
    process.kill()
    process.wait()
    # Left alone, each would sleep on for well over a minute.
    deadline = time.monotonic() + 10
    while simulators_writing_to(results) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert simulators_writing_to(results) == []
