"""A reproduction's values.json against a reference one, number by number.

Every measured number of values.json is a {"mean", "err"} pair. Two runs of
the same profile with the same simulator on the same instruction set give
the same numbers bit for bit; on another machine (another vector kernel,
another compiler) the trajectories part after a few steps and the numbers
differ within their errors. So each pair is compared by its pull,
z = (ours - reference) / sqrt(err_ours^2 + err_reference^2), and the
comparison fails where |z| exceeds a threshold (3 by default: with ~150
numbers, a few beyond 2 are expected by chance, beyond 3 about one in
three hundred).

Keys present in only one of the two files are listed, not failed: a newer
pipeline may write more. Numbers without an error (counts, settings) are
not compared. The reference names the simulator it came from; a different
version is reported, since it may move numbers on purpose.

A reference is either a whole values.json or the file `reference_from()`
writes from one (`python3 -m pipeline compare --write-reference`): its
measured numbers only, {path: [mean, err]}, with where they came from.
"""
import json
import math
from dataclasses import dataclass

from ..analysis.measured import pull

DEFAULT_THRESHOLD = 3.0


@dataclass(frozen=True)
class Pull:
    path: str
    reference: tuple  # (mean, err)
    ours: tuple
    z: float


@dataclass(frozen=True)
class Comparison:
    pulls: list
    only_in_reference: list
    only_in_ours: list
    reference_version: str
    our_version: str

    def beyond(self, threshold):
        return [p for p in self.pulls if not abs(p.z) <= threshold]


def measured_numbers(values, path=""):
    """{dotted path: (mean, err)} of every measured number in `values`."""
    found = {}
    if isinstance(values, dict):
        if {"mean", "err"} <= set(values) and _is_number(values["mean"]):
            found[path] = (values["mean"], values["err"])
            return found
        for key, item in values.items():
            found.update(measured_numbers(item, f"{path}.{key}" if path else str(key)))
    elif isinstance(values, list):
        for index, item in enumerate(values):
            found.update(measured_numbers(item, f"{path}[{index}]"))
    return found


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _version(values):
    runs = values.get("runs")
    return runs.get("simulator_version", "unknown") if isinstance(runs, dict) else "unknown"


def reference_from(values, made_from):
    """The reference file's content for a values.json: its measured numbers
    and its simulator version, with `made_from` saying how it was made."""
    return {"reference_of": "values.json", "profile": values.get("profile"),
            "simulator_version": _version(values), "made_from": made_from,
            "numbers": {path: list(pair) for path, pair in measured_numbers(values).items()}}


def _numbers_and_version(values):
    if values.get("reference_of") == "values.json":
        return ({path: tuple(pair) for path, pair in values["numbers"].items()},
                values.get("simulator_version", "unknown"))
    return measured_numbers(values), _version(values)


def compare(reference, ours):
    """The pulls of every measured number the two have in common (each a
    values.json or a reference file)."""
    (ref_numbers, ref_version), (our_numbers, our_version) = (
        _numbers_and_version(reference), _numbers_and_version(ours))
    pulls = []
    for path in sorted(ref_numbers.keys() & our_numbers.keys()):
        (ref_mean, ref_err), (our_mean, our_err) = ref_numbers[path], our_numbers[path]
        if not (_is_number(ref_err) and _is_number(our_err)):
            continue
        if ref_mean == our_mean:
            z = 0.0  # identical, also where both errors are zero
        else:
            z = pull(our_mean, ref_mean, our_err, ref_err)
            if z is None:  # different with no error to judge by, or not finite
                z = math.inf
        pulls.append(Pull(path, (ref_mean, ref_err), (our_mean, our_err), z))
    return Comparison(pulls, sorted(ref_numbers.keys() - our_numbers.keys()),
                      sorted(our_numbers.keys() - ref_numbers.keys()), ref_version, our_version)


def report_lines(comparison, threshold=DEFAULT_THRESHOLD):
    """A readable report: the verdict first, then what it rests on."""
    pulls = comparison.pulls
    beyond = comparison.beyond(threshold)
    identical = sum(1 for p in pulls if p.ours == p.reference)
    within_two = sum(1 for p in pulls if abs(p.z) <= 2.0)
    verdict = "agrees with" if not beyond else "DISAGREES with"
    lines = [f"compare: this reproduction {verdict} the reference: {len(beyond)} of "
             f"{len(pulls)} numbers beyond |z| = {threshold:g} ({identical} identical, "
             f"{within_two} within |z| <= 2)"]
    if comparison.reference_version != comparison.our_version:
        lines.append(f"  note: reference simulator {comparison.reference_version}, "
                     f"this one {comparison.our_version}")
    for p in sorted(beyond, key=lambda p: -abs(p.z)):
        lines.append(f"  {p.path}: {p.ours[0]:.6g} +- {p.ours[1]:.2g} against "
                     f"{p.reference[0]:.6g} +- {p.reference[1]:.2g} (z = {p.z:+.2f})")
    if comparison.only_in_reference:
        lines.append(f"  {len(comparison.only_in_reference)} number(s) only in the reference, "
                     f"e.g. {comparison.only_in_reference[0]}")
    if comparison.only_in_ours:
        lines.append(f"  {len(comparison.only_in_ours)} number(s) only in this reproduction, "
                     f"e.g. {comparison.only_in_ours[0]}")
    return lines


def load(path):
    """values.json as a dict; OSError or ValueError (with the file named) if unreadable."""
    try:
        with open(path) as handle:
            values = json.load(handle)
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not JSON ({error})") from None
    if not isinstance(values, dict):
        raise ValueError(f"{path} is not a values.json (no object at the top)")
    return values
