"""Figures of two profiles never mix: each has its own folder, and the
write-up of a profile reads that profile's figures with its values."""
import subprocess

from conftest import REPO_ROOT
from figures import __main__ as figures_main


def make_dry_run(*targets, **variables):
    line = ["make", "-n", "--no-print-directory", *targets, "SKIP_SETUP=1",
            *(f"{k}={v}" for k, v in variables.items())]
    return subprocess.run(line, cwd=REPO_ROOT, capture_output=True, text=True,
                          check=True).stdout


def test_make_figures_and_paper_use_the_profiles_own_folder():
    for profile in ("quick", "full"):
        commands = make_dry_run("figures", "paper", PROFILE=profile)
        assert f"-m figures --results results --profile {profile} --out figures/out/{profile}" \
            in commands
        assert (f"--values results/{profile}/values.json --figures figures/out/{profile}"
                in commands)


def test_the_figures_command_defaults_to_the_profiles_folder():
    assert str(figures_main.output_folder(None, "full")) == "figures/out/full"
    assert str(figures_main.output_folder(None, "pipeline/profiles/paper.toml")) == \
        "figures/out/paper"
    assert str(figures_main.output_folder("elsewhere", "full")) == "elsewhere"
