"""Recording at emulator speed (tripatrol.sim.record, host/csrc/recorder.c,
tripatrol.logs.chunkfile): the files hold what the capture path wrote
before, record for record, and every reader reads them.

The reference is the recorder as it was: each recorded robot's logger
emptied in Python every round and fed, framed, through the capture path a
serial port takes (`Capture` on a `LogWriter`: deframed, decoded, written
with the decoded copies).  The same seeded runs recorded both ways must
give the same /records messages (bytes, order, times, sequence numbers),
the same end markers and summaries, the same `log stats` and the same
tapes and verdicts; the new files lack only the decoded copies
(/log/<type>) and the frames (/raw/serial)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from helpers.clirun import ROOT, cli, run_main
from tripatrol.env import resolve
from tripatrol.logs.analyze import stats
from tripatrol.logs.mcapio import iter_mcap, read_log, read_raw
from tripatrol.replay.run import replay
from tripatrol.replay.tape import read_records, read_tape
from tripatrol.sim import record as record_mod
from tripatrol.sim.emulator import run_emulated


class CaptureRecorders(record_mod.Recorders):
    """The recorder before recorder.c: the emulated robots through the
    capture path (a RobotLogger emptied in Python each round, framed,
    Capture on a LogWriter)."""

    def _open_chunks(self) -> None:
        from tripatrol.logs.capture import Capture
        from tripatrol.logs.mcapio import LogWriter
        for e in self.live:
            path = e.file.path
            e.file.close()  # the ChunkFile opened for it: replaced
            os.unlink(path)
            e.cap = Capture(LogWriter(path, self.proto, e.file.source,
                                      extra={"robot": e.rid, "emulated": "yes"}, run=self.run), self.proto)
            e.sent = 0
        self.old = list(self.live)
        self.live = []

    def before_round(self) -> None:
        for e in self.old:
            if self.world.w.bots[e.i].alive:
                e.lg.snapshot_if_due(record_mod.ffi.addressof(self.world.w.nodes[e.i]))

    def after_round(self) -> None:
        from tripatrol.link.framing import encode_frame
        t = self._now()
        for e in self.old:
            e.lg.end_round(record_mod.ffi.addressof(self.world.w.nodes[e.i]))
            recs = e.lg.take()
            if recs:
                e.cap.feed_bytes(b"".join(encode_frame(r) for r in recs), t)
                e.sent += len(recs)

    def paths(self):
        return {e.rid: e.cap.writer.path for e in self.old}

    def __bool__(self) -> bool:
        return bool(getattr(self, "old", None))

    def close(self) -> None:
        from tripatrol.link.framing import encode_frame
        from tripatrol.logs.capture import END_CLOSED
        from tripatrol.logs.records import end_marker
        t = self._now()
        for e in getattr(self, "old", []):
            self.world.detach_logger(e.i)
            rest = e.lg.take()
            end = end_marker(self.proto, e.rid, int(self.world.w.nodes[e.i].now), int(e.lg.ptr.seq),
                             e.sent + len(rest))
            e.cap.feed_bytes(b"".join(encode_frame(r) for r in rest + [end]), t)
            e.cap.finish(END_CLOSED)
        self.old = []
        super().close()


def _recorded(tmp_path, name, recorders, monkeypatch, env, policy, **kw) -> dict:
    monkeypatch.setattr(record_mod, "Recorders", recorders)
    res = run_emulated(resolve(env), policy, record=str(tmp_path / name), **kw)
    monkeypatch.undo()
    return res.recorded


def _records(path):
    """/records as (time since the first record, MCAP sequence, bytes)."""
    channels, out = {}, []
    for kind, r in iter_mcap(path):
        if kind == "channel":
            channels[r.id] = r.topic
        elif kind == "message" and channels[r.channel_id] == "/records":
            out.append((r.log_time, r.publish_time, r.sequence, bytes(r.data)))
    t0 = out[0][0]
    return [(t - t0, p - t0, s, b) for t, p, s, b in out]


def _topics(path) -> set:
    return {r.topic for kind, r in iter_mcap(path) if kind == "channel"}


def _stats(path) -> dict:
    s = stats(read_log(path))
    for k in ("file", "raw_bytes", "start_time", "source"):
        s.pop(k)
    return s


RUNS = {
    "paper193-loss-async": ("paper193", "lrv-v", dict(robots=2, rounds=200, move_rounds=1, loss=0.05,
                                                      async_rounds=True, snap_period=7, seed=2,
                                                      record_robots=[90, 3, 65533, 65534])),
    "hardware16-random-kill": ("hardware16", "random", dict(robots=2, rounds=160, move_rounds=2, seed=3,
                                                            kill=[(80, "robot", 4)],
                                                            record_robots=[0, 4, 5, 65533, 65534])),
}


@pytest.mark.parametrize("run, small_chunks", [("paper193-loss-async", False), ("paper193-loss-async", True),
                                               ("hardware16-random-kill", True)])
def test_files_hold_what_the_capture_path_wrote(tmp_path, monkeypatch, run, small_chunks):
    env, policy, kw = RUNS[run]
    if small_chunks:  # many chunks, and rounds that find their chunk without room
        monkeypatch.setattr(record_mod, "CHUNK_BYTES", 2048)
        monkeypatch.setattr(record_mod, "MIN_CHUNK_BYTES", 2048)
    old = _recorded(tmp_path, "old", CaptureRecorders, monkeypatch, env, policy, **kw)
    if small_chunks:
        monkeypatch.setattr(record_mod, "CHUNK_BYTES", 2048)
        monkeypatch.setattr(record_mod, "MIN_CHUNK_BYTES", 2048)
    new = _recorded(tmp_path, "new", record_mod.Recorders, monkeypatch, env, policy, **kw)
    assert sorted(old) == sorted(new) and len(new) >= 4
    for rid in old:
        a, b = old[rid], new[rid]
        assert _records(a) == _records(b), rid
        ra, rb = read_raw(a), read_raw(b)
        assert ra.ends == rb.ends == {rid: len(ra.records)}
        assert not ra.truncation and not rb.truncation and ra.damaged == rb.damaged == 0
        sa, sb = (dict(r.metadata["tripatrol.summary"]) for r in (ra, rb))
        sa.pop("end_time_ns"), sb.pop("end_time_ns")
        assert sa == sb
        ca, cb = (dict(r.metadata["tripatrol.capture"]) for r in (ra, rb))
        for k in ("start_time", "start_time_ns"):
            ca.pop(k), cb.pop(k)
        assert ca == cb
        assert ra.metadata["tripatrol.run"].keys() == rb.metadata["tripatrol.run"].keys()
        assert _stats(a) == _stats(b)
        ta, tb = read_tape(read_records(a), rid), read_tape(read_records(b), rid)
        assert [(r.round, r.msgs, r.moved, r.events, r.output, r.complete) for r in ta.rounds] == \
               [(r.round, r.msgs, r.moved, r.events, r.output, r.complete) for r in tb.rounds]
        assert ta.snapshots == tb.snapshots and ta.incomplete == tb.incomplete == []
        va, vb = replay(ta), replay(tb)
        assert va.identical and vb.identical and va.rounds == vb.rounds
        # all but the copies a reader makes from /records
        assert _topics(a) - _topics(b) == {"/raw/serial"} | {t for t in _topics(a) if t.startswith("/log/")}
        assert _topics(b) == {"/records", "/capture/end", "/capture/status"}
        assert os.path.getsize(b) < 0.7 * os.path.getsize(a)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("rec") / "run"
    r = cli("sim", "--env", "hardware16", "--emulate", "--policy", "lfv-e", "--robots", "1", "--rounds",
            "300", "--move-rounds", "2", "--snap-period", "40", "--record", str(d), "--record-robots",
            "2,3,65534")
    assert r.returncode == 0, r.stderr
    return d


def test_every_reader_reads_the_new_files(run_dir, capsys):
    from mcap.reader import make_reader
    files = sorted(os.listdir(run_dir))
    assert files == ["robot-2.mcap", "robot-3.mcap", "robot-65534.mcap"]
    for f in files:
        path = str(run_dir / f)
        log = read_log(path)
        n = len(log.records)
        with open(path, "rb") as fh:  # the mcap library, through the summary and the indexes
            reader = make_reader(fh)
            summary = reader.get_summary()
            got = [(ch.topic, m.log_time, bytes(m.data)) for _, ch, m in reader.iter_messages()]
        assert summary.statistics.message_count == n + 2  # and the end marker, the status
        assert [(t, d) for topic, t, d in got if topic == "/records"] == [(r.t, r.raw) for r in log.records]
        assert sum(ci.uncompressed_size for ci in summary.chunk_indexes) > 0
        assert {c.topic for c in summary.channels.values()} == {"/records", "/capture/end", "/capture/status"}
        rc, out, err = run_main(["log", "stats", path, "--json"], capsys)
        assert rc == 0, err
        s = json.loads(out)
        assert s["complete"] is True and s["records"] == n and s["lost"] == 0 and s["ended"] == [int(f[6:-5])]
        rc, out, err = run_main(["log", "show", path, "--type", "output", "--from", "10", "--to", "12"], capsys)
        assert rc == 0 and out.count("output") == 3, out + err
        jsonl = str(run_dir.parent / f"{f}.jsonl")
        rc, out, err = run_main(["log", "export", path, "--jsonl", "-o", jsonl], capsys)
        assert rc == 0, err
        with open(jsonl) as fh:
            assert [json.loads(line)["seq"] for line in fh] == [r.seq for r in log.records]
    rc, out, err = run_main(["replay", str(run_dir), "--env", "hardware16"], capsys)
    assert rc == 0 and "3 of 3 robots identical" in out, out + err


def test_the_pytest_plugin_reads_the_new_files(run_dir):
    from tripatrol.testing import assert_replay_identical
    verdicts = assert_replay_identical(str(run_dir))
    assert sorted(v.robot for v in verdicts) == [2, 3, 65534] and all(v.complete for v in verdicts)


def test_a_killed_recording_keeps_what_it_wrote(tmp_path):
    """SIGKILL in the middle of a long recording: the files hold whole
    chunks up to the last flush, which read as a cut file."""
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "tripatrol", "sim", "--env", "paper193", "--emulate",
                             "--policy", "lfv-e", "--robots", "3", "--rounds", "2000000", "--move-rounds", "1",
                             "--record", str(out), "--record-robots", "90,65534"],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        path = out / "robot-90.mcap"
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and (not path.exists() or path.stat().st_size < 100_000):
            time.sleep(0.05)
        assert path.exists() and path.stat().st_size >= 100_000, "the recording wrote too little"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(30)
    log = read_log(str(path))
    assert log.truncated and len(log.records) > 500 and not log.damaged
    s = stats(log)
    assert s["complete"] is False and "the file ends early" in s["incomplete"]
    r = cli("replay", str(path), "--json")
    assert r.returncode == 3, r.stdout + r.stderr
    d = json.loads(r.stdout)
    assert d["verdict"] == "incomplete" and d["identical"] is True and d["rounds"] > 100
