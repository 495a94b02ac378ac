"""Ctrl-C and SIGTERM during a batch, as a counter the batch loop reads.

The handlers only count; they never raise.  An exception raised from a signal
handler can land anywhere, e.g. between starting a simulator and recording
it, which would orphan that simulator in its own session.  With a counter the
batch notices the request at its next poll and stops every child it knows
of, because it knows of every child it started.

SIGINT is installed explicitly: a background job of a non-interactive shell
starts with SIGINT ignored, and make or a CI timeout sends SIGTERM.
"""
import signal

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class StopSignals:
    def __init__(self):
        self.count = 0
        self.previous = {}

    @property
    def requested(self):
        return self.count > 0

    @property
    def forced(self):
        """A second Ctrl-C: stop at once instead of waiting for checkpoints."""
        return self.count > 1

    def _handle(self, signum, frame):
        self.count += 1

    def __enter__(self):
        try:
            for sig in SIGNALS:
                self.previous[sig] = signal.signal(sig, self._handle)
        except ValueError:   # not the main thread: signals stay as they are
            pass
        return self

    def __exit__(self, *exc):
        for sig, previous in self.previous.items():
            signal.signal(sig, previous)
        return False
