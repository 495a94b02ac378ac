"""Hand runs to Slurm as job arrays; follow them with squeue/sacct; scancel.

One array per distinct (time, memory) request, so short runs do not queue
with the time limit of the longest.  Each array task runs
``python3 -m pipeline.executors.slurm_task TASKS.json`` (slurm_task.py), which starts
exactly the simulator command of the local executor (attempt.command) as a
job step, with --resume when a checkpoint exists.  Every array asks for
``--signal=TERM@120`` (the simulator checkpoints 120 s before the time limit;
a quarter of a shorter limit, see warning_signal) and ``--requeue`` (a
preempted task is requeued and resumes; a task that reaches its limit
requeues itself, slurm_task.py).

Files, under results/<profile>/:
  slurm-jobs.json            submissions and job ids (slurm_state.py)
  slurm/<name>.sh            the batch script of one array
  slurm/<name>.json          its task list: binary and one run folder per index
  slurm/logs/<job>_<i>.out   what the task itself printed (the simulator's
                             output goes to <set>/<hash>.log as locally)
"""
import dataclasses
import json
import pathlib
import shlex
import sys
import time

from ..run import cost
from . import slurm_queue
from ..run.executor import ENDED, Executor, TaskStatus
from .slurm_state import SlurmState

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]
# The simulator's warning before a task's time limit: 120 s, or a quarter of
# a shorter limit (a debug partition's minute), at least 10 s.
WARNING_LEAD_SECONDS = 120
WARNING_LEAD_FRACTION = 0.25
MIN_WARNING_LEAD_SECONDS = 10


def warning_signal(wall):
    """sbatch --signal for a task of wall time `wall` (HH:MM:SS)."""
    limit = cost.parse_hms(wall)
    lead = min(WARNING_LEAD_SECONDS,
               max(MIN_WARNING_LEAD_SECONDS, int(WARNING_LEAD_FRACTION * limit)))
    return f"TERM@{lead}"


@dataclasses.dataclass
class SlurmOptions:
    partition: str = None
    account: str = None
    time: str = None           # HH:MM:SS for every task, instead of the estimate
    mem: str = None            # e.g. 2G, instead of the estimate
    threads: int = 1
    sbatch_args: list = dataclasses.field(default_factory=list)


def requests_by_array(jobs, options, rate):
    """{(time, mem): [jobs]}: the arrays a submission of `jobs` makes.

    `rate(run)`: seconds per grain-step (a cost.RateModel)."""
    groups = {}
    for job in jobs:
        wall = options.time or cost.format_hms(cost.time_request_seconds(job.cost,
                                                                         rate(job.run)))
        mem = options.mem or f"{cost.memory_request_mb(job.run.config)}M"
        groups.setdefault((wall, mem), []).append(job)
    return groups


class SlurmExecutor(Executor):
    name = "slurm"
    detaches = True
    poll_interval = 3.0

    def __init__(self, binary, profile_dir, options, rate, python=sys.executable):
        self.binary = str(pathlib.Path(binary).resolve())
        self.profile_dir = pathlib.Path(profile_dir).resolve()
        self.options = options
        self.rate = rate
        self.python = python
        self.state = SlurmState(self.profile_dir)
        self.jobs_folder = self.profile_dir / "slurm"

    # --- which task runs which run ------------------------------------------

    def _resolve_unrecorded_ids(self):
        """Entries whose sbatch answer was never recorded: find them by job name."""
        for entry in list(self.state.submissions):
            if entry["job_id"] is None:
                job_id = slurm_queue.find_by_name(entry["name"])
                if job_id:
                    self.state.set_job_id(entry, job_id)
                else:
                    self.state.remove(entry)   # never reached Slurm

    def task_states(self, keys=None):
        """{hash: (task id "12_3", Slurm state, node)} of the latest task of each run."""
        latest = self.state.latest_tasks()
        if keys is not None:
            latest = {k: v for k, v in latest.items() if k in set(keys)}
        queue = slurm_queue.query({entry["job_id"] for entry, _ in latest.values()})
        states = {}
        for digest, (entry, index) in latest.items():
            slurm_state, node = queue.get((entry["job_id"], index), ("FORGOTTEN", ""))
            states[digest] = (f"{entry['job_id']}_{index}", slurm_state, node)
        return states

    def active(self):
        self._resolve_unrecorded_ids()
        active = {}
        for digest, (task, slurm_state, node) in self.task_states().items():
            if slurm_state != "FORGOTTEN" and slurm_queue.phase(slurm_state) != ENDED:
                where = f" on {node}" if node else ""
                active[digest] = f"{slurm_state.lower()} as Slurm job {task}{where}"
        return active

    # --- the interface --------------------------------------------------------

    def submit(self, jobs):
        refused = []
        for index, ((wall, mem), group) in enumerate(
                requests_by_array(jobs, self.options, self.rate).items()):
            try:
                self._submit_array(group, wall, mem, index)
            except slurm_queue.SlurmError as error:
                refused.extend((job, str(error)) for job in group)
        return refused

    def _submit_array(self, jobs, wall, mem, index):
        self.jobs_folder.mkdir(parents=True, exist_ok=True)
        (self.jobs_folder / "logs").mkdir(exist_ok=True)
        name = f"gs-{self.profile_dir.name}-{time.strftime('%Y%m%dT%H%M%S')}-{index}"
        tasks_file = self.jobs_folder / f"{name}.json"
        tasks_file.write_text(json.dumps({
            "binary": self.binary, "threads": self.options.threads,
            "tasks": [{"set_dir": str(job.paths.set_dir.resolve()), "hash": job.key,
                       "name": job.name} for job in jobs]}, indent=1) + "\n")
        script = self.jobs_folder / f"{name}.sh"
        script.write_text(
            "#!/bin/sh\n"
            "# Written by `python3 -m pipeline run --executor slurm`: one array task\n"
            "# runs the simulator for the run of its index in the task list.\n"
            f"cd {shlex.quote(str(REPO_ROOT))} || exit 1\n"
            f"exec {shlex.quote(self.python)} -m pipeline.executors.slurm_task "
            f"{shlex.quote(str(tasks_file))}\n")
        command = ["sbatch", "--parsable", f"--job-name={name}", f"--array=0-{len(jobs) - 1}",
                   f"--time={wall}", f"--mem={mem}", f"--cpus-per-task={self.options.threads}",
                   "--ntasks=1", f"--signal={warning_signal(wall)}", "--requeue", "--open-mode=append",
                   f"--output={self.jobs_folder / 'logs'}/%A_%a.out"]
        if self.options.partition:
            command.append(f"--partition={self.options.partition}")
        if self.options.account:
            command.append(f"--account={self.options.account}")
        command += list(self.options.sbatch_args) + [str(script)]
        entry = self.state.add(name, [job.key for job in jobs], command)
        try:
            _, out, _ = slurm_queue.run_slurm(command)
        except slurm_queue.SlurmError:
            self.state.remove(entry)
            raise
        job_id = out.strip().split(";")[0]
        if not job_id.isdigit():
            self.state.remove(entry)
            raise slurm_queue.SlurmError(f"sbatch answered {out.strip()!r}, not a job id")
        self.state.set_job_id(entry, job_id)

    def poll(self, keys):
        statuses = {}
        for digest, (task, slurm_state, node) in self.task_states(keys).items():
            where = f" on {node}" if node else ""
            if slurm_state == "FORGOTTEN":
                statuses[digest] = TaskStatus(ENDED, None, f"Slurm job {task} ended")
                continue
            statuses[digest] = TaskStatus(slurm_queue.phase(slurm_state), None,
                                          f"Slurm job {task} {slurm_state}{where}")
        for key in keys:
            statuses.setdefault(key, TaskStatus(ENDED, None, "never submitted to Slurm"))
        return statuses

    def cancel(self, keys, force_requested=lambda: False):
        """scancel: the simulators get SIGTERM, checkpoint, and resume next time."""
        states = self.task_states(keys)
        tasks = [task for task, slurm_state, _ in states.values()
                 if slurm_state != "FORGOTTEN" and slurm_queue.phase(slurm_state) != ENDED]
        if tasks:
            slurm_queue.run_slurm(["scancel", *tasks])
        return tasks

