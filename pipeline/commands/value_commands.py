"""The commands on the values: ``values`` (the values stage writes
values.json) and ``compare`` (values.json against the committed reference)."""
import json
import pathlib

from jsonschema import ValidationError

from ..analysis.measured import AbsentError
from ..analysis.profile_fits import FitError
from ..analysis.tables import TableError
from ..values import compare as values_compare
from ..values import schema as values_schema
from ..values import stage as values_stage
from ..values.paper_comparison import ComparisonError
from .common import DEFAULT_RESULTS, EXIT_BAD_INPUT, EXIT_FAILED, print_error

REFERENCE_DIR = pathlib.Path(__file__).resolve().parents[1] / "values" / "reference"


def add_commands(commands):
    """The parsers of values and compare."""
    values = commands.add_parser("values", help="write results/<profile>/values.json")
    values.add_argument("--profile", default="quick",
                        help="profile name: reads <results>/NAME/tables (default: quick)")
    values.add_argument("--results", default=DEFAULT_RESULTS,
                        help=f"results root (default: {DEFAULT_RESULTS})")
    values.add_argument("--skip-layers", type=int, default=values_stage.DEFAULT_SKIP_LAYERS,
                        help="layers left out of the profile fits on each side of each "
                             "interface (default: %(default)s)")
    compare = commands.add_parser(
        "compare", help="compare <results>/<profile>/values.json with the committed reference "
                        "(pipeline/values/reference/<profile>.json), number by number")
    compare.add_argument("--profile", default="quick", help="profile name (default: quick)")
    compare.add_argument("--results", default=DEFAULT_RESULTS,
                         help=f"results root (default: {DEFAULT_RESULTS})")
    compare.add_argument("--values", default=None,
                         help="values.json to compare (default: <results>/<profile>/values.json)")
    compare.add_argument("--reference", default=None,
                         help="reference (default: pipeline/values/reference/<profile>.json)")
    compare.add_argument("--threshold", type=float, default=values_compare.DEFAULT_THRESHOLD,
                         help="largest |z| that agrees (default: %(default)s)")
    compare.add_argument("--write-reference", metavar="MADE_FROM", default=None,
                         help="instead of comparing, write the values' numbers as the reference, "
                              "MADE_FROM saying how they were made (e.g. 'clean clone of abc123')")


def command_compare(args):
    values_path = pathlib.Path(args.values or pathlib.Path(args.results) / args.profile
                               / "values.json")
    reference_path = pathlib.Path(args.reference or REFERENCE_DIR / f"{args.profile}.json")
    if not args.threshold > 0:
        print_error("--threshold must be > 0")
        return EXIT_BAD_INPUT
    try:
        values = values_compare.load(values_path)
        if args.write_reference is not None:
            reference = values_compare.reference_from(values, args.write_reference)
            reference_path.parent.mkdir(parents=True, exist_ok=True)
            partial = reference_path.with_name(reference_path.name + ".partial")
            partial.write_text(json.dumps(reference, indent=1, sort_keys=True) + "\n")
            partial.replace(reference_path)
            print(f"reference written to {reference_path} ({len(reference['numbers'])} numbers)")
            return 0
        reference = values_compare.load(reference_path)
    except (OSError, ValueError) as error:
        print_error(f"compare: {error}")
        return EXIT_BAD_INPUT
    comparison = values_compare.compare(reference, values)
    print(f"{values_path} against {reference_path}:")
    for line in values_compare.report_lines(comparison, args.threshold):
        print(line)
    if not comparison.pulls:
        print_error("compare: no measured number in common")
        return EXIT_BAD_INPUT
    return EXIT_FAILED if comparison.beyond(args.threshold) else 0


def command_values(args):
    """The values stage; a failure is reported with its cause and exit status 1."""
    if args.skip_layers < 0:
        print_error("--skip-layers must be >= 0")
        return EXIT_BAD_INPUT
    try:
        path = values_stage.write_values(args.results, args.profile, args.skip_layers)
    except TableError as error:
        print_error(str(error))
        return EXIT_BAD_INPUT
    except ValidationError as error:
        print_error(f"values: ValidationError: values.json would break the schema at "
                    f"{values_schema.violation(error)}")
        return EXIT_FAILED
    except (FitError, ComparisonError, AbsentError) as error:
        print_error(f"values: {type(error).__name__}: {error}")
        return EXIT_FAILED
    print(f"values written to {path}")
    return 0
