"""The analysis tables under ``<results>/<profile>/tables/``, read back.

CSV files become ``Table`` objects (numeric columns as float arrays, others
as str arrays); a missing file, column or system row raises ``TableError``
naming it.  Used by the values stage and by the figures.
"""
from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

SYSTEMS = ("A", "B", "C")
# every layer column of profile.csv the analysis needs, with its error
PROFILE_COLUMNS = ("y", "y_frac", "shear_rate_ratio", "shear_rate_ratio_err",
                   "phi", "phi_err")


class TableError(Exception):
    """A required table, file or column is missing or unreadable."""


# --------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------
class Table:
    """Columns of one CSV file: numeric columns as float arrays, others as
    arrays of str.  Missing columns raise TableError naming the file."""

    def __init__(self, columns: dict, name: str = "table"):
        self.columns = columns
        self.name = name
        lengths = {len(v) for v in columns.values()}
        self.n = lengths.pop() if lengths else 0

    def __len__(self):
        return self.n

    def __contains__(self, key):
        return key in self.columns

    def __getitem__(self, key):
        try:
            return self.columns[key]
        except KeyError:
            raise TableError(f"{self.name}: missing column '{key}'") from None

    def get(self, key, default=np.nan):
        """Float column, or a column filled with ``default`` if absent."""
        if key in self.columns:
            col = self.columns[key]
            if col.dtype.kind in "fiu":
                return col.astype(float)
        return np.full(self.n, default, dtype=float)

    def err(self, key):
        """Error column ``<key>_err`` (NaN where unknown)."""
        return self.get(key + "_err")

    def where(self, mask):
        mask = np.asarray(mask, bool)
        return Table({k: v[mask] for k, v in self.columns.items()}, self.name)

    def sorted_by(self, key):
        order = np.argsort(self.get(key), kind="stable")
        return Table({k: v[order] for k, v in self.columns.items()}, self.name)

    def require(self, *keys):
        for k in keys:
            self[k]
        return self


def read_csv(path: Path, name: str | None = None) -> Table:
    path = Path(path)
    name = name or path.name
    try:
        with path.open(newline="") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            rows = [r for r in reader if r]
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror}") from None
    if header is None:
        raise TableError(f"{path}: empty file (no header)")
    header = [h.strip() for h in header]
    raw = {h: [] for h in header}
    for r in rows:
        for h, v in zip(header, r + [""] * (len(header) - len(r))):
            raw[h].append(v.strip())
    columns = {}
    for h, vals in raw.items():
        try:
            columns[h] = np.array([float(v) if v not in ("", "nan", "NaN", "None")
                                   else np.nan for v in vals], dtype=float)
        except ValueError:
            columns[h] = np.array(vals, dtype=str)
    return Table(columns, name)


def read_json(path: Path) -> dict:
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror}") from None
    except json.JSONDecodeError as exc:
        raise TableError(f"{path}: invalid JSON ({exc.msg}, line {exc.lineno})") from None


# file name -> required columns
REQUIRED = {
    "inertia.csv": ("kind", "inertia", "phi", "mu_eff", "sxx_syy", "szz_syy"),
    "friction.csv": ("dispersity", "friction", "inertia", "phi", "mu_eff",
                     "sxx_syy", "szz_syy"),
    "critical_runs.csv": ("friction", "inertia", "phi", "mu_eff"),
    "systems.csv": ("system", "friction", "friction_upper", "interface", "Ly",
                    "mu_eff"),
    **{f"profile_{s}.csv": PROFILE_COLUMNS for s in SYSTEMS},
    "snapshot.csv": ("x", "y", "z", "radius"),
    "contacts.csv": ("i", "j", "kx", "ky", "kz", "fn"),
}
JSON_FILES = ("critical.json", "snapshot.json", "provenance.json")


@dataclass
class Tables:
    """Everything the figures read from ``<results>/<profile>/tables``."""
    root: Path
    profile: str
    inertia: Table
    friction: Table
    critical_runs: Table
    systems: Table
    profiles: dict
    snapshot: Table
    snapshot_meta: dict
    contacts: Table  # force-carrying contacts of the snapshot's frame
    critical: dict
    provenance: dict
    # per system its layer_history_<s>.csv (layer_history.py), None without frames
    layer_histories: dict = None

    @property
    def directory(self) -> Path:
        return self.root / self.profile / "tables"

    def system(self, name: str) -> dict:
        """Row of systems.csv for one system as a dict of floats."""
        sysnames = np.array([str(s).strip() for s in self.systems["system"]])
        hit = np.nonzero(sysnames == name)[0]
        if hit.size == 0:
            raise TableError(f"systems.csv: no row for system '{name}'")
        i = hit[0]
        out = {}
        for k, col in self.systems.columns.items():
            out[k] = col[i].item() if col.dtype.kind in "fiu" else str(col[i])
        return out


def optional_csv(path: Path):
    """A table that a run writes only with frames: its Table, or None."""
    return read_csv(path) if Path(path).is_file() else None


def load_tables(results, profile) -> Tables:
    directory = Path(results) / profile / "tables"
    if not directory.is_dir():
        raise TableError(f"missing tables directory {directory}")
    for fname in list(REQUIRED) + list(JSON_FILES):
        if not (directory / fname).is_file():
            raise TableError(f"missing table {directory / fname}")
    t = {f: read_csv(directory / f).require(*cols) for f, cols in REQUIRED.items()}
    critical = read_json(directory / "critical.json")
    if "materials" not in critical or "inertia_sweep" not in critical:
        raise TableError(f"{directory / 'critical.json'}: needs 'materials' and 'inertia_sweep'")
    snapshot_meta = read_json(directory / "snapshot.json")
    if "final_box" not in snapshot_meta:
        raise TableError(f"{directory / 'snapshot.json'}: missing 'final_box'")
    tables = Tables(root=Path(results), profile=profile,
                    inertia=t["inertia.csv"], friction=t["friction.csv"],
                    critical_runs=t["critical_runs.csv"],
                    systems=t["systems.csv"],
                    profiles={s: t[f"profile_{s}.csv"] for s in SYSTEMS},
                    snapshot=t["snapshot.csv"], snapshot_meta=snapshot_meta,
                    contacts=t["contacts.csv"],
                    critical=critical,
                    provenance=read_json(directory / "provenance.json"),
                    layer_histories={s: optional_csv(directory / f"layer_history_{s}.csv")
                                     for s in SYSTEMS})
    for s in SYSTEMS:
        tables.system(s)  # every system must have its row
    return tables


def material(critical: dict, friction: float):
    """Entry of critical.json 'materials' for a contact friction (or None)."""
    for key, entry in critical.get("materials", {}).items():
        if abs(float(entry.get("friction", key)) - float(friction)) < 1e-9:
            return entry
    return None
