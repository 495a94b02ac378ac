"""A run is done only when its folder matches its manifest (pipeline/run/cache.py).

Each test damages one finished run in a way a crash, a full disk or a hand
copy could, and checks that the run is no longer taken as done and that the
next `pipeline run` recomputes exactly that run.
"""
import json
import shutil

import pytest

from conftest import run_pipeline
from pipeline.run import cache, runsets
from pipeline.run.profile import load_profile

RUNS = runsets.expand(load_profile("smoke"), ["critical"])


def run_critical(fake_binary, results, env=None):
    result = run_pipeline("run", "--profile", "smoke", "--only", "critical", "--binary",
                          fake_binary, "--results", results, "--jobs", "2", env=env)
    assert result.returncode == 0, result.stderr
    return result


@pytest.fixture(scope="module")
def finished(tmp_path_factory, fake_binary):
    """The critical set, run once with the fake simulator (copied per test)."""
    results = tmp_path_factory.mktemp("done-rule")
    run_critical(fake_binary, results)
    return results


def paths_of(results, run):
    return cache.run_paths(results, "smoke", run, "0.0.0-fake")


def remove(folder, name):
    (folder / name).unlink()


def truncate(folder, name):
    text = (folder / name).read_bytes()
    (folder / name).write_bytes(text[: len(text) // 2])


def append(folder, name):
    with open(folder / name, "ab") as stream:
        stream.write(b"0.1,0.2\n")


def drop_list(folder, name):
    manifest = json.loads((folder / name).read_text())
    del manifest["files"]
    (folder / name).write_text(json.dumps(manifest))


def list_extra(folder, name):
    manifest = json.loads((folder / name).read_text())
    manifest["files"]["extra.csv"] = 10
    (folder / name).write_text(json.dumps(manifest))


DAMAGES = [
    ("profile.csv", remove, "profile.csv missing"),       # issue 12: summary but no profile
    ("summary.json", remove, "summary.json missing"),
    ("timeseries.csv", truncate, "timeseries.csv has"),
    ("snapshot.csv", append, "snapshot.csv has"),
    ("manifest.json", remove, "no manifest.json"),
    ("manifest.json", drop_list, "without a file list"),
    ("manifest.json", list_extra, "extra.csv missing"),
]


@pytest.mark.parametrize("name,damage,problem", DAMAGES,
                         ids=[f"{d[1].__name__}-{d[0]}" for d in DAMAGES])
def test_damaged_run_is_not_done_and_is_rerun(tmp_path, finished, fake_binary,
                                               name, damage, problem):
    results = tmp_path / "results"
    shutil.copytree(finished, results)
    victim = paths_of(results, RUNS[1])
    assert all(cache.state_of(paths_of(results, run)) == cache.DONE for run in RUNS)
    damage(victim.final, name)
    assert problem in cache.completeness_problem(victim.final)
    assert cache.state_of(victim) == cache.INCOMPLETE

    status = run_pipeline("status", "--profile", "smoke", "--only", "critical", "--binary",
                          fake_binary, "--results", results)
    assert problem in status.stdout

    record = tmp_path / "invocations.txt"
    run_critical(fake_binary, results, env={"FAKE_GS_INVOCATIONS": str(record)})
    started = record.read_text().splitlines()
    assert started == [f"{victim.hash} fresh 0"]
    assert all(cache.state_of(paths_of(results, run)) == cache.DONE for run in RUNS)


def test_the_simulator_manifest_lists_every_file(smoke_results):
    """The real simulator's manifest names every file of the folder (the
    contract cache.RESULT_FILES among them, frames too) with its size."""
    folders = [p.parent for p in (smoke_results / "smoke").glob("*/*/manifest.json")]
    assert folders
    for folder in folders:
        listed = json.loads((folder / cache.MANIFEST).read_text())["files"]
        present = {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}
        assert set(listed) == present - {cache.MANIFEST}
        assert set(cache.RESULT_FILES) <= set(listed)
        assert cache.completeness_problem(folder) is None
