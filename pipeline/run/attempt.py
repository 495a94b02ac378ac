"""One attempt at a run: the same folder rules and command for every executor.

Whether a run starts afresh or with ``--resume`` is decided when the attempt
starts, not when it is planned: a Slurm task may start hours after
submission, or again after a requeue, and must then continue from the
checkpoint its previous attempt left.  The local executor and the Slurm task
both call `prepare` and `command`, so a run is the same simulator command
wherever it executes.

Every attempt appends to ``<hash>.log``: a header line, the simulator's
stderr, and a footer line with the exit status.  The footer lets `status`
tell a failed Slurm task from one that is still going or was cancelled,
without Slurm accounting.
"""
import os
import re
import shutil
import time

from . import cache
from .progress import tail_text

HEADER = "=== pipeline"           # also ends the progress of an earlier attempt
_FOOTER = re.compile(r"^=== pipeline .*: exit status (-?\d+)\s*$")

# The simulator's exit status when it stopped on SIGINT/SIGTERM after writing
# its checkpoint (sim/src/run_driver.cpp): resumable, not a failure of the run.
EXIT_STOPPED_RESUMABLE = 3


def prepare(paths):
    """Clear what cannot be continued; True when the attempt resumes a checkpoint."""
    state = cache.state_of(paths)
    if state == cache.PARTIAL_RESTART:
        shutil.rmtree(paths.partial)
    elif state == cache.INCOMPLETE:
        shutil.rmtree(paths.final)
    return state == cache.PARTIAL


def command(binary, paths, resume, threads=1):
    """The simulator command line of a run (absolute paths: any working folder).

    `--threads` changes neither the results nor the resolved config (the
    simulator keeps it out of both), so a run may resume with another count.
    """
    line = [os.path.abspath(binary), "--config", str(paths.config_file.resolve()),
            "--out", str(paths.final.resolve())]
    if threads != 1:
        line.append(f"--threads={threads}")
    if resume:
        line.append("--resume")
    return line


def _stamp():
    return time.strftime("%Y-%m-%d %H:%M:%S")


def write_header(log, command_line, where=""):
    log.write(f"{HEADER} {_stamp()}{' ' + where if where else ''}: {' '.join(command_line)}\n")
    log.flush()


def write_footer(log, returncode, where=""):
    # The simulator's progress line has no newline: end it first.
    log.write(f"\n{HEADER} {_stamp()}{' ' + where if where else ''}: exit status {returncode}\n")
    log.flush()


def last_exit_status(log_path):
    """Exit status recorded by the last attempt, or None (no attempt, or not ended)."""
    for line in reversed(re.split(r"[\r\n]", tail_text(log_path))):
        match = _FOOTER.match(line)
        if match:
            return int(match[1])
        if line.startswith(HEADER):
            return None      # the last attempt's header, without a footer after it
    return None


# A progress report is padded with spaces and not ended by a newline, so an
# error message may follow it on the same line.
_PROGRESS_REPORT = re.compile(r"^\s*(?:preparing: t = |strain )\S.*?(?:\s{4,}|$)")


def last_log_line(path):
    """The simulator's last words (its error message), progress reports skipped."""
    lines = [_PROGRESS_REPORT.sub("", line).strip()
             for line in re.split(r"[\r\n]", tail_text(path))]
    lines = [line for line in lines if line and not line.startswith(HEADER)]
    return lines[-1] if lines else ""


def failure_reason(paths, returncode, ended_how=""):
    """None when the run is done; otherwise why not, in one line.

    `returncode` may be None when the executor does not know it (a Slurm task
    seen only in the queue's history); the log's footer is read instead.
    `ended_how` is what the executor saw (e.g. "Slurm job 12_3 CANCELLED").
    """
    if cache.state_of(paths) == cache.DONE:
        return None
    if returncode is None:
        returncode = last_exit_status(paths.log_file)
    if returncode is None:
        return ended_how or "ended without an exit status"
    if returncode == EXIT_STOPPED_RESUMABLE:
        text = "stopped with a checkpoint (run the same command again to resume)"
    elif returncode != 0:
        detail = last_log_line(paths.log_file)
        text = f"exit status {returncode}" + (f": {detail}" if detail else "")
    else:
        problem = cache.completeness_problem(paths.final)
        text = f"exit status 0 but {paths.final.name} is not complete: {problem}"
    return f"{ended_how}: {text}" if ended_how else text
