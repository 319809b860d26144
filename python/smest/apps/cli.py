"""The ``smest`` command line: ``smest <command> [options]``.

:data:`COMMANDS` is the one table of commands: a name, the module that implements it and its
help line. A command module defines ``add_arguments(parser)`` (its options) and
``run(args) -> int`` (the exit status); adding a command is one row here and one module.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Sequence
from typing import NamedTuple

from smest import __version__


class Command(NamedTuple):
    """A row of :data:`COMMANDS`: the implementing module (imported when the parser is built)
    and the help line of ``smest --help``."""

    module: str
    help: str


COMMANDS: dict[str, Command] = {
    "demo": Command(
        "smest.apps.demo",
        "Set-membership SLAM on the simulated E6 scenario with boxes and parallelograms.",
    ),
    "reproduce": Command(
        "smest.apps.experiments.command",
        "Run an experiment of SPEC 8 (JSON, CSV and PNG results).",
    ),
    "mrclam": Command(
        "smest.apps.mrclam.command",
        "SM-SLAM on real MRCLAM robots: calibrate | estimate (blind: no compass, no ground "
        "truth) | score; --robot N (blind one-shot; --compass-deg X: compass mode); --team.",
    ),
}


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``smest``, one sub-parser per row of :data:`COMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="smest", description="Guaranteed (set-membership) state estimation."
    )
    parser.add_argument("--version", action="version", version=f"smest {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="<command>")
    for name, cmd in COMMANDS.items():
        p = sub.add_parser(name, help=cmd.help, description=cmd.help)
        importlib.import_module(cmd.module).add_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``smest`` on ``argv`` (default: the process arguments); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    return int(importlib.import_module(COMMANDS[args.command].module).run(args))
