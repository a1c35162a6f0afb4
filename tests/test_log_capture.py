"""`tripatrol log capture` over serial links: loop://, a TCP socket to the
stream server, a pty; the records decoded equal the records produced, record
for record; and the faults: damaged bytes, a killed capture, a truncated
file, unknown record types, a missing port, a port that goes away."""
import os
import random
import signal
import subprocess
import sys
import threading
import time

from helpers.logutil import Server, damage, standin_rounds, wire
from tripatrol import protocol
from tripatrol.cli import main
from tripatrol.link.uart import open_serial
from tripatrol.logs.capture import Capture, capture_serial
from tripatrol.logs.mcapio import LogWriter, read_log

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TRIPATROL = [sys.executable, "-m", "tripatrol"]


def raws(path):
    return [r.raw for r in read_log(path).records]


def test_capture_over_loop_url(tmp_path):
    rounds, produced = standin_rounds(robot=5, n=60)
    port = open_serial("loop://")
    path = str(tmp_path / "loop.mcap")
    writer = LogWriter(path, protocol.get(), "loop://")
    cap = Capture(writer, protocol.get())
    data = wire(produced)
    t = threading.Thread(target=lambda: [port.write(data[i:i + 512]) for i in range(0, len(data), 512)])
    t.start()
    stats = capture_serial(port, cap, max_records=len(produced), duration=20)
    t.join()
    assert stats["records"] == len(produced) and stats["bad_frames"] == 0
    log = read_log(path)
    assert [r.raw for r in log.records] == produced
    assert not log.truncated and log.summary["robots_seen"] == "5"
    assert log.raw_bytes == len(data)


def test_capture_over_tcp_from_the_stream_server(tmp_path):
    rounds, produced = standin_rounds(robot=3, n=80, seed=7)
    srv = Server("tcp:127.0.0.1:0", rounds=rounds, robot=3)
    path = str(tmp_path / "tcp.mcap")
    port = srv.where.split(":")[-1]
    assert main(["log", "capture", "--port", f"socket://127.0.0.1:{port}", "-o", path, "--duration", "20"]) == 0
    assert srv.join() is None
    log = read_log(path)
    assert [r.raw for r in log.records] == produced
    assert all(r.ok for r in log.records)
    assert log.summary["end"] == "closed by the other end"
    # the decoded values are the C encoder's, field for field
    p = protocol.get()
    for r, raw in zip(log.records, produced):
        d = p.decode(raw)
        assert (r.name, r.robot, r.round16, r.seq, r.values) == (d.name, d.robot, d.round, d.seq, d.values)


def test_realtime_pacing(tmp_path):
    rounds, produced = standin_rounds(robot=1, n=6)
    srv = Server("tcp:127.0.0.1:0", rounds=rounds, realtime=True, round_ms=100)
    t0 = time.monotonic()
    path = str(tmp_path / "rt.mcap")
    assert main(["log", "capture", "--port", "socket://" + srv.where[4:], "-o", path, "--quiet"]) == 0
    srv.join()
    assert time.monotonic() - t0 >= 0.5  # rounds 0..5 at 100 ms
    log = read_log(path)
    assert [r.raw for r in log.records] == produced
    by_round = {}
    for r in log.records:
        by_round.setdefault(r.round, []).append(r.t)
    firsts = [min(v) for _, v in sorted(by_round.items())]
    assert all(b - a >= 60e6 for a, b in zip(firsts, firsts[1:]))


def test_damaged_bytes_cost_only_the_damaged_frames(tmp_path):
    rounds, produced = standin_rounds(robot=2, n=60, seed=3)
    data, damaged = damage(produced, random.Random(5), every=5)
    srv = Server("tcp:127.0.0.1:0", data=data)
    path = str(tmp_path / "damaged.mcap")
    assert main(["log", "capture", "--port", "socket://" + srv.where[4:], "-o", path, "--quiet"]) == 0
    srv.join()
    log = read_log(path)
    want = [r for i, r in enumerate(produced) if i not in set(damaged)]
    assert [r.raw for r in log.records] == want
    from tripatrol.logs.analyze import stats
    s = stats(log)
    assert s["bad_frames"] == len(damaged) and s["records"] == len(want)
    assert s["lost"] == len(damaged)  # the sequence gaps say the same


def test_unknown_record_types_are_kept_raw_and_reported(tmp_path):
    rounds, produced = standin_rounds(robot=4, n=10)
    alien = [bytes([0x3E, 0, 4, 0, 3, 200]) + b"future", bytes([0x1D, 0, 4, 0, 3, 201, 1, 2])]
    mixed = produced[:5] + alien + produced[5:]
    srv = Server("tcp:127.0.0.1:0", data=wire(mixed))
    path = str(tmp_path / "alien.mcap")
    assert main(["log", "capture", "--port", "socket://" + srv.where[4:], "-o", path, "--quiet"]) == 0
    srv.join()
    log = read_log(path)
    assert [r.raw for r in log.records] == mixed
    unknown = [r for r in log.records if not r.ok]
    assert [r.code for r in unknown] == [0x3E, 0x1D] and all(r.error == "unknown_type" for r in unknown)
    assert unknown[0].robot == 4
    from tripatrol.logs.analyze import stats
    s = stats(log)
    assert s["unknown"] == 2 and s["unknown_types"] == {"62": 1, "29": 1} and s["records"] == len(produced)


def test_a_port_that_does_not_exist_is_one_line_exit_2(tmp_path):
    for url in ("/dev/ttyNOPE", "socket://127.0.0.1:1", "nosuch://x"):
        proc = subprocess.run(TRIPATROL + ["log", "capture", "--port", url, "--connect-wait", "0.3",
                                           "-o", str(tmp_path / "x.mcap")],
                              capture_output=True, text=True, timeout=30)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tripatrol: error: cannot open serial port"), lines
    assert not (tmp_path / "x.mcap").exists()


def test_a_pty_closed_by_the_other_end_is_a_normal_end_with_nothing_lost(tmp_path):
    """The writer closing its side of a pty ends the stream: exit 0, every
    record kept, through the last (a pty drops what the reader has not read
    when the other side closes, so the writer waits for the reader), and the
    stats say complete only because the stream's end record was seen."""
    rounds, produced = standin_rounds(robot=6, n=600, bulk=2)
    srv = Server("pty", rounds=rounds, robot=6)
    path = str(tmp_path / "pty.mcap")
    proc = subprocess.run(TRIPATROL + ["log", "capture", "--port", srv.where, "-o", path],
                          capture_output=True, text=True, timeout=60)
    assert srv.join() is None
    assert proc.returncode == 0, proc.stderr
    assert "error" not in proc.stderr
    log = read_log(path)
    assert not log.truncated and log.summary["end"] == "the other end closed the pty"
    assert [r.raw for r in log.records] == produced
    assert log.ends == {6: len(produced)}
    from tripatrol.logs.analyze import stats
    s = stats(log)
    assert s["complete"] is True and s["lost"] == 0 and s["last_round"] == 599


def test_a_stream_that_ends_short_is_not_complete(tmp_path):
    """Records lost at the end of a stream (no sequence gap shows them) are
    counted from the stream's end record; without one, a log is not said to
    be complete."""
    from tripatrol.logs.analyze import stats
    from tripatrol.logs.records import end_marker
    rounds, produced = standin_rounds(robot=6, n=50)
    p = protocol.get()
    last = p.decode(produced[-1])
    for tail, marker, complete in ((10, True, False), (0, False, False), (0, True, True)):
        path = str(tmp_path / f"short{tail}{marker}.mcap")
        cap = Capture(LogWriter(path, p, "test"), p)
        cap.feed_bytes(wire(produced[:len(produced) - tail]))
        if marker:
            cap.feed_bytes(wire([end_marker(p, 6, last.round, last.seq + 1, len(produced))]))
        cap.finish(end="closed by the other end (pty)")
        s = stats(read_log(path))
        assert s["complete"] is complete, s
        assert s["lost"] == tail
        assert s["records"] == len(produced) - tail


def _reap(proc, timeout=20):
    """Wait for a server started by a test; never leave it running."""
    try:
        proc.wait(timeout)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def _synth(tmp_path, *extra):
    out = open(tmp_path / "synth.out", "w")
    proc = subprocess.Popen(TRIPATROL + ["log", "synth", "1=tcp:127.0.0.1:0", "--seed", "0", *extra],
                            stdout=subprocess.PIPE, stderr=out, text=True)
    line = proc.stdout.readline()
    assert "log stream on tcp:" in line, line
    return proc, line.strip().rsplit("tcp:", 1)[1]


def test_a_killed_capture_reads_up_to_the_kill(tmp_path):
    synth, where = _synth(tmp_path, "--realtime", "--round-ms", "20", "--rounds", "2000")
    path = str(tmp_path / "killed.mcap")
    cap = subprocess.Popen(TRIPATROL + ["log", "capture", "--port", f"socket://{where}", "-o", path,
                                        "--flush", "0.25"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 20  # started and capturing (a loaded machine starts Python slowly)
    while time.monotonic() < deadline and not (os.path.exists(path) and os.path.getsize(path) > 2000):
        time.sleep(0.05)
    time.sleep(1.5)
    cap.send_signal(signal.SIGKILL)
    killed_at = time.time()
    cap.wait(10)
    _reap(synth)
    log = read_log(path)
    assert log.truncated
    assert len(log.records) > 20
    # a prefix of the robot's stream (stand-in seed 0 + robot 1), nothing lost before the last flush
    from tripatrol.logs.standin import StandinRobot
    bot = StandinRobot(1, seed=1, round_ms=20)  # as `log synth --seed 0 --round-ms 20` makes it
    want = []
    while len(want) < len(log.records):
        want += bot.step()
    assert [r.raw for r in log.records] == want[:len(log.records)]
    assert killed_at - log.records[-1].t / 1e9 < 1.0
    # and the command line reads it, with a warning
    proc = subprocess.run(TRIPATROL + ["log", "stats", path, "--json"], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0 and "ends early" in proc.stderr


def test_sigterm_ends_a_capture_cleanly(tmp_path):
    synth, where = _synth(tmp_path, "--realtime", "--round-ms", "20", "--rounds", "2000")
    path = str(tmp_path / "term.mcap")
    cap = subprocess.Popen(TRIPATROL + ["log", "capture", "--port", f"socket://{where}", "-o", path],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 20  # started and capturing (a loaded machine starts Python slowly)
    while time.monotonic() < deadline and not (os.path.exists(path) and os.path.getsize(path) > 2000):
        time.sleep(0.05)
    time.sleep(0.5)
    cap.send_signal(signal.SIGTERM)
    assert cap.wait(10) == 0
    _reap(synth)
    log = read_log(path)
    assert not log.truncated and log.summary["end"] == "interrupted" and len(log.records) > 10


def test_a_truncated_file_reads_up_to_its_last_complete_chunk(tmp_path):
    rounds, produced = standin_rounds(robot=8, n=300, seed=2)
    path = str(tmp_path / "full.mcap")
    writer = LogWriter(path, protocol.get(), "test", chunk_size=2048, compression="none")
    cap = Capture(writer, protocol.get())
    data = wire(produced)
    for i in range(0, len(data), 300):
        cap.feed_bytes(data[i:i + 300])
        writer.flush() if i % 3000 == 0 else None
    cap.finish()
    full = open(path, "rb").read()
    counts = []
    for frac in (0.3, 0.6, 0.9, 0.999):
        cut = tmp_path / f"cut{frac}.mcap"
        cut.write_bytes(full[:int(len(full) * frac)])
        log = read_log(str(cut))
        assert log.truncated
        got = [r.raw for r in log.records]
        assert got == produced[:len(got)]
        counts.append(len(got))
    assert 0 < counts[0] < counts[1] < counts[2] <= len(produced)
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(full[:10])
    assert read_log(str(empty)).records == []
    not_mcap = tmp_path / "not.mcap"
    not_mcap.write_bytes(b"hello world, not a log")
    assert main(["log", "stats", str(not_mcap)]) == 2


def test_rounds_unwrap_past_65535(tmp_path):
    rounds, produced = standin_rounds(robot=1, n=20, first_round=65530)
    path = str(tmp_path / "wrap.mcap")
    writer = LogWriter(path, protocol.get(), "test")
    cap = Capture(writer, protocol.get())
    cap.feed_bytes(wire(produced))
    cap.finish()
    from tripatrol.logs.analyze import stats
    s = stats(read_log(path))
    assert (s["first_round"], s["last_round"]) == (65530, 65549)


def test_commands_reach_the_robot(tmp_path):
    """--hello: the capture asks, the stand-in robot answers (HELLO + ACK)."""
    from tripatrol.logs.standin import StandinRobot
    bot = StandinRobot(2, seed=0)
    srv = Server("tcp:127.0.0.1:0", on_command=bot.command)
    path = str(tmp_path / "cmd.mcap")

    def rounds():
        for _ in range(10):
            time.sleep(0.05)
            yield bot.step()
    srv.rounds = rounds()
    assert main(["log", "capture", "--port", "socket://" + srv.where[4:], "-o", path, "--hello",
                 "--quiet"]) == 0
    srv.join()
    names = [r.name for r in read_log(path).records]
    assert "ack" in names and names.count("hello") >= 2


def test_status_line_on_a_terminal_only(tmp_path):
    import pty
    rounds, produced = standin_rounds(robot=1, n=40)
    srv = Server("tcp:127.0.0.1:0", rounds=rounds, realtime=True, round_ms=40)
    master, slave = pty.openpty()
    proc = subprocess.Popen(TRIPATROL + ["log", "capture", "--port", "socket://" + srv.where[4:],
                                         "-o", str(tmp_path / "tty.mcap")],
                            stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    seen = b""
    while True:
        try:
            chunk = os.read(master, 4096)
        except OSError:  # the capture exited: the pty's last writer is gone
            break
        if not chunk:
            break
        seen += chunk
    proc.wait(20)
    os.close(master)
    srv.join()
    text = seen.decode()
    assert "\r" in text and "rec/s" in text and "robots" in text and "bad frames" in text
    assert f"captured {len(produced)} records" in text
    # not a terminal: no status line, the summary only
    srv = Server("tcp:127.0.0.1:0", rounds=rounds)
    out = subprocess.run(TRIPATROL + ["log", "capture", "--port", "socket://" + srv.where[4:],
                                      "-o", str(tmp_path / "pipe.mcap")], capture_output=True, text=True)
    srv.join()
    assert "rec/s" not in out.stderr and out.stderr.startswith(f"captured {len(produced)} records")
