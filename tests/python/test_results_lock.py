"""One `pipeline run` per results folder: refuse, --wait-lock, stale-lock take-over."""
import os
import subprocess
import sys
import time

from conftest import REPO_ROOT, run_pipeline
from pipeline.run.results_lock import FILE_NAME


def start_slow_run(fake_binary, results, *extra):
    # Slow enough that the two runs started after it (each a fresh Python
    # with SciPy to import, several seconds on a loaded machine) still find
    # it holding the lock: at 0.1 s it once finished first under load.
    env = dict(os.environ, FAKE_GS_SLEEP="0.6")
    return subprocess.Popen(
        [sys.executable, "-m", "pipeline", "run", "--profile", "smoke", "--only", "systems",
         "--binary", str(fake_binary), "--results", str(results), "--jobs", "3", *extra],
        cwd=REPO_ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_lock_holder(lock_file, pid, timeout=30):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if lock_file.is_file() and lock_file.read_text().strip() == str(pid):
            return
        time.sleep(0.05)
    raise AssertionError(f"pid {pid} never took {lock_file}")


def test_second_run_refuses_naming_the_holder_and_wait_lock_waits(tmp_path, fake_binary):
    results = tmp_path / "results"
    lock_file = results / "smoke" / FILE_NAME
    first = start_slow_run(fake_binary, results)
    try:
        wait_for_lock_holder(lock_file, first.pid)
        refused = run_pipeline("run", "--profile", "smoke", "--only", "systems",
                               "--binary", fake_binary, "--results", results)
        assert refused.returncode == 3
        assert refused.stderr.strip().count("\n") == 0, refused.stderr
        assert f"pid {first.pid}" in refused.stderr and "--wait-lock" in refused.stderr

        waiting = run_pipeline("run", "--profile", "smoke", "--only", "systems", "--wait-lock",
                               "--binary", fake_binary, "--results", results)
        assert waiting.returncode == 0, waiting.stderr
        assert "waiting" in waiting.stderr
        assert "3 runs: 3 cached, 0 computed now" in waiting.stderr
        first.communicate(timeout=60)
        assert first.returncode == 0
    finally:
        if first.poll() is None:
            first.kill()
            first.communicate()


def test_stale_lock_of_a_dead_process_is_taken_over(tmp_path, fake_binary):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    lock_file = tmp_path / "results" / "smoke" / FILE_NAME
    lock_file.parent.mkdir(parents=True)
    lock_file.write_text(f"{dead.pid}\n")
    result = run_pipeline("run", "--profile", "smoke", "--only", "systems",
                          "--binary", fake_binary, "--results", tmp_path / "results")
    assert result.returncode == 0, result.stderr
    assert f"took over the lock left by pid {dead.pid}" in result.stderr
    assert lock_file.read_text() == "", "the lock must be released at the end"
