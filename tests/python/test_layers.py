"""The subpackages of pipeline/ import one way: run <- executors,
run <- analysis <- models <- values (issue 28), and the cross-check against
LAMMPS (issue 29) on run, executors and analysis; the command line on all
but the cross-check.  Only __init__ and __main__ stay at the top."""
import ast
import pathlib

PIPELINE = pathlib.Path(__file__).resolve().parents[2] / "pipeline"
# subpackage -> the subpackages it may import from
ALLOWED = {"run": set(), "executors": {"run"}, "analysis": {"run"},
           "models": {"run", "analysis"}, "values": {"run", "analysis", "models"},
           "crosscheck": {"run", "executors", "analysis"},
           "commands": {"run", "executors", "analysis", "values"}}


def imported_subpackages(path: pathlib.Path, own: str) -> set:
    """The pipeline subpackages that the module at `path` (in `own`) imports."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0 and (node.module or "").startswith("pipeline."):
                found.add(node.module.split(".")[1])
            elif node.level == 1:
                found.add(own)
            elif node.level == 2:
                if node.module:
                    found.add(node.module.split(".")[0])
                else:
                    found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            found.update(a.name.split(".")[1] for a in node.names
                         if a.name.startswith("pipeline."))
    return found - {own}


def test_only_the_entry_points_are_flat():
    flat = sorted(p.name for p in PIPELINE.glob("*.py"))
    assert flat == ["__init__.py", "__main__.py"]


def test_subpackages_import_one_way():
    packages = sorted(p.name for p in PIPELINE.iterdir() if (p / "__init__.py").is_file())
    assert set(packages) == set(ALLOWED)
    wrong = []
    for pkg in packages:
        for module in sorted((PIPELINE / pkg).glob("*.py")):
            for other in sorted(imported_subpackages(module, pkg) - ALLOWED[pkg]):
                wrong.append(f"{pkg}/{module.name} imports pipeline.{other}")
    assert wrong == []


def test_the_checker_sees_a_wrong_import(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from ..values import stage\nfrom pipeline.models import cell\n")
    assert imported_subpackages(bad, "analysis") == {"values", "models"}
