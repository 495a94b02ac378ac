"""The commands on a profile's runs: ``run`` (locally or on Slurm), ``status``,
``cancel`` (the Slurm tasks) and ``analyse`` (the tables)."""
import os
import pathlib
import shutil
import sys

from ..run import cache, cost, runner, runsets
from ..run.profile import ProfileError, load_profile
from ..run.results_lock import LockedError, ResultsLock
from ..executors import status_view
from ..executors.local_executor import LocalExecutor
from ..executors.slurm_executor import SlurmExecutor, SlurmOptions
from ..executors.slurm_queue import SlurmError
from ..executors.slurm_state import FILE_NAME as SLURM_STATE_FILE
from ..analysis import stage as analysis_stage
from .common import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_INTERRUPTED, EXIT_LOCKED,
                     add_profile_options, print_error)


def _run_options(run):
    run.add_argument("--executor", choices=("local", "slurm"), default="local",
                     help="where the simulations run (default: local)")
    run.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                     help="local: cores to use; simulations x threads never exceed it "
                          "(default: number of CPUs)")
    run.add_argument("--dry-run", action="store_true",
                     help="only say what would run and why (same as `status`)")
    run.add_argument("--wait-lock", action="store_true",
                     help="wait for another `pipeline run` on these results instead of refusing")
    run.add_argument("--threads", type=int, default=None,
                     help="threads per simulation (simulator --threads; on Slurm also "
                          "--cpus-per-task). Default: local, the free cores shared among "
                          "the runs still waiting (1 each until fewer runs than cores are "
                          "left); Slurm, 1")
    slurm = run.add_argument_group("Slurm executor (--executor slurm)")
    slurm.add_argument("--wait", action="store_true",
                       help="block, with a progress line, until the submitted arrays end")
    slurm.add_argument("--partition", help="sbatch --partition")
    slurm.add_argument("--account", help="sbatch --account")
    slurm.add_argument("--time", help="wall time of every task, HH:MM:SS "
                                      "(default: from the cost estimate)")
    slurm.add_argument("--mem", help="memory of every task, e.g. 2G (default: from the grains)")
    slurm.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                       help="extra sbatch option, passed through unchanged (repeatable)")


def add_commands(commands):
    """The parsers of run, status, cancel and analyse."""
    run = commands.add_parser("run", help="run every missing simulation of a profile")
    add_profile_options(run)
    _run_options(run)

    status = commands.add_parser("status", help="list each run as done/missing/partial/"
                                                "queued/running/failed/stale")
    add_profile_options(status)
    status.add_argument("--threads", type=int, default=1,
                        help="CPUs per Slurm task, for the cluster estimate (default 1)")

    cancel = commands.add_parser("cancel", help="scancel the profile's queued and running "
                                                "Slurm tasks (they checkpoint; run resumes)")
    add_profile_options(cancel)

    analyse = commands.add_parser("analyse", aliases=["analyze"],
                                  help="write results/<profile>/tables/")
    add_profile_options(analyse, with_only=False)
    analyse.add_argument("--allow-missing", action="store_true",
                         help="write tables from the finished runs even if some are missing")
    analyse.add_argument("--simulator-version", default=None,
                         help="version whose runs to read, instead of asking --binary")


def _profile_dir(args, profile):
    return pathlib.Path(args.results) / profile.name


def command_run(args, profile, runs, version):
    if args.dry_run:
        status_view.print_status(profile, runs, version, args.results, binary=args.binary)
        return 0
    if args.jobs < 1:
        print_error("--jobs must be at least 1")
        return EXIT_BAD_INPUT
    if args.threads is not None and args.threads < 1:
        print_error("--threads must be at least 1")
        return EXIT_BAD_INPUT
    if args.executor == "local" and (args.wait or any(
            getattr(args, name) for name in ("partition", "account", "time", "mem", "sbatch_arg"))):
        print_error("--wait, --partition, --account, --time, --mem and --sbatch-arg "
               "need --executor slurm")
        return EXIT_BAD_INPUT
    if args.executor == "slurm" and shutil.which("sbatch") is None:
        print_error("sbatch not found: --executor slurm runs on a Slurm login node "
               "(Debian package slurm-client)")
        return EXIT_BAD_INPUT
    if args.time:
        try:
            cost.parse_hms(args.time)
        except ValueError as error:
            print_error(str(error))
            return EXIT_BAD_INPUT
    lock = ResultsLock(_profile_dir(args, profile), wait=args.wait_lock,
                       on_wait=lambda message: print(f"pipeline: {message}", file=sys.stderr))
    try:
        lock.acquire()
    except LockedError as error:
        print_error(str(error))
        return EXIT_LOCKED
    try:
        if lock.previous_holder:
            print(f"pipeline: took over the lock left by pid {lock.previous_holder} "
                  f"(no longer running)", file=sys.stderr)
        return _run_locked(args, profile, runs, version)
    finally:
        lock.release()


def _make_executor(args, profile, runs, version):
    if args.executor == "local":
        return LocalExecutor(args.binary, args.jobs, args.threads)
    finished = status_view.finished_runs(profile, runs, version, args.results)
    rate = cost.RateModel(finished)
    options = SlurmOptions(partition=args.partition, account=args.account, time=args.time,
                           mem=args.mem, threads=args.threads or 1, sbatch_args=args.sbatch_arg)
    return SlurmExecutor(args.binary, _profile_dir(args, profile), options, rate)


def _runs_under_slurm(args, profile, runs, version):
    """{hash: what Slurm does with it} for the runs of this invocation whose
    latest Slurm task (slurm-jobs.json) is queued or running, and a warning
    when there are recorded tasks but Slurm cannot be asked."""
    profile_dir = _profile_dir(args, profile)
    if not (profile_dir / SLURM_STATE_FILE).is_file():
        return {}, None
    try:
        active = SlurmExecutor(args.binary, profile_dir, SlurmOptions(), cost.RateModel()).active()
    except SlurmError as error:
        return {}, (f"cannot ask Slurm about the tasks in {profile_dir / SLURM_STATE_FILE} "
                    f"({error}); running locally as if none were left")
    ours = {cache.run_hash(run.config, version) for run in runs}
    return {digest: what for digest, what in active.items() if digest in ours}, None


def _run_locked(args, profile, runs, version):
    if args.executor == "local":
        # A Slurm task may be writing a run's .partial folder: running it here
        # too would resume the same folder twice.
        try:
            under_slurm, warning = _runs_under_slurm(args, profile, runs, version)
        except ValueError as error:  # an unreadable state file
            print_error(str(error))
            return EXIT_FAILED
        if warning:
            print(f"pipeline: warning: {warning}", file=sys.stderr)
        if under_slurm:
            example = next(iter(under_slurm.values()))
            print_error(f"{len(under_slurm)} run(s) of profile {profile.name} are still with Slurm "
                   f"(e.g. {example}); a local run would start them a second time. Wait for "
                   f"them (`pipeline run --executor slurm --wait`) or cancel them "
                   f"(`pipeline cancel`), then run again")
            return EXIT_LOCKED
    try:
        executor = _make_executor(args, profile, runs, version)
        result = runner.run_batch(runs, executor=executor, version=version,
                                  results_root=args.results, profile_name=profile.name,
                                  wait=args.executor == "local" or args.wait)
    except (SlurmError, ValueError) as error:
        print_error(str(error))
        return EXIT_FAILED
    for line in runner.summary_lines(result, len(runs), executor.name):
        print(line, file=sys.stderr)
    if result.interrupted or result.detached:
        return EXIT_INTERRUPTED
    return 0 if result.ok else EXIT_FAILED


def command_cancel(args, profile, runs, version):
    # No lock: cancelling only reads the state file, and must work while a
    # `run --wait` holds the lock.
    try:
        executor = SlurmExecutor(args.binary, _profile_dir(args, profile), SlurmOptions(),
                                 cost.RateModel())
        tasks = executor.cancel([cache.run_hash(run.config, version) for run in runs])
    except (SlurmError, ValueError) as error:
        print_error(str(error))
        return EXIT_FAILED
    print(f"cancelled {len(tasks)} Slurm task(s)" + (": " + " ".join(tasks) if tasks else ""))
    return 0


def command_analyse(args, profile, version):
    try:
        tables, warnings = analysis_stage.analyse(profile, version, args.results, args.allow_missing)
    except analysis_stage.AnalysisError as error:
        print_error(str(error))
        return EXIT_FAILED
    for warning in warnings:
        print(f"pipeline: warning: {warning}", file=sys.stderr)
    print(f"tables written to {tables}")
    return 0


def dispatch(args):
    """Run the command on the runs of ``args.profile`` (its exit status)."""
    try:
        profile = load_profile(args.profile)
        runs = runsets.expand(profile, getattr(args, "only", None))
    except ProfileError as exc:
        print_error(str(exc))
        return EXIT_BAD_INPUT
    try:
        version = getattr(args, "simulator_version", None) or cache.simulator_version(args.binary)
    except cache.BinaryError as exc:
        print_error(str(exc))
        return EXIT_BAD_INPUT
    if args.command == "run":
        return command_run(args, profile, runs, version)
    if args.command == "status":
        status_view.print_status(profile, runs, version, args.results, threads=args.threads,
                                 binary=args.binary)
        return 0
    if args.command == "cancel":
        return command_cancel(args, profile, runs, version)
    return command_analyse(args, profile, version)
