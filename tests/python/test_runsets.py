"""Profiles expand into the run sets the paper describes."""
import math
import tomllib

import pytest

from conftest import run_pipeline
from pipeline.run import cache, runsets, simconfig, tomlwrite
from pipeline.run.profile import ProfileError, load_profile

FULL_PROFILES = ("quick", "paper")
ALL_PROFILES = ("smoke", "quick", "paper")
PAPER_FRICTIONS = [0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0]


def runs_of(profile_name, set_name):
    return [r for r in runsets.expand(load_profile(profile_name)) if r.set_name == set_name]


def decades(values):
    return math.log10(max(values) / min(values))


@pytest.mark.parametrize("name", ALL_PROFILES)
def test_every_profile_expands_into_valid_configs(name):
    runs = runsets.expand(load_profile(name))
    assert {r.set_name for r in runs} == {"inertia", "friction", "systems", "critical"}
    for run in runs:
        assert simconfig.normalise_config(run.config) == run.config
        # Written as TOML, read back unchanged: the simulator sees what is hashed.
        assert tomllib.loads(tomlwrite.dumps(run.config, "header")) == run.config
        assert {"grains", "contact", "drive"} <= set(run.config)
        assert run.config["drive"]["strain"] > 0
    labels = [(r.set_name, r.label) for r in runs]
    assert len(labels) == len(set(labels)), "two runs of a set share a label"


@pytest.mark.parametrize("name", FULL_PROFILES)
def test_inertia_series_spans_two_and_a_half_decades_at_fixed_rho_p_dt(name):
    series = [r for r in runs_of(name, "inertia") if r.inputs["kind"] == "series"]
    inertias = [r.config["drive"]["inertia"] for r in series]
    assert len(set(inertias)) >= 8
    assert decades(inertias) >= 2.5 - 1e-9
    for run in series:
        assert run.config["grains"]["density"] == 1.0
        assert run.config["drive"]["pressure"] == 1.0
        assert "dt" not in run.config.get("numerics", {})
        assert run.config["contact"]["friction"] == 0.2
        assert (run.config["grains"]["radius_min"], run.config["grains"]["radius_max"]) == (1.0, 1.3)
    assert len({r.inputs["dt_scale"] for r in series}) == 1


@pytest.mark.parametrize("name", FULL_PROFILES)
def test_random_combinations_span_the_papers_factors(name):
    runs = runs_of(name, "inertia")
    series_inertia = [r.inputs["inertia_target"] for r in runs if r.inputs["kind"] == "series"]
    combos = [r for r in runs if r.inputs["kind"] == "random"]
    assert len(combos) >= 6
    densities = [r.config["grains"]["density"] for r in combos]
    pressures = [r.config["drive"]["pressure"] for r in combos]
    dt_scales = [r.config["numerics"]["dt_scale"] for r in combos]
    assert max(densities) / min(densities) > 1000
    assert max(pressures) / min(pressures) > 1000
    assert max(dt_scales) / min(dt_scales) >= 50 * (1 - 1e-12)
    for run in combos:
        assert min(series_inertia) <= run.config["drive"]["inertia"] <= max(series_inertia)
        assert run.config["contact"]["friction"] == 0.2
    # Combinations, not a diagonal: ρ/p (hence the time unit t0) varies too.
    ratios = [rho / p for rho, p in zip(densities, pressures)]
    assert all(ratio != 1.0 for ratio in ratios)
    assert max(ratios) / min(ratios) > 10


def test_random_combinations_are_reproducible_and_seeded(smoke_copy):
    first = [r.config for r in runs_of("quick", "inertia")]
    assert first == [r.config for r in runs_of("quick", "inertia")]
    profile = load_profile("quick")
    profile.sets["inertia"]["random"]["rng_seed"] += 1
    other = [r.config for r in runsets.inertia_runs(profile)]
    assert other != first


@pytest.mark.parametrize("name", FULL_PROFILES)
def test_friction_sweep_has_both_dispersities_and_the_papers_frictions(name):
    runs = runs_of(name, "friction")
    by_dispersity = {}
    for run in runs:
        by_dispersity.setdefault(run.inputs["dispersity"], []).append(run)
    assert set(by_dispersity) == {"poly", "mono"}
    expected = {"poly": (1.0, 1.3, 5.2e-3), "mono": (1.0, 1.0, 4.5e-3)}
    for dispersity, group in by_dispersity.items():
        assert sorted(r.config["contact"]["friction"] for r in group) == PAPER_FRICTIONS
        for run in group:
            grains, drive = run.config["grains"], run.config["drive"]
            assert (grains["radius_min"], grains["radius_max"], drive["inertia"]) == expected[dispersity]


@pytest.mark.parametrize("name", ALL_PROFILES)
def test_systems_a_b_c(name):
    runs = {r.inputs["system"]: r for r in runs_of(name, "systems")}
    assert set(runs) == {"A", "B", "C"}
    expected = {"A": (0.1, 0.2, 0.5), "B": (0.1, 0.2, 0.7), "C": (0.1, 0.5, 0.5)}
    for system, run in runs.items():
        contact = run.config["contact"]
        assert (contact["friction"], contact["friction_upper"], contact["interface"]) == expected[system]
        assert run.config["grains"]["radius_min"] == run.config["grains"]["radius_max"] == 1.0
        aspect = run.config["box"]["aspect"]
        assert aspect[1] > aspect[0] and aspect[1] > aspect[2], "box must be long in y"
        assert run.inputs["aspect"]
        if name != "smoke":
            assert run.config["output"]["layers"] >= 30
    if name == "paper":
        assert all(r.config["drive"]["inertia"] == 5e-4 for r in runs.values())


@pytest.mark.parametrize("name", ALL_PROFILES)
def test_critical_series_per_material(name):
    runs = runs_of(name, "critical")
    materials = {}
    for run in runs:
        materials.setdefault(run.config["contact"]["friction"], []).append(run)
        assert run.inputs["dispersity"] == "mono"
    assert sorted(materials) == [0.1, 0.2, 0.5]
    for group in materials.values():
        assert len({r.config["drive"]["inertia"] for r in group}) >= 2


@pytest.mark.parametrize("name", ALL_PROFILES)
def test_only_figure_ones_run_writes_contacts(name):
    profile = load_profile(name)
    runs = runsets.expand(profile)
    asking = [r for r in runs if r.config.get("output", {}).get("contacts")]
    assert len(asking) == 1, "contacts enter the hash: one run only"
    run = asking[0]
    assert run.inputs["snapshot"] and sum(bool(r.inputs.get("snapshot")) for r in runs) == 1
    assert run.set_name == "inertia" and run.inputs["kind"] == "series"
    series = [r.inputs["inertia_target"] for r in runs_of(name, "inertia")
              if r.inputs["kind"] == "series"]
    wanted = profile.analysis.get("snapshot_inertia") or min(series)
    nearest = min(series, key=lambda i: abs(math.log(i / wanted)))
    assert run.inputs["inertia_target"] == nearest
    # the other runs keep the configs (and hashes) they had
    assert all("output" not in r.config or "contacts" not in r.config["output"]
               for r in runs if r is not run)


def test_paper_profile_sizes_and_strains():
    grains = {s: {r.config["grains"]["count"] for r in runs_of("paper", s)}
              for s in ("inertia", "friction", "systems")}
    assert grains == {"inertia": {2500}, "friction": {5000}, "systems": {5000}}
    series_strains = [r.config["drive"]["strain"] for r in runs_of("paper", "inertia")
                      if r.inputs["kind"] == "series"]
    assert max(series_strains) == 100 and min(series_strains) >= 20
    assert {r.config["drive"]["strain"] for r in runs_of("paper", "friction")} == {30}
    assert {r.config["drive"]["strain"] for r in runs_of("paper", "systems")} == {100}


def test_smoke_profile_is_tiny():
    runs = runsets.expand(load_profile("smoke"))
    assert len(runs) <= 20
    for run in runs:
        assert run.config["grains"]["count"] <= 200
        assert run.config["drive"]["strain"] <= 1


def test_hash_depends_on_config_and_version_only():
    run = runs_of("smoke", "friction")[0]
    digest = cache.run_hash(run.config, "0.1.0")
    assert len(digest) == 16 and int(digest, 16) >= 0
    assert digest == cache.run_hash(dict(reversed(list(run.config.items()))), "0.1.0")
    assert digest != cache.run_hash(run.config, "0.1.1")
    changed = {**run.config, "drive": {**run.config["drive"], "strain": 0.6}}
    assert digest != cache.run_hash(changed, "0.1.0")
    # An integer in a profile gives the same run as the same float.
    as_int = simconfig.normalise_config({"contact": {"friction": 0}})
    assert as_int == simconfig.normalise_config({"contact": {"friction": 0.0}})
    assert isinstance(as_int["contact"]["friction"], float)


def test_shuffled_log_grid_includes_both_ends():
    import random
    values, order = runsets.shuffled_log_grid(0.02, 50.0, 6, random.Random(1))
    assert min(values) == 0.02 and max(values) == 50.0 and len(set(values)) == 6
    _, other = runsets.shuffled_log_grid(0.02, 50.0, 6, random.Random(1), avoid=order)
    assert all(a != b for a, b in zip(order, other))


# --- bad input --------------------------------------------------------------

def _single_line_error(result):
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("pipeline: error:")
    return lines[0]


def test_unknown_profile_is_a_one_line_error(fake_binary):
    line = _single_line_error(run_pipeline("status", "--profile", "nonesuch",
                                           "--binary", fake_binary))
    assert "unknown profile 'nonesuch'" in line and "smoke" in line


def test_malformed_profile_is_a_one_line_error(tmp_path, fake_binary):
    path = tmp_path / "broken.toml"
    path.write_text("[sets.inertia\ngrains = 3\n")
    line = _single_line_error(run_pipeline("run", "--profile", path, "--binary", fake_binary))
    assert "malformed TOML" in line


@pytest.mark.parametrize("old,new,message", [
    ("[sets.inertia]\n", "[sets.inertia]\ngrain = 3\n", "unknown key sets.inertia.grain"),
    ("preparation_time = 20.0", "preparation_tim = 20.0",
     "unknown simulator key numerics.preparation_tim"),
    ("frictions = [0.1, 0.5]", "frictions = [0.1, \"x\"]", "sets.friction.frictions[1]"),
    ("inertia = [8e-3, 2e-2]\nstrain = 0.3", "inertia = [8e-3, 2e-2]\nstrain = [0.3]",
     "strain has 1 values for 2"),
    ("inertia_range = [8e-3, 3e-2]", "inertia_range = [8e-3, 2e-1]", "inside the series"),
])
def test_bad_profile_values_are_one_line_errors(smoke_copy, fake_binary, old, new, message):
    path = smoke_copy((old, new))
    line = _single_line_error(run_pipeline("run", "--profile", path, "--binary", fake_binary))
    assert message in line


def test_profile_errors_name_the_key():
    with pytest.raises(ProfileError, match="missing key sets"):
        from pipeline.run.profile import PROFILE
        PROFILE({"profile": {}}, "")
