"""The log stream server the emulator will call (tripatrol.logs.stream)."""
import os
import socket
import time

import pytest

from helpers.logutil import standin_rounds
from tripatrol.errors import RunFailure, TripatrolError
from tripatrol.link.framing import FrameDecoder
from tripatrol.logs.stream import LogStream, StreamClosed, parse_log_stream, parse_target


def test_targets_parse():
    assert str(parse_target("tcp:127.0.0.1:5000")) == "tcp:127.0.0.1:5000"
    assert parse_target("pty").kind == "pty"
    t = parse_target("can:udp_multicast:239.74.163.2")
    assert (t.interface, t.channel) == ("udp_multicast", "239.74.163.2")
    assert parse_log_stream("3=tcp:localhost:0")[0] == 3
    for bad in ("tcp:5000", "tcp:h:x", "serial:/dev/x", "can:virtual", "pty:x"):
        with pytest.raises(TripatrolError):
            parse_target(bad)
    for bad in ("tcp:127.0.0.1:5000", "x=pty", "70000=pty"):
        with pytest.raises(TripatrolError):
            parse_log_stream(bad)


def test_tcp_waits_for_a_client_and_streams_frames():
    rounds, produced = standin_rounds(n=5)
    said = []
    s = LogStream("tcp:127.0.0.1:0", robot=3, announce=said.append)
    where = s.open()
    assert said == [f"robot 3 log stream on {where}"]
    with pytest.raises(RunFailure, match="no client"):
        s.wait_ready(timeout=0.05)
    c = socket.create_connection(("127.0.0.1", int(where.rsplit(":", 1)[1])))
    s.wait_ready(timeout=5)
    for r in rounds:
        s.send_round(r)
    assert (s.rounds, s.records) == (5, len(produced))
    data = b""
    c.settimeout(2)
    while len(data) < s.bytes:
        data += c.recv(65536)
    assert FrameDecoder().feed(data) == produced
    c.close()
    with pytest.raises(StreamClosed):
        for _ in range(100):  # the peer's close shows on a later send
            s.send_round(rounds[0])
            time.sleep(0.01)
    s.close()


def test_pty_announces_its_path_and_waits_for_a_reader():
    rounds, produced = standin_rounds(n=3)
    s = LogStream("pty")
    path = s.open()
    assert path.startswith("/dev/")
    with pytest.raises(RunFailure, match="nobody opened"):
        s.wait_ready(timeout=0.05)
    fd = os.open(path, os.O_RDWR | os.O_NOCTTY)
    s.wait_ready(timeout=5)
    for r in rounds:
        s.send_round(r)
    data = b""
    while len(data) < s.bytes:
        data += os.read(fd, 65536)
    assert FrameDecoder().feed(data) == produced  # raw: 0x00 and \n pass unchanged
    os.close(fd)
    assert s.reader_gone()
    with pytest.raises(StreamClosed):
        s.send_round(rounds[0])
    s.close()


def test_baud_pacing_holds_the_rate():
    rounds, produced = standin_rounds(n=10, bulk=3)
    s = LogStream("tcp:127.0.0.1:0", baud=115200)
    where = s.open()
    c = socket.create_connection(("127.0.0.1", int(where.rsplit(":", 1)[1])))
    s.wait_ready(5)
    t0 = time.monotonic()
    for r in rounds:
        s.send_round(r)
    took = time.monotonic() - t0
    want = s.bytes * 10 / 115200
    assert want > 0.2 and took >= want * 0.9
    c.close()
    s.close()


def test_can_target_needs_a_bus():
    with pytest.raises(TripatrolError, match="cannot open CAN bus"):
        LogStream("can:nosuchinterface:x").open()


def test_robot_logger_is_the_c_logger():
    from tripatrol import protocol
    from tripatrol.logs.robotlog import RobotLogger
    p = protocol.get()
    lg = RobotLogger(robot=9, role=0, round_ms=250)
    lg.hello(3)
    lg.text(4, "ready")
    ping = p.encode("ping", {"robot": 9, "token": 77})
    assert lg.command(4, ping) == 0
    recs = [p.decode(r) for r in lg.take()]
    assert [d.name for d in recs] == ["hello", "text", "ack"]
    assert [d.seq for d in recs] == [0, 1, 2] and all(d.robot == 9 for d in recs)
    assert recs[0].values["round_ms"] == 250 and recs[0].values["hash"] == p.hash
    assert recs[2].values == {"cmd": 33, "token": 77, "status": "ok"}
    assert lg.take() == [] and lg.lost == 0
    assert lg.event_hook is not None and lg.ctx is not None
