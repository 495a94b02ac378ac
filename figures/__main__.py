"""Regenerate every figure and values.json from the analysis tables.

    /usr/bin/python3 -m figures --results results --profile quick --out figures/out

Exit status 2 with a one-line message if a table is missing or malformed.
"""
from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path

from . import FIGURES
from .common import SYSTEMS, Context, TableError, load_tables
from .fits import fit_tables
from .values import build_values, jsonable, write_values

ROOT = Path(__file__).resolve().parents[1]


def model_systems(ctx: Context) -> dict:
    """Input of pipeline.nonlocal_model.predict: geometry, μ_eff, the
    measured profile and the fit of each two-material system."""
    out = {}
    for s in SYSTEMS:
        v = ctx.values["systems"][s]
        prof = ctx.tables.profiles[s]
        out[s] = {
            "friction_lower": v["friction_lower"],
            "friction_upper": v["friction_upper"],
            "interface": v["interface"],
            "Ly": v["Ly"],
            "inertia": v["inertia"],
            "mu_eff": dict(v["mu_eff"]),
            "profile": {"y": prof.get("y").tolist(),
                        "shear_rate_ratio": prof.get("shear_rate_ratio").tolist()},
            "fit": {k: dict(v[k]) for k in ("k_lo", "k_up", "A_lo", "A_up",
                                            "A_lo_over_A_up")},
        }
    return out


def run_model(ctx: Context):
    """Call the nonlocal model if it exists; None (with a note) otherwise."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    try:
        mod = importlib.import_module("pipeline.nonlocal_model")
        result = mod.predict(ctx.tables.critical, model_systems(ctx))
    except (ImportError, AttributeError) as exc:
        print(f"figures: note: model prediction skipped ({type(exc).__name__}: {exc})")
        ctx.values["model"] = {"status": "unavailable",
                               "reason": f"{type(exc).__name__}: {exc}"}
        return None
    if not isinstance(result, dict):
        ctx.values["model"] = {"status": "invalid", "reason": "predict() did not return a dict"}
        return None
    ctx.values["model"] = jsonable(result)
    return result


def run_fig12(ctx: Context, out_dir: Path):
    try:
        mod = importlib.import_module("figures.fig12_model_vs_simulation")
        main = mod.main
    except (ImportError, AttributeError) as exc:
        print(f"figures: note: fig12 skipped ({type(exc).__name__}: {exc})")
        return None
    return main(jsonable(ctx.values), out_dir)


def parse_args(argv):
    p = argparse.ArgumentParser(prog="python3 -m figures", description=__doc__.split("\n\n")[0])
    p.add_argument("--results", default="results", help="results root (default: results)")
    p.add_argument("--profile", default="quick", help="run profile (default: quick)")
    p.add_argument("--out", default="figures/out", help="output folder (default: figures/out)")
    p.add_argument("--skip-layers", type=int, default=1,
                   help="layers left out of the fits on each side of each interface (default 1)")
    p.add_argument("--only", action="append", default=None, metavar="figNN",
                   help="draw only the figures whose name starts with this (repeatable)")
    p.add_argument("--no-model", action="store_true", help="do not call the nonlocal model")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.skip_layers < 0:
        print("figures: error: --skip-layers must be >= 0", file=sys.stderr)
        return 2
    out_dir = Path(args.out)
    try:
        tables = load_tables(args.results, args.profile)
        fits = fit_tables(tables, skip_layers=args.skip_layers)
        values = build_values(tables, fits, args.results, args.profile, args.skip_layers)
    except TableError as exc:
        print(f"figures: error: {exc}", file=sys.stderr)
        return 2
    ctx = Context(tables=tables, fits=fits, values=values)
    if args.no_model:
        values["model"] = {"status": "disabled"}
    else:
        ctx.model = run_model(ctx)
    written = []
    for name in FIGURES:
        if args.only and not any(name.startswith(o) for o in args.only):
            continue
        mod = importlib.import_module(f"figures.{name}")
        written += mod.plot(ctx, out_dir)
    values["notes"] = list(ctx.notes)
    written.append(write_values(values, out_dir / "values.json"))
    if not args.no_model:
        extra = run_fig12(ctx, out_dir)
        if extra:
            written += [Path(p) for p in extra] if isinstance(extra, (list, tuple)) else []
    print(f"figures: wrote {len(written)} files to {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
