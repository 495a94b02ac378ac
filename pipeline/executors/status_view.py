"""`pipeline status`: every run's state, the work left, and what a cluster run asks for.

The state of a run is the cache's (done, missing, partial, ...), refined by
what is known of its last attempt: queued or running while its Slurm task
is (slurm-jobs.json + squeue/sacct), failed when that attempt ended with an
error (the footer of its log, or a Slurm failure state), with the log's path.
"""
import os
import pathlib
import sys

from ..run import attempt, cache, cost
from . import slurm_queue
from ..run.executor import ENDED
from ..run.profile import SET_NAMES
from ..run.runner import make_job
from .slurm_executor import SlurmExecutor, SlurmOptions, requests_by_array
from .slurm_state import FILE_NAME as SLURM_STATE_FILE

FAILED = "failed"


def finished_runs(profile, runs, version, results_root):
    pairs = [(run, cache.run_paths(results_root, profile.name, run, version)) for run in runs]
    return [(run, paths) for run, paths in pairs if cache.state_of(paths) == cache.DONE]


def _slurm_tasks(profile_dir, binary):
    """({hash: (task, Slurm state, node)}, note) from the state file, if there is one."""
    if not (profile_dir / SLURM_STATE_FILE).is_file():
        return {}, None
    try:
        executor = SlurmExecutor(binary, profile_dir, SlurmOptions(), cost.RateModel())
        return executor.task_states(), None
    except (slurm_queue.SlurmError, ValueError) as error:
        return {}, f"Slurm states unknown: {error}"


def describe(paths, state, slurm_task):
    """(shown state, note) of one run."""
    note = cache.STATE_REASONS[state]
    if state == cache.DONE:
        return state, note
    if state == cache.INCOMPLETE:
        note += f": {cache.completeness_problem(paths.final)}"
    if slurm_task is not None:
        task, slurm_state, node = slurm_task
        phase = slurm_queue.phase(slurm_state) if slurm_state != "FORGOTTEN" else ENDED
        if phase != ENDED:
            return phase, f"Slurm job {task} {slurm_state}" + (f" on {node}" if node else "")
        if slurm_state.split()[0] in slurm_queue.FAILED_STATES:
            reason = attempt.failure_reason(paths, None, f"Slurm job {task} {slurm_state}")
            return FAILED, f"{reason}; log: {paths.log_file}"
        if slurm_state != "FORGOTTEN":
            note += f"; Slurm job {task} ended {slurm_state}"
    returncode = attempt.last_exit_status(paths.log_file)
    if returncode not in (None, 0, attempt.EXIT_STOPPED_RESUMABLE):
        return FAILED, f"{attempt.failure_reason(paths, returncode)}; log: {paths.log_file}"
    return state, note


def print_status(profile, runs, version, results_root, stream=sys.stdout, threads=1,
                 binary="build/bin/granular-shear"):
    """One line per run and per stale folder, then the estimate; returns {state: count}."""
    profile_dir = pathlib.Path(results_root) / profile.name
    slurm_tasks, slurm_note = _slurm_tasks(profile_dir, binary)
    counts = {}
    to_run = []
    finished = []
    for set_name in SET_NAMES:
        set_runs = [run for run in runs if run.set_name == set_name]
        if not set_runs:
            continue
        print(f"[{set_name}]", file=stream)
        for run in set_runs:
            paths = cache.run_paths(results_root, profile.name, run, version)
            state = cache.state_of(paths)
            shown, note = describe(paths, state, slurm_tasks.get(paths.hash))
            counts[shown] = counts.get(shown, 0) + 1
            if state == cache.DONE:
                finished.append((run, paths))
            else:
                job = make_job(run, paths, state)
                to_run.append(job)
                note += f"; ~{job.cost:.2g} grain-steps"
            print(f"  {shown:<15} {paths.hash}  {run.label}  ({note})", file=stream)
        for path, reason in cache.stale_entries(results_root, profile.name, set_name,
                                                set_runs, version):
            counts[cache.STALE] = counts.get(cache.STALE, 0) + 1
            print(f"  {cache.STALE:<15} {path.name}  ({reason})", file=stream)
    if slurm_note:
        print(slurm_note, file=stream)
    summary = ", ".join(f"{n} {state}" for state, n in sorted(counts.items()))
    print(f"{len(runs)} runs of profile {profile.name} (simulator {version}): {summary}",
          file=stream)
    for line in estimate_lines(to_run, finished, threads):
        print(line, file=stream)
    return counts


def estimate_lines(to_run, finished, threads):
    """The work left in grain-steps and core-hours, and the Slurm arrays it would make."""
    rate = cost.RateModel(finished)
    work = sum(job.cost for job in to_run)
    seconds = [job.cost * rate(job.run) for job in to_run]
    mean_rate = sum(seconds) / work if work else 0.0
    lines = [f"work left ~{work:.2g} grain-steps ≈ {sum(seconds) / 3600:.3g} core-hours "
             f"at {mean_rate:.2g} s/grain-step on average ({rate.source})"]
    if not to_run:
        return lines
    cores = os.cpu_count() or 1
    longest = max(seconds)
    wall = max(sum(seconds) / cores, longest)
    lines.append(f"on this machine: ≈ {wall / 3600:.3g} wall hours with {cores} cores "
                 f"(local executor; the work shared over the cores, or the longest run, "
                 f"{longest / 3600:.2g} h, if that is longer)")
    groups = requests_by_array(to_run, SlurmOptions(threads=threads), rate)
    slices = [cost.requested_seconds_all_slices(job.cost, rate(job.run)) for job in to_run]
    requested = sum(slices)
    sliced = sum(s > cost.MAX_TIME_REQUEST for s in slices)
    arrays = "; ".join(f"{len(jobs)} x --time={wall} --mem={mem}"
                       for (wall, mem), jobs in sorted(groups.items()))
    lines.append(f"on Slurm (--threads {threads}): {len(to_run)} array task(s) in "
                 f"{len(groups)} array(s): {arrays}; {requested * threads / 3600:.3g} "
                 f"core-hours requested in all, {sliced} task(s) needing more than one "
                 f"{cost.format_hms(cost.MAX_TIME_REQUEST)} slice (they checkpoint and requeue)")
    return lines
