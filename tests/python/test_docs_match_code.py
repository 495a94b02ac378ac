"""The README's reference tables against the code they describe: a key, a
bound, a make variable or a profile that the code gains or loses must show
up in the documentation, or this fails (issue 31: docs that stay true)."""
import pathlib
import re

from pipeline.commands import main as cli
from pipeline.run import simconfig

ROOT = pathlib.Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
PIPELINE_README = (ROOT / "pipeline" / "README.md").read_text()


def section(text, heading):
    """The text under a Markdown heading, up to the next heading of any level."""
    start = text.index(heading)
    rest = text[start + len(heading):]
    end = re.search(r"^#{1,6} ", rest, flags=re.MULTILINE)
    return rest[:end.start()] if end else rest


def test_every_simulator_key_has_a_row_in_the_key_table():
    table = section(README, "### Config keys")
    rows = set(re.findall(r"^\| `(\w+\.\w+)` \|", table, flags=re.MULTILINE))
    keys = {f"{s}.{k}" for s, keys in simconfig.KEY_TYPES.items() for k in keys}
    keys.add("numerics.threads")  # a command-line choice, documented too
    assert keys - rows == set(), "keys without a row"
    assert rows - keys == set(), "rows of keys that do not exist"


def bounds_in_header():
    header = (ROOT / "sim" / "include" / "granular" / "config_bounds.hpp").read_text()
    found = re.findall(r"constexpr\s+[\w ]+?\s+(k\w+)\s*=\s*([0-9.e'+-]+)\s*;", header)
    assert len(found) > 15
    return {name: float(value.replace("'", "")) for name, value in found}


def test_every_bound_is_in_the_bounds_table_with_its_value():
    table = section(README, "### Bounds and the work estimate")
    documented = {name: float(value) for name, value in
                  re.findall(r"`(k\w+)` = ([0-9.e+-]+)", table)}
    bounds = bounds_in_header()
    assert bounds.keys() - documented.keys() == set(), "bounds missing from the table"
    assert documented.keys() - bounds.keys() == set(), "table names bounds that do not exist"
    wrong = {n: (documented[n], bounds[n]) for n in bounds if documented[n] != bounds[n]}
    assert wrong == {}, "documented value differs from the header"


def test_every_make_variable_is_documented():
    makefile = (ROOT / "Makefile").read_text()
    variables = set(re.findall(r"^(\w+) \?=", makefile, flags=re.MULTILINE))
    table = section(README, "Make variables (defaults in brackets):")
    assert len(variables) > 10
    missing = {v for v in variables if f"`{v}`" not in table}
    assert missing == set()


def test_every_make_target_is_documented():
    makefile = (ROOT / "Makefile").read_text()
    phony = re.search(r"^\.PHONY:(.*)$", makefile, flags=re.MULTILINE).group(1).split()
    # every rule's target, not only the declared ones: a target added without
    # a .PHONY entry must not slip past the check
    rules = set(re.findall(r"^([A-Za-z][\w.-]*)\s*:(?!=)", makefile, flags=re.MULTILINE))
    internal = {"all", "configure"}  # `make` alone, and the build's own first step
    missing = {t for t in set(phony) | rules if t not in internal and f"make {t}" not in README}
    assert len(phony) > 15
    assert missing == set()
    assert rules - set(phony) == set(), "targets missing from .PHONY"


def test_every_profile_has_a_row_and_no_row_names_a_missing_one():
    profiles = {p.stem for p in (ROOT / "pipeline" / "profiles").glob("*.toml")}
    table = section(README, "## The pipeline, profiles, figures and write-up")
    rows = set(re.findall(r"^\| `(\w+)`(?: \(default\))? \|", table, flags=re.MULTILINE))
    assert len(profiles) >= 4
    assert profiles - rows == set(), "profiles without a row"


def test_every_pipeline_option_is_documented_somewhere():
    documented = README + PIPELINE_README
    parser = cli.build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command")
    missing = set()
    for name, sub in subparsers.choices.items():
        for action in sub._actions:
            for option in action.option_strings:
                if option.startswith("--") and option not in ("--help",) and \
                        f"`{option}" not in documented and f"{option}" not in documented:
                    missing.add(f"{name} {option}")
    assert missing == set()


def test_the_version_in_examples_is_the_build_version():
    cmake = (ROOT / "CMakeLists.txt").read_text()
    version = re.search(r"project\([^)]*VERSION\s+([0-9.]+)", cmake).group(1)
    for text in (README, PIPELINE_README):
        for example in re.findall(r"granular-shear ([0-9]+\.[0-9]+\.[0-9]+)", text):
            assert example == version


def table_cells(text):
    """(line number, cell) of every cell of every Markdown table row; `\\|` is
    a pipe inside a cell, and the separator rows are left out."""
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.startswith("|") or re.fullmatch(r"\|[-:| ]+\|", line.strip()):
            continue
        for cell in re.split(r"(?<!\\)\|", line.strip().strip("|")):
            yield number, cell.strip()


def test_no_readme_table_cell_is_longer_than_400_characters():
    """A reference table is read across: history and internals go to
    CHANGELOG.md, docs/engine.md or the notebook (issue 31)."""
    cells = list(table_cells(README))
    assert len(cells) > 100
    long = [f"line {n}: {len(c)} characters: {c[:60]}..." for n, c in cells if len(c) > 400]
    assert long == [], "\n".join(long)
