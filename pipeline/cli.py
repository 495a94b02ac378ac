"""Command line: ``python3 -m pipeline {run,status,analyse}``.

Exit status: 0 success; 1 a run failed or analysis could not finish;
2 bad input (unknown or malformed profile, missing simulator binary);
130 interrupted (rerun the same command to resume).
"""
import argparse
import json
import os
import statistics
import sys

from . import analysis, cache, runner, runsets, simconfig
from .profile import ProfileError, SET_NAMES, load_profile

DEFAULT_BINARY = "build/bin/granular-shear"
DEFAULT_RESULTS = "results"

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def _common(parser, with_only=True):
    parser.add_argument("--profile", default="quick",
                        help="profile name (pipeline/profiles/NAME.toml) or path to a "
                             "profile file (default: quick)")
    parser.add_argument("--results", default=DEFAULT_RESULTS,
                        help=f"results root (default: {DEFAULT_RESULTS})")
    parser.add_argument("--binary", default=DEFAULT_BINARY,
                        help=f"simulator executable (default: {DEFAULT_BINARY})")
    if with_only:
        parser.add_argument("--only", action="append", choices=SET_NAMES, metavar="SET",
                            help="restrict to one run set (repeatable): " + ", ".join(SET_NAMES))


def build_parser():
    parser = argparse.ArgumentParser(prog="python3 -m pipeline", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)

    run = commands.add_parser("run", help="run every missing simulation of a profile")
    _common(run)
    run.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                     help="simulations at a time (default: number of CPUs)")
    run.add_argument("--dry-run", action="store_true",
                     help="only say what would run and why (same as `status`)")

    status = commands.add_parser("status", help="list each run as done/missing/partial/stale")
    _common(status)

    analyse = commands.add_parser("analyse", aliases=["analyze"],
                                  help="write results/<profile>/tables/")
    _common(analyse, with_only=False)
    analyse.add_argument("--allow-missing", action="store_true",
                         help="write tables from the finished runs even if some are missing")
    analyse.add_argument("--simulator-version", default=None,
                         help="version whose runs to read, instead of asking --binary")
    return parser


def _error(message):
    print(f"pipeline: error: {message}", file=sys.stderr)


def seconds_per_grain_step(finished):
    """Median measured CPU cost of the finished runs, to turn estimates into hours."""
    rates = []
    for run, paths in finished:
        try:
            wall = json.loads((paths.final / "summary.json").read_text())["wall_seconds"]
        except (OSError, KeyError, ValueError):
            continue
        rates.append(wall / simconfig.estimated_cost(run.config))
    return statistics.median(rates) if rates else None


def print_status(profile, runs, version, results_root, stream=sys.stdout):
    """One line per run and per stale folder; returns {state: count}."""
    counts = {}
    work_left = 0.0
    finished = []
    for set_name in SET_NAMES:
        set_runs = [run for run in runs if run.set_name == set_name]
        if not set_runs:
            continue
        print(f"[{set_name}]", file=stream)
        for run in set_runs:
            paths = cache.run_paths(results_root, profile.name, run, version)
            state = cache.state_of(paths)
            counts[state] = counts.get(state, 0) + 1
            note = cache.STATE_REASONS[state]
            if state == cache.INCOMPLETE:
                note += f": {cache.completeness_problem(paths.final)}"
            if state == cache.DONE:
                finished.append((run, paths))
            else:
                cost = simconfig.estimated_cost(run.config)
                work_left += cost
                note += f"; ~{cost:.2g} grain-steps"
            print(f"  {state:<15} {paths.hash}  {run.label}  ({note})", file=stream)
        for path, reason in cache.stale_entries(results_root, profile.name, set_name,
                                                set_runs, version):
            counts[cache.STALE] = counts.get(cache.STALE, 0) + 1
            print(f"  {cache.STALE:<15} {path.name}  ({reason})", file=stream)
    summary = ", ".join(f"{n} {state}" for state, n in sorted(counts.items()))
    left = f"work left ~{work_left:.2g} grain-steps"
    rate = seconds_per_grain_step(finished)
    if rate is not None and work_left > 0:
        left += (f" ≈ {work_left * rate / 3600:.2g} CPU-hours at the {rate:.2g} s/grain-step "
                 f"measured on the finished runs")
    print(f"{len(runs)} runs of profile {profile.name} (simulator {version}): {summary}; "
          f"{left}", file=stream)
    return counts


def command_run(args, profile, runs, version):
    if args.dry_run:
        print_status(profile, runs, version, args.results)
        return 0
    if args.jobs < 1:
        _error("--jobs must be at least 1")
        return EXIT_BAD_INPUT
    result = runner.run_batch(runs, binary=args.binary, version=version,
                              results_root=args.results, profile_name=profile.name,
                              jobs=args.jobs)
    for line in runner.summary_lines(result, len(runs)):
        print(line, file=sys.stderr)
    if result.interrupted:
        return EXIT_INTERRUPTED
    return 0 if result.ok else EXIT_FAILED


def command_analyse(args, profile, version):
    try:
        tables, warnings = analysis.analyse(profile, version, args.results, args.allow_missing)
    except analysis.AnalysisError as error:
        _error(str(error))
        return EXIT_FAILED
    for warning in warnings:
        print(f"pipeline: warning: {warning}", file=sys.stderr)
    print(f"tables written to {tables}")
    return 0


def main(argv=None):
    try:
        return _main(argv)
    except BrokenPipeError:      # `... status | head`: not an error
        sys.stderr.close()
        return 0


def _main(argv):
    args = build_parser().parse_args(argv)
    try:
        profile = load_profile(args.profile)
        runs = runsets.expand(profile, getattr(args, "only", None))
    except ProfileError as error:
        _error(str(error))
        return EXIT_BAD_INPUT
    try:
        version = getattr(args, "simulator_version", None) or cache.simulator_version(args.binary)
    except cache.BinaryError as error:
        _error(str(error))
        return EXIT_BAD_INPUT
    if args.command == "run":
        return command_run(args, profile, runs, version)
    if args.command == "status":
        print_status(profile, runs, version, args.results)
        return 0
    return command_analyse(args, profile, version)
