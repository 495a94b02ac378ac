"""How far the running simulations are, and when the whole batch will end.

The simulator writes timeseries.csv only when a run ends, so a running run's
progress is read from the progress lines it prints on stderr (captured in
``<hash>.log``): ``preparing: t = T / T_total, ...`` and
``strain S / S_total (...)``, rewritten in place with carriage returns.  The
ETA weighs each run by its estimated cost (grain-steps), so one long run at
small I does not look as cheap as a short one.
"""
import dataclasses
import math
import os
import re
import shutil
import sys
import time

_NUMBER = r"([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)"
PREPARING_LINE = re.compile(r"preparing: t = " + _NUMBER + r"\s*/\s*" + _NUMBER)
STRAIN_LINE = re.compile(r"strain " + _NUMBER + r"\s*/\s*" + _NUMBER)


@dataclasses.dataclass
class RunProgress:
    phase: str      # "preparing" or "shearing"
    done: float     # time (preparing) or strain (shearing) reached
    total: float


def tail_text(path, size=4096):
    try:
        with open(path, "rb") as stream:
            stream.seek(0, os.SEEK_END)
            stream.seek(max(0, stream.tell() - size))
            return stream.read().decode(errors="replace")
    except OSError:
        return ""


def progress_from_log(path):
    """The last progress report in a simulator log, or None."""
    for line in reversed(re.split(r"[\r\n]", tail_text(path))):
        match = STRAIN_LINE.search(line)
        if match:
            return RunProgress("shearing", float(match[1]), float(match[2]))
        match = PREPARING_LINE.search(line)
        if match:
            return RunProgress("preparing", float(match[1]), float(match[2]))
        if line.startswith("=== pipeline"):
            break   # older lines belong to an earlier attempt
    return None


def format_duration(seconds):
    if seconds is None or not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    if seconds < 60:
        return f"{seconds}s"
    if seconds < 3600:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds // 3600}h{(seconds % 3600) // 60:02d}m"


class WorkTracker:
    """Fraction of estimated work done by the runs this invocation started."""

    def __init__(self, costs):
        self.costs = dict(costs)      # job key -> estimated cost
        self.start_fraction = {}      # work already done before (resume)
        self.fraction = {}
        self.started_at = time.monotonic()

    def update(self, key, fraction):
        fraction = min(max(fraction, 0.0), 1.0)
        self.start_fraction.setdefault(key, fraction)
        self.fraction[key] = fraction

    def finish(self, key):
        self.start_fraction.setdefault(key, 0.0)
        self.fraction[key] = 1.0

    def eta_seconds(self):
        done = sum(self.costs[k] * (self.fraction[k] - self.start_fraction[k])
                   for k in self.fraction)
        remaining = sum(cost * (1.0 - self.fraction.get(key, 0.0))
                        for key, cost in self.costs.items())
        elapsed = time.monotonic() - self.started_at
        if done <= 0 or elapsed <= 0:
            return None
        return remaining * elapsed / done


def work_fraction(progress, preparation_share):
    """Share of a run's work done: preparation first, then the shear strain."""
    if progress is None or progress.total <= 0:
        return 0.0
    done = min(max(progress.done / progress.total, 0.0), 1.0)
    if progress.phase == "preparing":
        return preparation_share * done
    return preparation_share + (1.0 - preparation_share) * done


class StatusLine:
    """One line rewritten in place on a terminal; periodic plain lines otherwise."""

    def __init__(self, stream=sys.stderr, plain_interval=30.0):
        self.stream = stream
        self.is_tty = hasattr(stream, "isatty") and stream.isatty()
        self.plain_interval = plain_interval
        self.last_plain = -math.inf
        self.shown = False

    def show(self, text):
        if self.is_tty:
            width = shutil.get_terminal_size((120, 20)).columns - 1
            self.stream.write("\r" + text[:width].ljust(width))
            self.shown = True
        elif time.monotonic() - self.last_plain >= self.plain_interval:
            self.stream.write(text + "\n")
            self.last_plain = time.monotonic()
        self.stream.flush()

    def event(self, text):
        """A line that stays (run finished, run failed)."""
        if self.shown:
            self.stream.write("\r" + " " * (shutil.get_terminal_size((120, 20)).columns - 1) + "\r")
            self.shown = False
        self.stream.write(text + "\n")
        self.stream.flush()
