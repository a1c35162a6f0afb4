"""The `tripatrol` command line: a thin layer over the library.

Each subcommand lives in its own module with a ``register(subparsers)``
function; this module only assembles them and turns every TripatrolError
into one line on stderr and its exit status (never a traceback): 2 for bad
input, 6 for a failure while running (tripatrol.errors).
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
from typing import NoReturn

from .. import __version__
from ..errors import EXIT_BAD_INPUT, EXIT_RUN_FAILURE, TripatrolError

#: how every command ends (a command's --help says which of its own it uses)
EPILOG = (f"exit status: 0 done; 1 the command's answer is no (replay: a robot diverges; robot: a robot "
          f"refused; sweep: a cell failed); {EXIT_BAD_INPUT} bad input (an argument, a file, an image, a "
          f"description); 3 to 5 a command's own (replay: 3, identical "
          f"as far as an incomplete log goes; flash: 3 to 5, how far a transfer got, 4 for --swarm); "
          f"{EXIT_RUN_FAILURE} a failure while running, the input being fine (a device or port gone, a "
          f"socket closed or reset, a QEMU process that died, a robot or loader that stopped answering); "
          f"130 interrupted. Every error is one line on stderr.")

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
    parser = Parser(prog="tripatrol", description="Patrol a triangulated region with a robot swarm.",
                    epilog=EPILOG)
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
        # bad input or a failure while running; a command may document
        # finer statuses of its own (e.g. flash --target rone)
        return int(e.exit_status)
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
