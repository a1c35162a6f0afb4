"""The two kinds of one-line error and their exit statuses: bad input
(TripatrolError, 2) and a failure while running (RunFailure, 6), each error
class of the package on its side, and `tripatrol --help` listing both."""
import pytest

from helpers.clirun import run_main
from tripatrol.errors import EXIT_BAD_INPUT, EXIT_RUN_FAILURE, RunFailure, TripatrolError
from tripatrol.flash.plan import FlashError, FlashFailed
from tripatrol.flash.port import PortError
from tripatrol.flash.rone import EXIT_NOT_ENTERED, RoneError
from tripatrol.flash.stellaris import StellarisError
from tripatrol.flash.xmodem import XmodemError
from tripatrol.image.load import ImageError
from tripatrol.link.commands import CommandError
from tripatrol.link.uart import PortGone
from tripatrol.logs.stream import StreamClosed
from tripatrol.protocol.schema import ProtocolError

RUNNING = (PortGone, StreamClosed, CommandError, XmodemError, StellarisError, FlashFailed)
INPUT = (FlashError, PortError, ImageError, ProtocolError)


@pytest.mark.parametrize("cls", RUNNING)
def test_failures_while_running_are_run_failures(cls):
    assert issubclass(cls, RunFailure) and cls("x").exit_status == EXIT_RUN_FAILURE


@pytest.mark.parametrize("cls", INPUT)
def test_bad_input_is_not(cls):
    assert issubclass(cls, TripatrolError) and not issubclass(cls, RunFailure)
    assert cls("x").exit_status == EXIT_BAD_INPUT


def test_a_command_keeps_its_own_finer_status():
    e = RoneError("ronebl's XMODEM was not reached", EXIT_NOT_ENTERED)
    assert isinstance(e, RunFailure) and e.exit_status == EXIT_NOT_ENTERED


def test_help_lists_both(capsys):
    r = run_main(["--help"], capsys)
    text = " ".join(r.out.split())
    assert r.code == 0
    assert f"{EXIT_BAD_INPUT} bad input" in text and f"{EXIT_RUN_FAILURE} a failure while running" in text
