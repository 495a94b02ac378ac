#!/usr/bin/env python3
"""Build the write-up: generate its inputs, run latexmk, check the log.

    /usr/bin/python3 -m paper.build_paper --values results/quick/values.json \
        --figures figures/out/quick --profiles pipeline/profiles --profile quick \
        --build paper/build

takes the arguments of make_variables.py, plus ``--tex`` (default
paper/reproduction.tex). The PDF is <build>/<tex stem>.pdf. Exit status:
0 built and clean; 1 LaTeX failed; 2 bad input (values.json unreadable or
without a key the text needs, a figure missing); 3 the log reports undefined or multiply defined references or
citations, or labels that did not settle. Only ``--check-log LOG`` runs the
last step alone.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

from . import make_variables

PAPER_DIR = make_variables.PAPER_DIR

LOG_PROBLEMS = (
    r"LaTeX Warning: Reference `[^']*' on page \S+ undefined",
    r"LaTeX Warning: Citation `[^']*' on page \S+ undefined",
    r"LaTeX Warning: There were undefined references",
    r"LaTeX Warning: There were multiply-defined labels",
    r"LaTeX Warning: Label `[^']*' multiply defined",
    r"LaTeX Warning: Label\(s\) may have changed",
    r"Package natbib Warning: Citation `[^']*' .*undefined",
    r"pdfTeX warning \(dest\): name\{[^}]*\} has been referenced but does not exist",
)


def check_log(log: Path) -> list[str]:
    """Lines of the final LaTeX log that make the build count as failed."""
    try:
        text = log.read_text(errors="replace")
    except OSError:
        return [f"no log file {log}"]
    # TeX wraps log lines at max_print_line characters (set very large by
    # run_latexmk); join anyway, so that a log made elsewhere is read right
    joined = text.replace("\n", "")
    problems = []
    for pat in LOG_PROBLEMS:
        problems += [m.group(0) for m in re.finditer(pat, joined)]
    return problems


LABELS_UNSETTLED = "LaTeX Warning: Label(s) may have changed"
EXTRA_LATEX_RUNS = 2   # when latexmk stops with labels still moving (a float flips page)


def run_latexmk(tex: Path, build: Path, force: bool = False) -> int:
    build = build.resolve()
    inputs = [str(build), str(tex.resolve().parent), str(PAPER_DIR)]
    env = dict(os.environ)
    # trailing separator: append the default search path
    env["TEXINPUTS"] = os.pathsep.join(inputs + [env.get("TEXINPUTS", "")])
    env["max_print_line"] = "100000"   # unwrapped log lines for check_log
    cmd = ["latexmk", "-pdf", "-interaction=nonstopmode", "-halt-on-error",
           "-file-line-error", f"-outdir={build}", str(tex.resolve())]
    if force:
        cmd.insert(1, "-g")
    with open(build / "latexmk.out", "w") as out:
        proc = subprocess.run(cmd, env=env, stdout=out, stderr=subprocess.STDOUT)
    if proc.returncode != 0:
        tail = (build / "latexmk.out").read_text(errors="replace").splitlines()
        errors = [ln for ln in tail if re.search(r"^!|:\d+: |Error", ln)]
        print("build_paper: latexmk failed (exit %d); first errors:" % proc.returncode,
              file=sys.stderr)
        for ln in (errors or tail[-20:])[:15]:
            print("  " + ln, file=sys.stderr)
        print(f"build_paper: full output in {build / 'latexmk.out'}", file=sys.stderr)
    return proc.returncode


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--tex", type=Path, default=PAPER_DIR / "reproduction.tex")
    pre.add_argument("--check-log", type=Path, default=None)
    own, rest = pre.parse_known_args(argv)
    if own.check_log is not None:
        problems = check_log(own.check_log)
        for p in problems:
            print("build_paper: " + p, file=sys.stderr)
        return 3 if problems else 0
    args = make_variables.parse_args(rest)
    status = make_variables.generate(args)
    if status != 0:
        return status
    if run_latexmk(own.tex, args.build) != 0:
        return 1
    log = args.build / (own.tex.stem + ".log")
    problems = check_log(log)
    # latexmk can stop while labels still move (a float that changes page
    # between two runs changes the page numbers); a few more forced runs let
    # them settle. Any other problem is reported at once.
    for _ in range(EXTRA_LATEX_RUNS):
        if not problems or any(p != LABELS_UNSETTLED for p in problems):
            break
        if run_latexmk(own.tex, args.build, force=True) != 0:
            return 1
        problems = check_log(log)
    if problems:
        print("build_paper: the LaTeX log reports problems:", file=sys.stderr)
        for p in sorted(set(problems)):
            print("  " + p, file=sys.stderr)
        return 3
    print(f"build_paper: wrote {args.build / (own.tex.stem + '.pdf')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
