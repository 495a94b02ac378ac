"""Shared fixtures for the pipeline tests.

`smoke_results` runs the smoke profile once per test session with the REAL
simulator (build/bin/granular-shear) and returns the results root; tables are
at ``<root>/smoke/tables``.  Figure and paper tests reuse it.  Set
GRANULAR_SMOKE_RESULTS to a folder to keep those results between sessions
(the run cache then makes a second session almost free).

`frames_run` runs the real simulator once with frames and contacts output
(output.snapshot_strain, output.contacts) and returns its output folder; the
readers' tests (ASE, VTK) and the contact-stress test share it.

`fake_binary` is an executable wrapper around fake_granular_shear.py, for
testing the runner's logic in seconds.
"""
import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]
REAL_BINARY = REPO_ROOT / "build" / "bin" / "granular-shear"
FAKE_SCRIPT = pathlib.Path(__file__).resolve().parent / "fake_granular_shear.py"
SMOKE_PROFILE = REPO_ROOT / "pipeline" / "profiles" / "smoke.toml"


FRAMES_CONFIG = (pathlib.Path(__file__).resolve().parent / "frames_run.toml").read_text()
FRAMES_EXPECTED = 9  # strains 0.1, 0.15, ..., 0.5 (the last one is the final frame)


def xyz_frames(folder):
    """(time, positions, radius, velocities, spins) per frame of
    folder/trajectory.xyz, read as plain text in the README's column order."""
    lines = (pathlib.Path(folder) / "trajectory.xyz").read_text().splitlines()
    frames, k = [], 0
    while k < len(lines):
        n = int(lines[k])
        time = float(lines[k + 1].split("Time=")[1].split()[0])
        rows = np.array([line.split()[1:] for line in lines[k + 2:k + 2 + n]], float)
        frames.append((time, rows[:, 0:3], rows[:, 3], rows[:, 4:7], rows[:, 7:10]))
        k += n + 2
    return frames


def run_simulator(config_text, out, *args, wait=True):
    """The real simulator on a config text (written beside `out`)."""
    out = pathlib.Path(out)
    config = out.parent / (out.name + ".toml")
    config.write_text(config_text)
    command = [str(REAL_BINARY), "--config", str(config), "--out", str(out), "--quiet", *args]
    if not wait:
        return subprocess.Popen(command, stderr=subprocess.PIPE, text=True)
    return subprocess.run(command, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="session")
def frames_run(tmp_path_factory):
    """Output folder of one finished run with frames and contacts."""
    if not REAL_BINARY.is_file():
        pytest.fail(f"the real simulator {REAL_BINARY} is not built: run `make sim` first")
    out = tmp_path_factory.mktemp("frames") / "run"
    result = run_simulator(FRAMES_CONFIG, out)
    assert result.returncode == 0, result.stderr
    return out


def run_pipeline(*args, env=None, timeout=600):
    """`python3 -m pipeline ARGS` from the repository root; returns CompletedProcess."""
    full_env = dict(os.environ)
    full_env.update(env or {})
    return subprocess.run([sys.executable, "-m", "pipeline", *map(str, args)],
                          cwd=REPO_ROOT, env=full_env, capture_output=True, text=True,
                          timeout=timeout)


def write_fake_binary(folder):
    """A shell wrapper, so the fake is started exactly like the real binary."""
    path = pathlib.Path(folder) / "granular-shear"
    path.write_text(f'#!/bin/sh\nexec "{sys.executable}" "{FAKE_SCRIPT}" "$@"\n')
    path.chmod(0o755)
    return path


@pytest.fixture(scope="session")
def fake_binary(tmp_path_factory):
    return write_fake_binary(tmp_path_factory.mktemp("fake-bin"))


@pytest.fixture
def smoke_copy(tmp_path):
    """A writable copy of the smoke profile (named smoke.toml: same results folder)."""
    def make(*replacements):
        text = SMOKE_PROFILE.read_text()
        for old, new in replacements:
            assert old in text, f"{old!r} not in the smoke profile"
            text = text.replace(old, new)
        folder = tmp_path / f"profile{len(list(tmp_path.glob('profile*')))}"
        folder.mkdir()
        path = folder / "smoke.toml"
        path.write_text(text)
        return path
    return make


@pytest.fixture(scope="session")
def fake_smoke_results(tmp_path_factory, fake_binary):
    """The smoke profile run and analysed with the fake simulator."""
    root = tmp_path_factory.mktemp("fake-smoke-results")
    for command in ("run", "analyse"):
        result = run_pipeline(command, "--profile", "smoke", "--binary", fake_binary,
                              "--results", root, *(["--jobs", "4"] if command == "run" else []))
        assert result.returncode == 0, result.stderr
    return root


def _smoke_failure(step, result):
    tail = "\n".join((result.stdout + result.stderr).strip().splitlines()[-25:])
    return f"smoke pipeline `{step}` failed with exit status {result.returncode}:\n{tail}"


@pytest.fixture(scope="session")
def smoke_results(tmp_path_factory):
    """Run + analyse the smoke profile with the real simulator; the results root."""
    if not REAL_BINARY.is_file():
        pytest.fail(f"the real simulator {REAL_BINARY} is not built: run `make sim` first "
                    f"(the smoke pipeline test needs it and is deliberately not skipped)")
    wanted = os.environ.get("GRANULAR_SMOKE_RESULTS")
    root = pathlib.Path(wanted) if wanted else tmp_path_factory.mktemp("smoke-results")
    root.mkdir(parents=True, exist_ok=True)
    jobs = str(os.cpu_count() or 2)
    for step in (("run", "--jobs", jobs), ("analyse",)):
        result = run_pipeline(step[0], "--profile", "smoke", "--binary", REAL_BINARY,
                              "--results", root, *step[1:], timeout=1800)
        if result.returncode != 0:
            pytest.fail(_smoke_failure(step[0], result))
    return root


def run_module(module, *args, timeout=900):
    """`python3 -m MODULE ARGS` from the repository root; returns CompletedProcess."""
    return subprocess.run([sys.executable, "-m", module, *map(str, args)], cwd=REPO_ROOT,
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="session")
def synthetic_stage(tmp_path_factory):
    """Synthetic tables with known truth (synthetic_tables.py) through
    `pipeline values` and `figures`: (results root, values dict, figure folder)."""
    from synthetic_tables import write_synthetic_results
    root = write_synthetic_results(tmp_path_factory.mktemp("synthetic-results"))
    figs = tmp_path_factory.mktemp("synthetic-figures")
    for module, args in (("pipeline", ("values", "--profile", "synthetic", "--results", root)),
                         ("figures", ("--results", root, "--profile", "synthetic", "--out", figs))):
        result = run_module(module, *args)
        assert result.returncode == 0, result.stderr
    values = json.loads((root / "synthetic" / "values.json").read_text())
    return root, values, figs
