"""Expand a profile into the list of simulator runs it asks for.

Each run is a complete simulator config (nested dict with the README's keys)
plus descriptive inputs (kind, dispersity, friction, ...) that the analysis
writes into the tables.  The expansion is deterministic: the "random"
combinations of the inertia set come from a seeded generator, so a profile
always expands to the same runs.
"""
import dataclasses
import math
import random

from . import simconfig
from .profile import ProfileError, SET_NAMES


@dataclasses.dataclass
class Run:
    set_name: str
    label: str      # short human-readable name, e.g. "series I=0.001"
    inputs: dict    # descriptive inputs: table columns, never hashed
    config: dict    # the simulator config: hashed, written as TOML


def dispersity(radius_min, radius_max):
    return "mono" if radius_min == radius_max else "poly"


def round_significant(value, digits=3):
    """Round for readable configs; the randomness is in the combination."""
    if value == 0:
        return 0.0
    return float(f"{value:.{digits}g}")


def log_grid(low, high, n):
    """n values log-evenly spaced over [low, high], both ends included (exactly).

    A grid instead of independent log-uniform draws guarantees that the values
    really span the whole range (the paper's "factors over 1000" for ρ and p,
    50 for Δt), whatever the seed; the randomness is in how the grids of the
    different parameters are combined.
    """
    if n == 1:
        return [round_significant(math.sqrt(low * high))]
    inner = [round_significant(low * (high / low) ** (k / (n - 1))) for k in range(1, n - 1)]
    return [low] + inner + [high]


def shuffled_log_grid(low, high, n, rng, avoid=None):
    """log_grid in random order; with `avoid` (an earlier order) no position
    repeats its grid index, so e.g. ρ and p are never drawn from the same step
    of their grids (which for equal ranges would mean ρ/p = 1, t0 unchanged)."""
    order = list(range(n))
    rng.shuffle(order)
    while avoid is not None and n > 1 and any(a == b for a, b in zip(order, avoid)):
        rng.shuffle(order)
    grid = log_grid(low, high, n)
    return [grid[k] for k in order], order


def per_run(value, n):
    """A profile value given once for a series, or once per run."""
    return list(value) if isinstance(value, list) else [value] * n


def _grain_config(count, radius_min, radius_max, seed, density=1.0):
    return {"grains": {"count": count, "radius_min": radius_min,
                       "radius_max": radius_max, "seed": seed, "density": density}}


class _SetBuilder:
    """Combines profile defaults, set-wide simulator keys and per-run keys."""

    def __init__(self, profile, set_name):
        self.defaults = profile.defaults
        self.set_table = profile.sets[set_name]
        self.set_name = set_name
        self.runs = []

    def add(self, label, inputs, run_keys):
        set_keys = self.set_table.get("simulator", {})
        for section, table in set_keys.items():
            for key in table:
                if key in run_keys.get(section, {}):
                    raise ProfileError(
                        f"sets.{self.set_name}.simulator.{section}.{key} is set by the "
                        f"run set itself; change the set's own key instead")
        config = simconfig.normalise_config(
            simconfig.merge_configs(self.defaults, set_keys, run_keys))
        inputs = dict(inputs)
        inputs.setdefault("n_grains", config["grains"]["count"])
        inputs.setdefault("seed", config["grains"].get("seed", 1))
        inputs.setdefault("strain", config["drive"]["strain"])
        inputs.setdefault("dt_scale", config.get("numerics", {}).get(
            "dt_scale", simconfig.DEFAULT_DT_SCALE))
        self.runs.append(Run(self.set_name, label, inputs, config))


def snapshot_series_index(inertias, wanted):
    """Index of the inertia-series run whose final frame figure 1 draws: the
    one nearest to `wanted` on a log scale (default: the smallest I)."""
    if wanted is None:
        return min(range(len(inertias)), key=lambda k: inertias[k])
    return min(range(len(inertias)), key=lambda k: abs(math.log(inertias[k] / wanted)))


def _fmt(value):
    return f"{value:g}"


def inertia_runs(profile):
    build = _SetBuilder(profile, "inertia")
    s = build.set_table
    common = {"dispersity": dispersity(s["radius_min"], s["radius_max"]),
              "friction": s["friction"]}
    series = s["series"]
    strains = per_run(series["strain"], len(series["inertia"]))
    # Only figure 1's run writes its contacts (output keys enter the hash:
    # asking every run for them would recompute every run).
    snapshot = snapshot_series_index(series["inertia"], profile.analysis.get("snapshot_inertia"))
    for index, (inertia, strain) in enumerate(zip(series["inertia"], strains)):
        keys = simconfig.merge_configs(
            _grain_config(s["grains"], s["radius_min"], s["radius_max"], s["seed"],
                          series["density"]),
            {"contact": {"friction": s["friction"]},
             "drive": {"inertia": inertia, "pressure": series["pressure"], "strain": strain}})
        if "dt_scale" in series:
            keys["numerics"] = {"dt_scale": series["dt_scale"]}
        if index == snapshot:
            keys["output"] = {"contacts": True}
        build.add(f"series I={_fmt(inertia)}",
                  {**common, "kind": "series", "density": series["density"],
                   "pressure": series["pressure"], "inertia_target": inertia,
                   "snapshot": index == snapshot}, keys)

    combos = s["random"]
    n = combos["count"]
    rng = random.Random(combos["rng_seed"])
    # Draw in a fixed order so that a profile always yields the same combos.
    inertias, _ = shuffled_log_grid(*combos["inertia_range"], n, rng)
    densities, density_order = shuffled_log_grid(*combos["density_range"], n, rng)
    pressures, _ = shuffled_log_grid(*combos["pressure_range"], n, rng, avoid=density_order)
    # Not shuffled: the smallest time steps go with the largest I, so that the
    # 50x range of dt does not put 1/(I dt) steps per strain on one run.
    dt_grid = log_grid(*combos["dt_scale_range"], n)
    by_inertia = sorted(range(n), key=lambda k: inertias[k], reverse=True)
    dt_scales = [0.0] * n
    for rank, k in enumerate(by_inertia):
        dt_scales[k] = dt_grid[rank]
    low, high = min(series["inertia"]), max(series["inertia"])
    for i, (inertia, rho, p, dt_scale) in enumerate(zip(inertias, densities, pressures, dt_scales)):
        if not low <= inertia <= high:
            raise ProfileError(
                f"sets.inertia.random.inertia_range must lie inside the series' "
                f"range [{_fmt(low)}, {_fmt(high)}]")
        keys = simconfig.merge_configs(
            _grain_config(s["grains"], s["radius_min"], s["radius_max"], s["seed"], rho),
            {"contact": {"friction": s["friction"]},
             "drive": {"inertia": inertia, "pressure": p, "strain": combos["strain"]},
             "numerics": {"dt_scale": dt_scale}})
        build.add(f"random#{i} I={_fmt(inertia)} rho={_fmt(rho)} p={_fmt(p)} dt={_fmt(dt_scale)}",
                  {**common, "kind": "random", "density": rho, "pressure": p,
                   "dt_scale": dt_scale, "inertia_target": inertia}, keys)
    return build.runs


def friction_runs(profile):
    build = _SetBuilder(profile, "friction")
    s = build.set_table
    for name, variant in s["variants"].items():
        for friction in s["frictions"]:
            keys = simconfig.merge_configs(
                _grain_config(s["grains"], variant["radius_min"], variant["radius_max"], s["seed"]),
                {"contact": {"friction": friction},
                 "drive": {"inertia": variant["inertia"], "strain": s["strain"]}})
            build.add(f"{name} mu={_fmt(friction)}",
                      {"dispersity": name, "friction": friction,
                       "inertia_target": variant["inertia"]}, keys)
    return build.runs


def systems_runs(profile):
    build = _SetBuilder(profile, "systems")
    s = build.set_table
    for name, cell in s["variants"].items():
        keys = simconfig.merge_configs(
            _grain_config(s["grains"], s["radius_min"], s["radius_max"], s["seed"]),
            {"contact": {"friction": cell["friction"], "friction_upper": cell["friction_upper"],
                         "interface": cell["interface"]},
             "box": {"aspect": s["aspect"]},
             "drive": {"inertia": s["inertia"], "strain": s["strain"]},
             "output": {"layers": s["layers"]}})
        build.add(f"system {name}",
                  {"system": name, "dispersity": dispersity(s["radius_min"], s["radius_max"]),
                   "friction": cell["friction"], "friction_upper": cell["friction_upper"],
                   "interface": cell["interface"], "inertia_target": s["inertia"],
                   "aspect": "x".join(_fmt(a) for a in s["aspect"])}, keys)
    return build.runs


def critical_runs(profile):
    build = _SetBuilder(profile, "critical")
    s = build.set_table
    strains = per_run(s["strain"], len(s["inertia"]))
    for friction in s["frictions"]:
        for inertia, strain in zip(s["inertia"], strains):
            keys = simconfig.merge_configs(
                _grain_config(s["grains"], s["radius_min"], s["radius_max"], s["seed"]),
                {"contact": {"friction": friction},
                 "drive": {"inertia": inertia, "strain": strain}})
            build.add(f"mu={_fmt(friction)} I={_fmt(inertia)}",
                      {"dispersity": dispersity(s["radius_min"], s["radius_max"]),
                       "friction": friction, "inertia_target": inertia}, keys)
    return build.runs


EXPANDERS = {
    "inertia": inertia_runs,
    "friction": friction_runs,
    "systems": systems_runs,
    "critical": critical_runs,
}
assert tuple(EXPANDERS) == SET_NAMES


def expand(profile, only=None):
    """All runs of the profile, set by set (or only the sets named in `only`)."""
    runs = []
    for name in SET_NAMES:
        if only and name not in only:
            continue
        try:
            runs.extend(EXPANDERS[name](profile))
        except (simconfig.SimConfigError, ProfileError) as error:
            raise ProfileError(f"profile {profile.path}: {error}") from None
    return runs
