"""The `rms` command line (DESIGN.md "Command line and outputs").

Exit status: 0 done, 1 the run failed, 2 bad input or usage (one line, no traceback).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from app.scenario import REPO, ScenarioError, load, summary

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2


class UsageError(Exception):
    """Bad input or usage: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # argparse would print usage over several lines
        raise UsageError(f"{self.prog}: {message}")


def _add_scenario(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="scenario file (TOML), e.g. scenarios/overhead.toml")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value, e.g. --set washout.k_acc=0.5 (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="rms", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    check = sub.add_parser("check", help="validate a scenario and print a summary")
    _add_scenario(check)

    test = sub.add_parser("test", help="run the whole test suite")
    test.add_argument("pytest_args", nargs=argparse.REMAINDER, help="passed to pytest")
    return parser


def cmd_check(args: argparse.Namespace) -> int:
    scenario = load(args.scenario, args.overrides)
    table = Table(title=f"{args.scenario}: valid", show_header=False)
    for key, value in summary(scenario):
        table.add_row(key, value)
    Console().print(table)
    return EXIT_OK


def cmd_test(args: argparse.Namespace) -> int:
    env = dict(os.environ)
    cmd = [sys.executable, "-m", "pytest", "-n", str(os.cpu_count() or 2), *args.pytest_args]
    return subprocess.call(cmd, cwd=REPO, env=env)


COMMANDS = {"check": cmd_check, "test": cmd_test}


def main(argv: list[str] | None = None) -> int:
    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except (UsageError, ScenarioError) as err:
        for line in str(err).splitlines():
            print(line if line.startswith("rms") else f"rms: {line}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return EXIT_FAILED


if __name__ == "__main__":
    raise SystemExit(main())
