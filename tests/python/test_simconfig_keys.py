"""The pipeline's table of simulator keys (pipeline/run/simconfig.py) and the
simulator's own schema (sim/src/config.cpp) name the same keys: a key the
simulator gains must not be refused by the pipeline, nor the reverse."""
import pathlib
import re

from pipeline.run import simconfig

CONFIG_CPP = pathlib.Path(__file__).resolve().parents[2] / "sim" / "src" / "config.cpp"
# Keys the pipeline never writes into a run's config: the thread count is a
# command-line choice of the executor (`--threads`), which changes no result.
COMMAND_LINE_ONLY = {("numerics", "threads")}


def simulator_schema():
    text = CONFIG_CPP.read_text()
    body = text[text.index("schema() {"):]
    body = body[:body.index("return keys;")]
    sections = re.findall(r'\{"(\w+)",\s*\{([^}]*)\}\}', body)
    assert sections, "schema() of config.cpp not found"
    return {(section, key) for section, keys in sections for key in re.findall(r'"(\w+)"', keys)}


def test_the_pipeline_knows_every_simulator_key_and_no_other():
    pipeline = {(section, key) for section, keys in simconfig.KEY_TYPES.items() for key in keys}
    simulator = simulator_schema()
    assert simulator - COMMAND_LINE_ONLY - pipeline == set(), "keys the pipeline would refuse"
    assert pipeline - simulator == set(), "keys the simulator would refuse"
    assert len(simulator) > 20


def test_a_velocity_rule_profile_passes_the_pipeline():
    config = simconfig.normalise_config({"numerics": {"stopping_rule": "velocity",
                                                      "velocity_tolerance": 0.3,
                                                      "residual_check_interval": 5}})
    assert config["numerics"]["velocity_tolerance"] == 0.3
    assert config["numerics"]["residual_check_interval"] == 5
