"""Config fuzz: random mutations of a valid config against the real simulator.

Each mutation (fixed seed) is first given to ``--print-config``.  Refused: exit
2, one line on stderr, and a run with ``--out`` is refused the same way
without creating anything.  Accepted: the printed config holds no NaN/inf;
if the work estimate it prints is small, the run itself is done and must exit
0 (or 2, for a box the neighbour search cannot handle, again writing
nothing) with no NaN, inf or null in any file.  Exit 1, a crash or a
timeout fails the test.
"""
import collections
import math
import random
import re
import subprocess

import pytest

from conftest import REAL_BINARY

SEED = 20261214
MUTATIONS = 400
# Accepted configs are run when their estimated work is below this (a few
# tenths of a second each); the rest are checked through --print-config only.
RUN_GRAIN_STEPS = 2e5

# Values as TOML literals, so that wrong types and nan/inf can be written.
BASE = {
    "grains": {"count": "80", "radius_min": "1.0", "radius_max": "1.2", "density": "1.0",
               "seed": "3"},
    "contact": {"friction": "0.3"},
    "box": {"aspect": "[1.0, 1.0, 1.0]"},
    "drive": {"pressure": "1.0", "inertia": "0.05", "strain": "0.05"},
    # (numerics.threads is left at its default: a mutation to 1e3 threads
    # would be valid and only slow the shared machine down.)
    "numerics": {"dt_scale": "0.05", "tolerance": "1e-3", "max_sweeps": "200",
                 "barostat_mass": "0.1", "overlap_correction": "0.2",
                 "preparation_time": "2.0", "stopping_rule": '"stress"',
                 "stress_tolerance": "1e-3", "penetration_tolerance": "5e-4", "skin": "0.1"},
    "output": {"layers": "4", "sample_strain": "0.01", "checkpoint_seconds": "120"},
}
OPTIONAL_KEYS = {
    "contact": ["friction_upper", "interface"],
    "drive": ["shear_rate", "transient"],
    "numerics": ["dt"],
}
ODD_VALUES = ['"text"', "true", "[1, 2]", "{ a = 1 }", "1979-05-27", '""', "nan", "-nan", "inf",
              "-inf", "0", "-1", "0.0", "1e300", "-1e300", "1e-300", "4611686018427387904",
              "9223372036854775807", "-9223372036854775808", "0.5", "1", "2", "1e6", "1e-6",
              "[1.0, 1.0, 1e-300]", "[1.0, 2.0, 1.0]", "[0, 1, 1]", "[nan, 1, 1]"]
NONFINITE_TEXT = re.compile(r"(?i)\b(nan|inf|infinity|null)\b")


def render(config):
    lines = []
    for section, table in config.items():
        lines.append(f"[{section}]")
        lines += [f"{key} = {value}" for key, value in table.items()]
    return "\n".join(lines) + "\n"


def scaled(value, rng):
    """The value times a random power of ten, or negated."""
    try:
        number = float(value)
    except ValueError:
        return value
    if rng.random() < 0.3:
        return repr(-number)
    return repr(number * 10.0 ** rng.choice([-300, -12, -6, -3, -1, 1, 3, 6, 12, 300]))


def mutate_config(config, rng):
    """One structural or value mutation in place; returns its description."""
    section = rng.choice(list(config))
    kind = rng.choice(["odd", "odd", "scale", "scale", "delete", "unknown", "contradict",
                       "optional"])
    if kind == "odd" and config[section]:
        key = rng.choice(list(config[section]))
        config[section][key] = rng.choice(ODD_VALUES)
        return f"{section}.{key} = {config[section][key]}"
    if kind == "scale" and config[section]:
        key = rng.choice(list(config[section]))
        config[section][key] = scaled(config[section][key], rng)
        return f"{section}.{key} = {config[section][key]}"
    if kind == "delete" and config[section]:
        key = rng.choice(list(config[section]))
        del config[section][key]
        return f"delete {section}.{key}"
    if kind == "unknown":
        if rng.random() < 0.5:
            config[section]["speed"] = "1.0"
            return f"unknown key {section}.speed"
        config["extras"] = {"a": "1"}
        return "unknown section [extras]"
    if kind == "contradict":
        choice = rng.randrange(5)
        if choice == 0:
            config["drive"]["shear_rate"] = "0.01"
            return "inertia and shear_rate"
        if choice == 1:
            config["contact"]["friction_upper"] = "0.5"
            return "friction_upper without interface"
        if choice == 2:
            config["contact"]["interface"] = "0.5"
            return "interface without friction_upper"
        if choice == 3:
            config["drive"]["transient"] = config["drive"].get("strain", "1.0")
            return "transient = strain"
        config["grains"]["radius_max"] = "0.5"
        return "radius_max < radius_min"
    # An optional key with a random (often sane) value.
    section = rng.choice(list(OPTIONAL_KEYS))
    key = rng.choice(OPTIONAL_KEYS[section])
    config[section][key] = rng.choice(["0.5", "0.01", "1e-3", "0.02"] + ODD_VALUES[:8])
    return f"{section}.{key} = {config[section][key]}"


def break_text(text, rng):
    """Broken TOML: a character removed or inserted, a line doubled or cut."""
    position = rng.randrange(len(text))
    choice = rng.randrange(4)
    if choice == 0:
        return text[:position] + text[position + 1:], "character removed"
    if choice == 1:
        return text[:position] + rng.choice("=[]\"'#,.") + text[position:], "character inserted"
    if choice == 2:
        lines = text.splitlines(keepends=True)
        k = rng.randrange(len(lines))
        return "".join(lines[:k + 1] + lines[k:]), "line doubled"
    return text[:position], "text cut short"


def mutations():
    rng = random.Random(SEED)
    cases = []
    for _ in range(MUTATIONS):
        config = {section: dict(table) for section, table in BASE.items()}
        described = [mutate_config(config, rng) for _ in range(rng.choice([1, 1, 1, 2]))]
        text = render(config)
        if rng.random() < 0.12:
            text, how = break_text(text, rng)
            described.append(how)
        cases.append(("; ".join(described), text))
    return cases


def simulator(*args, timeout=60):
    return subprocess.run([str(REAL_BINARY), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def estimated_grain_steps(printed):
    match = re.search(r"^# estimated steps: .*, (\S+) grain-steps$", printed, re.MULTILINE)
    assert match, f"--print-config printed no work estimate:\n{printed}"
    return float(match.group(1))


def assert_refused(result, what):
    assert result.returncode == 2, f"{what}: exit {result.returncode}: {result.stderr}"
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("granular-shear: "), \
        f"{what}: not a one-line message: {result.stderr!r}"


def test_mutated_configs_are_refused_cleanly_or_run_cleanly(tmp_path):
    if not REAL_BINARY.is_file():
        pytest.fail(f"{REAL_BINARY} is not built (make sim)")
    outcomes = collections.Counter()
    for index, (what, text) in enumerate(mutations()):
        config = tmp_path / f"m{index}.toml"
        config.write_text(text)
        out = tmp_path / f"out{index}"
        what = f"mutation {index} ({what})"
        printed = simulator("--config", config, "--print-config")
        assert printed.returncode in (0, 2), f"{what}: exit {printed.returncode}: {printed.stderr}"
        if printed.returncode == 2:
            assert_refused(printed, what)
            assert_refused(simulator("--config", config, "--out", out, "--quiet"), what)
            assert not out.exists() and not out.with_name(out.name + ".partial").exists(), \
                f"{what}: output written on refusal"
            outcomes["refused"] += 1
            continue
        assert not NONFINITE_TEXT.search(printed.stdout.split("# estimated")[0]), \
            f"{what}: non-finite value in the resolved config:\n{printed.stdout}"
        work = estimated_grain_steps(printed.stdout)
        assert math.isfinite(work) and work > 0, what
        if work > RUN_GRAIN_STEPS:
            outcomes["accepted, too long to run here"] += 1
            continue
        ran = simulator("--config", config, "--out", out, "--quiet", timeout=120)
        if ran.returncode == 2:   # refused once the box is built (too small)
            assert_refused(ran, what)
            assert not out.exists() and not out.with_name(out.name + ".partial").exists(), what
            outcomes["refused by the box check"] += 1
            continue
        assert ran.returncode == 0, f"{what}: exit {ran.returncode}: {ran.stderr}"
        # Every text file, frames included; the .vtp frames hold base64 floats
        # (the same values as trajectory.xyz), which a text search cannot read.
        for path in (p for p in out.rglob("*") if p.is_file() and p.suffix != ".vtp"):
            found = NONFINITE_TEXT.search(path.read_text())
            assert not found, f"{what}: {path.name} contains {found.group(0)}"
        outcomes["ran"] += 1
    print("config fuzz:", MUTATIONS, "mutations:", dict(outcomes))
    assert sum(outcomes.values()) == MUTATIONS
    # The fuzz is only worth something if it reaches both sides.
    assert outcomes["refused"] >= MUTATIONS // 2 and outcomes["ran"] >= 10, outcomes
