"""Replay speed, without timing anything: the bench's replay section runs
and prints its line (quick, a tiny recording), and the fast tape reader
(tape.read_records: raw records, C validation, fields at the description's
offsets) makes exactly the Tape that reading through read_log makes, on
clean, cut, damaged and gappy files."""
import os
import subprocess
import sys

import pytest

from tripatrol.link.framing import encode_frame
from tripatrol.logs.capture import END_CLOSED, Capture
from tripatrol.logs.mcapio import LogWriter, read_log, read_raw_records
from tripatrol.protocol import load
from tripatrol.replay.run import replay
from tripatrol.replay.tape import RecordLog, read_records, read_tape, robots_in

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FIXTURE = os.path.join(ROOT, "tests", "replay", "hardware16-lfv-e", "robot-3.mcap")


def test_bench_replay_section_prints_its_line():
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "bench.py"), "--quick",
                           "--section", "replay", "--replay-rounds", "60"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "replay, file to verdict" in out and "replay loop alone" in out
    line = [l for l in out.splitlines() if l.startswith("replay speed: ")]
    assert len(line) == 1 and "rounds/s from the file" in line[0] and "robot-rounds/s" in line[0]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    from tripatrol.env import resolve
    from tripatrol.sim.emulator import run_emulated
    d = tmp_path_factory.mktemp("rec")
    run_emulated(resolve("paper193"), "lfv-e", robots=3, rounds=600, move_rounds=1, record=str(d),
                 record_robots=[90], snap_period=40)
    return str(d / "robot-90.mcap")


def _same_tapes(path):
    """The fast and the read_log tapes of every robot of `path` (equal)."""
    log = read_log(path)
    fast = read_records(path)
    assert isinstance(fast, RecordLog)
    assert read_raw_records(path)[0] == [(r.t, r.raw) for r in log.records]
    assert robots_in(fast) == robots_in(log) == robots_in(path)
    tapes = []
    for robot in robots_in(log):
        a, b = read_tape(fast, robot), read_tape(log, robot)
        assert [(r.round, r.msgs, r.moved, r.events, r.output, r.complete, r.t) for r in a.rounds] == \
               [(r.round, r.msgs, r.moved, r.events, r.output, r.complete, r.t) for r in b.rounds]
        assert a.snapshots == b.snapshots
        assert (a.hello, a.events_logged, a.gaps, a.broken_snapshots) == \
               (b.hello, b.events_logged, b.gaps, b.broken_snapshots)
        assert a == b and read_tape(path, robot) == b
        tapes.append((a, b))
    return tapes


def test_fast_tape_is_read_logs_tape_on_a_recording(recorded):
    ((fast, slow),) = _same_tapes(recorded)
    assert len(fast.rounds) >= 250 and len(fast.snapshots) >= 5 and fast.events_logged
    a, b = replay(fast), replay(slow)
    assert a.identical and a == b


def test_fast_tape_is_read_logs_tape_on_the_hardware16_fixture():
    ((fast, _),) = _same_tapes(FIXTURE)
    assert replay(fast).identical


def test_fast_tape_on_a_cut_file(recorded, tmp_path):
    data = open(recorded, "rb").read()
    for frac in (0.3, 0.77):
        cut = tmp_path / f"cut-{frac}.mcap"
        cut.write_bytes(data[:int(len(data) * frac)])
        assert read_log(str(cut)).truncated
        _same_tapes(str(cut))


def _middle_chunk(data: bytes) -> int:
    """A byte inside the data of the middle one of the file's chunk
    records (neither the first nor the last: records are lost between
    records kept)."""
    import struct
    at, chunks = 8, []  # past the magic
    while at + 9 <= len(data):
        op, length = struct.unpack_from("<BQ", data, at)
        if op == 0x06:  # a chunk
            chunks.append(at + 9 + length // 2)
        at += 9 + length
    assert len(chunks) >= 3, "the recording is too short to lose a chunk in its middle"
    return chunks[len(chunks) // 2]


def test_fast_tape_on_a_damaged_chunk(recorded, tmp_path):
    data = bytearray(open(recorded, "rb").read())
    at = _middle_chunk(bytes(data))
    data[at] ^= 0xFF
    bad = tmp_path / "damaged.mcap"
    bad.write_bytes(bytes(data))
    assert read_log(str(bad)).damaged
    ((fast, _),) = _same_tapes(str(bad))
    assert fast.gaps >= 1 or any(not r.complete for r in fast.rounds)


def test_fast_tape_with_lost_and_malformed_records(recorded, tmp_path):
    """Records dropped (sequence gaps) and made malformed (skipped, their
    round still counting), as a damaged link leaves them."""
    proto = load()
    dst = str(tmp_path / "gappy.mcap")
    cap = Capture(LogWriter(dst, proto, "test rewrite"), proto)
    for k, rec in enumerate(read_log(recorded).records):
        raw = rec.raw
        if k % 97 == 13:
            continue  # lost
        if k % 89 == 7:
            raw = raw + b"\x00"  # one byte too long: malformed
        cap.feed_bytes(encode_frame(raw), rec.t)
    cap.finish(END_CLOSED)
    ((fast, _),) = _same_tapes(dst)
    assert fast.gaps > 0


def test_a_file_of_another_description_is_read_by_read_log(recorded, tmp_path):
    """A log carrying another records.json than this host's is decoded by
    the description it carries (read_log), not read the fast way."""
    import copy
    proto = load()
    docs = copy.deepcopy(proto.docs)
    docs[proto.file]["doc"] = str(docs[proto.file].get("doc", "")) + " (changed)"
    other = load(docs=docs)
    dst = str(tmp_path / "other.mcap")
    w = LogWriter(dst, other, "test other description")
    cap = Capture(w, other)
    for rec in read_log(recorded).records:
        cap.feed_bytes(encode_frame(rec.raw), rec.t)
    cap.finish(END_CLOSED)
    log = read_records(dst)
    assert not isinstance(log, RecordLog)
    assert read_tape(log, 90) == read_tape(read_log(dst), 90) == read_tape(dst, 90)
