"""The values stage: every number of the figures and the write-up.

    python3 -m pipeline values --profile P [--results R]

reads ``R/P/tables/`` (the CSV tables, critical.json, provenance.json),
runs the cos/cosh fits of the two-material profiles, the derived findings,
the nonlocal model, the fluidity model (with the measured μ(I)), the two
models side by side and the comparison with the paper's numbers, and writes
``R/P/values.json``, validated against ``pipeline/values/values.schema.json``
(every field documented there: meaning, unit, origin).  Any failing step
raises: nothing becomes a silent null.  A value that cannot be computed is
named where it is made (``measured.absent(reason)``, ``cell.mc_stat(..., why)``);
a measured number with a NaN mean or error raises (``measured.AbsentError``),
and one that arrives as null breaks the schema (no measured mean or error
is nullable).
"""
from __future__ import annotations

import json
from pathlib import Path

from ..analysis import steadiness
from ..analysis.measured import jsonable
from ..analysis.profile_fits import fit_system
from ..analysis.records import RUN_TABLES, Records, read_records  # noqa: F401  (RUN_TABLES: the tests)
from ..analysis.tables import load_tables
from ..models import fluidity_model, nonlocal_model
from ..run.profile import load_profile
from . import findings, model_comparison, paper_comparison, profile_checks
from . import schema as values_schema
from .figure_numbers import figure_numbers

SCHEMA_FILE = values_schema.SCHEMA_FILE
DEFAULT_SKIP_LAYERS = 1


def paper_inertia() -> float:
    """The paper's I_glob: the rate of the paper profile's systems, where the
    run sets write it down (the fluidity model is evaluated there too)."""
    return float(load_profile("paper").data["sets"]["systems"]["inertia"])


def fit_profiles(records: Records, skip_layers: int) -> dict:
    """SystemFit of each two-material system."""
    return {s: fit_system(v.profile.y, v.profile.shear_rate_ratio, v.profile.shear_rate_ratio_err,
                          v.Ly, v.interface, skip_layers=skip_layers, y_frac=v.profile.y_frac)
            for s, v in records.systems.items()}


def measured_profiles(records: Records, layer_errors: dict) -> dict:
    """The measured layer profiles and their errors after the layer error
    model (``layer_errors``, {system: errors}), for the models' χ²."""
    return {s: {"shear_rate_ratio": v.profile.shear_rate_ratio.tolist(),
                "err": layer_errors[s].tolist()}
            for s, v in records.systems.items()}


def profile_shapes(systems: dict) -> str:
    """The shapes in words, each with its significance ("not resolved" below 2σ)."""
    return ", ".join(f"{s}: {v['shape_verdict_lo']['text']} below, "
                     f"{v['shape_verdict_up']['text']} above" for s, v in systems.items())


def build_values(records: Records, skip_layers=DEFAULT_SKIP_LAYERS,
                 paper_numbers=None) -> dict:
    """values.json from the records (``read_records``): every later step reads
    the records, the fits and the values built before it, never the tables."""
    fits = fit_profiles(records, skip_layers)
    error_models = profile_checks.layer_error_models(records.systems, fits)
    error_records = profile_checks.layer_error_records(error_models)
    # The models are calibrated on, and compared with, γ̇(y) with the errors
    # that describe its scatter (block errors widened where they are too small).
    rate_errors = {s: profile_checks.widened_errors(v, fits[s], error_models[s], "shear_rate_ratio")
                   for s, v in records.systems.items()}
    systems = {s: findings.system_entry(v, fits[s]) for s, v in records.systems.items()}
    for s, v in records.systems.items():
        systems[s]["steadiness"] = profile_checks.system_steadiness(v, fits[s])
        systems[s]["layer_errors"] = error_records[s]
    fs = findings.friction_sweep(records)
    sweep = records.inertia_sweep.values()
    values = {
        "profile": records.profile,
        "tables": str(records.directory),
        "skip_layers": int(skip_layers),
        "runs": records.runs,
        "materials": {k: m.values() for k, m in records.materials.items()},
        "inertia_sweep": sweep,
        "inertia_runs": {"n_series": records.inertia_runs.n_series,
                         "n_random": records.inertia_runs.n_random},
        "normal_stress": {"inertia_sweep": {"szz_weakening": 1.0 - sweep["szz_syy_crit"]},
                          "friction_sweep": fs["normal"]},
        "friction_sweep_excess": fs["excess"],
        "poly_vs_mono": fs["poly_vs_mono"],
        "friction_sweep_phi_span": fs["phi_span"],
        "systems": systems,
        "steadiness_criterion": steadiness.STEADY_CRITERION,
        "unsteady_systems": profile_checks.unsteady_systems(systems),
        "systems_mu_eff": findings.systems_mu_eff(systems),
        "profile_shapes": profile_shapes(systems),
        "phi_profile_A": findings.phi_profile(records.systems["A"], fits["A"], error_models["A"]),
        "naive": findings.naive_picture(records.systems["A"]),
        "figure_numbers": figure_numbers(records),
    }
    values["model"] = nonlocal_model.predict(records.systems, fits)
    values["fluidity_model"] = fluidity_model.predict(records.systems, fits, rate_errors,
                                                      records.critical_series, paper_inertia())
    values = jsonable(values)
    values["model_comparison"] = model_comparison.comparison(values, measured_profiles(records, rate_errors))
    values = jsonable(values)
    numbers = paper_numbers if paper_numbers is not None else paper_comparison.load_paper_numbers()
    values["paper_comparison"] = jsonable(paper_comparison.comparison(values, numbers))
    return values


def schema() -> dict:
    return json.loads(SCHEMA_FILE.read_text())


validate = values_schema.validate   # jsonschema.ValidationError if values breaks the schema


def values_path(results, profile) -> Path:
    return Path(results) / profile / "values.json"


def write_values(results, profile, skip_layers=DEFAULT_SKIP_LAYERS) -> Path:
    values = build_values(read_records(load_tables(results, profile)), skip_layers)
    validate(values)
    path = values_path(results, profile)
    path.write_text(json.dumps(values, indent=2, allow_nan=False) + "\n")
    return path
