#!/usr/bin/env python3
"""Generate every input of the write-up that depends on results.

    /usr/bin/python3 paper/make_variables.py --values figures/out/values.json \
        --figures figures/out --profiles pipeline/profiles --profile quick \
        --results results --build paper/build

writes into the build folder

    variables.tex         one \\newcommand per number of values.json (generic
                          flattening: path -> \\Val<CamelCase>), followed by
                          the named macros the text uses (\\MuEffA, ...), each
                          defined even when the value is missing ("n/a")
    profiles_table.tex    every parameter of every run profile (TOML, read
                          generically: tables -> groups, keys -> rows)
    comparison_table.tex  the paper's numbers (paper/paper_numbers.toml)
                          beside ours, with the difference in error bars
    fits_table.tex        cos/cosh fit parameters and fit quality, A/B/C
    model_table.tex       nonlocal-model predictions beside the simulations
    provenance.tex        profile, git describe, date, run statistics
    figures_list.tex      \\FigureEntry{NN}{file}{display name} per figure
    figures/              copies of figures/out/figNN_*.pdf
    missing_values.txt    the named values that were not found

Nothing here reads outside the paths given on the command line and the
project's own paper/ folder. Missing numbers never crash the generator: they
print as "n/a" and are listed on stderr (``--strict`` makes them fatal).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tomllib
import unicodedata
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

PAPER_DIR = Path(__file__).resolve().parent
REPO_ROOT = PAPER_DIR.parent
NA = r"\textit{n/a}"

# --------------------------------------------------------------------------
# Macro names
# --------------------------------------------------------------------------
DIGIT_WORDS = ("Zero", "One", "Two", "Three", "Four", "Five", "Six", "Seven",
               "Eight", "Nine")


def key_words(key: str) -> list[str]:
    """Split one JSON key into CamelCase words made of letters only.

    Letter runs are capitalised on their first letter (the rest is kept, so
    "kLo" stays "KLo"); every digit becomes its English word; a decimal point
    becomes "Point" and a minus sign before a digit "Minus"; any other
    character separates words.
    """
    words: list[str] = []
    for run in re.findall(r"[A-Za-z]+|\d|\.(?=\d)|-(?=[\d.])", str(key)):
        if run == ".":
            words.append("Point")
        elif run == "-":
            words.append("Minus")
        elif run.isdigit():
            words.append(DIGIT_WORDS[int(run)])
        else:
            words.append(run[0].upper() + run[1:])
    return words


def macro_name(path: Iterable[Any], prefix: str = "Val") -> str:
    name = prefix + "".join(
        "Item" + "".join(DIGIT_WORDS[int(c)] for c in str(p))
        if isinstance(p, int) else "".join(key_words(p))
        for p in path)
    assert re.fullmatch(r"[A-Za-z]+", name), name
    return name


# --------------------------------------------------------------------------
# Number formatting (LaTeX math-mode content, wrapped by \ensuremath later)
# --------------------------------------------------------------------------
def is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _finite(x: Any) -> bool:
    return is_number(x) and math.isfinite(x)


def _clean_zero(s: str) -> str:
    return s[1:] if re.fullmatch(r"-0(\.0*)?", s) else s


def _strip(s: str) -> str:
    return s.rstrip("0").rstrip(".") if "." in s else s


def fmt_value(x: Any, sig: int = 4, strip: bool = True) -> str:
    """A number alone: `sig` significant digits (trailing zeros dropped unless
    strip is False), scientific notation outside [1e-3, 1e5)."""
    keep = (lambda t: t) if not strip else _strip
    if x is None:
        return NA
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if not is_number(x):
        return latex_escape(str(x))
    if math.isnan(x):
        return NA
    if math.isinf(x):
        return r"\infty" if x > 0 else r"-\infty"
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)))
    if -3 <= e < 5:
        return _clean_zero(keep(f"{x:.{max(sig - 1 - e, 0)}f}"))
    m = round(x / 10.0 ** e, sig - 1)
    if abs(m) >= 10.0:                 # 9.999 rounds up to 10: next decade
        e += 1
        m = round(x / 10.0 ** e, sig - 1)
    m_s = keep(f"{m:.{sig - 1}f}")
    if m_s in ("1", "-1"):
        return f"{m_s[:-1]}10^{{{e}}}"
    return rf"{m_s}\times 10^{{{e}}}"


def fmt_pm(mean: Any, err: Any) -> tuple[str, str | None, str]:
    """(mean, err, "mean \\pm err") with the error rounded to one significant
    digit (two when it starts with 1 or 2) and the mean to the same decimal."""
    if not _finite(mean):
        return fmt_value(mean), None, fmt_value(mean)
    if not _finite(err) or err <= 0:
        s = fmt_value(mean)
        return s, None, s
    e_err = math.floor(math.log10(err))
    sig = 2 if err / 10.0 ** e_err < 2.95 else 1
    last = e_err - (sig - 1)                 # power of ten of the last digit
    err_r = round(err, -last)
    if err_r >= 10.0 ** (e_err + 1) and sig == 2:   # 2.96 -> 3.0: keep 1 digit
        last += 1
    big = max(abs(mean), err)
    e = math.floor(math.log10(big))
    if -4 <= e < 5:
        dec = max(-last, 0)
        m_s = _clean_zero(f"{round(mean, -last):.{dec}f}")
        e_s = f"{round(err, -last):.{dec}f}"
        return m_s, e_s, rf"{m_s} \pm {e_s}"
    dec = max(e - last, 0)
    m_s = _clean_zero(f"{mean / 10.0 ** e:.{dec}f}")
    e_s = f"{err / 10.0 ** e:.{dec}f}"
    tail = rf"\times 10^{{{e}}}"
    return m_s + tail, e_s + tail, rf"({m_s} \pm {e_s}){tail}"


_UNICODE_TEX = {
    "\u03bc": r"\ensuremath{\mu}", "\u03b3": r"\ensuremath{\gamma}",
    "\u03c4": r"\ensuremath{\tau}", "\u03a6": r"\ensuremath{\Phi}",
    "\u03c6": r"\ensuremath{\phi}", "\u03c3": r"\ensuremath{\sigma}",
    "\u03c1": r"\ensuremath{\rho}", "\u03b4": r"\ensuremath{\delta}",
    "\u0394": r"\ensuremath{\Delta}", "\u03c7": r"\ensuremath{\chi}",
    "\u2113": r"\ensuremath{\ell}", "\u2264": r"\ensuremath{\le}",
    "\u2265": r"\ensuremath{\ge}", "\u00b1": r"\ensuremath{\pm}",
    "\u00d7": r"\ensuremath{\times}", "\u2192": r"\ensuremath{\to}",
    "\u2212": "-", "\u2013": "--", "\u2014": "---", "\u2018": "`", "\u2019": "'",
    "\u201c": "``", "\u201d": "''", "\u2026": r"\dots{}", "\u00b7": r"\ensuremath{\cdot}",
    "\u221a": r"\ensuremath{\surd}", "\u00b2": r"\ensuremath{^2}",
    "\u00b3": r"\ensuremath{^3}", "\u207b": r"\ensuremath{^-}",
    "\u2248": r"\ensuremath{\approx}", "\u221e": r"\ensuremath{\infty}",
    "\u00e9": r"\'e", "\u00e1": r"\'a", "\u00f6": r'\"o', "\u00fc": r'\"u',
}


def latex_escape(s: str) -> str:
    """Plain text for LaTeX: special characters escaped, line breaks made
    spaces (a blank line would end a macro argument), common non-ASCII
    symbols translated and any other one shown as [U+XXXX] (pdflatex stops
    on characters it does not know)."""
    repl = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$",
            "#": r"\#", "_": r"\_", "{": r"\{", "}": r"\}",
            "~": r"\textasciitilde{}", "^": r"\textasciicircum{}",
            "<": r"\textless{}", ">": r"\textgreater{}",
            "\n": " ", "\r": " ", "\t": " "}
    out = []
    for c in str(s):
        if c in repl:
            out.append(repl[c])
        elif ord(c) < 128:
            out.append(c)
        elif c in _UNICODE_TEX:
            out.append(_UNICODE_TEX[c])
        elif unicodedata.combining(c):
            continue                      # e.g. the dot of a gamma-dot
        else:
            out.append(f"[U+{ord(c):04X}]")
    return "".join(out)


def math_or_text(s: str) -> str:
    """Body of a macro: numbers go through \\ensuremath, n/a stays text."""
    return s if s == NA else rf"\ensuremath{{{s}}}"


# --------------------------------------------------------------------------
# Quantities and lookups in values.json
# --------------------------------------------------------------------------
class Q:
    """A measured number with an optional error."""

    def __init__(self, mean: float | None, err: float | None = None):
        self.mean = mean if _finite(mean) else None
        self.err = err if _finite(err) and err > 0 else None

    def ok(self) -> bool:
        return self.mean is not None

    def tex(self) -> str:
        if not self.ok():
            return NA
        if self.err is None:          # a bare number: three digits are plenty
            return math_or_text(fmt_value(self.mean, 3, strip=False))
        return math_or_text(fmt_pm(self.mean, self.err)[2])

    def __repr__(self) -> str:
        return f"Q({self.mean!r}, {self.err!r})"


def as_q(node: Any) -> Q | None:
    if is_number(node):
        return Q(float(node))
    if isinstance(node, dict):
        for k in ("mean", "value", "val"):
            if k in node and is_number(node[k]):
                err = next((node[e] for e in ("err", "error", "stderr", "sigma")
                            if e in node and is_number(node[e])), None)
                return Q(float(node[k]), err)
    return None


def num_key(x: float) -> Callable[[str], bool]:
    """Matches keys that are the number x, maybe with a prefix: "0.1",
    "0.10", "mu0.1", "mu=0.1", "mu_0.1"."""
    def match(key: str) -> bool:
        m = re.fullmatch(r"(?:[A-Za-z_]*[=_]?)?(-?\d+(?:\.\d*)?(?:[eE]-?\d+)?)", str(key))
        return bool(m) and math.isclose(float(m.group(1)), x, rel_tol=1e-9)
    return match


def _match_one(m: Any, key: Any) -> bool:
    if callable(m):
        return m(str(key))
    return re.fullmatch(m, str(key), flags=re.IGNORECASE) is not None


def _match_path(pattern: tuple, path: tuple) -> bool:
    """Pattern anchored at the end of path; '**' matches any run of keys."""
    if not pattern:
        return not path
    head = pattern[-1]
    if head == "**":
        return any(_match_path(pattern[:-1], path[:i]) for i in range(len(path) + 1))
    return bool(path) and _match_one(head, path[-1]) and _match_path(pattern[:-1], path[:-1])


def walk(tree: Any, path: tuple = ()) -> Iterator[tuple[tuple, Any]]:
    """Every node (not only leaves), breadth-first so shorter paths win."""
    queue = [(path, tree)]
    while queue:
        nxt = []
        for p, node in queue:
            yield p, node
            if isinstance(node, dict):
                nxt.extend((p + (k,), v) for k, v in node.items())
        queue = nxt


def find(tree: Any, *patterns: tuple, exclude: tuple = ("model", "generated_from")) -> Any:
    """The node of the first pattern (in order) that matches any path."""
    for pattern in patterns:
        full = ("**",) + tuple(pattern)
        for path, node in walk(tree):
            if path and path[0] in exclude:
                continue
            if _match_path(full, path) and (as_q(node) is not None or not isinstance(node, dict)):
                return node
    return None


def find_q(tree: Any, *patterns: tuple, **kw: Any) -> Q:
    q = as_q(find(tree, *patterns, **kw))
    return q if q is not None else Q(None)


MATERIALS = (0.1, 0.2, 0.5)
SYSTEMS = ("A", "B", "C")


def material_word(m: float) -> str:
    return "".join(key_words(str(m)))


def model_tree(values: dict) -> dict:
    m = values.get("model")
    return m if isinstance(m, dict) else {}


def model_q(values: dict, system: str, quantity: str) -> Q:
    tree = model_tree(values)
    return find_q(tree, ("systems", system, "prediction", quantity),
                  (system, "prediction", quantity), (system, quantity), exclude=())


def lever_q(values: dict, system: str) -> Q:
    tree = model_tree(values)
    return find_q(tree, ("systems", system, "lever_rule_mu_eff"),
                  (system, "**", "lever_rule_mu_eff"), (system, "**", "lever.*"),
                  exclude=())


def percent_q(q: Q, key_hint: str = "") -> Q:
    """Weakening values may be stored as fractions or percentages."""
    if not q.ok() or "percent" in key_hint or "pct" in key_hint:
        return q
    if abs(q.mean) <= 1.0:
        return Q(100 * q.mean, None if q.err is None else 100 * q.err)
    return q


def weakening_q(values: dict, which: str) -> Q:
    """1 - sigma_zz/sigma_yy of the friction sweep in percent; which is
    "large" (largest friction) or "small" (smallest friction)."""
    end = "largest_friction" if which == "large" else "smallest_friction"
    q = find_q(values, ("friction_sweep", "poly", end, "szz_weakening"),
               ("friction_sweep", "**", end, "szz_weakening"),
               (r".*friction.*", "**", rf"(szz_)?weakening_{which}.*"),
               (rf"(szz_)?weakening_{which}.*",))
    if q.ok():
        return percent_q(q)
    ratio = find_q(values, ("friction_sweep", "poly", end, "szz_syy"),
                   (r".*friction.*", "**", rf"szz_syy_{which}.*"))
    if ratio.ok():
        return Q(100 * (1 - ratio.mean), None if ratio.err is None else 100 * ratio.err)
    return Q(None)


def difference_q(a: Q, b: Q) -> Q:
    if not (a.ok() and b.ok()):
        return Q(None)
    err = math.hypot(a.err or 0.0, b.err or 0.0)
    return Q(a.mean - b.mean, err if err > 0 else None)


def phi_order_q(values: dict) -> Q:
    """Phi of the lower minus the upper material in system A."""
    q = find_q(values, ("A", r"phi_lo_minus_(phi_)?up|delta_phi|phi_order"))
    if q.ok():
        return q
    return difference_q(find_q(values, ("phi_profile_A", "lower", "phi")),
                        find_q(values, ("phi_profile_A", "upper", "phi")))


# Our value for each entry of paper_numbers.toml (same keys). Each lookup
# tries a few layouts of values.json; the first that exists wins. Returns a
# Q (number) or a str (LaTeX text) or None. Edit here when values.json moves.
QUANTITY_LOOKUPS: dict[str, Callable[[dict], Any]] = {
    **{f"mu_crit_{m}": (lambda v, m=m: find_q(v, ("materials", num_key(m), "mu_crit"),
                                              (num_key(m), "mu_crit")))
       for m in MATERIALS},
    "friction_sweep_offset": lambda v: find_q(
        v, ("friction_sweep_excess", "poly", "mean"),
        (r".*friction.*", "**", r"mu_eff_minus_mu_crit|offset|excess"),
        (r"mu_eff_minus_mu_crit",)),
    "friction_sweep_offset_slope": lambda v: find_q(
        v, ("friction_sweep_excess", "poly", "slope_times_inertia"),
        ("**", "slope_times_inertia")),
    **{f"mu_eff_{s}": (lambda v, s=s: find_q(v, (s, "mu_eff"))) for s in SYSTEMS},
    "sxx_syy_qs": lambda v: find_q(
        v, ("normal_stress", "inertia_sweep", "sxx_syy_crit"),
        (r".*inertia.*", "**", r"sxx_syy(_qs|_crit)?"), (r"sxx_syy(_qs|_crit)?",)),
    "szz_syy_qs": lambda v: find_q(
        v, ("normal_stress", "inertia_sweep", "szz_syy_crit"),
        (r".*inertia.*", "**", r"szz_syy(_qs|_crit)?"), (r"szz_syy(_qs|_crit)?",)),
    "szz_weakening_large_mu": lambda v: weakening_q(v, "large"),
    "szz_weakening_small_mu": lambda v: weakening_q(v, "small"),
    "poly_vs_mono": lambda v: find_q(
        v, ("poly_vs_mono", "phi", "max_abs_difference"),
        ("**", r"(max_)?abs_?d(elta_)?phi.*|phi_poly_minus_mono.*")),
    "poly_vs_mono_mu": lambda v: find_q(
        v, ("poly_vs_mono", "mu_eff", "max_abs_difference")),
    "phi_order_A": phi_order_q,
    "phi_lo_vs_crit_A": lambda v: find_q(
        v, ("phi_profile_A", "lower", "phi_minus_phi_crit")),
    "phi_up_vs_crit_A": lambda v: find_q(
        v, ("phi_profile_A", "upper", "phi_minus_phi_crit")),
    "profiles_shape": lambda v: profiles_shape_text(v),
}


def profiles_shape_text(values: dict) -> str | None:
    """Our counterpart of the qualitative statement: the fit quality."""
    parts = []
    for s in SYSTEMS:
        lo = find_q(values, (s, "r2_lo"))
        up = find_q(values, (s, "r2_up"))
        if lo.ok() or up.ok():
            parts.append(rf"{s}: $R^2={fmt_value(lo.mean, 3)}/{fmt_value(up.mean, 3)}$")
    return ("; ".join(parts) + " (cos/cosh)") if parts else None


# --------------------------------------------------------------------------
# variables.tex
# --------------------------------------------------------------------------
class MacroFile:
    def __init__(self) -> None:
        self.lines: list[str] = []
        self.names: dict[str, str] = {}     # name -> origin
        self.missing: list[str] = []

    def comment(self, text: str) -> None:
        self.lines.append(f"% {text}")

    def add(self, name: str, body: str, origin: str = "") -> None:
        if name in self.names:
            print(f"make_variables: macro \\{name} from {origin} clashes with "
                  f"{self.names[name]}; kept the first", file=sys.stderr)
            return
        self.names[name] = origin
        self.lines.append(rf"\newcommand{{\{name}}}{{{body}}}")

    def add_q(self, name: str, q: Q, origin: str) -> None:
        if not q.ok():
            self.missing.append(f"\\{name}: {origin}")
        self.add(name, q.tex(), origin)

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


MAX_LIST = 12


def flatten_values(values: Any, out: MacroFile) -> None:
    """Generic part: one macro per number/string of the JSON tree."""
    def visit(path: tuple, node: Any) -> None:
        origin = "/".join(map(str, path))
        if isinstance(node, dict):
            q = as_q(node)
            if q is not None and "mean" in node:
                m_s, e_s, both = fmt_pm(q.mean, q.err)
                out.add(macro_name(path), math_or_text(both), origin)
                out.add(macro_name(path + ("mean",)), math_or_text(m_s), origin + "/mean")
                if "err" in node:
                    out.add(macro_name(path + ("err",)),
                            math_or_text(e_s if e_s is not None else fmt_value(node["err"])),
                            origin + "/err")
                for k, v in node.items():
                    if k not in ("mean", "err"):
                        visit(path + (k,), v)
                return
            for k, v in node.items():
                visit(path + (k,), v)
        elif isinstance(node, list):
            if len(node) > MAX_LIST:
                out.add(macro_name(path + ("count",)), str(len(node)), origin + " (length)")
                return
            for i, v in enumerate(node):
                visit(path + (i,), v)
        elif node is None:
            out.add(macro_name(path), NA, origin)
        elif isinstance(node, str):
            out.add(macro_name(path), latex_escape(node), origin)
        else:
            out.add(macro_name(path), math_or_text(fmt_value(node)), origin)

    visit((), values)


# Named scalars of the text: macro -> patterns (tried in order, see find()).
NAMED_SCALARS: tuple[tuple[str, tuple[tuple, ...]], ...] = (
    ("PhiCritSweep", (("inertia_sweep", "phi_crit"),)),
    ("MuCritSweep", (("inertia_sweep", "mu_crit"),)),
    ("SlopePhiSweep", (("inertia_sweep", "slope_phi"),)),
    ("SlopeMuSweep", (("inertia_sweep", "slope_mu"),)),
    ("SxxSyyCritSweep", (("inertia_sweep", "sxx_syy_crit"),)),
    ("SzzSyyCritSweep", (("inertia_sweep", "szz_syy_crit"),)),
    ("InertiaRunsSeries", (("inertia_runs", "n_series"),)),
    ("InertiaRunsRandom", (("inertia_runs", "n_random"),)),
    ("PhiSpanMin", (("friction_sweep_phi_span", "phi_min"),)),
    ("PhiSpanMax", (("friction_sweep_phi_span", "phi_max"),)),
    ("FrictionMin", (("friction_sweep_phi_span", "friction_min"),)),
    ("FrictionMax", (("friction_sweep_phi_span", "friction_max"),)),
    ("MuEffSystemsMean", (("systems_mu_eff", "mean"),)),
    ("MuEffSystemsSpread", (("systems_mu_eff", "spread"),)),
    ("PhiLowerA", (("phi_profile_A", "lower", "phi"),)),
    ("PhiUpperA", (("phi_profile_A", "upper", "phi"),)),
    ("PhiCritLowerA", (("phi_profile_A", "lower", "phi_crit"),)),
    ("PhiCritUpperA", (("phi_profile_A", "upper", "phi_crit"),)),
    ("NaiveTau", (("naive", "tau"),)),
    ("NaiveInertiaLower", (("naive", "inertia_lower"),)),
    ("NaiveStrainRatioLower", (("naive", "strain_ratio_lower"),)),
    ("SkipLayers", (("skip_layers",),)),
)
MODEL_SCALARS: tuple[tuple[str, tuple[tuple, ...]], ...] = (
    ("ModelEllOverD", (("calibrations", "all", "ell_over_d"),)),
    ("ModelEllOverDCalibA", (("calibrations", "A", "ell_over_d"),)),
    ("ModelChiTwo", (("calibrations", "all", "chi2"),)),
    ("ModelMonteCarloSamples", (("monte_carlo", "samples"),)),
)


def named_values(values: dict, out: MacroFile) -> None:
    """The macros the text of the write-up uses; always all defined."""
    out.comment("materials (homogeneous shear, I -> 0)")
    for m in MATERIALS:
        w = material_word(m)
        for key, macro in (("mu_crit", "MuCrit"), ("phi_crit", "PhiCrit")):
            out.add_q(macro + w, find_q(values, ("materials", num_key(m), key),
                                        (num_key(m), key)), f"{m}/{key}")
    out.comment("homogeneous runs, friction sweep, A's density profile")
    for macro, patterns in NAMED_SCALARS:
        out.add_q(macro, find_q(values, *patterns), macro)
    order = find(values, ("phi_profile_A", "order_reversed"))
    out.add("PhiOrderReversedA", NA if not isinstance(order, bool) else ("yes" if order else "no"),
            "phi_profile_A/order_reversed")
    out.comment("two-material systems: measured")
    fields = (("mu_eff", "MuEff"), ("k_lo", "KLo"), ("k_up", "KUp"), ("A_lo", "ALo"),
              ("A_up", "AUp"), ("A_lo_over_A_up", "ALoOverAUp"), ("r2_lo", "RTwoLo"),
              ("r2_up", "RTwoUp"), ("chi2red_lo", "ChiTwoRedLo"),
              ("chi2red_up", "ChiTwoRedUp"), ("skip_layers", "SkipLayers"),
              ("Ly", "Ly"), ("interface", "Interface"), ("inertia", "Inertia"),
              ("mu_eff_minus_mu_crit_lower", "MuEffMinusMuCritLower"),
              ("mu_eff_minus_mu_crit_upper", "MuEffMinusMuCritUpper"))
    for s in SYSTEMS:
        for key, macro in fields:
            out.add_q(macro + s, find_q(values, (s, key)), f"{s}/{key}")
    out.comment("two-material systems: nonlocal-model predictions")
    tree = model_tree(values)
    for macro, patterns in MODEL_SCALARS:
        out.add_q(macro, find_q(tree, *patterns, exclude=()), "model/" + macro)
    for s in SYSTEMS:
        for key, macro in (("mu_eff", "MuEff"), ("k_lo", "KLo"), ("k_up", "KUp"),
                           ("A_lo_over_A_up", "ALoOverAUp")):
            out.add_q("Model" + macro + s, model_q(values, s, key), f"model/{s}/{key}")
        out.add_q("ModelLeverMuEff" + s, lever_q(values, s), f"model/{s}/lever_rule_mu_eff")
        out.add_q("ModelWindowUpper" + s, find_q(tree, ("systems", s, "mu_eff_window", "upper"),
                                                 exclude=()), f"model/{s}/mu_eff_window")
        out.add_q("StrainFractionLower" + s, find_q(tree, ("systems", s, "strain_fraction_lower"),
                                                    exclude=()), f"model/{s}/strain_fraction_lower")
        out.add_q("ModelKRatio" + s, find_q(tree, ("parameter_free", s, "k_ratio_model"),
                                            exclude=()), f"model/parameter_free/{s}")
        out.add_q("KRatio" + s, find_q(tree, ("parameter_free", s, "k_ratio_measured"),
                                       exclude=()), f"model/parameter_free/{s}/measured")


def variables_tex(values: dict, comparison: MacroFile | None = None) -> MacroFile:
    out = MacroFile()
    out.comment("Generated by paper/make_variables.py from values.json. Do not edit.")
    out.comment("Part 1: every value of values.json, path -> \\Val<CamelCase path>.")
    flatten_values(values, out)
    out.comment("Part 2: named values used by the text (n/a when missing).")
    named_values(values, out)
    return out


# --------------------------------------------------------------------------
# Comparison with the paper
# --------------------------------------------------------------------------
def rounding_half_unit(x: float) -> float:
    """Half a unit of the last digit the paper printed (0.264 -> 5e-4)."""
    if isinstance(x, int):
        return 0.5
    s = repr(float(x))
    if "e" in s:
        mant, exp = s.split("e")
        dec = len(mant.split(".")[1]) if "." in mant else 0
        return 0.5 * 10.0 ** (int(exp) - dec)
    dec = len(s.split(".")[1].rstrip("0")) if "." in s else 0
    return 0.5 * 10.0 ** (-dec)


def compare(entry: dict, ours: Any) -> dict:
    """Numbers and words for one row of the comparison."""
    row: dict[str, Any] = {"label": entry.get("label", "?")}
    unit = r"\,\%" if entry.get("unit") == "percent" else ""
    if is_number(entry.get("value")):
        pv = entry["value"]
        perr = entry.get("err")
        body = fmt_pm(float(pv), perr)[2] if is_number(perr) else fmt_value(pv)
        row["paper"] = r"\ensuremath{" + (r"\approx " if entry.get("approx") else "") + body + unit + "}"
    else:
        row["paper"] = r"\emph{" + latex_escape(entry.get("text", "")) + "}"
    row["ours"], row["delta"], row["sigma"], row["verdict"] = NA, NA, NA, NA
    if isinstance(ours, str):
        row["ours"] = ours
        row["verdict"] = "see the table"
        return row
    if not isinstance(ours, Q) or not ours.ok():
        row["verdict"] = "not available in this build"
        return row
    body = fmt_pm(ours.mean, ours.err)[2] if ours.err else fmt_value(ours.mean, 3, strip=False)
    row["ours"] = math_or_text(body + unit)
    expect = entry.get("expect")
    if expect in ("negative", "positive"):
        want = -1 if expect == "negative" else 1
        same = ours.mean * want > 0
        z = abs(ours.mean) / ours.err if ours.err else None
        zs = rf", \ensuremath{{{z:.1f}\,\sigma}} from zero" if z is not None else ""
        row["sigma"] = "sign ok" if same else "sign differs"
        row["verdict"] = (f"same sign as in the paper{zs}" if same
                          else f"opposite sign to the paper{zs}")
        return row
    if not is_number(entry.get("value")):
        row["verdict"] = "see the table"
        return row
    pv = float(entry["value"])
    delta = ours.mean - pv
    var = (ours.err or 0.0) ** 2
    if is_number(entry.get("err")):
        var += float(entry["err"]) ** 2
    elif entry.get("approx"):
        r = entry.get("rounding")
        var += (float(r) if is_number(r) else rounding_half_unit(entry["value"])) ** 2
    sigma = math.sqrt(var)
    row["delta"] = math_or_text((fmt_pm(delta, sigma)[2] if sigma > 0 else fmt_value(delta)) + unit)
    if sigma > 0:
        z = abs(delta) / sigma
        row["z"] = z
        row["sigma"] = f"{z:.1f}"
        row["verdict"] = (rf"consistent, \ensuremath{{{z:.1f}\,\sigma}} apart" if z <= 2
                          else rf"differs by \ensuremath{{{z:.1f}\,\sigma}}")
    else:
        row["verdict"] = "difference without an error bar"
    return row


def load_paper_numbers(path: Path) -> dict[str, dict]:
    with open(path, "rb") as fh:
        return tomllib.load(fh)


def comparison(values: dict, paper_numbers: dict[str, dict],
               profile: str, macros: MacroFile) -> str:
    rows = []
    n_num = n_ok = 0
    macros.comment("comparison with the paper (\\Cmp<Id>Paper/Ours/Delta/Sigma/Verdict)")
    for key, entry in paper_numbers.items():
        lookup = QUANTITY_LOOKUPS.get(key)
        try:
            ours = lookup(values) if lookup else None
        except Exception as exc:  # a lookup must never stop the build
            print(f"make_variables: lookup {key} failed: {exc!r}", file=sys.stderr)
            ours = None
        if lookup is None:
            print(f"make_variables: no lookup for paper number {key!r}", file=sys.stderr)
        row = compare(entry, ours)
        rows.append(row)
        if "z" in row:
            n_num += 1
            n_ok += row["z"] <= 2
        base = macro_name((key,), prefix="Cmp")
        for part in ("paper", "ours", "delta", "sigma", "verdict"):
            macros.add(base + part.capitalize(), row[part], f"comparison/{key}/{part}")
        if row["ours"] == NA:
            macros.missing.append(f"comparison row {key}")
    macros.add("CmpCountTested", str(n_num), "comparison")
    macros.add("CmpCountConsistent", str(n_ok), "comparison")
    lines = [
        r"\begin{tabular}{@{}>{\raggedright\arraybackslash}p{0.27\linewidth}"
        r">{\raggedright\arraybackslash}p{0.19\linewidth}"
        r">{\raggedright\arraybackslash}p{0.2\linewidth}"
        r">{\raggedright\arraybackslash}p{0.2\linewidth}r@{}}",
        r"\toprule",
        rf"quantity & paper & ours (\texttt{{{latex_escape(profile)}}}) & ours $-$ paper"
        r" & $|\Delta|/\sigma$ \\",
        r"\midrule",
    ]
    for r in rows:
        lines.append(rf"{r['label']} & {r['paper']} & {r['ours']} & {r['delta']} & {r['sigma']} \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Fit and model tables
# --------------------------------------------------------------------------
def fits_table(values: dict) -> str:
    cols = (("k_lo", r"$k_\mathrm{lo}$"), ("k_up", r"$k_\mathrm{up}$"),
            ("A_lo_over_A_up", r"$A_\mathrm{lo}/A_\mathrm{up}$"),
            ("r2_lo", r"$R^2_\mathrm{lo}$"), ("r2_up", r"$R^2_\mathrm{up}$"),
            ("chi2red_lo", r"$\chi^2_{\nu,\mathrm{lo}}$"),
            ("chi2red_up", r"$\chi^2_{\nu,\mathrm{up}}$"), ("skip_layers", "skip"))
    lines = [r"\begin{tabular}{@{}l" + "c" * len(cols) + "@{}}", r"\toprule",
             "system & " + " & ".join(c[1] for c in cols) + r" \\", r"\midrule"]
    for s in SYSTEMS:
        cells = []
        for key, _ in cols:
            q = find_q(values, (s, key))
            if key.startswith(("r2", "chi2")) and q.ok():
                cells.append(f"${fmt_value(q.mean, 3)}$")
            else:
                cells.append(q.tex())
        lines.append(f"{s} & " + " & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def _prediction_keys(values: dict, system: str) -> list[tuple[str, str]]:
    """(key, row label) of each model prediction stored for a system."""
    entry = (model_tree(values).get("systems") or {}).get(system) or {}
    keys = [k for k in entry if k.startswith("prediction_")]
    if not keys and "prediction" in entry:
        return [("prediction", "model")]
    out = []
    for k in keys:
        tag = k[len("prediction_"):]
        tag = tag[len("calib_"):] if tag.startswith("calib_") else tag
        out.append((k, r"model, $\ell$ from " + ("all" if tag == "all" else latex_escape(tag))))
    return out


def model_table(values: dict) -> str:
    cols = (("mu_eff", r"$\mu_\mathrm{eff}$"), ("k_lo", r"$k_\mathrm{lo}$"),
            ("k_up", r"$k_\mathrm{up}$"), ("A_lo_over_A_up", r"$A_\mathrm{lo}/A_\mathrm{up}$"),
            ("k_ratio", r"$k_\mathrm{lo}/k_\mathrm{up}$"))
    tree = model_tree(values)
    lines = [r"\begin{tabular}{@{}ll" + "c" * len(cols) + "@{}}", r"\toprule",
             "system & source & " + " & ".join(c[1] for c in cols) + r" \\"]
    for s in SYSTEMS:
        lines.append(r"\midrule")
        k_meas = find_q(tree, ("parameter_free", s, "k_ratio_measured"), exclude=())
        if not k_meas.ok():
            lo, up = find_q(values, (s, "k_lo")), find_q(values, (s, "k_up"))
            if lo.ok() and up.ok() and up.mean:
                k_meas = Q(lo.mean / up.mean)
        meas = [find_q(values, (s, k)).tex() for k, _ in cols[:-1]] + [k_meas.tex()]
        lines.append(rf"{s} & simulation & " + " & ".join(meas) + r" \\")
        preds = _prediction_keys(values, s) or [("prediction", "model")]
        for key, label in preds:
            cells = [find_q(tree, ("systems", s, key, k), exclude=()).tex() for k, _ in cols[:-1]]
            lines.append(rf" & {label} & " + " & ".join(cells) + r" & --- \\")
        k_free = find_q(tree, ("parameter_free", s, "k_ratio_model"), exclude=())
        lines.append(r" & lever rule & " + lever_q(values, s).tex() + " & --- & --- & --- & --- \\\\")
        lines.append(r" & parameter-free & --- & --- & --- & --- & " + k_free.tex() + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def calibration_table(values: dict) -> str:
    """One row per calibration of the model's length ell."""
    cal = model_tree(values).get("calibrations")
    if not isinstance(cal, dict) or not cal:
        return r"\emph{values.json holds no calibration of the model length.}" + "\n"
    lines = [r"\begin{tabular}{@{}l c c c >{\raggedright\arraybackslash}p{0.42\linewidth}@{}}",
             r"\toprule",
             r"calibrated on & $\ell/d$ & systems & $\chi^2$/dof & notes \\", r"\midrule"]
    for name, entry in cal.items():
        if not isinstance(entry, dict):
            continue
        ell = find_q(entry, ("ell_over_d",), exclude=())
        used = entry.get("systems_used")
        used_s = ", ".join(map(str, used)) if isinstance(used, list) and used else "--"
        chi2, dof = entry.get("chi2"), entry.get("dof")
        chi_s = (f"${fmt_value(chi2, 3)}/{dof}$" if _finite(chi2) and is_number(dof)
                 else "--")
        notes = latex_escape(entry.get("notes") or "") or "--"
        label = "all systems" if name == "all" else f"system {latex_escape(name)}"
        lines.append(rf"{label} & {ell.tex()} & {latex_escape(used_s)} & {chi_s} & \footnotesize {notes} \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def flat_items(tree: Any, prefix: str = "") -> Iterator[tuple[str, str]]:
    """(dotted path, LaTeX text) of every leaf, mean/err pairs joined."""
    q = as_q(tree) if isinstance(tree, dict) else None
    if isinstance(tree, dict) and q is not None and "mean" in tree:
        yield prefix, q.tex()
        return
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from flat_items(v, f"{prefix}.{k}" if prefix else str(k))
    else:
        yield prefix, format_leaf(tree)


# --------------------------------------------------------------------------
# Profiles table (generic TOML)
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


# --------------------------------------------------------------------------
# Provenance
# --------------------------------------------------------------------------
def git_describe(repo: Path) -> str:
    try:
        out = subprocess.run(["git", "-C", str(repo), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return "unknown (git not available)"
    if out.returncode != 0 or not out.stdout.strip():
        return "unknown (no commit yet)"
    return out.stdout.strip()


def build_date() -> str:
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = (_dt.datetime.fromtimestamp(int(epoch), _dt.timezone.utc) if epoch
            else _dt.datetime.now(_dt.timezone.utc))
    return when.strftime("%Y-%m-%d")


def _read_json(path: Path) -> Any:
    try:
        with open(path) as fh:
            return json.load(fh)
    except (OSError, ValueError):
        return None


def run_statistics(results: Path | None, profile: str) -> dict[str, Any]:
    """Summaries over every finished run of the profile (results/p/<set>/<hash>/)."""
    stats: dict[str, Any] = {"runs": 0}
    root = results / profile if results else None
    if root is None or not root.is_dir():
        return stats
    summaries = [p for p in root.glob("*/*/summary.json") if not p.parent.name.endswith(".partial")]
    stats["runs"] = len(summaries)
    wall = overlap = 0.0
    sweeps: list[float] = []
    versions: set[str] = set()
    configs: list[dict] = []
    for s in summaries:
        d = _read_json(s) or {}
        wall += float(d.get("wall_seconds", 0) or 0)
        if is_number(d.get("max_overlap")):
            overlap = max(overlap, d["max_overlap"])
        if is_number(d.get("mean_sweeps")):
            sweeps.append(d["mean_sweeps"])
        man = _read_json(s.parent / "manifest.json") or {}
        parts = [str(man[k]) for k in ("simulator", "version") if man.get(k)]
        if man.get("git_describe"):
            parts.append(f"(git {man['git_describe']})")
        if man.get("build"):
            parts.append(f"built with {man['build']}")
        if parts:
            versions.add(" ".join(parts))
        try:
            with open(s.parent / "config.toml", "rb") as fh:
                configs.append(tomllib.load(fh))
        except (OSError, tomllib.TOMLDecodeError):
            pass
    stats["wall_hours"] = wall / 3600.0
    stats["max_overlap"] = overlap if summaries else None
    stats["mean_sweeps"] = sum(sweeps) / len(sweeps) if sweeps else None
    stats["versions"] = sorted(versions)
    stats["configs"] = configs
    return stats


def config_macros(configs: list[dict], out: MacroFile) -> None:
    """\\Cfg<Section><Key> for the numerics/output keys of the resolved run
    configs: the value when all runs share it, else its range."""
    out.comment("resolved run configuration (from results/<profile>/*/*/config.toml)")
    seen: dict[tuple[str, str], list[Any]] = {}
    for c in configs:
        for section in ("numerics", "output", "drive"):
            for k, v in (c.get(section) or {}).items():
                seen.setdefault((section, k), []).append(v)
    for section, keys in (("numerics", ("dt", "dt_scale", "tolerance", "max_sweeps",
                                        "barostat_mass", "overlap_correction",
                                        "preparation_time")),
                          ("output", ("layers", "sample_strain")),
                          ("drive", ("pressure",))):
        for k in keys:
            vals = seen.get((section, k), [])
            nums = [v for v in vals if is_number(v)]
            if not vals:
                body = NA
                out.missing.append(f"config {section}.{k} (no runs)")
            elif len(set(map(repr, vals))) == 1:
                body = math_or_text(fmt_value(vals[0])) if nums else format_leaf(vals[0])
            elif nums:
                body = math_or_text(fmt_value(min(nums)) + r"\ldots " + fmt_value(max(nums)))
            else:
                body = "varies"
            out.add(macro_name((section, k), prefix="Cfg"), body, f"config {section}.{k}")


def values_profile(values: dict) -> str | None:
    """The profile values.json says it was made from, if it says."""
    gen = values.get("generated_from")
    p = gen.get("profile") if isinstance(gen, dict) else None
    p = p if isinstance(p, str) else values.get("profile")
    return p if isinstance(p, str) else None


def provenance(profile: str, values: dict, results: Path | None,
               out: MacroFile) -> str:
    describe = git_describe(REPO_ROOT)
    stats = run_statistics(results, profile)
    config_macros(stats.get("configs", []), out)
    gen = values.get("generated_from")
    gen_profile = values_profile(values)
    lines = [
        "% Generated by paper/make_variables.py. Do not edit.",
        rf"\newcommand{{\ProfileName}}{{\texttt{{{latex_escape(profile)}}}}}",
        rf"\newcommand{{\GitDescribe}}{{\texttt{{{latex_escape(describe)}}}}}",
        rf"\newcommand{{\BuildDate}}{{{build_date()}}}",
        rf"\newcommand{{\ValuesProfile}}{{\texttt{{{latex_escape(gen_profile or profile)}}}}}",
        rf"\newcommand{{\RunCount}}{{{stats['runs']}}}",
        rf"\newcommand{{\RunWallHours}}{{{math_or_text(fmt_value(stats.get('wall_hours'), 3)) if stats['runs'] else NA}}}",
        rf"\newcommand{{\RunMaxOverlap}}{{{math_or_text(fmt_value(stats.get('max_overlap'), 2)) if stats.get('max_overlap') is not None else NA}}}",
        rf"\newcommand{{\RunMeanSweeps}}{{{math_or_text(fmt_value(stats.get('mean_sweeps'), 3)) if stats.get('mean_sweeps') is not None else NA}}}",
        rf"\newcommand{{\RunSimulatorVersions}}{{{latex_escape(', '.join(stats.get('versions', [])) or 'n/a')}}}",
    ]
    gen_rows = list(flat_items(gen)) if isinstance(gen, dict) else (
        [("generated_from", format_leaf(gen))] if gen is not None else [])
    body = "\n".join(rf"\texttt{{{latex_escape(p)}}} & {t} \\" for p, t in gen_rows)
    lines.append(r"\newcommand{\ValuesOrigin}{" + (
        r"\begin{tabular}{@{}>{\raggedright\arraybackslash}p{0.3\linewidth}"
        r">{\raggedright\arraybackslash}p{0.6\linewidth}@{}}" + "\n" + body + "\n" + r"\end{tabular}"
        if gen_rows else r"\emph{values.json records no origin.}") + "}")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------
FIG_PATTERN = re.compile(r"fig(\d\d)_[A-Za-z0-9_\-]+\.pdf")


def collect_figures(fig_dir: Path, build: Path) -> str:
    """Copy figNN_*.pdf into build/figures (stale copies removed first, so a
    figure that disappeared cannot survive in the build) and list them."""
    dest = build / "figures"
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    found: dict[str, Path] = {}
    for pdf in sorted(fig_dir.glob("fig??_*.pdf")) if fig_dir.is_dir() else []:
        m = FIG_PATTERN.fullmatch(pdf.name)
        if not m:
            continue
        if m.group(1) in found:
            print(f"make_variables: two files for figure {m.group(1)}: "
                  f"{found[m.group(1)].name}, {pdf.name}; using the first", file=sys.stderr)
            continue
        found[m.group(1)] = pdf
        shutil.copy2(pdf, dest / pdf.name)
    lines = ["% Generated by paper/make_variables.py: \\FigureEntry{NN}{file stem}{display}"]
    for nn, pdf in found.items():
        lines.append(rf"\FigureEntry{{{nn}}}{{{pdf.stem}}}{{{latex_escape(pdf.stem)}}}")
    expected = [f"{i:02d}" for i in range(1, 13)]
    missing = [n for n in expected if n not in found]
    if missing:
        print("make_variables: figures missing from " + str(fig_dir) + ": "
              + ", ".join("fig" + n for n in missing), file=sys.stderr)
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Driver
# --------------------------------------------------------------------------
def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--values", type=Path, required=True, help="values.json of the figures step")
    ap.add_argument("--figures", type=Path, required=True, help="folder with figNN_*.pdf")
    ap.add_argument("--profiles", type=Path, required=True, help="folder with <profile>.toml")
    ap.add_argument("--profile", required=True, help="profile the numbers come from")
    ap.add_argument("--results", type=Path, default=None, help="results root (run statistics)")
    ap.add_argument("--build", type=Path, required=True, help="output folder")
    ap.add_argument("--paper-numbers", type=Path, default=PAPER_DIR / "paper_numbers.toml")
    ap.add_argument("--allow-profile-mismatch", action="store_true",
                    help="build even if values.json names another profile")
    ap.add_argument("--strict", action="store_true",
                    help="exit with status 1 when a named value is missing")
    return ap.parse_args(argv)


def generate(args: argparse.Namespace) -> int:
    build: Path = args.build
    build.mkdir(parents=True, exist_ok=True)
    values = _read_json(args.values)
    if not isinstance(values, dict):
        print(f"make_variables: cannot read {args.values} as a JSON object", file=sys.stderr)
        return 2
    made_from = values_profile(values)
    if made_from and made_from != args.profile and not args.allow_profile_mismatch:
        print(f"make_variables: values.json was made from profile {made_from!r}, not "
              f"{args.profile!r}: run the figures for {args.profile!r} first "
              "(or pass --allow-profile-mismatch)", file=sys.stderr)
        return 2
    macros = variables_tex(values)
    cmp_tex = comparison(values, load_paper_numbers(args.paper_numbers), args.profile, macros)
    prov_tex = provenance(args.profile, values, args.results, macros)
    files = {
        "variables.tex": macros.text(),
        "comparison_table.tex": cmp_tex,
        "fits_table.tex": fits_table(values),
        "model_table.tex": model_table(values),
        "calibration_table.tex": calibration_table(values),
        "profiles_table.tex": profiles_table(args.profiles, args.profile),
        "provenance.tex": prov_tex,
        "figures_list.tex": collect_figures(args.figures, build),
        "missing_values.txt": "\n".join(macros.missing) + ("\n" if macros.missing else ""),
    }
    for name, text in files.items():
        (build / name).write_text(text)
    if macros.missing:
        print(f"make_variables: {len(macros.missing)} named values missing "
              f"(printed as n/a; list in {build / 'missing_values.txt'})", file=sys.stderr)
        if args.strict:
            return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    return generate(parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
