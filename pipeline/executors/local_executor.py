"""Run attempts as subprocesses on this machine, within a budget of `cores`.

Each simulator gets `threads` threads, or, by default, as many as its share
of the free cores: one while at least as many runs wait as cores are free,
more for a set's last runs (threads do not change a single number the
simulator writes, only its wall time). Running threads never exceed `cores`.

A small scheduler of its own: `submit` queues every job, `poll` starts
queued ones as slots free up.  Each simulator runs in its own session, so a
Ctrl-C in the terminal reaches only the pipeline, which then stops the
children in an orderly way (`cancel`).  Every child is recorded the moment
Popen returns, and `close` (run however the batch ends, exceptions
included) signals and reaps whatever is still alive: no simulator outlives
the batch.
"""
import ctypes
import signal
import subprocess
import time

from ..run import attempt
from ..run.executor import ENDED, QUEUED, RUNNING, Executor, TaskStatus

INTERRUPT_GRACE_SECONDS = 120.0  # time given to a simulator to write its checkpoint


_PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _stop_with_parent():
    """In the child, before exec: SIGTERM it when the pipeline dies, however
    it dies (SIGKILL included). The simulator then checkpoints and exits
    instead of running on unwatched; on systems without prctl it runs on."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM))
    except (OSError, AttributeError):
        pass


class _Child:
    def __init__(self, job, process, log, threads):
        self.job, self.process, self.log, self.threads = job, process, log, threads

    def finish(self, returncode):
        attempt.write_footer(self.log, returncode)
        self.log.close()


class LocalExecutor(Executor):
    name = "local"
    detaches = False

    def __init__(self, binary, cores, threads=None, grace=INTERRUPT_GRACE_SECONDS,
                 popen=subprocess.Popen):
        self.binary = binary
        self.cores = cores
        self.threads = threads      # None: by the free cores (see the module text)
        self.grace = grace
        self.popen = popen          # replaceable, for fault-injection tests
        self.queue = []
        self.children = {}          # key -> _Child
        self.ended = {}             # key -> TaskStatus

    def submit(self, jobs):
        self.queue.extend(jobs)
        self._start_queued()
        return []

    def _busy_cores(self):
        return sum(child.threads for child in self.children.values())

    def _threads_for_next(self):
        """Threads of the run at the head of the queue, given the free cores."""
        free = self.cores - self._busy_cores()
        if self.threads is not None:
            return min(self.threads, max(free, 1))
        return max(1, free // len(self.queue))

    def _start(self, job, threads):
        resume = attempt.prepare(job.paths)
        line = attempt.command(self.binary, job.paths, resume, threads)
        log = open(job.paths.log_file, "a")
        try:
            attempt.write_header(log, line)
            process = self.popen(line, stdout=log, stderr=subprocess.STDOUT,
                                 stdin=subprocess.DEVNULL, start_new_session=True,
                                 preexec_fn=_stop_with_parent)
        except OSError as error:
            log.write(f"cannot start the simulator: {error}\n")
            log.close()
            self.ended[job.key] = TaskStatus(ENDED, None, f"cannot start: {error}")
            return
        except BaseException:
            log.close()
            raise
        self.children[job.key] = _Child(job, process, log, threads)
        job.started_at = time.monotonic()

    def _start_queued(self):
        while self.queue and self._busy_cores() < self.cores:
            threads = self._threads_for_next()
            self._start(self.queue.pop(0), threads)

    def _reap(self):
        for key, child in list(self.children.items()):
            returncode = child.process.poll()
            if returncode is not None:
                child.finish(returncode)
                del self.children[key]
                self.ended[key] = TaskStatus(ENDED, returncode)

    def poll(self, keys):
        self._reap()
        self._start_queued()
        queued = {job.key for job in self.queue}
        statuses = {}
        for key in keys:
            if key in self.children:
                statuses[key] = TaskStatus(RUNNING)
            elif key in queued:
                statuses[key] = TaskStatus(QUEUED)
            else:
                statuses[key] = self.ended.get(key, TaskStatus(ENDED, None, "never submitted"))
        return statuses

    def cancel(self, keys, force_requested=lambda: False):
        """SIGINT: each simulator checkpoints at its next sample and exits.

        Killed if it takes longer than the grace time or when
        `force_requested()` turns true (a second Ctrl-C).
        """
        keys = set(keys)
        self.queue = [job for job in self.queue if job.key not in keys]
        children = [child for key, child in self.children.items() if key in keys]
        for child in children:
            _send(child.process, signal.SIGINT)
        deadline = time.monotonic() + self.grace
        while any(child.process.poll() is None for child in children):
            if force_requested() or time.monotonic() >= deadline:
                for child in children:
                    _send(child.process, signal.SIGKILL)
                break
            time.sleep(0.1)
        for child in children:
            child.process.wait()
        self._reap()

    def close(self):
        """However the batch ended: nothing of ours keeps running."""
        self.queue = []
        if self.children:
            self.cancel(list(self.children))


def _send(process, sig):
    if process.poll() is None:
        try:
            process.send_signal(sig)
        except ProcessLookupError:
            pass
