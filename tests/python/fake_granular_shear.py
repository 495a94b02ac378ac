#!/usr/bin/python3
"""A stand-in for build/bin/granular-shear, for testing the pipeline quickly.

It speaks the simulator's command line (README "Running one simulation") and
writes the README's output files with plausible numbers, working in
DIR.partial/ and renaming it to DIR at the end, with a checkpoint after every
sample so that a killed run can be resumed.  No physics: Φ and μ_eff are
smooth functions of I and μ plus a little seeded noise.

Knobs (environment variables):
  FAKE_GS_VERSION      version printed by --version (default 0.0.0-fake)
  FAKE_GS_SLEEP        seconds to sleep per sample (default 0)
  FAKE_GS_FAIL_WHEN    "section.key=value": fail (exit 1) after 2 samples
                       when the config has that value
  FAKE_GS_INVOCATIONS  file to which every simulation start appends one line
  FAKE_GS_IGNORE_TERMS number of SIGTERMs to ignore before stopping (default
                       0): 1 sleeps through a time-limit warning, so that the
                       task runs into the limit itself
"""
import argparse
import json
import math
import os
import pathlib
import random
import signal
import sys
import time
import tomllib

SECTIONS = {
    "grains": {"count", "radius_min", "radius_max", "density", "seed"},
    "contact": {"friction", "friction_upper", "interface"},
    "box": {"aspect"},
    "drive": {"pressure", "inertia", "shear_rate", "strain", "transient"},
    "numerics": {"dt", "dt_scale", "tolerance", "max_sweeps", "barostat_mass",
                 "overlap_correction", "preparation_time"},
    "output": {"layers", "sample_strain", "checkpoint_seconds", "snapshot_strain", "contacts"},
}
TIMESERIES_COLUMNS = ["t", "gamma", "Ly", "phi", "sxx", "syy", "szz", "sxy", "sxz", "syz",
                      "inertia", "contacts", "sweeps", "residual", "max_overlap",
                      "velocity_residual_rms", "velocity_residual_max"]

stop_requested = False


class ConfigError(Exception):
    pass


ignored_terms = 0


def request_stop(signum, frame):
    global stop_requested, ignored_terms
    if signum == signal.SIGTERM and ignored_terms < int(os.environ.get("FAKE_GS_IGNORE_TERMS", "0")):
        ignored_terms += 1
        return
    stop_requested = True


def parse_arguments(argv):
    parser = argparse.ArgumentParser(prog="granular-shear")
    parser.add_argument("--config")
    parser.add_argument("--out")
    parser.add_argument("--set", action="append", default=[])
    parser.add_argument("--resume", action="store_true")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--version", action="store_true")
    return parser.parse_args(argv)


def load_config(path, overrides):
    try:
        config = tomllib.loads(pathlib.Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise ConfigError(f"{path}: {error}")
    for item in overrides:
        name, _, value = item.partition("=")
        section, _, key = name.partition(".")
        config.setdefault(section, {})[key] = tomllib.loads(f"v = {value}")["v"]
    for section, table in config.items():
        if section not in SECTIONS:
            raise ConfigError(f"unknown section [{section}]")
        for key in table:
            if key not in SECTIONS[section]:
                raise ConfigError(f"unknown key {section}.{key}")
    for section, key in (("grains", "count"), ("grains", "radius_min"),
                         ("contact", "friction"), ("drive", "strain")):
        if key not in config.get(section, {}):
            raise ConfigError(f"missing required key {section}.{key}")
    grains = config["grains"]
    grains.setdefault("radius_max", grains["radius_min"])
    grains.setdefault("density", 1.0)
    grains.setdefault("seed", 1)
    drive = config["drive"]
    drive.setdefault("pressure", 1.0)
    if "inertia" not in drive and "shear_rate" not in drive:
        raise ConfigError("give drive.inertia or drive.shear_rate")
    drive.setdefault("transient", 0.25 * drive["strain"])
    config.setdefault("box", {}).setdefault("aspect", [1.0, 1.0, 1.0])
    numerics = config.setdefault("numerics", {})
    numerics.setdefault("dt_scale", 0.05)
    output = config.setdefault("output", {})
    output.setdefault("layers", 40)
    output.setdefault("sample_strain", 0.01)
    return config


def fail_requested(config):
    rule = os.environ.get("FAKE_GS_FAIL_WHEN")
    if not rule:
        return False
    name, _, value = rule.partition("=")
    section, _, key = name.partition(".")
    return config.get(section, {}).get(key) == tomllib.loads(f"v = {value}")["v"]


def diameter_of(config):
    return config["grains"]["radius_min"] + config["grains"]["radius_max"]


def inertia_of(config):
    drive, grains = config["drive"], config["grains"]
    if "inertia" in drive:
        return drive["inertia"]
    return drive["shear_rate"] * diameter_of(config) * math.sqrt(grains["density"] / drive["pressure"])


def material_law(friction, inertia):
    """Smooth, monotonic stand-ins for Φ(μ, I) and μ_eff(μ, I)."""
    phi_crit = 0.64 - 0.08 * friction / (friction + 0.1)
    mu_crit = 0.10 + 0.26 * friction / (friction + 0.05)
    return phi_crit - 0.6 * inertia, mu_crit + 1.5 * inertia


def write_atomically(path, text):
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text)
    temporary.replace(path)


def simulate(config, out, resume, quiet):
    final = pathlib.Path(out)
    partial = final.with_name(final.name + ".partial")
    if final.exists():
        print(f"error: {final} exists; refusing to overwrite a finished run", file=sys.stderr)
        return 1
    checkpoint = partial / "checkpoint.bin"
    canonical = json.dumps(config, sort_keys=True)
    start_sample = 0
    if resume:
        if not checkpoint.is_file():
            print(f"error: --resume but no {checkpoint}", file=sys.stderr)
            return 1
        state = json.loads(checkpoint.read_text())
        if state["config"] != canonical:
            print("error: resolved config differs from the checkpoint's", file=sys.stderr)
            return 1
        start_sample = state["sample"]
    else:
        if partial.exists():
            print(f"error: {partial} exists (an interrupted run): use --resume or remove it",
                  file=sys.stderr)
            return 1
        partial.mkdir(parents=True)

    record = os.environ.get("FAKE_GS_INVOCATIONS")
    if record:
        with open(record, "a") as stream:
            stream.write(f"{final.name} {'resume' if resume else 'fresh'} {start_sample}\n")

    drive, output = config["drive"], config["output"]
    strain = drive["strain"]
    n_samples = max(1, round(strain / output["sample_strain"]))
    inertia = inertia_of(config)
    friction = config["contact"]["friction"]
    phi, mu = material_law(friction, inertia)
    rng = random.Random(canonical)
    sleep = float(os.environ.get("FAKE_GS_SLEEP", "0"))
    will_fail = fail_requested(config)

    ts_path = partial / "timeseries.csv"
    if start_sample == 0:
        ts_path.write_text(",".join(TIMESERIES_COLUMNS) + "\n")
    else:
        # Drop rows written after the checkpoint, as a real resume would.
        lines = ts_path.read_text().splitlines()[: start_sample + 1]
        ts_path.write_text("\n".join(lines) + "\n")

    if not quiet and start_sample == 0:
        preparation = config["numerics"].get("preparation_time", 100.0)
        print(f"\rpreparing: t = {preparation:.0f} / {preparation:.0f}, phi = 0.600, "
              "1000 steps/s      ", end="", file=sys.stderr, flush=True)
    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    with open(ts_path, "a") as series:
        for sample in range(start_sample, n_samples):
            if stop_requested:
                write_atomically(checkpoint, json.dumps({"sample": sample, "config": canonical}))
                print(f"\nstopped at strain {sample * strain / n_samples:g}; checkpoint written, "
                      "continue with --resume", file=sys.stderr)
                return 3
            if will_fail and sample >= 2:
                print("error: simulated failure (FAKE_GS_FAIL_WHEN)", file=sys.stderr)
                return 1   # the real simulator's status for an error (3 = stopped, resumable)
            gamma = (sample + 1) * strain / n_samples
            series.write(",".join(f"{v:.6g}" for v in (
                gamma / 0.01, gamma, 20.0, phi + rng.gauss(0, 0.002), 1.0, 1.0, 0.9, -mu, 0.0,
                0.0, inertia, 300, 20, 1e-5, 1e-3)) + "\n")
            series.flush()
            write_atomically(checkpoint, json.dumps({"sample": sample + 1, "config": canonical}))
            if not quiet:   # the real simulator's progress format
                print(f"\rstrain {gamma:.3f} / {strain:.3f} ({100 * gamma / strain:.0f}%), "
                      f"1 strain/s, ETA 1s      ", end="", file=sys.stderr, flush=True)
            if sleep:
                time.sleep(sleep)

    # A generator of its own, so that a resumed run ends with the same numbers.
    write_outputs(config, partial, phi, mu, inertia, random.Random(canonical + "summary"))
    checkpoint.unlink()
    partial.rename(final)
    return 0


def write_outputs(config, partial, phi, mu, inertia, rng):
    grains, drive, output = config["grains"], config["drive"], config["output"]
    d = diameter_of(config)
    shear_rate = inertia / (d * math.sqrt(grains["density"] / drive["pressure"]))
    volume = grains["count"] * 4.0 / 3.0 * math.pi * ((grains["radius_min"] + grains["radius_max"]) / 2) ** 3 / phi
    aspect = config["box"]["aspect"]
    scale = (volume / (aspect[0] * aspect[1] * aspect[2])) ** (1 / 3)
    box = [a * scale for a in aspect]

    def measured(mean, err):
        return {"mean": mean + rng.gauss(0, err), "err": err}

    summary = {
        "phi": measured(phi, 0.001), "mu_eff": measured(mu, 0.002),
        "sxx_syy": measured(1.0, 0.003), "szz_syy": measured(0.9, 0.003),
        "syy": measured(drive["pressure"], 0.01 * drive["pressure"]),
        "inertia": inertia * (1 + rng.gauss(0, 0.001)), "shear_rate": shear_rate,
        "strain": drive["strain"], "transient": drive["transient"],
        "n_grains": grains["count"], "box": box,
        "max_overlap": 1e-3, "mean_sweeps": 25.0, "wall_seconds": 0.1, "diameter": d,
        "dt": config["numerics"]["dt_scale"] * d * math.sqrt(grains["density"] / drive["pressure"]),
        "n_samples": max(1, round(drive["strain"] / output["sample_strain"])),
        "final_box": box, "shear_offset": 0.3 * box[0],
    }
    (partial / "summary.json").write_text(json.dumps(summary, indent=2))

    layers = output["layers"]
    contact = config["contact"]
    rows = ["y,y_frac,vx,shear_rate_ratio,phi,tau,syy,friction,"
            "vx_err,shear_rate_ratio_err,phi_err,tau_err,syy_err"]
    for i in range(layers):
        y_frac = (i + 0.5) / layers
        upper = "interface" in contact and y_frac >= contact["interface"]
        friction = contact.get("friction_upper") if upper else contact["friction"]
        ratio = 1.0 + (0.3 * math.cos(2 * math.pi * y_frac) if "interface" in contact else 0.0)
        rows.append(",".join(f"{v:.6g}" for v in (
            y_frac * box[1], y_frac, y_frac - 0.5, ratio, phi, mu, 1.0, friction,
            1e-3, 0.02, 1e-3, 0.01, 0.01)))
    (partial / "profile.csv").write_text("\n".join(rows) + "\n")

    lines = ["x,y,z,radius,vx"]
    for _ in range(grains["count"]):
        y = rng.uniform(0, box[1])
        lines.append(",".join(f"{v:.6g}" for v in (
            rng.uniform(0, box[0]), y, rng.uniform(0, box[2]),
            rng.uniform(grains["radius_min"], grains["radius_max"]), shear_rate * 2 * (y - box[1] / 2))))
    (partial / "snapshot.csv").write_text("\n".join(lines) + "\n")
    if output.get("contacts"):
        rows = ["frame,i,j,kx,ky,kz,fn,ft,fx,fy,fz,px,py,pz"]
        for i in range(grains["count"] - 1):
            fn = rng.expovariate(1.0)
            rows.append(f"0,{i},{i + 1},0,0,0,{fn:.6g},0,{fn:.6g},0,0,0,0,0")
        (partial / "contacts.csv").write_text("\n".join(rows) + "\n")

    resolved = []
    for section in sorted(config):
        resolved.append(f"[{section}]")
        for key in sorted(config[section]):
            resolved.append(f"{key} = {json.dumps(config[section][key])}")
    (partial / "config.toml").write_text("\n".join(resolved) + "\n")
    # Last, as the simulator does: the list of result files with their sizes.
    files = {name: (partial / name).stat().st_size for name in (
        "config.toml", "timeseries.csv", "profile.csv", "snapshot.csv", "summary.json")}
    (partial / "manifest.json").write_text(json.dumps({
        "version": version(), "git_describe": "fake", "compiler": "python",
        "build_type": "fake", "seed": grains["seed"], "host": "test", "wall_seconds": 0.1,
        "files": files}))


def version():
    return os.environ.get("FAKE_GS_VERSION", "0.0.0-fake")


def main(argv=None):
    args = parse_arguments(argv)
    if args.version:
        print(f"granular-shear {version()}")
        return 0
    if not args.config or not args.out:
        print("error: --config and --out are required", file=sys.stderr)
        return 2
    try:
        config = load_config(args.config, args.set)
    except ConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return simulate(config, args.out, args.resume, args.quiet)


if __name__ == "__main__":
    sys.exit(main())
