"""The ``smest`` command line: ``smest <command> [options]``.

Each command lives in its own module and registers itself in :data:`COMMANDS` with a function
that adds its arguments and a function that runs it; later chapters (localization, SLAM,
experiments) add commands the same way.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from . import __version__

Register = Callable[[argparse.ArgumentParser], None]
Run = Callable[[argparse.Namespace], int]

COMMANDS: dict[str, tuple[str, Register, Run]] = {}


def command(name: str, help_text: str, register: Register) -> Callable[[Run], Run]:
    """Decorator adding a sub-command ``smest <name>``."""

    def wrap(run: Run) -> Run:
        COMMANDS[name] = (help_text, register, run)
        return run

    return wrap


def _load_commands() -> None:
    # Each import registers its commands. One line per feature module.
    from . import demo  # noqa: F401  (registers "demo")
    from .experiments import command  # noqa: F401  (registers "reproduce")

    # -- slam (issue 4): `smest mrclam` --
    from .mrclam import run_mrclam  # noqa: F401  (registers "mrclam")

    # -- end of command modules --


def build_parser() -> argparse.ArgumentParser:
    _load_commands()
    parser = argparse.ArgumentParser(
        prog="smest", description="Guaranteed (set-membership) state estimation."
    )
    parser.add_argument("--version", action="version", version=f"smest {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="<command>")
    for name, (help_text, register, _) in COMMANDS.items():
        register(sub.add_parser(name, help=help_text, description=help_text))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    _, _, run = COMMANDS[args.command]
    return run(args)
