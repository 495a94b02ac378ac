"""``results/<profile>/slurm-jobs.json``: which run went to which Slurm array task.

One entry per submission (one job array): its job name, the array job id,
and per task index the run's hash.  A submission is recorded *before*
sbatch is called and gets its job id right after, so an invocation killed in
between leaves an entry that the next one resolves by job name instead of
submitting the same runs again.  Written atomically (temporary file +
rename); only `pipeline run` writes it, under the results lock.
"""
import json
import os
import pathlib
import time

FILE_NAME = "slurm-jobs.json"


class SlurmState:
    def __init__(self, profile_dir):
        self.path = pathlib.Path(profile_dir) / FILE_NAME
        self.submissions = []
        if self.path.is_file():
            try:
                self.submissions = json.loads(self.path.read_text())["submissions"]
            except (ValueError, KeyError, TypeError) as error:
                raise ValueError(f"{self.path} is not a state file of the pipeline "
                                 f"({error}); move it away to start over") from None

    def save(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        temporary = self.path.with_name(self.path.name + f".{os.getpid()}.tmp")
        temporary.write_text(json.dumps({"submissions": self.submissions}, indent=1) + "\n")
        os.replace(temporary, self.path)

    def add(self, name, hashes, sbatch_command):
        entry = {"name": name, "job_id": None, "tasks": list(hashes),
                 "sbatch": list(sbatch_command),
                 "submitted_at": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        self.submissions.append(entry)
        self.save()
        return entry

    def set_job_id(self, entry, job_id):
        entry["job_id"] = str(job_id)
        self.save()

    def remove(self, entry):
        self.submissions.remove(entry)
        self.save()

    def latest_tasks(self):
        """{hash: (entry, task index)}: the last submission of each run wins."""
        tasks = {}
        for entry in self.submissions:
            for index, digest in enumerate(entry["tasks"]):
                tasks[digest] = (entry, index)
        return tasks
