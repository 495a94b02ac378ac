"""The simulator's config keys (README, "Config keys") and their value types.

The pipeline checks every simulator key a profile mentions against this table
so that a typo fails at once with the profile's name in the message, instead
of after a sweep of runs has been started.  Values are also coerced to the
declared type: ``friction = 0`` in a profile and ``friction = 0.0`` must give
the same run hash, and the simulator must receive a float where it wants one.
"""

FLOAT = "float"
INT = "int"
VECTOR3 = "vector3"
BOOL = "bool"
STRING = "string"

KEY_TYPES = {
    "grains": {
        "count": INT,
        "radius_min": FLOAT,
        "radius_max": FLOAT,
        "density": FLOAT,
        "seed": INT,
    },
    "contact": {
        "friction": FLOAT,
        "friction_upper": FLOAT,
        "interface": FLOAT,
    },
    "box": {
        "aspect": VECTOR3,
    },
    "drive": {
        "pressure": FLOAT,
        "inertia": FLOAT,
        "shear_rate": FLOAT,
        "strain": FLOAT,
        "transient": FLOAT,
    },
    "numerics": {
        "dt": FLOAT,
        "dt_scale": FLOAT,
        "stopping_rule": STRING,
        "stress_tolerance": FLOAT,
        "penetration_tolerance": FLOAT,
        "tolerance": FLOAT,
        "tolerance_strain_step": FLOAT,
        "velocity_tolerance": FLOAT,
        "residual_check_interval": INT,
        "max_sweeps": INT,
        "acceleration": STRING,
        "skin": FLOAT,
        "barostat_mass": FLOAT,
        "overlap_correction": FLOAT,
        "preparation_time": FLOAT,
    },
    "output": {
        "layers": INT,
        "sample_strain": FLOAT,
        "checkpoint_seconds": FLOAT,
        "snapshot_strain": FLOAT,
        "contacts": BOOL,
    },
}

# Simulator defaults the pipeline needs for its own estimates (cost, ETA);
# they never enter a config file, so a changed default cannot go unnoticed:
# the simulator version is part of every run hash.
DEFAULT_DT_SCALE = 0.05
DEFAULT_PREPARATION_TIME = 100.0
MAX_STRAIN_PER_STEP = 1e-3   # the simulator's kAutoStrainPerStep (sim/include/granular/config_bounds.hpp)
# numerics.tolerance and numerics.tolerance_strain_step (sim/include/granular/config.hpp)
DEFAULT_TOLERANCE = 1e-3
DEFAULT_TOLERANCE_STRAIN_STEP = 2.5e-4


class SimConfigError(ValueError):
    """A simulator key or value that the simulator would reject."""


def is_number(value):
    """An int or float that is not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def coerce_value(section, key, value):
    """Return `value` as the type the simulator expects for section.key."""
    kind = KEY_TYPES[section][key]
    name = f"{section}.{key}"
    if kind == INT:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SimConfigError(f"{name} must be an integer, got {value!r}")
        return int(value)
    if kind == BOOL:
        if not isinstance(value, bool):
            raise SimConfigError(f"{name} must be true or false, got {value!r}")
        return value
    if kind == STRING:
        if not isinstance(value, str):
            raise SimConfigError(f"{name} must be a string, got {value!r}")
        return value
    if kind == FLOAT:
        if not is_number(value):
            raise SimConfigError(f"{name} must be a number, got {value!r}")
        return float(value)
    if not (isinstance(value, list) and len(value) == 3 and all(map(is_number, value))):
        raise SimConfigError(f"{name} must be a list of 3 numbers, got {value!r}")
    return [float(v) for v in value]


def normalise_config(config):
    """Check every key of a nested {section: {key: value}} config; coerce values."""
    result = {}
    for section, table in config.items():
        if section not in KEY_TYPES:
            raise SimConfigError(f"unknown simulator section [{section}]")
        if not isinstance(table, dict):
            raise SimConfigError(f"simulator section [{section}] must be a table")
        for key, value in table.items():
            if key not in KEY_TYPES[section]:
                raise SimConfigError(f"unknown simulator key {section}.{key}")
            result.setdefault(section, {})[key] = coerce_value(section, key, value)
    return result


def merge_configs(*configs):
    """Merge nested configs; later ones win key by key."""
    merged = {}
    for config in configs:
        for section, table in config.items():
            merged.setdefault(section, {}).update(table)
    return merged


def estimated_step_counts(config):
    """(preparation steps, shear steps) of a run, from the README's dt rule.

    Only an estimate for scheduling and ETAs: with dt = dt_scale·t0 and
    I = γ̇·t0, a shear step advances the strain by I·dt_scale (at most
    MAX_STRAIN_PER_STEP); preparation lasts preparation_time·t0.
    """
    numerics = config.get("numerics", {})
    preparation = numerics.get("preparation_time", DEFAULT_PREPARATION_TIME)
    return preparation / step_scale(config), config["drive"]["strain"] / strain_per_step(config)


def step_scale(config):
    """The time step in units of t0 before the strain-per-step cap: an
    explicit numerics.dt over t0, else numerics.dt_scale or its default."""
    numerics = config.get("numerics", {})
    if "dt" in numerics:
        return numerics["dt"] / _time_unit(config)
    return numerics.get("dt_scale", DEFAULT_DT_SCALE)


def strain_per_step(config):
    """γ̇·dt of a shear step: I·dt_scale, at most MAX_STRAIN_PER_STEP."""
    return min(imposed_inertia(config) * step_scale(config), MAX_STRAIN_PER_STEP)


def shear_tolerance(config):
    """The impulse tolerance of a shear step, as the simulator's
    Config::shear_tolerance: numerics.tolerance, shrunk in proportion to the
    strain per step below numerics.tolerance_strain_step (0: fixed)."""
    numerics = config.get("numerics", {})
    tolerance = numerics.get("tolerance", DEFAULT_TOLERANCE)
    reference = numerics.get("tolerance_strain_step", DEFAULT_TOLERANCE_STRAIN_STEP)
    if reference <= 0:
        return tolerance
    return tolerance * min(1.0, strain_per_step(config) / reference)


def _time_unit(config):
    """t0 = d sqrt(rho/p), with d the mean of the smallest and largest diameter."""
    grains, drive = config["grains"], config["drive"]
    diameter = grains["radius_min"] + grains.get("radius_max", grains["radius_min"])
    return diameter * (grains.get("density", 1.0) / drive.get("pressure", 1.0)) ** 0.5


def imposed_inertia(config):
    """The inertia number a run is driven at: given, or γ̇ t0 from a shear rate."""
    drive = config["drive"]
    if drive.get("inertia") is not None:
        return drive["inertia"]
    return drive["shear_rate"] * _time_unit(config)


def estimated_cost(config):
    """Grain-steps: proportional to the CPU time of a run."""
    return config["grains"]["count"] * sum(estimated_step_counts(config))


def preparation_share(config):
    """Estimated fraction of a run's work spent before shearing starts."""
    preparation, shear = estimated_step_counts(config)
    return preparation / (preparation + shear)
