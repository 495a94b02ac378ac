"""One `pipeline run` at a time per results/<profile>/ folder.

The lock is an flock on ``results/<profile>/run.lock``, which also holds the
holder's pid for the refusal message.  The kernel drops an flock when its
holder dies, so a lock file left by a dead process (a stale lock) is simply
taken over; the pid in it is only information.
"""
import fcntl
import os
import pathlib
import time

FILE_NAME = "run.lock"


class LockedError(RuntimeError):
    """Another live process holds the lock; the message names its pid."""


class ResultsLock:
    def __init__(self, profile_dir, wait=False, on_wait=None):
        self.path = pathlib.Path(profile_dir) / FILE_NAME
        self.wait = wait
        self.on_wait = on_wait or (lambda message: None)
        self.stream = None
        self.previous_holder = None

    def _holder(self):
        try:
            return int(self.path.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            return None

    def acquire(self):
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.stream = open(self.path, "a+")
        announced = False
        while True:
            try:
                fcntl.flock(self.stream, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                holder = self._holder()
                message = (f"results folder {self.path.parent} is in use by pipeline pid "
                           f"{holder if holder else '?'} (lock {self.path})")
                if not self.wait:
                    self.stream.close()
                    raise LockedError(message + "; use --wait-lock to wait for it") from None
                if not announced:
                    self.on_wait(message + "; waiting (--wait-lock)")
                    announced = True
                time.sleep(0.5)
        self.previous_holder = self._holder()
        self.stream.seek(0)
        self.stream.truncate()
        self.stream.write(f"{os.getpid()}\n")
        self.stream.flush()
        return self

    def release(self):
        if self.stream is not None:
            self.stream.seek(0)
            self.stream.truncate()
            self.stream.flush()
            fcntl.flock(self.stream, fcntl.LOCK_UN)
            self.stream.close()
            self.stream = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False
