"""What Slurm says about our array tasks: squeue, then sacct when accounting is on.

`squeue --states=all` also lists tasks that ended less than MinJobAge ago
(default 300 s) with their final state; older ones are only in sacct, and
where accounting is off (``sacct`` fails) a task that Slurm has forgotten
is judged from its run folder and the footer of its log (attempt.py).
Every command runs in its own session, so a Ctrl-C meant for the pipeline
cannot cut an sbatch in half.
"""
import subprocess

from ..run.executor import ENDED, QUEUED, RUNNING

_QUEUED_STATES = {"PENDING", "REQUEUED", "REQUEUE_FED", "REQUEUE_HOLD", "RESV_DEL_HOLD",
                  "SPECIAL_EXIT"}
_ENDED_STATES = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "PREEMPTED", "NODE_FAIL",
                 "BOOT_FAIL", "DEADLINE", "OUT_OF_MEMORY", "REVOKED"}
# States that mean the task itself failed, whatever its log says.
FAILED_STATES = {"FAILED", "NODE_FAIL", "BOOT_FAIL", "OUT_OF_MEMORY", "DEADLINE"}


class SlurmError(RuntimeError):
    """A Slurm command is missing or failed; the message is one line."""


def phase(slurm_state):
    """QUEUED, RUNNING or ENDED; an unknown state counts as running (never resubmitted)."""
    state = slurm_state.split()[0].rstrip("+") if slurm_state else ""
    if state in _QUEUED_STATES:
        return QUEUED
    if state in _ENDED_STATES:
        return ENDED
    return RUNNING


def run_slurm(args, check=True):
    """(returncode, stdout, stderr) of a Slurm command; SlurmError if it cannot run."""
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=120,
                              stdin=subprocess.DEVNULL, start_new_session=True)
    except FileNotFoundError:
        raise SlurmError(f"{args[0]} not found: is this a Slurm login node "
                         f"(Debian package slurm-client)?") from None
    except (OSError, subprocess.TimeoutExpired) as error:
        raise SlurmError(f"{args[0]} failed: {error}") from None
    if check and done.returncode != 0:
        message = " ".join(done.stderr.split()) or f"exit status {done.returncode}"
        raise SlurmError(f"{args[0]}: {message}")
    return done.returncode, done.stdout, done.stderr


def _squeue(job_ids):
    code, out, err = run_slurm(["squeue", "--noheader", "--array", "--states=all",
                                f"--jobs={','.join(sorted(job_ids))}",
                                "--format=%F|%K|%T|%N"], check=False)
    if code != 0:
        if "Invalid job id" in err:      # all of them forgotten already
            return {}
        raise SlurmError("squeue: " + (" ".join(err.split()) or f"exit status {code}"))
    tasks = {}
    for line in out.splitlines():
        fields = line.strip().split("|")
        if len(fields) == 4 and fields[1].isdigit():
            tasks[(fields[0], int(fields[1]))] = (fields[2], fields[3])
    return tasks


def _sacct(job_ids):
    """Ended tasks from accounting; {} where accounting is off."""
    code, out, _ = run_slurm(["sacct", "--noheader", "--parsable2", "--allocations",
                              f"--jobs={','.join(sorted(job_ids))}",
                              "--format=JobID,State,NodeList"], check=False)
    if code != 0:
        return {}
    tasks = {}
    for line in out.splitlines():
        fields = line.strip().split("|")
        if len(fields) == 3 and "_" in fields[0]:
            array_id, _, index = fields[0].partition("_")
            if index.isdigit():
                tasks[(array_id, int(index))] = (fields[1], fields[2])
    return tasks


def query(job_ids):
    """{(array job id, task index): (Slurm state, node list)} for the given arrays."""
    job_ids = {str(j) for j in job_ids if j}
    if not job_ids:
        return {}
    tasks = _squeue(job_ids)
    known_arrays = {array_id for array_id, _ in tasks}
    forgotten = job_ids - known_arrays
    if forgotten:
        for key, value in _sacct(forgotten).items():
            tasks.setdefault(key, value)
    return tasks


def find_by_name(name):
    """Array job id of a job of ours named `name` still known to squeue, or None."""
    _, out, _ = run_slurm(["squeue", "--noheader", "--states=all", f"--name={name}",
                           "--format=%F"], check=False)
    ids = {line.strip() for line in out.splitlines() if line.strip()}
    return ids.pop() if len(ids) == 1 else None
