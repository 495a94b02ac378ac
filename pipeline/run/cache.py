"""Where each run lives, its hash, and whether it is done.

A run is stored in ``<results>/<profile>/<set>/<hash>/``.  The hash covers
exactly what changes the result: the simulator config the pipeline passes and
the simulator's version.  Descriptive inputs, the profile's name and the
manifest (host, wall time) are not hashed.  Beside the folder sit
``<hash>.toml`` (the config given to the simulator), ``<hash>.json`` (the
record used to explain why an old run is stale) and ``<hash>.log``.
"""
import dataclasses
import hashlib
import json
import pathlib
import re
import subprocess

HASH_LENGTH = 16
HASH_PATTERN = re.compile(r"^[0-9a-f]{%d}(\.partial)?$" % HASH_LENGTH)

# The contract of a finished run (README "Output folder"): these files, and
# manifest.json listing them (and anything else written) with their sizes in
# bytes.  The simulator writes the manifest last (sim/src/run_output.cpp).
RESULT_FILES = ("config.toml", "timeseries.csv", "profile.csv", "snapshot.csv", "summary.json")
MANIFEST = "manifest.json"

DONE = "done"
MISSING = "missing"
PARTIAL = "partial"            # resumable: checkpoint.bin present
PARTIAL_RESTART = "partial-restart"  # no checkpoint yet: start afresh
INCOMPLETE = "incomplete"      # DIR whose files do not match its manifest
STALE = "stale"


class BinaryError(RuntimeError):
    """The simulator binary is missing or does not answer --version."""


def simulator_version(binary):
    """The version token of ``granular-shear --version`` ("0.1.0").

    Deliberately not `git describe`: a commit that leaves the simulator alone
    must not invalidate every cached run.
    """
    path = pathlib.Path(binary)
    if not path.is_file():
        raise BinaryError(f"simulator binary {binary} not found (build it with `make sim`)")
    try:
        result = subprocess.run([str(path), "--version"], capture_output=True,
                                text=True, timeout=60, check=False)
    except OSError as error:
        raise BinaryError(f"cannot run {binary}: {error}") from None
    lines = result.stdout.strip().splitlines()
    tokens = lines[0].split() if lines else []
    if result.returncode != 0 or len(tokens) < 2:
        raise BinaryError(f"{binary} --version gave no version (exit {result.returncode})")
    return tokens[1]


def canonical_json(value):
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def run_hash(config, version):
    text = canonical_json({"config": config, "simulator_version": version})
    return hashlib.sha256(text.encode()).hexdigest()[:HASH_LENGTH]


@dataclasses.dataclass
class RunPaths:
    set_dir: pathlib.Path
    hash: str

    @property
    def final(self):
        return self.set_dir / self.hash

    @property
    def partial(self):
        return self.set_dir / f"{self.hash}.partial"

    @property
    def checkpoint(self):
        return self.partial / "checkpoint.bin"

    @property
    def config_file(self):
        return self.set_dir / f"{self.hash}.toml"

    @property
    def record_file(self):
        return self.set_dir / f"{self.hash}.json"

    @property
    def log_file(self):
        return self.set_dir / f"{self.hash}.log"


def set_dir(results_root, profile_name, set_name):
    return pathlib.Path(results_root) / profile_name / set_name


def run_paths(results_root, profile_name, run, version):
    return RunPaths(set_dir(results_root, profile_name, run.set_name),
                    run_hash(run.config, version))


def completeness_problem(folder):
    """Why `folder` is not a complete run, in a few words; None when it is.

    Complete: every file of RESULT_FILES is present, and every file the
    manifest lists (all of those, at least) has exactly the listed size.  A
    missing file, a truncated copy or a folder assembled by hand fails.
    """
    folder = pathlib.Path(folder)
    try:
        listed = json.loads((folder / MANIFEST).read_text())["files"]
    except FileNotFoundError:
        return f"no {MANIFEST}"
    except (OSError, ValueError, KeyError, TypeError):
        return f"{MANIFEST} unreadable or without a file list"
    if not isinstance(listed, dict):
        return f"{MANIFEST} has no file list"
    for name in RESULT_FILES:
        if name not in listed:
            return f"{MANIFEST} does not list {name}"
    for name, size in sorted(listed.items()):
        path = folder / name
        if not path.is_file():
            return f"{name} missing"
        actual = path.stat().st_size
        if actual != size:
            return f"{name} has {actual} bytes, {MANIFEST} says {size}"
    return None


def state_of(paths):
    if paths.final.is_dir():
        return DONE if completeness_problem(paths.final) is None else INCOMPLETE
    if paths.partial.is_dir():
        return PARTIAL if paths.checkpoint.is_file() else PARTIAL_RESTART
    return MISSING


STATE_REASONS = {
    DONE: "every result file present, sizes as in manifest.json",
    MISSING: "not run yet with this config and simulator version",
    PARTIAL: "interrupted; resumes from checkpoint.bin",
    PARTIAL_RESTART: "interrupted before its first checkpoint; starts afresh",
    INCOMPLETE: "files do not match manifest.json; will be removed and rerun",
}


def record(run, version, digest):
    return {"hash": digest, "set": run.set_name, "label": run.label,
            "simulator_version": version, "inputs": run.inputs, "config": run.config}


def _flatten(config):
    return {f"{section}.{key}": value
            for section, table in config.items() for key, value in table.items()}


def _describe_difference(old_config, new_config):
    old, new = _flatten(old_config), _flatten(new_config)
    changes = []
    for key in sorted(set(old) | set(new)):
        if old.get(key) != new.get(key):
            changes.append(f"{key} {old.get(key, 'unset')} -> {new.get(key, 'unset')}")
    return changes


def stale_reason(stored, current_runs, version, done_labels=frozenset()):
    """Why a stored run no longer belongs to the profile, in one line."""
    if stored is None:
        return "no record <hash>.json beside it: unknown origin"
    stored_version = stored.get("simulator_version")
    old_config = stored.get("config", {})
    matches = [r for r in current_runs if r.config == old_config]
    if matches and stored_version != version:
        return f"simulator version {stored_version} -> {version}"
    if not current_runs:
        return "its run set has no runs in the profile any more"
    # The run that replaced it is most likely a not-yet-done one with the
    # fewest changed keys.
    nearest = min(current_runs, key=lambda r: (
        len(_describe_difference(old_config, r.config)), r.label in done_labels))
    changes = _describe_difference(old_config, nearest.config)
    if stored_version != version:
        changes.append(f"simulator version {stored_version} -> {version}")
    shown = "; ".join(changes[:3]) + ("; ..." if len(changes) > 3 else "")
    return f"superseded by '{nearest.label}': {shown}"


def stale_entries(results_root, profile_name, set_name, current_runs, version):
    """[(path, reason)] for run folders of this set that the profile no longer asks for."""
    folder = set_dir(results_root, profile_name, set_name)
    if not folder.is_dir():
        return []
    current_hashes = {run_hash(r.config, version) for r in current_runs}
    done_labels = {r.label for r in current_runs
                   if state_of(RunPaths(folder, run_hash(r.config, version))) == DONE}
    entries = []
    for path in sorted(folder.iterdir()):
        if not (path.is_dir() and HASH_PATTERN.match(path.name)):
            continue
        digest = path.name.split(".")[0]
        if digest in current_hashes:
            continue
        record_file = folder / f"{digest}.json"
        stored = json.loads(record_file.read_text()) if record_file.is_file() else None
        entries.append((path, stale_reason(stored, current_runs, version, done_labels)))
    return entries
