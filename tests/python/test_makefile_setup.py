"""The Makefile's set-up by purpose, read from `make -n` (nothing is run):
`make sim` checks only the build packages, `make figures` build and python,
`make test` every package; SKIP_SETUP=1 checks nothing; CMAKE_ARGS reaches
the configure step."""
import subprocess

import pytest

from conftest import REPO_ROOT

SETS = ("BUILD_PACKAGES", "PYTHON_PACKAGES", "TEST_PACKAGES", "PAPER_PACKAGES", "SLURM_PACKAGES")


def make(*args):
    result = subprocess.run(["make", "--no-print-directory", *args], cwd=REPO_ROOT,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return result.stdout


def variable(name):
    return make("-s", f"--eval=print-var: ; @echo $({name})", "print-var").split()


@pytest.fixture(scope="module")
def packages():
    sets = {name: variable(name) for name in SETS}
    assert all(sets.values())
    assert sorted(variable("DEB_PACKAGES")) == sorted(p for s in sets.values() for p in s)
    return sets


def checked(target, tmp_path, *extra):
    """The packages whose status `make -n TARGET` would query."""
    out = make("-n", target, f"BUILD_DIR={tmp_path / 'build'}", *extra)
    words = set()
    for line in out.splitlines():
        if "dpkg-query" in line:
            words.update(line.split("for p in ")[1].split("; do")[0].split())
    return words


@pytest.mark.parametrize("target, wanted", [
    ("sim", ("BUILD_PACKAGES",)),
    ("build-all", ("BUILD_PACKAGES",)),
    ("figures", ("BUILD_PACKAGES", "PYTHON_PACKAGES")),
    ("paper", ("PYTHON_PACKAGES", "PAPER_PACKAGES")),
    ("test", SETS),
])
def test_each_target_checks_the_packages_of_its_purpose(packages, tmp_path, target, wanted):
    expected = {p for name in wanted for p in packages[name]}
    assert checked(target, tmp_path) == expected


def test_skip_setup_checks_nothing(tmp_path):
    for target in ("sim", "figures", "test"):
        out = make("-n", target, "SKIP_SETUP=1", f"BUILD_DIR={tmp_path / 'build'}")
        assert "dpkg-query" not in out and "import" not in out
        assert "cmake -S . -B" in out


def test_cmake_args_reach_the_configure_step(tmp_path):
    out = make("-n", "sim", "SKIP_SETUP=1", f"BUILD_DIR={tmp_path / 'b'}",
               "CMAKE_ARGS=-DGRANULAR_NATIVE=OFF")
    configure = [line for line in out.splitlines() if line.strip().startswith("cmake -S . -B")]
    assert configure and all("-DGRANULAR_NATIVE=OFF" in line for line in configure)
    assert f"cmake --build {tmp_path / 'b'}" in out
