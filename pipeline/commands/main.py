"""Command line: ``python3 -m pipeline {run,status,cancel,analyse,values,compare}``.

Exit status: 0 success; 1 a run failed, Slurm refused, analysis could not
finish, or `compare` found numbers beyond its threshold; 2 bad input
(unknown or malformed profile, missing simulator binary, bad option); 3 the results folder is locked by another `pipeline run`, or
a local `run` finds some of its runs still queued or running under Slurm;
130 interrupted (rerun the same command to resume).
"""
import argparse
import sys

from . import run_commands, value_commands


def build_parser():
    parser = argparse.ArgumentParser(prog="python3 -m pipeline", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    commands = parser.add_subparsers(dest="command", required=True)
    run_commands.add_commands(commands)
    value_commands.add_commands(commands)
    return parser


def main(argv=None):
    try:
        args = build_parser().parse_args(argv)
        if args.command == "values":
            return value_commands.command_values(args)
        if args.command == "compare":
            return value_commands.command_compare(args)
        return run_commands.dispatch(args)
    except BrokenPipeError:      # `... status | head`: not an error
        sys.stderr.close()
        return 0
