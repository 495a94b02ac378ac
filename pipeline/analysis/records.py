"""The tables, read once into the typed records the models and the values
stage work on.

``read_records(tables)`` is the one place the values stage reads
``pipeline.analysis.tables``: the materials with their I → 0 values
(``Material``, from critical.json), the inertia and friction sweeps
(``InertiaRuns``, ``SweepRun``), the two-material systems with their
profiles, errors and materials (``System``, ``Profile``), the measured μ(I)
of the critical series (``SeriesRun``), the snapshot run of figure 1
(``Snapshot``) and the runs' statistics.  The fits, findings, models
(pipeline/models/, hence this module's place below them) and comparisons
take these records and never reach back into the tables; every measured
number is an ``uncertainties`` number from here on.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from uncertainties import UFloat

from . import ordering
from .measured import from_record, measured
from .tables import SYSTEMS, Table, TableError, Tables, material

# the I → 0 values of a critical.json entry, and the keys that say how they were fitted
CRIT_FIELDS = ("phi_crit", "mu_crit", "sxx_syy_crit", "szz_syy_crit",
               "slope_phi", "slope_mu", "slope_sxx_syy", "slope_szz_syy")
CRIT_FIT_INFO = ("friction", "dispersity", "n_fit_points", "fit_I_max", "fit_inertia",
                 "reduced_chi2", "excluded_ordered", "excluded_near_cut", "slope_signs",
                 "wrong_sign_slopes")
RUN_TABLES = ("inertia", "friction", "critical_runs", "systems")
SWEEP_OBSERVABLES = ("phi", "mu_eff", "sxx_syy", "szz_syy")


@dataclass(frozen=True)
class Material:
    """One critical.json entry: a material's (or the inertia sweep's) I → 0
    values, each a measured number, and how they were fitted.  Each access to
    a value (``m.mu_crit``) gives a new, independent measured number, as when
    each finding read it for itself: the values' errors do not depend on
    which findings share a material."""
    entry: dict                     # the critical.json entry as read

    def __getattr__(self, name):
        if name in CRIT_FIELDS:
            return from_record(self.entry[name])
        raise AttributeError(name)

    @property
    def friction(self) -> float:
        return float(self.entry["friction"])

    @property
    def dispersity(self) -> str:
        return self.entry["dispersity"]

    @property
    def fit_inertia(self) -> list:
        """The measured I of the runs its I → 0 lines were fitted to."""
        return [float(v) for v in self.entry["fit_inertia"]]

    def values(self) -> dict:
        """Its values.json block: the I → 0 values and the fit information."""
        out = {k: getattr(self, k) for k in CRIT_FIELDS}
        out.update({k: self.entry[k] for k in CRIT_FIT_INFO})
        return out

    def mu_eff_at(self, inertia: float) -> UFloat:
        """μ_eff(I) from the small-I line: μ_crit + slope_mu · I."""
        return self.mu_crit + self.slope_mu * inertia


@dataclass(frozen=True)
class SeriesRun:
    """One run of a critical series (critical_runs.csv): the measured μ(I)."""
    friction: float
    inertia: float
    mu_eff: float
    mu_eff_err: float


@dataclass(frozen=True)
class SweepRun:
    """One run of the friction sweep (friction.csv)."""
    dispersity: str
    friction: float
    inertia: float
    phi: UFloat
    mu_eff: UFloat
    sxx_syy: UFloat
    szz_syy: UFloat


@dataclass(frozen=True)
class RunColumns:
    """Measured I and observables (with their errors) of a set of runs."""
    inertia: np.ndarray
    values: dict                    # observable -> array
    errors: dict                    # observable -> array


@dataclass(frozen=True)
class InertiaRuns:
    """The runs of the inertia sweep (inertia.csv) by kind: the shear-rate
    series in the order of its measured I, the random combinations in the
    table's order (as figures 2 and 3 draw them)."""
    n_series: int
    n_random: int
    series: RunColumns
    random: RunColumns


@dataclass(frozen=True)
class Snapshot:
    """The snapshot run of figure 1 (snapshot.json, snapshot.csv): the v_shear
    it recorded (None if not) and the grains' y (in [0, Ly)) and v_x (0 where
    unknown)."""
    recorded_v_shear: float | None
    Ly: float
    y: np.ndarray
    vx: np.ndarray


@dataclass(frozen=True)
class Profile:
    """The layer profile of a system (profile_<s>.csv): one entry per layer."""
    y: np.ndarray
    y_frac: np.ndarray
    shear_rate_ratio: np.ndarray
    shear_rate_ratio_err: np.ndarray
    phi: np.ndarray
    phi_err: np.ndarray


@dataclass(frozen=True)
class LayerHistory:
    """Φ and γ̇/γ̇_glob of every layer in every frame of the averaging window
    (layer_history_<s>.csv): one entry per (frame, layer)."""
    strain: np.ndarray
    layer: np.ndarray
    phi: np.ndarray
    shear_rate_ratio: np.ndarray

    def get(self, column: str) -> np.ndarray:
        """A column by name (the interface steadiness.py reads a history by)."""
        return getattr(self, column)


@dataclass(frozen=True)
class System:
    """One two-material system: its row of systems.csv, its profile, its
    layer history (None without frames) and its two materials."""
    name: str
    friction_lower: float
    friction_upper: float
    interface: float                # y_int/Ly
    inertia: float                  # measured I_glob
    Lx: float
    Ly: float
    Lz: float
    transient: float
    strain: float
    mu_eff: UFloat
    phi: UFloat
    lower: Material
    upper: Material
    profile: Profile
    history: LayerHistory | None = None

    @property
    def strong_material(self) -> str:
        """The material of the higher contact friction: it shears least."""
        return "upper" if self.friction_upper > self.friction_lower else "lower"


@dataclass(frozen=True)
class Records:
    """Everything the values stage reads from ``<results>/<profile>/tables``."""
    profile: str
    directory: Path
    materials: dict                 # critical.json key -> Material
    inertia_sweep: Material
    inertia_runs: InertiaRuns
    friction_runs: list             # [SweepRun]
    systems: dict                   # name -> System
    critical_series: list           # [SeriesRun]: the measured μ(I) of the disordered flow
    runs: dict                      # the runs' statistics (values.json "runs")
    snapshot: Snapshot

    def material(self, friction: float):
        """The material of a contact friction, or None."""
        for entry in self.materials.values():
            if abs(entry.friction - float(friction)) < 1e-9:
                return entry
        return None


def order_states(table) -> list:
    """order_state of each row (ordering.py), from its q6 alone where the
    table has no history (an older table, or a run without trajectory)."""
    states = table["order_state"] if "order_state" in table else [""] * len(table)
    return [str(s) if str(s) not in ("", "nan") else ordering.state_of_history([q])
            for s, q in zip(states, table.get("q6"))]


def critical_series(table: Table) -> list:
    """The runs of critical_runs.csv as SeriesRun: the measured μ(I) of the
    disordered flow, so without the runs whose Q6 history is ordered or near
    the cut (ordering.py), as in the critical fits."""
    return [SeriesRun(float(f), float(i), float(m), float(e))
            for f, i, m, e, s in zip(table.get("friction"), table.get("inertia"),
                                     table.get("mu_eff"), table.err("mu_eff"), order_states(table))
            if ordering.is_trusted_disordered(s)]


def run_statistics(tables: Tables) -> dict:
    """Cost and numerics of the runs in the tables (one row per run used)."""
    runs = [getattr(tables, name) for name in RUN_TABLES]
    wall = np.concatenate([t.get("wall_seconds") for t in runs])
    overlap = np.concatenate([t.get("max_overlap") for t in runs])
    sweeps = np.concatenate([t.get("mean_sweeps") for t in runs])
    prov = tables.provenance

    def runs_in(state):
        return sorted(str(d) for t in runs if "run_dir" in t
                      for d, s in zip(t["run_dir"], order_states(t)) if s == state)

    near = [{"run": str(d), "q6_max": float(peak if np.isfinite(peak) else last)}
            for t in runs if "run_dir" in t
            for d, s, peak, last in zip(t["run_dir"], order_states(t), t.get("q6_max"),
                                        t.get("q6"))
            if s == ordering.NEAR_CUT]
    ordered = runs_in(ordering.ORDERED)
    return {"count": int(wall.size), "wall_hours": float(np.sum(wall)) / 3600.0,
            "ordered_runs": ordered,
            "near_cut_runs": near,
            "ordered_q6": ordering.ORDERED_Q6, "near_cut_q6": ordering.NEAR_CUT_Q6,
            "max_overlap": float(np.max(overlap)), "mean_sweeps": float(np.mean(sweeps)),
            "simulator_version": prov["simulator_version"],
            "missing_runs": prov["missing_runs"],
            "config_values": prov["config_values"],
            "n_ordered": len(ordered),
            "n_ordered_systems": sum(run.startswith("systems/") for run in ordered),
            "n_near_cut": len(near),
            "bond_factor": ordering.NEIGHBOUR_FACTOR,
            "config_span": config_span(prov["config_values"])}


def config_span(config_values: dict) -> dict:
    """{key: {min, max}} of the config keys that take several numbers over the
    runs (booleans and strings left out), from provenance.json's config_values."""
    return {key: {"min": min(numbers), "max": max(numbers)}
            for key, values in config_values.items()
            if len(numbers := [v for v in values
                               if isinstance(v, (int, float)) and not isinstance(v, bool)]) > 1}


def _cell(table: Table, i: int, name: str) -> UFloat:
    return measured(table.get(name)[i], table.err(name)[i])


def friction_runs(table: Table) -> list:
    disp = [str(d).strip() for d in table["dispersity"]]
    mu, inertia = table.get("friction"), table.get("inertia")
    return [SweepRun(disp[i], float(mu[i]), float(inertia[i]),
                     *(_cell(table, i, name) for name in SWEEP_OBSERVABLES))
            for i in range(len(table))]


def _columns(table: Table) -> RunColumns:
    return RunColumns(table.get("inertia"), {k: table.get(k) for k in SWEEP_OBSERVABLES},
                      {k: table.err(k) for k in SWEEP_OBSERVABLES})


def inertia_runs(table: Table) -> InertiaRuns:
    kinds = np.char.strip(table["kind"].astype(str))
    return InertiaRuns(int(np.sum(kinds == "series")), int(np.sum(kinds == "random")),
                       series=_columns(table.where(kinds == "series").sorted_by("inertia")),
                       random=_columns(table.where(kinds != "series")))


def snapshot(table: Table, meta: dict) -> Snapshot:
    recorded = None
    for key in ("v_shear", "shear_velocity"):
        if key in meta and meta[key]:
            recorded = abs(float(meta[key]))
            break
    Ly = float(meta["final_box"][1])
    vx = table.get("vx", 0.0)
    return Snapshot(recorded, Ly, np.mod(table.get("y"), Ly), np.where(np.isfinite(vx), vx, 0.0))


def _profile(table: Table) -> Profile:
    return Profile(y=table.get("y"), y_frac=table.get("y_frac"),
                   shear_rate_ratio=table.get("shear_rate_ratio"),
                   shear_rate_ratio_err=table.err("shear_rate_ratio"),
                   phi=table.get("phi"), phi_err=table.err("phi"))


def _history(table):
    if table is None:
        return None
    return LayerHistory(*(table.get(k) for k in ("strain", "layer", "phi", "shear_rate_ratio")))


def _material(critical: dict, friction) -> Material:
    entry = material(critical, friction)
    if entry is None:
        raise TableError(f"critical.json has no material with friction {float(friction):g}")
    return Material(entry)


def _system(tables: Tables, name: str) -> System:
    row = tables.system(name)
    crit = tables.critical
    return System(name=name, friction_lower=float(row["friction"]),
                  friction_upper=float(row["friction_upper"]),
                  interface=float(row["interface"]), inertia=float(row["inertia"]),
                  Lx=float(row["Lx"]), Ly=float(row["Ly"]), Lz=float(row["Lz"]),
                  transient=float(row["transient"]), strain=float(row["strain"]),
                  mu_eff=measured(row["mu_eff"], row["mu_eff_err"]),
                  phi=measured(row["phi"], row["phi_err"]),
                  lower=_material(crit, row["friction"]),
                  upper=_material(crit, row["friction_upper"]),
                  profile=_profile(tables.profiles[name]),
                  history=_history((tables.layer_histories or {}).get(name)))


def read_records(tables: Tables) -> Records:
    """The tables as records; every later step of the values stage reads these."""
    crit = tables.critical
    return Records(profile=tables.profile, directory=tables.directory,
                   materials={k: Material(v) for k, v in crit["materials"].items()},
                   inertia_sweep=Material(crit["inertia_sweep"]),
                   inertia_runs=inertia_runs(tables.inertia),
                   friction_runs=friction_runs(tables.friction),
                   systems={s: _system(tables, s) for s in SYSTEMS},
                   critical_series=critical_series(tables.critical_runs),
                   runs=run_statistics(tables),
                   snapshot=snapshot(tables.snapshot, tables.snapshot_meta))
