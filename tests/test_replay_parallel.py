"""`tripatrol replay DIR` on several processes says what it said on one:
the same verdicts, the same first divergence, the same incomplete logs
and the same exit status, whichever scheduler runs the files (the
default process pool, --scheduler serial, a dask LocalCluster); and what
the fast path (raw records, the tape grouped and replayed in C) says
equals what replaying each file read by read_log says."""
from __future__ import annotations

import json
import os
import shutil

import pytest

from tripatrol import engine
from tripatrol.cli import main
from tripatrol.link.framing import encode_frame
from tripatrol.logs.capture import END_CLOSED, Capture
from tripatrol.logs.mcapio import LogWriter, read_log
from tripatrol.logs.records import end_marker
from tripatrol.protocol import load

ROBOTS = [17, 42, 90, 101, 65533, 65534]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    from tripatrol.env import resolve
    from tripatrol.sim.emulator import run_emulated
    d = tmp_path_factory.mktemp("par") / "run"
    run_emulated(resolve("paper193"), "lfv-e", robots=2, rounds=250, move_rounds=1, loss=0.03, seed=5,
                 snap_period=50, record=str(d), record_robots=ROBOTS)
    return d


def _replay(capsys, *argv):
    rc = main(["replay", *map(str, argv), "--json"])
    out, err = capsys.readouterr()
    return rc, json.loads(out) if out.strip().startswith("{") else out, err


def _all_ways(capsys, where, *extra, dask=False):
    """The replay of `where` on the default pool and on one process: the
    same exit status, JSON and warnings; returned once."""
    runs = [_replay(capsys, where, *extra), _replay(capsys, where, *extra, "--scheduler", "serial")]
    if dask:
        runs.append(_replay(capsys, where, *extra, "--scheduler", "local:1"))
    for r in runs[1:]:
        assert r == runs[0]
    return runs[0]


def _copy(run_dir, tmp_path) -> str:
    d = tmp_path / "run"
    shutil.copytree(run_dir, d)
    return d


def _rewrite(path, change):
    """The file's records again, each through change(raw) (None: dropped),
    with its run and its end marker: a file as a capture writes it."""
    proto = load()
    log = read_log(str(path))
    rid = int(log.capture["robot"])
    os.unlink(path)
    cap = Capture(LogWriter(str(path), proto, "test rewrite", run=log.metadata["tripatrol.run"]), proto)
    kept = 0
    for rec in log.records:
        raw = change(rec.raw)
        if raw is not None:
            cap.feed_bytes(encode_frame(raw), rec.t)
            kept += 1
    last = log.records[-1]
    cap.feed_bytes(encode_frame(end_marker(proto, rid, last.round16, (last.seq + 1) & 0xFF, log.ends[rid])),
                   last.t)
    cap.finish(END_CLOSED)


def test_a_clean_run_the_same_on_every_scheduler_and_the_decoded_path(run_dir, capsys):
    rc, d, err = _all_ways(capsys, run_dir, "--env", "paper193", dask=True)
    assert rc == 0 and d["verdict"] == "identical" and err == ""
    assert sorted(v["robot"] for v in d["robots"]) == ROBOTS
    assert d["experiment"]["max_refresh"] > 0 and len(d["experiment"]["patrollers"]) == 2
    # the decoded path: read_log, Round objects, the tape packed for C from them
    from tripatrol.testing.logs import log_files, replay_files
    slow = replay_files(log_files(str(run_dir)), read=read_log)
    assert sorted((v.to_dict() for v in slow), key=lambda v: v["robot"]) == d["robots"]


def test_a_what_if_the_same_on_every_scheduler(run_dir, capsys):
    rc, d, _ = _all_ways(capsys, run_dir, "--policy", "lrv-v")
    assert rc == 1 and d["verdict"] == "diverges"
    differs = [v for v in d["robots"] if v["verdict"] == "differs"]
    assert differs and all(v["differing_rounds"] >= 1 and v["first_divergence"] for v in differs)


def test_a_divergence_the_same_on_every_scheduler(run_dir, tmp_path, capsys):
    d = _copy(run_dir, tmp_path)
    seen = {"n": 0}

    def change(raw):  # the 150th OUTPUT's events CRC changed
        if raw[0] == 8:
            seen["n"] += 1
            if seen["n"] == 150:
                return raw[:-1] + bytes([raw[-1] ^ 0x5A])
        return raw
    _rewrite(d / "robot-42.mcap", change)
    rc, out, err = _all_ways(capsys, d)
    assert rc == 1 and out["verdict"] == "diverges"
    bad = [v for v in out["robots"] if not v["identical"]]
    assert [v["robot"] for v in bad] == [42]
    dv = bad[0]["first_divergence"]
    assert dv["round"] == bad[0]["first_round"] + 149 - _rounds_before_snapshot(d / "robot-42.mcap")
    assert dv["what"] == ["the OUTPUT records differ"] and len(dv["context"]) == 3
    assert dv["expected"]["output"]["events_crc"] != dv["got"]["output"]["events_crc"]


def _rounds_before_snapshot(path) -> int:
    from tripatrol.replay.tape import read_records, read_tape
    tape = read_tape(read_records(str(path)))
    return tape.snapshots[0].index


def test_incomplete_logs_the_same_on_every_scheduler(run_dir, tmp_path, capsys):
    d = _copy(run_dir, tmp_path)
    data = (d / "robot-90.mcap").read_bytes()
    (d / "robot-90.mcap").write_bytes(data[:int(len(data) * 0.6)])
    _rewrite(d / "robot-65534.mcap", lambda raw: None if raw[0] == 2 and raw[5] % 50 == 7 else raw)
    rc, out, err = _all_ways(capsys, d, "--env", "paper193")
    assert rc == 3 and out["verdict"] == "incomplete" and out["complete"] is False
    cut = {v["robot"]: v for v in out["robots"] if not v["complete"]}
    assert sorted(cut) == [90, 65534] and all(v["identical"] for v in out["robots"])
    assert "the file ends early" in "; ".join(cut[90]["incomplete"])
    assert "records lost" in "; ".join(cut[65534]["incomplete"])
    assert err.count("warning") == 2
    assert any("incomplete logs" in n for n in out["experiment"]["notes"])
    rc = main(["replay", str(d), "--scheduler", "serial"])
    text = capsys.readouterr().out
    assert rc == 3 and "2 logs INCOMPLETE (robots 90, 65534): no verdict on the whole recording" in text


def test_the_first_failing_file_is_the_error_on_every_scheduler(run_dir, tmp_path, capsys):
    d = _copy(run_dir, tmp_path)
    # no black box in two files: the first of them (in file order) is named
    for rid in (17, 101):
        _rewrite(d / f"robot-{rid}.mcap", lambda raw: None if raw[0] in (7, 8, 9) else raw)
    errs = []
    for extra in ((), ("--scheduler", "serial")):
        rc = main(["replay", str(d), *extra])
        out, err = capsys.readouterr()
        assert rc == 2 and "Traceback" not in err
        errs.append(err)
    assert errs[0] == errs[1] and "robot-17.mcap" in errs[0] and "no black-box records" in errs[0]


def _square(x):
    return x * x


def _boom(x):
    raise ValueError(f"task {x} refused")


def test_the_engine_process_pool():
    tasks = [engine.Task(k, _square, (k,), cost=k) for k in range(20)]
    with engine.open_pool(engine.Scheduler("processes", 2)) as pool:
        got = {o.task.key: o.value for o in pool.run(tasks)}
        assert pool.workers == 2
    assert got == {k: k * k for k in range(20)}
    with engine.open_pool(engine.Scheduler("processes", 2)) as pool:
        outs = list(pool.run([engine.Task("ok", _square, (3,)), engine.Task("bad", _boom, (7,))]))
    by = {o.task.key: o for o in outs}
    assert by["ok"].ok and by["ok"].value == 9
    assert not by["bad"].ok and isinstance(by["bad"].error, ValueError) and "task 7 refused" in str(by["bad"].error)
    assert str(engine.Scheduler("processes", 2)) == "processes:2"
