"""Log records on CAN: the identifier layout and segmentation (the firmware's
C, through cffi), capture over a python-can virtual bus, and the raw-frame
log files (.log, .asc, .blf) read back by python-can's own readers."""
import random
import threading
import time

import can
import pytest

from helpers.logutil import Server, standin_rounds
from tripatrol import protocol
from tripatrol.cli import main
from tripatrol.errors import TripatrolError
from tripatrol.link.can import CanDecoder, parse_can_spec, robot_filter, segment, split_id, to_messages, type_filter
from tripatrol.logs.capture import Capture, capture_can
from tripatrol.logs.mcapio import LogWriter, read_log


def test_identifier_layout_matches_the_description():
    can_desc = protocol.get().desc.can
    rec = bytes([5, 0x01, 0x02]) + bytes(range(30))  # TEXT of robot 0x0102
    frames = segment(rec)
    fields = {f["name"]: f for f in can_desc["id_fields"]}
    for i, (fid, _data) in enumerate(frames):
        got = {n: (fid >> f["shift"]) & ((1 << f["bits"]) - 1) for n, f in fields.items()}
        assert got == split_id(fid)
        assert got["type"] == 5 and got["robot"] == 0x0102 and got["index"] == i
        assert got["kind"] == (1 if i == 0 else 2)
        assert fid < 1 << 29
    assert frames[0][1][0] == len(rec) - 3
    assert b"".join([frames[0][1][1:]] + [d for _, d in frames[1:]]) == rec[3:]
    # short records: one frame, no length byte
    (fid, data), = segment(rec[:11])
    assert split_id(fid)["kind"] == 0 and data == rec[3:11]


def test_priority_follows_the_type_code():
    hello = segment(bytes([1, 0, 200]) + bytes(14))[0][0]
    text = segment(bytes([5, 0, 1]) + b"abc")[0][0]
    assert hello < text  # a HELLO of robot 200 wins over a TEXT of robot 1


def test_every_length_round_trips_and_interleaves():
    rnd = random.Random(1)
    recs = [bytes([rnd.randint(1, 63), 0, rnd.randrange(4)]) + bytes(rnd.randrange(256) for _ in range(n))
            for n in range(0, 248, 3)]
    # frames of different (robot, type) keys interleaved as on a busy bus
    queues = [list(segment(r)) for r in recs]
    dec = CanDecoder()
    out = []
    order = [i for i, q in enumerate(queues) for _ in q]
    rnd.shuffle(order)
    pending = {i: 0 for i in range(len(queues))}
    keys_busy = {}
    for i in order:
        key = (recs[i][0], recs[i][2])
        if keys_busy.get(key, i) != i:
            continue  # one record per (type, robot) at a time, as a robot sends
        keys_busy[key] = i
        fid, data = queues[i][pending[i]]
        pending[i] += 1
        if pending[i] == len(queues[i]):
            del keys_busy[key]
        got = dec.feed_frame(fid, True, data)
        if got is not None:
            out.append(got)
    # the records whose frames all went through came out whole
    complete = [recs[i] for i in range(len(recs)) if pending[i] == len(queues[i])]
    assert sorted(out) == sorted(complete)
    with pytest.raises(TripatrolError):
        segment(bytes([64, 0, 1]))  # type beyond 6 bits
    with pytest.raises(TripatrolError):
        segment(bytes([5, 0]))


def test_lost_and_foreign_frames_are_counted():
    rec = bytes([3, 0, 9]) + bytes(range(40))
    frames = segment(rec)
    dec = CanDecoder()
    for k, (fid, data) in enumerate(frames):
        if k != 2:
            assert dec.feed_frame(fid, True, data) is None
    assert dec.dropped["sequence"] == 1 and dec.dropped["orphan"] == len(frames) - 4
    assert dec.feed_frame(0x123, False, b"\x01") is None
    assert dec.dropped["foreign"] == 1 and dec.bad_frames == len(frames) - 3
    for fid, data in frames:
        out = dec.feed_frame(fid, True, data)
    assert out == rec


def test_filters():
    m = to_messages(bytes([2, 0, 7]) + bytes(13))[0]
    f = robot_filter(7)
    assert m.arbitration_id & f["can_mask"] == f["can_id"]
    f = type_filter(2)
    assert m.arbitration_id & f["can_mask"] == f["can_id"]
    assert parse_can_spec("udp_multicast:ff15:7079::1") == ("udp_multicast", "ff15:7079::1")
    with pytest.raises(TripatrolError):
        parse_can_spec("can0")


def _sent_frames(produced):
    return [(i, d) for r in produced for i, d in segment(r)]


@pytest.mark.parametrize("ext", [".log", ".asc", ".blf"])
def test_capture_on_a_virtual_bus_with_raw_frame_logs(tmp_path, ext):
    chan = f"tp_test_{ext[1:]}_{time.monotonic_ns()}"
    rounds, produced = standin_rounds(robot=11, n=40, seed=4)
    bus = can.Bus(interface="virtual", channel=chan)
    path, raw = str(tmp_path / "can.mcap"), str(tmp_path / f"raw{ext}")
    writer = LogWriter(path, protocol.get(), f"can virtual:{chan}")
    cap = Capture(writer, protocol.get())
    srv = Server(f"can:virtual:{chan}", rounds=rounds)
    stats = capture_can(bus, cap, can_log=raw, max_records=len(produced), duration=20)
    srv.join()
    bus.shutdown()
    assert stats["records"] == len(produced) and stats["bad_frames"] == 0
    log = read_log(path)
    assert [r.raw for r in log.records] == produced
    assert log.can_frames == len(_sent_frames(produced))
    # python-can reads the raw frames back, the same frames
    back = [(m.arbitration_id, bytes(m.data)) for m in can.LogReader(raw)
            if not m.is_error_frame]
    assert back == _sent_frames(produced)
    assert all(m.is_extended_id for m in can.LogReader(raw))


def _group():
    return f"udp_multicast:239.{random.randrange(1, 255)}.{random.randrange(1, 255)}.{random.randrange(1, 255)}"


def _synth_can(spec, *extra):
    import subprocess
    import sys
    return subprocess.Popen([sys.executable, "-m", "tripatrol", "log", "synth", f"12=can:{spec}",
                             "--seed", "0", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def test_cli_capture_between_processes_on_udp_multicast(tmp_path):
    """Two processes: the stream's end record ends the capture, and with
    every record seen through it the log is complete."""
    spec = _group()
    path = str(tmp_path / "cli.mcap")
    result = {}
    t = threading.Thread(target=lambda: result.setdefault("rc", main(
        ["log", "capture", "--can", spec, "-o", path, "--duration", "30",
         "--can-log", str(tmp_path / "raw.log"), "--quiet"])))
    t.start()
    time.sleep(0.5)
    synth = _synth_can(spec, "--rounds", "30", "--realtime", "--round-ms", "10")
    synth.communicate(timeout=30)
    t.join(30)
    assert not t.is_alive() and result["rc"] == 0
    from tripatrol.logs.analyze import stats
    from tripatrol.logs.standin import StandinRobot
    bot = StandinRobot(12, seed=12, round_ms=10)  # as `log synth --seed 0 --round-ms 10` makes it
    produced = [r for _ in range(30) for r in bot.step()]
    log = read_log(path)
    assert [r.raw for r in log.records] == produced
    s = stats(log)
    assert s["complete"] is True and s["lost"] == 0 and s["end"] == "every stream ended"
    text = (tmp_path / "raw.log").read_text()
    assert f"{segment(produced[0])[0][0]:08X}#" in text  # candump -L format: ID#DATA


def test_a_capture_that_misses_part_of_a_can_stream_says_so(tmp_path):
    """The capture starts late: no sequence gap shows the missed records,
    the stream's end record does."""
    spec = _group()
    path = str(tmp_path / "late.mcap")
    synth = _synth_can(spec, "--rounds", "80", "--realtime", "--round-ms", "20")
    assert "log stream on" in synth.stdout.readline()
    time.sleep(0.6)  # the first rounds go by unheard
    assert main(["log", "capture", "--can", spec, "-o", path, "--duration", "30", "--quiet"]) == 0
    synth.communicate(timeout=30)
    from tripatrol.logs.analyze import stats
    s = stats(read_log(path))
    assert s["records"] > 0 and s["first_round"] > 0
    assert s["complete"] is False and s["lost"] > 0
    assert s["per_robot"]["12"]["sent"] == s["records"] + s["lost"]


def test_the_virtual_bus_is_refused_between_processes(tmp_path, capsys):
    for argv in (["log", "capture", "--can", "virtual:demo", "-o", str(tmp_path / "v.mcap")],
                 ["log", "synth", "3=can:virtual:demo", "--rounds", "1"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("tripatrol: error:") and "udp_multicast" in err[0]
    assert not (tmp_path / "v.mcap").exists()


def test_a_bus_that_cannot_be_opened(tmp_path):
    assert main(["log", "capture", "--can", "nosuchinterface:x", "-o", str(tmp_path / "x.mcap")]) == 2
    assert main(["log", "capture", "--can", "udp_multicast:239.1.2.3", "--can-log", str(tmp_path / "x.txt"),
                 "-o", str(tmp_path / "y.mcap")]) == 2


def test_a_burst_between_processes_is_captured_whole_or_counted(tmp_path):
    """`log synth` sends 50 rounds as fast as it can (the stream sent in a
    burst): the capture asks for a large socket buffer and keeps up; where
    the kernel allows less and frames are dropped, the log says how many
    records it lacks and is not complete."""
    spec = _group()
    path = str(tmp_path / "burst.mcap")
    result = {}
    t = threading.Thread(target=lambda: result.setdefault("rc", main(
        ["log", "capture", "--can", spec, "-o", path, "--duration", "30", "--quiet"])))
    t.start()
    time.sleep(0.5)
    synth = _synth_can(spec, "--rounds", "50")
    synth.communicate(timeout=30)
    t.join(30)
    assert result["rc"] == 0
    from tripatrol.logs.analyze import stats
    s = stats(read_log(path))
    sent = s["per_robot"]["12"]["sent"]
    assert s["records"] + s["lost"] == sent
    assert s["complete"] is (s["lost"] == 0)
    import socket

    from tripatrol.link.can import RECEIVE_BUFFER
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RECEIVE_BUFFER)
    granted = probe.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
    probe.close()
    if granted >= 1 << 20:  # the kernel gave the capture a buffer that holds the burst
        assert s["lost"] == 0 and s["complete"] is True
