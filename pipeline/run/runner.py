"""The batch: bring every run of a profile to 'done', through any executor.

Written once for all executors (executor.py): plan which runs need work,
hand them to the executor, follow them with a progress line, report each
failure with its log, and on Ctrl-C either stop the tasks (local: they
checkpoint) or stop only the waiting (Slurm: the cluster goes on).  The
simulator itself does the DIR.partial -> DIR rename, so an interrupted batch
needs no cleanup: the next invocation resumes.
"""
import dataclasses
import json
import time

from . import cache, simconfig, tomlwrite
from .attempt import failure_reason
from .executor import ENDED, QUEUED, RUNNING
from .progress import StatusLine, WorkTracker, format_duration, progress_from_log, work_fraction
from .stop_signals import StopSignals


@dataclasses.dataclass
class Job:
    run: object
    paths: cache.RunPaths
    planned_state: str         # cache state when planned (partial: resumes)
    cost: float
    preparation_share: float
    started_at: float = 0.0

    @property
    def key(self):
        return self.paths.hash

    @property
    def name(self):
        return f"{self.run.set_name}/{self.run.label}"


@dataclasses.dataclass
class BatchResult:
    cached: list = dataclasses.field(default_factory=list)
    computed: list = dataclasses.field(default_factory=list)
    failed: list = dataclasses.field(default_factory=list)     # (job, reason)
    submitted: list = dataclasses.field(default_factory=list)  # jobs handed over now
    adopted: list = dataclasses.field(default_factory=list)    # (job, description)
    waiting: list = dataclasses.field(default_factory=list)    # jobs still going at the end
    interrupted: bool = False   # Ctrl-C: local simulations stopped with checkpoints
    detached: bool = False      # Ctrl-C while waiting for Slurm: the tasks go on

    @property
    def ok(self):
        return not self.failed and not self.interrupted


def write_run_files(run, paths, version):
    """The config the simulator reads and the record that explains the hash."""
    paths.set_dir.mkdir(parents=True, exist_ok=True)
    header = (f"{run.set_name}: {run.label}\n"
              f"written by the pipeline; hash {paths.hash} over this config "
              f"and simulator version {version}")
    paths.config_file.write_text(tomlwrite.dumps(run.config, header))
    paths.record_file.write_text(
        json.dumps(cache.record(run, version, paths.hash), indent=2, sort_keys=True) + "\n")


def make_job(run, paths, state):
    return Job(run=run, paths=paths, planned_state=state,
               cost=simconfig.estimated_cost(run.config),
               preparation_share=simconfig.preparation_share(run.config))


def plan(runs, results_root, profile_name, version, active):
    """(cached runs, [(job, description)] already with the executor, jobs to submit).

    Runs whose task is already queued or running (`active`, by hash) are
    left entirely alone: their files may be in use.
    """
    cached, adopted, pending = [], [], []
    for run in runs:
        paths = cache.run_paths(results_root, profile_name, run, version)
        state = cache.state_of(paths)
        if state == cache.DONE:
            cached.append(run)
        elif paths.hash in active:
            adopted.append((make_job(run, paths, state), active[paths.hash]))
        else:
            pending.append(make_job(run, paths, state))
    # Longest first: the batch ends soonest when the big runs start early.
    pending.sort(key=lambda job: job.cost, reverse=True)
    return cached, adopted, pending


def _progress_text(result, total, running, queued, tracker):
    parts = [f"runs {len(result.cached) + len(result.computed)}/{total} done"]
    if result.failed:
        parts[0] += f", {len(result.failed)} failed"
    if queued:
        parts[0] += f", {queued} queued"
    shown = []
    for job in running:
        progress = progress_from_log(job.paths.log_file)
        if progress is None or progress.phase == "preparing":
            where = "preparing"
        else:
            where = f"γ={progress.done:.3g}/{progress.total:g}"
        shown.append(f"{job.name} {where}")
    if shown:
        parts.append("running: " + ", ".join(shown))
    parts.append(f"ETA {format_duration(tracker.eta_seconds())}")
    return " | ".join(parts)


def _record_end(job, status_of_task, result, tracker, status):
    tracker.finish(job.key)
    reason = failure_reason(job.paths, status_of_task.returncode, status_of_task.detail)
    if reason is None:
        result.computed.append(job.run)
        took = f" in {format_duration(time.monotonic() - job.started_at)}" if job.started_at else ""
        status.event(f"done {job.name} ({job.paths.hash}){took}")
    else:
        result.failed.append((job, reason))
        status.event(f"FAILED {job.name}: {reason}\n    log: {job.paths.log_file}")


def _sleep_unless_stopped(seconds, stop):
    deadline = time.monotonic() + seconds
    while not stop.requested and time.monotonic() < deadline:
        time.sleep(min(0.1, seconds))


def _watch(jobs, executor, result, total, stop, status, poll_interval):
    """Follow the jobs until they end or the user interrupts."""
    tracker = WorkTracker({job.key: job.cost for job in jobs})
    outstanding = {job.key: job for job in jobs}
    while outstanding:
        if stop.requested:
            break
        statuses = executor.poll(list(outstanding))
        running, queued = [], 0
        for key, task in statuses.items():
            job = outstanding[key]
            if task.state == ENDED:
                del outstanding[key]
                _record_end(job, task, result, tracker, status)
            elif task.state == RUNNING:
                running.append(job)
                progress = progress_from_log(job.paths.log_file)
                if progress is not None:   # nothing printed yet: unknown, not zero
                    tracker.update(key, work_fraction(progress, job.preparation_share))
            elif task.state == QUEUED:
                queued += 1
        if outstanding:
            status.show(_progress_text(result, total, running, queued, tracker))
            _sleep_unless_stopped(poll_interval, stop)
    if not outstanding:
        return
    if executor.detaches:
        status.event(f"stopped waiting; {len(outstanding)} run(s) go on under {executor.name} "
                     f"(`pipeline status` follows them, run the same command to wait again)")
        result.waiting = list(outstanding.values())
        result.detached = True
        return
    status.event(f"interrupted: stopping {len(outstanding)} simulation(s) "
                 f"(they checkpoint; run the same command again to resume; "
                 f"Ctrl-C again to kill them now)")
    executor.cancel(list(outstanding), lambda: stop.forced)
    result.interrupted = True
    for key, task in executor.poll(list(outstanding)).items():
        if task.state == ENDED and failure_reason(outstanding[key].paths, task.returncode) is None:
            result.computed.append(outstanding[key].run)


def run_batch(runs, *, executor, version, results_root, profile_name, wait=True,
              status=None, poll_interval=None):
    """Bring every run to 'done' (or hand it to the executor when not `wait`).

    Returns a BatchResult; run failures never raise.  Whatever happens,
    `executor.close()` runs, so no local simulator outlives the batch.
    """
    status = status or StatusLine()
    result = BatchResult()
    with StopSignals() as stop, executor:
        result.cached, result.adopted, pending = plan(
            runs, results_root, profile_name, version, executor.active())
        for job in pending:
            write_run_files(job.run, job.paths, version)
            if job.planned_state == cache.PARTIAL:
                status.event(f"resuming {job.name} ({job.paths.partial})")
        for job, description in result.adopted:
            status.event(f"{job.name}: already {description}; not submitted again")
        refused = executor.submit(pending)
        for job, reason in refused:
            result.failed.append((job, reason))
            status.event(f"FAILED {job.name}: {reason}")
        refused_keys = {job.key for job, _ in refused}
        result.submitted = [job for job in pending if job.key not in refused_keys]
        watched = [job for job, _ in result.adopted] + result.submitted
        if wait:
            _watch(watched, executor, result, len(runs), stop, status,
                   poll_interval or executor.poll_interval)
        else:
            result.waiting = watched
    return result


def summary_lines(result, total, executor_name="local"):
    counts = [f"{len(result.cached)} cached", f"{len(result.computed)} computed now"]
    if executor_name != "local":
        counts.append(f"{len(result.submitted)} submitted to {executor_name} now")
        if result.adopted:
            counts.append(f"{len(result.adopted)} already queued or running")
        if result.waiting:
            counts.append(f"{len(result.waiting)} still queued or running")
    counts.append(f"{len(result.failed)} failed")
    ending = ", interrupted" if result.interrupted else ", stopped waiting" if result.detached else ""
    lines = [f"{total} runs: " + ", ".join(counts) + ending]
    for job, reason in result.failed:
        lines.append(f"  failed {job.name}: {reason}")
        lines.append(f"    log: {job.paths.log_file}")
    return lines
