"""The `tripatrol` command line: a thin layer over the library.

Each subcommand lives in its own module with a ``register(subparsers)``
function; this module only assembles them and turns user errors into one
line on stderr with exit status 2 (never a traceback).
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import NoReturn

from .. import __version__
from ..errors import TripatrolError

# subcommand modules, in the order `tripatrol --help` lists them
COMMANDS = ("sim", "compare", "env", "worstcase", "log", "replay", "experiment", "sweep", "image", "flash",
            "robot")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (exit 2) instead of a usage dump."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser(argv: list[str] | None = None) -> Parser:
    """The parser of every subcommand, or, when `argv` names one, of that
    one only: each subcommand's module imports the library it runs, so a
    command starts with what it needs and only --help loads them all."""
    parser = Parser(prog="tripatrol",
                    description="Patrol a triangulated region with a robot swarm.")
    parser.add_argument("--version", action="version", version=f"tripatrol {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    first = next((a for a in (argv or ()) if not a.startswith("-")), None)
    for name in (first,) if first in COMMANDS else COMMANDS:
        importlib.import_module(f".{name}", __name__).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except TripatrolError as e:
        print(f"tripatrol: error: {e}", file=sys.stderr)
        # a command may document finer statuses (e.g. flash --target rone)
        return int(getattr(e, "exit_status", 2))
    except KeyboardInterrupt:
        print("tripatrol: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # e.g. `tripatrol sim ... | head`: the reader left; silence the
        # final flush at exit instead of printing a traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
