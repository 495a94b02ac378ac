"""Turn finished runs into tidy tables and the I -> 0 critical values.

Writes into ``<results>/<profile>/tables/``:
  inertia.csv, friction.csv, critical_runs.csv, systems.csv   one row per run
  profile_<system>.csv      each two-material system's layer profile
  layer_history_<system>.csv  its Φ and γ̇/γ̇_glob per layer in every frame of
                            the averaging window (layer_history.py), when the
                            run wrote frames there (output.snapshot_strain)
  snapshot.csv, snapshot.json   one inertia-series configuration (figure 1)
  contacts.csv              its force-carrying contacts (the same, final frame)
  critical.json             Φ_crit, μ_crit, ... per material, from linear fits
                            (runs whose Q6 history over the averaging window
                            is ordered or near the cut, ordering.py, are left
                            out of the fits; slopes of the wrong sign flagged)
  provenance.json           profile, simulator version and the runs used
Only the runs the profile asks for (same config, same simulator version) are
read, so stale folders lying around can never leak into a table.
"""
import csv
import json
import math
import pathlib
import shutil
import tomllib

from ..run import cache, runsets
from . import layer_history, ordering, verdicts
from .frames import FrameError
from .extrapolate import FitError, fit_line, select_small_x

MEASURED_WITH_ERRORS = ("phi", "mu_eff", "sxx_syy", "szz_syy", "syy")
MEASURED_SCALARS = ("inertia", "shear_rate", "dt", "diameter", "max_overlap",
                    "mean_sweeps", "n_samples", "wall_seconds", "transient")
BOX_COLUMNS = ("Lx", "Ly", "Lz")

INPUT_COLUMNS = {
    "inertia": ("kind", "dispersity", "friction", "density", "pressure", "dt_scale",
                "n_grains", "strain", "inertia_target", "seed"),
    "friction": ("dispersity", "friction", "dt_scale", "n_grains", "strain",
                 "inertia_target", "seed"),
    "critical": ("dispersity", "friction", "dt_scale", "n_grains", "strain",
                 "inertia_target", "seed"),
    "systems": ("system", "dispersity", "friction", "friction_upper", "interface", "aspect",
                "dt_scale", "n_grains", "strain", "inertia_target", "seed"),
}
TABLE_NAMES = {"inertia": "inertia.csv", "friction": "friction.csv",
               "critical": "critical_runs.csv", "systems": "systems.csv"}
ROW_ORDER = {
    "inertia": lambda row: (row["kind"] != "series", row["inertia_target"]),
    "friction": lambda row: (row["dispersity"], row["friction"]),
    "critical": lambda row: (row["friction"], row["inertia_target"]),
    "systems": lambda row: row["system"],
}
# critical.json: output name -> summary observable
CRITICAL_VALUES = {"phi_crit": "phi", "mu_crit": "mu_eff",
                   "sxx_syy_crit": "sxx_syy", "szz_syy_crit": "szz_syy"}
# resolved-config sections whose values provenance.json lists
CONFIG_SECTIONS = ("numerics", "output", "drive")
SLOPE_NAMES = {"phi": "slope_phi", "mu_eff": "slope_mu",
               "sxx_syy": "slope_sxx_syy", "szz_syy": "slope_szz_syy"}
# The sign each slope of a disordered critical series must have: the packing
# dilates (Φ falls) and μ_eff rises with I (the paper's Φ − Φ_crit ∝ −I and
# μ_eff − μ_crit ∝ I).  A series with the other sign is flagged (issue 30).
EXPECTED_SLOPE_SIGN = {"slope_phi": -1.0, "slope_mu": +1.0}
# the Q6 columns of every run table (ordering.py)
ORDER_COLUMNS = ("q6", "q6_max", "q6_frames", "order_state")


class AnalysisError(RuntimeError):
    pass


def summary_columns():
    columns = []
    for name in MEASURED_WITH_ERRORS:
        columns += [name, f"{name}_err"]
    return columns + list(MEASURED_SCALARS) + list(BOX_COLUMNS)


def summary_values(summary):
    """Flatten summary.json into table columns (missing values become blank)."""
    values = {}
    for name in MEASURED_WITH_ERRORS:
        entry = summary.get(name, {})
        values[name] = entry.get("mean") if isinstance(entry, dict) else entry
        values[f"{name}_err"] = entry.get("err") if isinstance(entry, dict) else None
    for name in MEASURED_SCALARS:
        entry = summary.get(name)
        values[name] = entry.get("mean") if isinstance(entry, dict) else entry
    box = summary.get("box") or [None, None, None]
    values.update(zip(BOX_COLUMNS, box))
    return values


def _format_cell(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    return str(value)


def write_csv(path, columns, rows):
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(columns)
        for row in rows:
            writer.writerow([_format_cell(row.get(column)) for column in columns])


def collect(profile, version, results_root, allow_missing=False):
    """[(run, paths, summary)] of the profile's finished runs."""
    finished, missing = [], []
    for run in runsets.expand(profile):
        paths = cache.run_paths(results_root, profile.name, run, version)
        if cache.state_of(paths) != cache.DONE:
            missing.append(f"{run.set_name}/{run.label}")
            continue
        summary = json.loads((paths.final / "summary.json").read_text())
        finished.append((run, paths, summary))
    if missing and not allow_missing:
        shown = ", ".join(missing[:5]) + (", ..." if len(missing) > 5 else "")
        raise AnalysisError(f"{len(missing)} run(s) of profile {profile.name} not done "
                            f"({shown}); run `pipeline run --profile {profile.name}` first")
    return finished, missing


def run_rows(finished, set_name, profile_root):
    rows = []
    for run, paths, summary in finished:
        if run.set_name != set_name:
            continue
        row = {column: run.inputs.get(column) for column in INPUT_COLUMNS[set_name]}
        row["run_dir"] = str(paths.final.relative_to(profile_root))
        row.update(summary_values(summary))
        row.update(order_columns(paths.final))
        rows.append(row)
    rows.sort(key=ROW_ORDER[set_name])
    return rows


def order_columns(run_dir):
    """q6 (final frame), q6_max and q6_frames (over every frame of
    trajectory.xyz: the averaging window's and the final one) and the
    order_state of that history; blank without trajectory.xyz."""
    path = pathlib.Path(run_dir) / "trajectory.xyz"
    if not path.is_file():
        return {name: None for name in ORDER_COLUMNS}
    try:
        history = [value for _, value in ordering.q6_history(path)]
    except FrameError as error:
        raise AnalysisError(f"{path}: {error}") from None
    return {"q6": history[-1], "q6_max": max(history), "q6_frames": len(history),
            "order_state": ordering.state_of_history(history)}


def slope_signs(entry):
    """{slope: {expected, z, wrong_sign, verdict}} for the slopes whose sign
    is known (EXPECTED_SLOPE_SIGN); z = slope/err in the expected direction."""
    out = {}
    for name, sign in EXPECTED_SLOPE_SIGN.items():
        z = verdicts.significance(sign * entry[name]["mean"], entry[name]["err"])
        out[name] = {"expected": "negative" if sign < 0 else "positive", "z": z,
                     "wrong_sign": bool(z is not None and z < 0),
                     "verdict": verdicts.verdict(z, "expected sign", "wrong sign")["text"]}
    return out


def _state(row):
    """order_state of a row, from its q6 alone for a row without a history."""
    return row.get("order_state") or ordering.state_of_history([row.get("q6")])


def critical_entry(rows, fit_settings):
    """Intercepts and slopes of the small-I fits for one material's rows.

    Points are chosen by their *target* I (what the profile and fit_I_max
    name) but fitted at the *measured* I. Runs whose Q6 history is ordered
    (crystallised monodisperse cells, ordering.py) describe another state,
    and runs near the cut are not trusted as disordered: both are left out,
    listed in ``excluded_ordered`` and ``excluded_near_cut``.  Slopes of the
    wrong sign are flagged in ``slope_signs`` and ``wrong_sign_slopes``.
    """
    states = [_state(row) for row in rows]
    excluded = sorted(row["run_dir"] for row, s in zip(rows, states) if s == ordering.ORDERED)
    near = sorted(row["run_dir"] for row, s in zip(rows, states) if s == ordering.NEAR_CUT)
    rows = [row for row, s in zip(rows, states) if ordering.is_trusted_disordered(s)]
    if len(rows) < 2:
        raise FitError(f"fewer than 2 disordered runs ({len(excluded)} ordered: "
                       f"{', '.join(excluded)}; {len(near)} near the cut: {', '.join(near)})")
    targets = [row["inertia_target"] for row in rows]
    measured = [row["inertia"] if row["inertia"] is not None else row["inertia_target"]
                for row in rows]
    chosen = select_small_x(targets, fit_settings.get("fit_I_max"),
                            fit_settings.get("fit_points"))
    entry = {"reduced_chi2": {}}
    for output, observable in CRITICAL_VALUES.items():
        x = [measured[i] for i in chosen]
        y = [rows[i][observable] for i in chosen]
        err = [rows[i][f"{observable}_err"] for i in chosen]
        if any(v is None for v in y):
            raise FitError(f"{observable} missing in a summary")
        fit = fit_line(x, y, err)
        entry[output] = fit.intercept_dict()
        entry[SLOPE_NAMES[observable]] = fit.slope_dict()
        entry["reduced_chi2"][output] = (fit.reduced_chi2 if math.isfinite(fit.reduced_chi2)
                                         else None)
    entry["n_fit_points"] = len(chosen)
    entry["fit_I_max"] = max(targets[i] for i in chosen)
    entry["fit_inertia"] = sorted(measured[i] for i in chosen)
    entry["fit_runs"] = sorted(rows[i]["run_dir"] for i in chosen)
    entry["excluded_ordered"] = excluded
    entry["excluded_near_cut"] = near
    entry["slope_signs"] = slope_signs(entry)
    entry["wrong_sign_slopes"] = sorted(k for k, v in entry["slope_signs"].items()
                                        if v["wrong_sign"])
    return entry


def critical_values(rows_by_set, analysis_settings):
    """critical.json; a fit that cannot be made (FitError) stops the analysis."""
    result = {"materials": {}, "inertia_sweep": None}
    by_material = {}
    for row in rows_by_set["critical"]:
        by_material.setdefault(row["friction"], []).append(row)
    for friction in sorted(by_material):
        rows = by_material[friction]
        try:
            entry = critical_entry(rows, analysis_settings["critical"])
        except FitError as error:
            raise AnalysisError(f"critical fit for friction {friction:g}: {error}") from None
        result["materials"][f"{friction:g}"] = {
            "friction": friction, "dispersity": rows[0]["dispersity"], **entry}
    series = [row for row in rows_by_set["inertia"] if row["kind"] == "series"]
    if series:
        try:
            entry = critical_entry(series, analysis_settings["inertia_sweep"])
        except FitError as error:
            raise AnalysisError(f"critical fit for the inertia sweep: {error}") from None
        result["inertia_sweep"] = {"friction": series[0]["friction"],
                                   "dispersity": series[0]["dispersity"], **entry}
    return result


def config_values(finished):
    """Every distinct value of each numerics/output/drive key over the
    resolved configs (config.toml) of the runs used, as sorted lists."""
    seen = {}
    for _, paths, _ in finished:
        with open(paths.final / "config.toml", "rb") as stream:
            config = tomllib.load(stream)
        for section in CONFIG_SECTIONS:
            for key, value in config.get(section, {}).items():
                seen.setdefault(f"{section}.{key}", set()).add(json.dumps(value))
    return {key: sorted((json.loads(v) for v in values), key=json.dumps)
            for key, values in sorted(seen.items())}


def choose_snapshot_run(finished):
    """The inertia-series run that runsets marked for figure 1 (it writes its
    contacts), or None if it has not finished."""
    chosen = [item for item in finished if item[0].inputs.get("snapshot")]
    return chosen[0] if chosen else None


def final_frame_contacts(run_dir, tables):
    """Copy the final frame's rows of the run's contacts.csv (the frame of
    snapshot.csv) to tables/contacts.csv; returns that frame's index."""
    with open(run_dir / "contacts.csv", newline="") as source:
        reader = csv.reader(source)
        header = next(reader)
        column = header.index("frame")
        last, rows = None, []
        for row in reader:  # streamed: a long trajectory is never held whole
            if row[column] != last:
                last, rows = row[column], []
            rows.append(row)
    with open(tables / "contacts.csv", "w", newline="") as target:
        writer = csv.writer(target, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)
    return int(last) if last is not None else None


def write_snapshot(tables, chosen, profile_root):
    run, paths, summary = chosen
    shutil.copyfile(paths.final / "snapshot.csv", tables / "snapshot.csv")
    frame = final_frame_contacts(paths.final, tables)
    grains = run.config["grains"]
    final_box = summary.get("final_box")
    shear_rate = summary.get("shear_rate")
    # README: v_shear = 2 γ̇ Ly, the velocity of the Lees-Edwards image above.
    v_shear = 2.0 * shear_rate * final_box[1] if final_box and shear_rate else None
    info = {"final_box": final_box, "shear_offset": summary.get("shear_offset"),
            "v_shear": v_shear, "shear_rate": shear_rate, "box": summary.get("box"), "run_dir": str(paths.final.relative_to(profile_root)),
            "label": run.label, "inertia_target": run.inputs["inertia_target"],
            "friction": run.inputs["friction"], "n_grains": grains["count"],
            "radius_min": grains["radius_min"], "radius_max": grains["radius_max"],
            "contacts_frame": frame}
    (tables / "snapshot.json").write_text(json.dumps(info, indent=2) + "\n")


def write_layer_history(run, paths, summary, tables):
    """tables/layer_history_<system>.csv from the run's frames in its window;
    none (and an older one removed) when the run wrote no frame there."""
    target = tables / f"layer_history_{run.inputs['system']}.csv"
    target.unlink(missing_ok=True)
    trajectory = paths.final / "trajectory.xyz"
    if not (run.config.get("output", {}).get("snapshot_strain") and trajectory.is_file()):
        return
    try:
        rows = layer_history.history(trajectory,
                                     int(run.config["output"]["layers"]),
                                     summary["shear_rate"], summary["transient"])
    except FrameError as error:
        raise AnalysisError(f"{trajectory}: {error}") from None
    write_csv(target, layer_history.COLUMNS, rows)


def write_json(path, value):
    path.write_text(json.dumps(value, indent=2, sort_keys=True) + "\n")


def analyse(profile, version, results_root, allow_missing=False):
    """Write every table; returns (tables folder, list of warning lines)."""
    profile_root = pathlib.Path(results_root) / profile.name
    finished, missing = collect(profile, version, results_root, allow_missing)
    warnings = [f"{len(missing)} run(s) not done, left out of the tables"] if missing else []
    tables = profile_root / "tables"
    tables.mkdir(parents=True, exist_ok=True)

    rows_by_set = {}
    for set_name, file_name in TABLE_NAMES.items():
        rows = run_rows(finished, set_name, profile_root)
        rows_by_set[set_name] = rows
        columns = (list(INPUT_COLUMNS[set_name]) + ["run_dir"] + summary_columns()
                   + list(ORDER_COLUMNS))
        write_csv(tables / file_name, columns, rows)

    for run, paths, summary in finished:
        if run.set_name == "systems":
            shutil.copyfile(paths.final / "profile.csv",
                            tables / f"profile_{run.inputs['system']}.csv")
            write_layer_history(run, paths, summary, tables)

    chosen = choose_snapshot_run(finished)
    if chosen is not None:
        write_snapshot(tables, chosen, profile_root)
    else:
        warnings.append("the snapshot run (inertia series) did not finish: no snapshot for figure 1")

    write_json(tables / "critical.json", critical_values(rows_by_set, profile.analysis))
    write_json(tables / "provenance.json", {
        "profile": profile.name,
        "profile_file": profile.path.name,
        "simulator_version": version,
        "runs": sorted(str(paths.final.relative_to(profile_root))
                       for _, paths, _ in finished),
        "missing_runs": len(missing),
        "config_values": config_values(finished),
    })
    return tables, warnings
