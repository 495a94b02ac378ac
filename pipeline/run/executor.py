"""The one small interface every executor implements: submit, poll, cancel.

The batch logic (runner.py: planning, progress, failure reporting, resume)
is written once against it.  An executor only hands attempts to something
that runs them (local subprocesses, a Slurm job array) and says how each one
is doing; what an attempt runs is attempt.command, whatever the executor.
"""
import dataclasses

QUEUED = "queued"
RUNNING = "running"
ENDED = "ended"


@dataclasses.dataclass
class TaskStatus:
    state: str                 # QUEUED, RUNNING or ENDED
    returncode: int = None     # ENDED: the simulator's exit status when known
    detail: str = ""           # e.g. "Slurm job 12_3 on node01", "FAILED"


class Executor:
    """Runs attempts of runs, identified by their job's key (the run hash).

    `detaches`: the tasks go on without this process (a scheduler), so an
    interrupt stops the waiting, not the tasks.
    """

    name = "abstract"
    detaches = False
    poll_interval = 0.5        # seconds between two polls of a waiting batch

    def active(self):
        """{key: description} of tasks already queued or running before this
        invocation (submitted by an earlier one); they must not be submitted again."""
        return {}

    def submit(self, jobs):
        """Hand over runner.Job objects; returns [(job, reason)] that could not be submitted."""
        raise NotImplementedError

    def poll(self, keys):
        """{key: TaskStatus} for the given keys (submitted or active)."""
        raise NotImplementedError

    def cancel(self, keys, force_requested=lambda: False):
        """Stop the tasks of these keys; a run left partial resumes next time."""
        raise NotImplementedError

    def close(self):
        """Called when the batch ends however it ends (exceptions included)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
