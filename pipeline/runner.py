"""Run the simulations a profile asks for: cached, in parallel, resumable.

Each missing run becomes one ``granular-shear`` subprocess writing into its
hash folder; finished folders are never touched again.  The runner only
decides *whether* and *how* to start a run (fresh or ``--resume``); the
simulator itself does the DIR.partial -> DIR rename, so an interrupted batch
needs no cleanup: the next invocation simply resumes.
"""
import dataclasses
import json
import os
import re
import shutil
import signal
import subprocess
import time

from . import cache, simconfig, tomlwrite
from .progress import (StatusLine, WorkTracker, format_duration,
                       progress_from_log, tail_text, work_fraction)

INTERRUPT_GRACE_SECONDS = 120.0  # time given to a simulator to write its checkpoint


@dataclasses.dataclass
class Job:
    run: object
    paths: cache.RunPaths
    resume: bool
    cost: float
    preparation_share: float
    process: subprocess.Popen = None
    log: object = None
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
    failed: list = dataclasses.field(default_factory=list)   # (job, reason)
    interrupted: bool = False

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


def plan_job(run, paths, version):
    """A Job for a run that must be (re)started, or None when it is done."""
    state = cache.state_of(paths)
    if state == cache.DONE:
        return None
    if state == cache.PARTIAL_RESTART:
        shutil.rmtree(paths.partial)
    elif state == cache.INCOMPLETE:
        shutil.rmtree(paths.final)
    write_run_files(run, paths, version)
    return Job(run=run, paths=paths, resume=(state == cache.PARTIAL),
               cost=simconfig.estimated_cost(run.config),
               preparation_share=simconfig.preparation_share(run.config))


def start(job, binary):
    command = [os.path.abspath(binary), "--config", str(job.paths.config_file.resolve()),
               "--out", str(job.paths.final.resolve())]
    if job.resume:
        command.append("--resume")
    job.log = open(job.paths.log_file, "a")
    job.log.write(f"=== pipeline {time.strftime('%Y-%m-%d %H:%M:%S')}: {' '.join(command)}\n")
    job.log.flush()
    # A session of its own: Ctrl-C reaches only the runner, which then stops
    # every child in an orderly way (see interrupt_all).
    job.process = subprocess.Popen(command, stdout=job.log, stderr=subprocess.STDOUT,
                                   stdin=subprocess.DEVNULL, start_new_session=True)
    job.started_at = time.monotonic()


# A progress report is padded with spaces and not ended by a newline, so an
# error message may follow it on the same line.
_PROGRESS_REPORT = re.compile(r"^\s*(?:preparing: t = |strain )\S.*?(?:\s{4,}|$)")


def last_log_line(path):
    """The simulator's last words (its error message), progress reports skipped."""
    lines = [_PROGRESS_REPORT.sub("", line).strip()
             for line in re.split(r"[\r\n]", tail_text(path))]
    lines = [line for line in lines if line and not line.startswith("=== pipeline")]
    return lines[-1] if lines else ""


def failure_reason(job, returncode):
    if returncode != 0:
        detail = last_log_line(job.paths.log_file)
        return f"exit status {returncode}" + (f": {detail}" if detail else "")
    problem = cache.completeness_problem(job.paths.final)
    if problem is not None:
        return f"exit status 0 but {job.paths.final.name} is not complete: {problem}"
    return None


def current_progress(job):
    return progress_from_log(job.paths.log_file)


def interrupt_all(running, status, grace=INTERRUPT_GRACE_SECONDS):
    """Ask every child to checkpoint and stop; kill them if they take too long.

    The simulator stops at its next safe point (end of a sample) on SIGINT or
    SIGTERM and writes checkpoint.bin.  A second Ctrl-C kills at once; the
    last periodic checkpoint (if any) still allows a resume.
    """
    for job in running:
        if job.process.poll() is None:
            try:
                job.process.send_signal(signal.SIGINT)
            except ProcessLookupError:
                pass
    deadline = time.monotonic() + grace
    try:
        for job in running:
            try:
                job.process.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                status.event(f"{job.name} did not stop within {grace:g}s: killed")
                job.process.kill()
    except KeyboardInterrupt:
        status.event("second interrupt: killing the simulations")
        for job in running:
            if job.process.poll() is None:
                job.process.kill()
    for job in running:
        job.process.wait()
        job.log.close()


class _TerminateAsInterrupt:
    """Treat SIGTERM (e.g. from make or a CI timeout) like Ctrl-C while a batch
    runs, and make Ctrl-C work even when the shell started us with SIGINT
    ignored (background jobs of non-interactive shells)."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __enter__(self):
        def handler(signum, frame):
            raise KeyboardInterrupt
        self.previous = {}
        try:
            for sig in self.SIGNALS:
                self.previous[sig] = signal.signal(sig, handler)
        except ValueError:   # not the main thread: leave signals alone
            pass
        return self

    def __exit__(self, *exc):
        for sig, previous in self.previous.items():
            signal.signal(sig, previous)
        return False


def _progress_text(result, total, running, tracker):
    parts = [f"runs {len(result.cached) + len(result.computed)}/{total} done"]
    if result.failed:
        parts[0] += f", {len(result.failed)} failed"
    shown = []
    for job in running:
        progress = current_progress(job)
        if progress is None or progress.phase == "preparing":
            where = "preparing"
        else:
            where = f"γ={progress.done:.3g}/{progress.total:g}"
        shown.append(f"{job.run.set_name}/{job.run.label} {where}")
    if shown:
        parts.append("running: " + ", ".join(shown))
    parts.append(f"ETA {format_duration(tracker.eta_seconds())}")
    return " | ".join(parts)


def run_batch(runs, *, binary, version, results_root, profile_name, jobs,
              status=None, poll_interval=0.5, grace=INTERRUPT_GRACE_SECONDS):
    """Bring every run to 'done'; returns a BatchResult (never raises on run failures)."""
    status = status or StatusLine()
    result = BatchResult()
    pending = []
    for run in runs:
        paths = cache.run_paths(results_root, profile_name, run, version)
        job = plan_job(run, paths, version)
        if job is None:
            result.cached.append(run)
        else:
            pending.append(job)
    # Longest first: the batch ends soonest when the big runs start early.
    pending.sort(key=lambda job: job.cost, reverse=True)
    tracker = WorkTracker({job.key: job.cost for job in pending})
    total = len(runs)
    running = []
    with _TerminateAsInterrupt():
        try:
            while pending or running:
                while pending and len(running) < jobs:
                    job = pending.pop(0)
                    start(job, binary)
                    running.append(job)
                    if job.resume:
                        status.event(f"resuming {job.name} ({job.paths.partial})")
                time.sleep(poll_interval)
                for job in list(running):
                    returncode = job.process.poll()
                    if returncode is None:
                        progress = current_progress(job)
                        if progress is not None:   # nothing printed yet: unknown, not zero
                            tracker.update(job.key, work_fraction(progress, job.preparation_share))
                        continue
                    running.remove(job)
                    job.log.close()
                    tracker.finish(job.key)
                    took = format_duration(time.monotonic() - job.started_at)
                    reason = failure_reason(job, returncode)
                    if reason is None:
                        result.computed.append(job.run)
                        status.event(f"done {job.name} ({job.paths.hash}) in {took}")
                    else:
                        result.failed.append((job, reason))
                        status.event(f"FAILED {job.name}: {reason}\n"
                                     f"    log: {job.paths.log_file}")
                status.show(_progress_text(result, total, running, tracker))
        except KeyboardInterrupt:
            status.event(f"interrupted: stopping {len(running)} running simulation(s) "
                         f"(they checkpoint; run the same command again to resume; "
                         f"Ctrl-C again to kill them now)")
            interrupt_all(running, status, grace)
            result.interrupted = True
    return result


def summary_lines(result, total):
    lines = [f"{total} runs: {len(result.cached)} cached, {len(result.computed)} computed now, "
             f"{len(result.failed)} failed" + (", interrupted" if result.interrupted else "")]
    for job, reason in result.failed:
        lines.append(f"  failed {job.name}: {reason}")
        lines.append(f"    log: {job.paths.log_file}")
    return lines
