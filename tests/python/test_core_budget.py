"""The local executor shares the cores: simulations x threads never exceed
them, and the last runs of a batch get the cores the others leave free."""
import os

from pipeline.run import runner, runsets
from pipeline.executors.local_executor import LocalExecutor
from pipeline.run.profile import load_profile
from pipeline.run.progress import StatusLine
from test_local_children import RecordingPopen

SYSTEMS = runsets.expand(load_profile("smoke"), ["systems"])  # three runs


def threads_of(process):
    flags = [a for a in process.args if a.startswith("--threads=")]
    return int(flags[0].split("=")[1]) if flags else 1


def run_with(executor, results):
    result = runner.run_batch(SYSTEMS, executor=executor, version="0.0.0-fake",
                              results_root=results, profile_name="smoke",
                              status=StatusLine(stream=open(os.devnull, "w")),
                              poll_interval=0.02)
    assert result.ok
    return result


def test_more_cores_than_runs_gives_each_run_its_share(tmp_path, fake_binary):
    popen = RecordingPopen()
    run_with(LocalExecutor(fake_binary, 6, popen=popen), tmp_path)
    assert sorted(threads_of(p) for p in popen.processes) == [2, 2, 2]


def test_a_lone_last_run_gets_every_core(tmp_path, fake_binary, monkeypatch):
    monkeypatch.setenv("FAKE_GS_SLEEP", "0.05")
    popen = RecordingPopen()
    # One core: runs one after the other, one thread each.
    run_with(LocalExecutor(fake_binary, 1, popen=popen), tmp_path / "one")
    assert [threads_of(p) for p in popen.processes] == [1, 1, 1]
    # Four cores, three runs: 1 + 1 while more runs wait than cores are free,
    # then the last run shares out what is left (4 - 2 busy = 2).
    popen = RecordingPopen()
    run_with(LocalExecutor(fake_binary, 4, popen=popen), tmp_path / "four")
    assert [threads_of(p) for p in popen.processes] == [1, 1, 2]


def test_fixed_threads_limit_the_simulations_at_a_time(tmp_path, fake_binary, monkeypatch):
    monkeypatch.setenv("FAKE_GS_SLEEP", "0.1")
    popen = RecordingPopen()
    executor = LocalExecutor(fake_binary, 4, threads=2, popen=popen)
    peak = []
    real_poll = executor.poll

    def poll(keys):
        peak.append(executor._busy_cores())
        return real_poll(keys)
    executor.poll = poll
    run_with(executor, tmp_path)
    assert [threads_of(p) for p in popen.processes] == [2, 2, 2]
    assert max(peak) <= 4
