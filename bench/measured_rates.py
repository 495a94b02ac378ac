"""Seconds per estimated grain-step of finished runs: what pipeline/run/cost.py's
DEFAULT_RATE_BY_INERTIA is measured from.

    python3 bench/measured_rates.py [--version 0.6] results/quick [more folders ...]

Each folder is searched (recursively) for finished runs, i.e. folders
holding summary.json, manifest.json and config.toml; --version keeps the runs
whose simulator version starts with it. Printed per run: set (the parent
folder), simulator version, I, grains, stopping rule and tolerance, sweeps
per step, wall seconds, the grain-steps simconfig.estimated_cost expects,
and their ratio; then the median rate per I, for each stopping rule.
"""
import argparse
import json
import pathlib
import statistics
import sys
import tomllib
from collections import defaultdict

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
from pipeline.run import simconfig  # noqa: E402


def finished_runs(folder):
    for summary in sorted(pathlib.Path(folder).rglob("summary.json")):
        run = summary.parent
        if (run / "manifest.json").exists() and (run / "config.toml").exists():
            yield run


def numerics_label(config):
    n = config.get("numerics", {})
    rule = n.get("stopping_rule", "impulse")
    tolerance = (n.get("tolerance", 1e-3) if rule == "impulse"
                 else n.get("stress_tolerance", 1e-3))
    label = f"{rule} {tolerance:g}"
    if rule == "impulse":
        # Since simulator 0.7 the shear steps may run at a tighter tolerance.
        shear = simconfig.shear_tolerance(config)
        if abs(shear - tolerance) > 1e-6 * tolerance:
            label += f" (shear {shear:.2g})"
    return label + ("" if n.get("acceleration", "conjugate_gradient")
                    == "conjugate_gradient" else " plain")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--version", default="", help="simulator version prefix, e.g. 0.6")
    p.add_argument("folders", nargs="+", help="folders of finished runs")
    args = p.parse_args(argv)
    by_inertia = defaultdict(list)
    print("| set | simulator | I | grains | numerics | sweeps/step | wall s | grain-steps "
          "| s per grain-step |")
    print("|---|---|---|---|---|---|---|---|---|")
    for folder in args.folders:
        if not pathlib.Path(folder).is_dir():
            sys.exit(f"measured_rates.py: no folder {folder}")
        for run in finished_runs(folder):
            manifest = json.loads((run / "manifest.json").read_text())
            version = str(manifest.get("version", "?"))
            if not version.startswith(args.version):
                continue
            config = tomllib.loads((run / "config.toml").read_text())
            summary = json.loads((run / "summary.json").read_text())
            wall = manifest["wall_seconds"]
            inertia = simconfig.imposed_inertia(config)
            cost = simconfig.estimated_cost(config)
            label = numerics_label(config)
            by_inertia[(label, inertia)].append(wall / cost)
            print(f"| {run.parent.name} | {version.split('+')[0]} | {inertia:g} | {config['grains']['count']} | {label} "
                  f"| {summary['mean_sweeps']:.1f} | {wall:.0f} | {cost:.2e} | {wall / cost:.2e} |")
    print("\n| numerics | I | runs | median s per grain-step |")
    print("|---|---|---|---|")
    for (label, inertia), rates in sorted(by_inertia.items()):
        print(f"| {label} | {inertia:g} | {len(rates)} | {statistics.median(rates):.2e} |")


if __name__ == "__main__":
    main()
