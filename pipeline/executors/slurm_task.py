"""What one Slurm array task does: ``python3 -m pipeline.executors.slurm_task TASKS.json``.

It picks its run by SLURM_ARRAY_TASK_ID, decides fresh or --resume *now*
(attempt.prepare: a requeued task continues from its checkpoint), and runs
the same simulator command as the local executor as a job step (srun),
because ``--signal=TERM@120`` signals job steps, not the batch script.

When the simulator stopped with a checkpoint (exit 3), the task requeues
itself, and its next start resumes, in two cases:
- the job is still RUNNING and this script got no SIGTERM itself: the
  signal was the time-limit warning (`--signal`, sent to job steps only);
- the job has reached its time limit (Slurm's reason "TimeLimit", the job
  COMPLETING): at the limit Slurm signals the batch script as well, and the
  simulator had no warning early enough (a limit shorter than the warning's
  lead, or Slurm's ~1-minute resolution). `scontrol requeue` still works on
  the completing job (measured on the one-node cluster of the tests).
A cancelled (scancel) or preempted task is not requeued by us: scancel
means stop, and Slurm requeues preempted jobs itself (--requeue).
"""
import json
import os
import pathlib
import signal
import subprocess
import sys

from ..run import attempt, cache

# A run that keeps stopping at its time limit is requeued at most this often
# (each slice is a full time request, so this is a bound, not a budget).
MAX_REQUEUES = 50


def _own_state(job_id):
    """(state, reason) of this job as squeue has them, ("", "") if unknown."""
    try:
        done = subprocess.run(["squeue", "--noheader", f"--jobs={job_id}", "--format=%T|%r"],
                              capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return "", ""
    state, _, reason = done.stdout.strip().partition("|")
    return state, reason


def should_requeue(returncode, signalled, state, reason, requeued_before):
    """Whether a task whose simulator ended with `returncode` continues in a
    requeued slice (see the module text)."""
    if returncode != attempt.EXIT_STOPPED_RESUMABLE or requeued_before >= MAX_REQUEUES:
        return False
    warned = not signalled and state == "RUNNING"
    return warned or reason == "TimeLimit"


def main(argv):
    if len(argv) != 1 or "SLURM_ARRAY_TASK_ID" not in os.environ:
        print("usage: python3 -m pipeline.executors.slurm_task TASKS.json (inside a Slurm array task)",
              file=sys.stderr)
        return 2
    spec = json.loads(pathlib.Path(argv[0]).read_text())
    task = spec["tasks"][int(os.environ["SLURM_ARRAY_TASK_ID"])]
    paths = cache.RunPaths(pathlib.Path(task["set_dir"]), task["hash"])
    job_id = os.environ.get("SLURM_JOB_ID", "?")
    where = (f"slurm job {os.environ.get('SLURM_ARRAY_JOB_ID', '?')}_"
             f"{os.environ['SLURM_ARRAY_TASK_ID']} (id {job_id}) on "
             f"{os.environ.get('SLURMD_NODENAME', '?')}")
    print(f"{where}: {task['name']} ({paths.final})", flush=True)
    if cache.state_of(paths) == cache.DONE:
        print("already done", flush=True)
        return 0

    signalled = []
    # scancel signals this script too: remember it, and let the simulator
    # finish its checkpoint instead of dying first.
    signal.signal(signal.SIGTERM, lambda signum, frame: signalled.append(signum))

    resume = attempt.prepare(paths)
    threads = spec.get("threads", 1)
    line = attempt.command(spec["binary"], paths, resume, threads)
    # The step appends to the log itself, as the local executor's child does:
    # srun's own output path buffers until a newline, and the simulator's
    # progress reports end with a carriage return only.
    step = ["srun", "--ntasks=1", "--nodes=1", f"--cpus-per-task={threads}", "--input=none",
            "/bin/sh", "-c", 'exec "$@" >> "$0" 2>&1', str(paths.log_file), *line]
    with open(paths.log_file, "a") as log:
        attempt.write_header(log, line, where)
    returncode = subprocess.call(step, stdin=subprocess.DEVNULL)
    with open(paths.log_file, "a") as log:
        attempt.write_footer(log, returncode, where)
    print(f"simulator exit status {returncode}", flush=True)

    requeued_before = int(os.environ.get("SLURM_RESTART_COUNT", "0") or 0)
    state, reason = _own_state(job_id)
    if should_requeue(returncode, bool(signalled), state, reason, requeued_before):
        why = "time limit reached" if reason == "TimeLimit" else "time-limit warning"
        print(f"{why}: requeueing this task to continue from the checkpoint", flush=True)
        subprocess.call(["scontrol", "requeue", job_id])
    return returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
