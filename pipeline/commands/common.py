"""What every command of ``python3 -m pipeline`` shares: the exit statuses,
the default paths, the options of a profile's runs and the error line."""
import sys

from ..run.profile import SET_NAMES

DEFAULT_BINARY = "build/bin/granular-shear"
DEFAULT_RESULTS = "results"

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_LOCKED = 3
EXIT_INTERRUPTED = 130


def add_profile_options(parser, with_only=True):
    """--profile, --results, --binary (and --only) of the commands on runs."""
    parser.add_argument("--profile", default="quick",
                        help="profile name (pipeline/profiles/NAME.toml) or path to a "
                             "profile file (default: quick)")
    parser.add_argument("--results", default=DEFAULT_RESULTS,
                        help=f"results root (default: {DEFAULT_RESULTS})")
    parser.add_argument("--binary", default=DEFAULT_BINARY,
                        help=f"simulator executable (default: {DEFAULT_BINARY})")
    if with_only:
        parser.add_argument("--only", action="append", choices=SET_NAMES, metavar="SET",
                            help="restrict to one run set (repeatable): " + ", ".join(SET_NAMES))


def print_error(message):
    print(f"pipeline: error: {message}", file=sys.stderr)
