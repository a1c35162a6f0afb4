"""Errors a user is told about in one line, and the exit status each means.

Two kinds, told apart by the command line's exit status:

- ``TripatrolError``, raised as itself or as most of its subclasses, is bad
  input: a file, an argument, an image or a description that is wrong.
  Fix the input and run again.  Exit status 2 (argparse's own, too).
- ``RunFailure`` is a failure while running, the input being fine: a
  device unplugged, a serial port or a socket closed or reset by the other
  end, a QEMU process that died, a robot or loader that stopped answering.
  Look at the hardware or the process and run again.  Exit status 6.

A RunFailure is a TripatrolError too, so code that catches the one-line
errors of a call catches both.  A command may document finer statuses of
its own (replay's 3, flash's 3 to 5): an error carrying ``exit_status``
ends the command with it.  ``tripatrol --help`` lists every status.
"""

#: exit statuses every command shares (cli/__init__.py's --help lists them)
EXIT_BAD_INPUT = 2
EXIT_RUN_FAILURE = 6


class TripatrolError(ValueError):
    """Bad input: the message names the problem in one line."""
    exit_status = EXIT_BAD_INPUT


class GraphError(TripatrolError):
    """A graph (adjacency list) that breaks the rules of a simple graph."""


class RunFailure(TripatrolError):
    """A failure while running, not of the input: the message says what
    failed (the device, the port, the peer, the process) in one line."""
    exit_status = EXIT_RUN_FAILURE
