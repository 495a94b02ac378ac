"""From estimated work (grain-steps) to hours: the CPU estimate and Slurm requests.

The rate is measured where it can be: the median wall seconds per estimated
grain-step of the profile's finished runs.  Without finished runs it is
DEFAULT_SECONDS_PER_GRAIN_STEP, from BENCHMARKS.md (`make bench`, simulator
0.3, default numerics, one thread, I = 5e-3): 18.2 s per unit strain at
4000 steps per unit strain for 1000 grains (4.6e-6 s) and 150 s for 5000
grains (7.5e-6 s); 6e-6 s in between. Quasi-static runs need fewer sweeps
per step (8 at I = 5e-4 against 51 at 5e-3), so this errs on the long side
there.

A Slurm time request is the estimate with a safety margin, rounded up to a
few fixed lengths (so that runs of similar length share one job array) and
capped at MAX_TIME_REQUEST: a run that needs longer is stopped with a
checkpoint 120 s before its limit and requeued, so it continues in further
slices instead of being lost.
"""
import json
import math
import statistics

from . import simconfig

DEFAULT_SECONDS_PER_GRAIN_STEP = 6e-6
TIME_SAFETY_FACTOR = 1.5
TIME_MARGIN_SECONDS = 600          # start-up, preparation estimate error, checkpoint
TIME_STEPS_HOURS = (0.5, 1, 2, 4, 8, 12, 24)
MAX_TIME_REQUEST = 24 * 3600
# Measured peak RSS of the simulator (GNU time, 2026-12-14): 4.9 MB for 200
# grains, 11.5 MB for 5000; a generous base plus a per-grain share, since a
# task that runs out of memory is lost work while a larger request costs little.
MEMORY_BASE_MB = 200
MEMORY_PER_GRAIN_MB = 0.01
MEMORY_ROUNDING_MB = 256           # similar runs share one array


def measured_seconds_per_grain_step(finished):
    """Median wall seconds per estimated grain-step of [(run, paths)] done, or None."""
    rates = []
    for run, paths in finished:
        try:
            wall = json.loads((paths.final / "summary.json").read_text())["wall_seconds"]
        except (OSError, KeyError, ValueError):
            continue
        rates.append(wall / simconfig.estimated_cost(run.config))
    return statistics.median(rates) if rates else None


def rate_and_source(finished):
    rate = measured_seconds_per_grain_step(finished)
    if rate is not None:
        return rate, f"measured on {len(finished)} finished run(s)"
    return DEFAULT_SECONDS_PER_GRAIN_STEP, "default from BENCHMARKS.md, no finished runs yet"


def time_request_seconds(cost, rate):
    """Wall time to ask Slurm for one run of `cost` grain-steps."""
    wanted = cost * rate * TIME_SAFETY_FACTOR + TIME_MARGIN_SECONDS
    for hours in TIME_STEPS_HOURS:
        if wanted <= hours * 3600:
            return min(int(hours * 3600), MAX_TIME_REQUEST)
    return MAX_TIME_REQUEST


def requested_seconds_all_slices(cost, rate):
    """Wall time requested over every slice of a run longer than MAX_TIME_REQUEST."""
    wanted = cost * rate * TIME_SAFETY_FACTOR + TIME_MARGIN_SECONDS
    if wanted <= MAX_TIME_REQUEST:
        return time_request_seconds(cost, rate)
    return math.ceil(wanted / MAX_TIME_REQUEST) * MAX_TIME_REQUEST


def memory_request_mb(config):
    wanted = MEMORY_BASE_MB + MEMORY_PER_GRAIN_MB * config["grains"]["count"]
    return int(math.ceil(wanted / MEMORY_ROUNDING_MB) * MEMORY_ROUNDING_MB)


def format_hms(seconds):
    seconds = int(seconds)
    return f"{seconds // 3600:02d}:{(seconds % 3600) // 60:02d}:{seconds % 60:02d}"


def parse_hms(text):
    """Seconds of an HH:MM:SS (or D-HH:MM:SS) Slurm time; ValueError with the reason."""
    days, _, clock = text.rpartition("-")
    parts = clock.split(":")
    if len(parts) != 3 or not all(p.isdigit() for p in parts) or (days and not days.isdigit()):
        raise ValueError(f"--time {text!r} is not HH:MM:SS (or D-HH:MM:SS)")
    hours, minutes, seconds = map(int, parts)
    if minutes > 59 or seconds > 59:
        raise ValueError(f"--time {text!r}: minutes and seconds must be below 60")
    total = (int(days or 0) * 24 + hours) * 3600 + minutes * 60 + seconds
    if total <= 0:
        raise ValueError(f"--time {text!r} must be longer than zero")
    return total
