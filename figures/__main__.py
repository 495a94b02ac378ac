"""Draw every figure from the analysis tables and values.json.

    /usr/bin/python3 -m figures --results results --profile quick [--out figures/out/quick]

Exit status 2 with a one-line message if a table or values.json is missing
or malformed; any other failure is an error with its traceback.
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

from pipeline.analysis.tables import TableError, load_tables
from pipeline.values.stage import validate, values_path

from . import FIGURES
from .common import Context


def parse_args(argv):
    p = argparse.ArgumentParser(prog="python3 -m figures", description=__doc__.split("\n\n")[0])
    p.add_argument("--results", default="results", help="results root (default: results)")
    p.add_argument("--profile", default="quick", help="run profile (default: quick)")
    p.add_argument("--out", default=None,
                   help="output folder (default: figures/out/<profile>)")
    p.add_argument("--only", action="append", default=None, metavar="figNN",
                   help="draw only the figures whose name starts with this (repeatable)")
    return p.parse_args(argv)


def load_values(results, profile) -> dict:
    path = values_path(results, profile)
    try:
        values = json.loads(path.read_text())
    except OSError as exc:
        raise TableError(f"cannot read {path}: {exc.strerror} "
                         f"(run `python3 -m pipeline values --profile {profile}`)") from None
    validate(values)
    return values


def output_folder(out, profile) -> Path:
    """--out, or figures/out/<profile name>: one folder per profile."""
    return Path(out) if out else Path("figures/out") / Path(profile).stem


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    out_dir = output_folder(args.out, args.profile)
    try:
        ctx = Context(tables=load_tables(args.results, args.profile),
                      values=load_values(args.results, args.profile))
    except TableError as exc:
        print(f"figures: error: {exc}", file=sys.stderr)
        return 2
    written = []
    for name in FIGURES:
        if args.only and not any(name.startswith(o) for o in args.only):
            continue
        written += importlib.import_module(f"figures.{name}").plot(ctx, out_dir)
    for note in ctx.notes:
        print(f"figures: note: {note}")
    print(f"figures: wrote {len(written)} files to {out_dir}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
