#!/usr/bin/python3
"""Fault soak: SIGKILL the pipeline at random moments of the smoke profile.

A power cut, an OOM kill or `kill -9` of a terminal leaves whatever the
pipeline and its simulators had written at that instant.  This script starts
`python3 -m pipeline run --profile smoke`, kills its process group with
SIGKILL after a random delay, and kills every simulator that outlived it
(they run in sessions of their own, so a process-group kill alone leaves
them running; the soak is made their subreaper to find them), as a machine
crash would.  After each kill it checks every run of the profile:

  * a run the cache takes as done (pipeline/run/cache.py) must be complete: its
    folder holds the same files as the uninterrupted reference run's, and
    each is identical to it (summary.json up to the wall-clock timings; the
    manifest, which records host and times, is left out);
  * everything else is counted as missing, resumable (checkpoint),
    restartable or incomplete: the next invocation has to deal with it.

The next invocation is the next kill's run; each kill comes at a random
moment of the work still left.  After the last kill of a round one run goes
to the end, `pipeline analyse` writes the tables, and they must equal the
reference's tables (up to the wall_seconds column).  Should a run finish
before its kill, that round is completed and checked the same way and a new
one starts from nothing, until the requested number of kills has landed.

  tests/fault_soak.py --binary build/bin/granular-shear --kills 20 --work build/soak
  (make soak); make test runs a short version on one run set
  (tests/python/test_fault_soak.py).

Exit status 0 when every check held, 1 otherwise; the last line sums up.
"""
import argparse
import csv
import ctypes
import json
import os
import pathlib
import random
import shutil
import signal
import subprocess
import sys
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from pipeline.run import cache, runsets, simconfig  # noqa: E402
from pipeline.run.profile import load_profile  # noqa: E402

PROFILE = "smoke"
PR_SET_CHILD_SUBREAPER = 36
# The only machine-dependent numbers of a run (summary.json) and of the tables.
TIMING_KEYS = {"wall_seconds", "solver_seconds", "search_seconds"}


class SoakFailure(AssertionError):
    pass


def become_subreaper():
    """Orphaned descendants are re-parented to us instead of to init."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_CHILD_SUBREAPER)")


def children_of(pid):
    found = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def pipeline_command(command, results, binary, jobs):
    extra = ["--jobs", str(jobs)] if command == "run" else []
    return [sys.executable, "-m", "pipeline", command, "--profile", PROFILE,
            "--results", str(results), "--binary", str(binary), *extra]


def run_to_end(command, results, binary, jobs, log):
    with open(log, "a") as stream:
        result = subprocess.run(pipeline_command(command, results, binary, jobs), cwd=REPO,
                                stdout=stream, stderr=stream, timeout=3600)
    if result.returncode != 0:
        raise SoakFailure(f"`pipeline {command}` exited {result.returncode} (log {log})")


def kill_at(delay, results, binary, jobs, log):
    """Start a run, SIGKILL it (and every survivor) after `delay` seconds.

    Returns (killed: bool, orphans: number of simulators left running by the
    process-group kill)."""
    with open(log, "a") as stream:
        process = subprocess.Popen(pipeline_command("run", results, binary, jobs), cwd=REPO,
                                   stdout=stream, stderr=stream, start_new_session=True)
    try:
        process.wait(timeout=delay)
        return False, 0          # finished before the kill
    except subprocess.TimeoutExpired:
        pass
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    orphans = 0
    while True:
        survivors = children_of(os.getpid())
        if not survivors:
            return True, orphans
        for pid in survivors:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
            orphans += 1


def comparable_summary(path):
    summary = json.loads(path.read_text())
    return {key: value for key, value in summary.items() if key not in TIMING_KEYS}


def check_runs(results, reference, runs, version):
    """{state: count} of every run; raises SoakFailure for a run wrongly taken as done."""
    counts = {}
    for run in runs:
        paths = cache.run_paths(results, PROFILE, run, version)
        state = cache.state_of(paths)
        counts[state] = counts.get(state, 0) + 1
        if state != cache.DONE:
            continue
        name = f"{run.set_name}/{run.label} ({paths.hash})"
        present = {str(p.relative_to(paths.final)) for p in paths.final.rglob("*")
                   if p.is_file()}
        ref = cache.run_paths(reference, PROFILE, run, version).final
        expected = {str(p.relative_to(ref)) for p in ref.rglob("*") if p.is_file()}
        if present != expected:
            raise SoakFailure(f"{name} taken as done with files {sorted(present)}, "
                              f"the uninterrupted run has {sorted(expected)}")
        for file_name in sorted(expected - {cache.MANIFEST}):
            if file_name == "summary.json":
                same = comparable_summary(paths.final / file_name) == \
                    comparable_summary(ref / file_name)
            else:
                same = (paths.final / file_name).read_bytes() == (ref / file_name).read_bytes()
            if not same:
                raise SoakFailure(f"{name} taken as done but its {file_name} differs from "
                                  f"the uninterrupted run's")
    return counts


def read_table(path):
    if path.suffix == ".json":
        return json.loads(path.read_text())
    with open(path, newline="") as stream:
        rows = list(csv.reader(stream))
    keep = [k for k, column in enumerate(rows[0]) if column not in TIMING_KEYS] if rows else []
    return [[row[k] for k in keep] for row in rows]


def compare_tables(results, reference):
    mine = results / PROFILE / "tables"
    theirs = reference / PROFILE / "tables"
    names = sorted(p.name for p in theirs.iterdir())
    if sorted(p.name for p in mine.iterdir()) != names:
        raise SoakFailure(f"tables differ in their files: {sorted(p.name for p in mine.iterdir())}"
                          f" vs {names}")
    for name in names:
        if read_table(mine / name) != read_table(theirs / name):
            raise SoakFailure(f"table {name} differs from the uninterrupted run's")
    return len(names)


def seed_results(results, reference, soaked_sets):
    """Start from the reference's finished runs except those of the soaked sets."""
    shutil.copytree(reference / PROFILE, results / PROFILE)
    shutil.rmtree(results / PROFILE / "tables")
    for set_name in soaked_sets:
        shutil.rmtree(results / PROFILE / set_name, ignore_errors=True)


def soak(args):
    become_subreaper()
    work = pathlib.Path(args.work).resolve()
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    log = work / "pipeline.log"
    binary = pathlib.Path(args.binary).resolve()
    version = cache.simulator_version(binary)
    runs = runsets.expand(load_profile(PROFILE))

    if args.reference:
        reference = pathlib.Path(args.reference).resolve()
        max_delay = args.max_delay
    else:
        reference = work / "reference"
        started = time.monotonic()
        run_to_end("run", reference, binary, args.jobs, log)
        duration = time.monotonic() - started
        max_delay = args.max_delay or duration
        run_to_end("analyse", reference, binary, args.jobs, log)
        print(f"reference: uninterrupted run in {duration:.1f} s; kills at random moments "
              f"in (0, {max_delay:.1f} s)")
    soaked = args.sets or sorted({run.set_name for run in runs})
    soaked_runs = [run for run in runs if run.set_name in soaked]
    total_cost = sum(simconfig.estimated_cost(run.config) for run in soaked_runs)

    rng = random.Random(args.seed)
    kills, rounds, tables = 0, 0, 0
    while kills < args.kills:
        # One round: the soaked runs from nothing to the final tables.
        rounds += 1
        results = work / f"soak{rounds}"
        if args.sets:
            seed_results(results, reference, soaked)
        while kills < args.kills:
            # A random moment of the work that is left (plus the pipeline's
            # start-up), so that later kills still land inside the run.
            left = [run for run in soaked_runs if cache.state_of(
                cache.run_paths(results, PROFILE, run, version)) != cache.DONE]
            left_share = sum(simconfig.estimated_cost(run.config) for run in left) / total_cost
            delay = rng.uniform(0.05, args.startup + max_delay * left_share)
            killed, orphans = kill_at(delay, results, binary, args.jobs, log)
            counts = check_runs(results, reference, soaked_runs, version)
            shown = ", ".join(f"{n} {state}" for state, n in sorted(counts.items()))
            if not killed:
                print(f"round {rounds}: the run finished before the kill at {delay:.2f} s; "
                      f"{shown}")
                break
            kills += 1
            print(f"kill {kills} (round {rounds}) at {delay:.2f} s, {orphans} simulator(s) "
                  f"outlived the group kill and were killed: {shown}; every 'done' run "
                  f"identical to the reference")
        run_to_end("run", results, binary, args.jobs, log)
        final = check_runs(results, reference, soaked_runs, version)
        if final != {cache.DONE: len(soaked_runs)}:
            raise SoakFailure(f"after the final run of round {rounds}: {final}")
        run_to_end("analyse", results, binary, args.jobs, log)
        tables = compare_tables(results, reference)
        print(f"round {rounds}: completed; {tables} tables identical to the uninterrupted run's")
    print(f"fault soak: {kills} SIGKILLs over {len(soaked_runs)} runs ({', '.join(soaked)}) in "
          f"{rounds} round(s); no run wrongly taken as done; {tables} tables identical to the "
          f"uninterrupted run's")
    return kills


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--binary", required=True, help="the real granular-shear")
    parser.add_argument("--kills", type=int, default=20)
    parser.add_argument("--seed", type=int, default=12, help="of the kill moments")
    parser.add_argument("--work", required=True, help="scratch folder (emptied first)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--reference", help="results root of an uninterrupted, analysed "
                        "smoke run to compare with (default: make one)")
    parser.add_argument("--sets", action="append",
                        help="soak only these run sets; the others are copied from the reference")
    parser.add_argument("--max-delay", type=float, default=None,
                        help="duration of the soaked runs in seconds, over which the kill "
                             "moments are drawn (default: the reference's measured duration)")
    parser.add_argument("--startup", type=float, default=1.0,
                        help="seconds the pipeline takes to start its first simulator")
    args = parser.parse_args(argv)
    if args.reference and not args.max_delay:
        parser.error("--reference needs --max-delay")
    try:
        soak(args)
    except SoakFailure as failure:
        print(f"fault soak FAILED: {failure}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
