"""`log capture --port socket://...` started before the server listens:
it keeps trying to connect for a few seconds, and says so when it gives up."""
import socket
import threading
import time

from helpers.logutil import Server, standin_rounds
from tripatrol.cli import build_parser, main
from tripatrol.logs.mcapio import read_log


def _free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_capture_waits_for_a_server_that_is_not_listening_yet(tmp_path):
    rounds, produced = standin_rounds(robot=3, n=20, seed=5)
    port = _free_port()
    path = str(tmp_path / "late.mcap")
    holder = {}

    def late_server():
        time.sleep(1.0)  # the capture has already tried (and been refused)
        holder["srv"] = Server(f"tcp:127.0.0.1:{port}", rounds=rounds, robot=3)

    t = threading.Thread(target=late_server)
    t.start()
    rc = main(["log", "capture", "--port", f"socket://127.0.0.1:{port}", "-o", path, "--quiet",
               "--duration", "20"])
    t.join()
    assert holder["srv"].join() is None
    assert rc == 0
    assert [r.raw for r in read_log(path).records] == produced


def test_giving_up_says_it_retried(tmp_path, capsys):
    port = _free_port()
    t0 = time.monotonic()
    assert main(["log", "capture", "--port", f"socket://127.0.0.1:{port}", "--connect-wait", "0.6",
                 "-o", str(tmp_path / "x.mcap")]) == 2
    assert time.monotonic() - t0 >= 0.6
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tripatrol: error: cannot open serial port")
    assert "retried for 0.6 s" in err[0]
    assert not (tmp_path / "x.mcap").exists()


def test_help_says_so(capsys):
    parser = build_parser()
    log = parser._subparsers._group_actions[0].choices["log"]
    capture = log._subparsers._group_actions[0].choices["capture"]
    text = capture.format_help()
    assert "--connect-wait" in text and "retried" in text
