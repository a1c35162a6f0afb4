"""`tripatrol robot`: host commands to running robots and their ACKs, here
to an emulated robot serving its log stream (the same logger C as a robot's;
the hand-over to the r-one's loader itself runs under QEMU in
tests/test_ronebl_handoff.py)."""
from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

from tripatrol.errors import EXIT_RUN_FAILURE

EXE = os.path.join(os.path.dirname(sys.executable), "tripatrol")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _serve(rounds: int = 4000):
    port = _free_port()
    sim = subprocess.Popen([EXE, "sim", "--env", "hardware16", "--emulate", "--policy", "lrv-v",
                            "--robots", "1", "--rounds", str(rounds), "--move-rounds", "2", "--realtime",
                            "--round-ms", "5", "--log-stream", f"3=tcp:127.0.0.1:{port}"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    assert f"log stream on tcp:127.0.0.1:{port}" in sim.stderr.readline()
    return sim, f"socket://127.0.0.1:{port}"


def _robot(url, *args):
    return subprocess.run([EXE, "robot", *args, "--port", url, "--json"], capture_output=True, text=True,
                          timeout=60)


def _once(*args):
    """One `tripatrol robot` run against a fresh emulated robot (a log
    stream serves one reader)."""
    sim, url = _serve()
    try:
        return _robot(url, *args)
    finally:
        sim.kill()
        sim.wait()


def test_ping_answered():
    r = _once("ping", "--robot", "3")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["ok"] and out["answers"][0]["robot"] == 3 and out["answers"][0]["status"] == "ok"


def test_the_loader_refused_by_an_image_without_one():
    # an emulated robot has no loader to hand over to: it says so, exit 1
    r = _once("enter-loader", "xmodem", "--robot", "3")
    assert r.returncode == 1, r.stderr
    out = json.loads(r.stdout)
    assert not out["ok"] and "no boot loader to hand over to" in out["error"]
    assert out["answers"][0]["status"] == "unsupported"


def test_a_robot_not_on_the_link_is_named():
    r = _once("ping", "--robot", "7", "--timeout", "0.5")
    assert r.returncode == EXIT_RUN_FAILURE and r.stdout == ""  # a failure while running, not bad input
    assert r.stderr.count("\n") == 1 and "robot 7 did not answer ping" in r.stderr


def test_bad_arguments_are_one_line():
    r = subprocess.run([EXE, "robot", "ping", "xmodem", "--port", "loop://"], capture_output=True, text=True)
    assert r.returncode == 2 and "MODE goes with enter-loader only" in r.stderr
    r = subprocess.run([EXE, "robot", "ping", "--port", "loop://", "--robot", "65535"], capture_output=True,
                       text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
