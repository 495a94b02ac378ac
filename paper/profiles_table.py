"""Every key of every run profile (pipeline/profiles/*.toml) as one LaTeX
longtable, read generically: TOML tables become groups, keys rows, one
column per profile, the active one starred."""
from __future__ import annotations

import datetime as _dt
import sys
import tomllib
from pathlib import Path
from typing import Any, Iterator

from .texformat import NA, fmt_value, is_number, latex_escape

# --------------------------------------------------------------------------
PROFILE_ORDER = ("smoke", "quick", "paper")


def format_leaf(v: Any, max_items: int = 10) -> str:
    if isinstance(v, str):
        return r"\texttt{" + latex_escape(v) + "}"
    if isinstance(v, (_dt.date, _dt.time, _dt.datetime)):
        return latex_escape(v.isoformat())
    if isinstance(v, list):
        if v and all(isinstance(x, dict) for x in v):
            return f"{len(v)} entries: " + "; ".join(
                r"\{" + ", ".join(f"{latex_escape(k)}={format_leaf(x, 4)}" for k, x in d.items())
                + r"\}" for d in v[:3]) + ("; \\dots" if len(v) > 3 else "")
        items = [format_leaf(x, max_items) for x in v]
        if len(items) > max_items:
            items = items[:max_items - 2] + [r"\dots", items[-1]]
            return "[" + ", ".join(items) + rf"] ({len(v)} values)"
        return "[" + ", ".join(items) + "]"
    if isinstance(v, dict):
        return r"\{" + ", ".join(f"{latex_escape(k)}={format_leaf(x, 4)}" for k, x in v.items()) + r"\}"
    if is_number(v) or isinstance(v, bool):
        s = fmt_value(v, sig=6)
        return s if s == NA or isinstance(v, bool) else f"${s}$"
    return latex_escape(repr(v))


def toml_rows(tree: dict) -> Iterator[tuple[str, str, Any]]:
    """(table, key, value): tables become groups, keys rows; arrays of tables
    are indexed tables, scalar arrays stay one value."""
    def visit(table: str, node: dict) -> Iterator[tuple[str, str, Any]]:
        subtables = []
        for k, v in node.items():
            if isinstance(v, dict):
                subtables.append((k, v))
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v) and len(v) <= 20:
                subtables.extend((f"{k}[{i}]", x) for i, x in enumerate(v))
            else:
                yield table, k, v
        for k, v in subtables:
            yield from visit(f"{table}.{k}" if table else k, v)
    yield from visit("", tree)


def profile_files(profile_dir: Path) -> list[Path]:
    files = sorted(profile_dir.glob("*.toml")) if profile_dir.is_dir() else []
    rank = {n: i for i, n in enumerate(PROFILE_ORDER)}
    return sorted(files, key=lambda p: (rank.get(p.stem, len(rank)), p.stem))


def _no_profiles(text: str) -> str:
    return ("\\begin{table}[htbp]\\caption{\\ProfilesCaption}\\label{tab:profiles}\n"
            + r"\emph{" + text + "}\n\\end{table}\n")


def profiles_table(profile_dir: Path, active: str) -> str:
    files = profile_files(profile_dir)
    if not files:
        return _no_profiles(r"No profile files were found in \texttt{"
                            + latex_escape(str(profile_dir)) + "} when this document was built.")
    profiles: dict[str, dict[tuple[str, str], Any]] = {}
    order: list[tuple[str, str]] = []
    for f in files:
        try:
            with open(f, "rb") as fh:
                tree = tomllib.load(fh)
        except (OSError, tomllib.TOMLDecodeError) as exc:
            print(f"make_variables: cannot read profile {f}: {exc}", file=sys.stderr)
            continue
        rows = {}
        for table, key, value in toml_rows(tree):
            rows[(table, key)] = value
            if (table, key) not in order:
                order.append((table, key))
        profiles[f.stem] = rows
    names = list(profiles)
    if not names:
        return _no_profiles("The profile files could not be read.")
    # keep each table's keys together, tables in order of first appearance
    tables: list[str] = []
    for t, _ in order:
        if t not in tables:
            tables.append(t)
    width = 0.62 / len(names)
    head = " & ".join(
        (r"\textbf{\texttt{" + latex_escape(n) + r"}}$^\star$" if n == active
         else r"\texttt{" + latex_escape(n) + "}") for n in names)
    spec = r"@{}>{\raggedright\arraybackslash}p{0.3\linewidth}" + "".join(
        rf">{{\raggedright\arraybackslash}}p{{{width:.3f}\linewidth}}" for _ in names) + "@{}"
    ncol = len(names) + 1
    lines = [rf"\begin{{longtable}}{{{spec}}}",
             r"\caption{\ProfilesCaption}\label{tab:profiles}\\",
             r"\toprule", rf"key & {head} \\", r"\midrule", r"\endfirsthead",
             rf"\multicolumn{{{ncol}}}{{@{{}}l}}{{\emph{{(continued)}}}} \\",
             r"\toprule", rf"key & {head} \\", r"\midrule", r"\endhead",
             r"\bottomrule", r"\endfoot"]
    for t in tables:
        if t:
            lines.append(rf"\multicolumn{{{ncol}}}{{@{{}}l}}{{\textbf{{[{latex_escape(t)}]}}}} \\*")
        for (tt, key) in order:
            if tt != t:
                continue
            cells = [format_leaf(profiles[n][(t, key)]) if (t, key) in profiles[n] else "--"
                     for n in names]
            lines.append(r"\quad\texttt{" + latex_escape(key) + "} & " + " & ".join(cells) + r" \\")
    lines.append(r"\end{longtable}")
    return "\n".join(lines) + "\n"
