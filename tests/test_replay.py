"""`tripatrol replay`: a recorded robot re-run through the C core, as its
users run it: identical on a faithful recording, the first divergence on a
changed one, refused when it is not what it claims, what-if under another
policy."""
import json
import os
import re

import pytest

from helpers.clirun import run_main
from tripatrol.cli import main
from tripatrol.link.framing import encode_frame
from tripatrol.logs.capture import END_CLOSED, Capture
from tripatrol.logs.mcapio import LogWriter, read_log
from tripatrol.protocol import load
from tripatrol.replay import read_tape, replay

HERE = os.path.dirname(os.path.abspath(__file__))
FILE = os.path.join(HERE, "replay", "hardware16-lfv-e", "robot-3.mcap")


def _rewrite(src, dst, change):
    """dst: src's records, each passed through change(raw) -> raw (or None: dropped)."""
    proto = load()
    cap = Capture(LogWriter(dst, proto, "test rewrite"), proto)
    for rec in read_log(src).records:
        raw = change(rec.raw)
        if raw is not None:
            cap.feed_bytes(encode_frame(raw), rec.t)
    cap.finish(END_CLOSED)


def test_a_faithful_recording_replays_identical(capsys):
    rc, out, err = run_main(["replay", FILE], capsys)
    assert rc == 0 and err == ""
    tape = read_tape(read_log(FILE))
    assert out.strip() == (f"replayed {len(tape.rounds)} rounds of robot 3: identical "
                           f"({tape.rounds[0].round}..{tape.rounds[-1].round})")


def test_json(capsys):
    rc, out, _ = run_main(["replay", FILE, "--json", "--from", "100", "--to", "150"], capsys)
    d = json.loads(out)
    assert rc == 0 and d["robot"] == 3 and d["identical"] is True
    assert d["rounds"] == 51 and d["first_round"] == 100 and d["last_round"] == 150


def test_from_starts_at_the_snapshot_before_it():
    tape = read_tape(read_log(FILE))
    snaps = [s.round for s in tape.snapshots]
    assert len(snaps) >= 3 and snaps[0] == tape.rounds[0].round
    start = snaps[2] + 7
    assert tape.snapshot_at(start).round == snaps[2]
    v = replay(tape, start=start)
    assert v.identical and v.first_round == start and v.last_round == tape.rounds[-1].round


def test_a_changed_output_is_the_first_divergence(tmp_path, capsys):
    proto = load()
    out_code = proto.message("output").code
    target = {"round": None}

    def change(raw):
        # the 40th OUTPUT record: its IR beacon's CRC changed
        if raw[0] == out_code:
            target["n"] = target.get("n", 0) + 1
            if target["n"] == 40:
                d = proto.decode(raw)
                target["round"] = d.header["round"]
                v = dict(d.values)
                v["ir_crc"] ^= 0x0101
                return proto.encode("output", {**d.header, **v})
        return raw
    bad = str(tmp_path / "bad.mcap")
    _rewrite(FILE, bad, change)
    rc, out, err = run_main(["replay", bad], capsys)
    assert rc == 1 and err == ""
    lines = out.splitlines()
    assert lines[0].endswith(f"diverges at round {target['round']}")
    m = re.match(r"IR beacon: expected (\d+) bytes \(crc 0x([0-9a-f]{4})\), got \1 bytes \(crc 0x([0-9a-f]{4})\)$",
                 lines[1].strip())
    assert m and int(m.group(2), 16) ^ int(m.group(3), 16) == 0x0101, lines[1]
    assert "the rounds before, as recorded:" in out
    rc, out, _ = run_main(["replay", bad, "--json"], capsys)
    d = json.loads(out)
    assert rc == 1 and d["identical"] is False and d["first_divergence"]["round"] == target["round"]


def test_firmware_of_another_protocol_is_refused(tmp_path, capsys):
    proto = load()
    hello = proto.message("hello").code

    def change(raw):
        if raw[0] == hello:
            d = proto.decode(raw)
            return proto.encode("hello", {**d.header, **d.values, "hash": d.values["hash"] ^ 1})
        return raw
    other = str(tmp_path / "other.mcap")
    _rewrite(FILE, other, change)
    rc, out, err = run_main(["replay", other], capsys)
    assert rc == 2 and out == ""
    assert err.startswith("tripatrol: error: ") and "runs firmware of protocol 0x" in err
    assert len(err.strip().splitlines()) == 1


def test_a_log_without_a_black_box_says_so(tmp_path, capsys):
    proto = load()
    bbox = {proto.message(n).code for n in ("input", "output", "snap")}
    plain = str(tmp_path / "plain.mcap")
    _rewrite(FILE, plain, lambda raw: None if raw[0] in bbox else raw)
    rc, out, err = run_main(["replay", plain], capsys)
    assert rc == 2 and "no black-box records" in err and len(err.strip().splitlines()) == 1


def test_lost_snapshot_parts_leave_no_snapshot_to_start_from(tmp_path, capsys):
    proto = load()
    snap = proto.message("snap").code
    cut = str(tmp_path / "cut.mcap")
    _rewrite(FILE, cut, lambda raw: None if raw[0] == snap and proto.decode(raw).values["part"] == 1 else raw)
    rc, out, err = run_main(["replay", cut], capsys)
    assert rc == 2 and "has no complete snapshot" in err


@pytest.mark.parametrize("argv, msg", [
    (["--from", "50", "--to", "10"], "--to 10 is before --from 50"),
    (["--robot", "7"], "no black-box records of robot 7"),
])
def test_bad_arguments(capsys, argv, msg):
    rc, out, err = run_main(["replay", FILE, *argv], capsys)
    assert rc == 2 and msg in err


def test_what_if_another_policy(capsys):
    rc, out, _ = run_main(["replay", FILE, "--policy", "lrv-v"], capsys)
    assert rc == 1
    assert out.startswith("what-if policy lrv-v: robot 3 goes differently in ")
    assert "decision" in out
    rc, out, _ = run_main(["replay", FILE, "--policy", "lfv-e"], capsys)  # the policy it ran: the same
    assert rc == 0 and "decides the same in all" in out


def test_an_emulated_experiment_recorded_and_replayed(tmp_path, capsys):
    rec = str(tmp_path / "rec")
    assert main(["sim", "--env", "hardware16", "--emulate", "--policy", "lrv-v", "--robots", "1",
                 "--rounds", "120", "--move-rounds", "2", "--record", rec, "--record-robots", "0-3,65534"]) == 0
    capsys.readouterr()
    assert sorted(os.listdir(rec)) == sorted(f"robot-{i}.mcap" for i in (0, 1, 2, 3, 65534))
    rc, out, _ = run_main(["replay", rec], capsys)
    assert rc == 0 and "\n5 of 5 robots identical\n" in out
    rc, out, _ = run_main(["replay", rec, "--json"], capsys)
    d = json.loads(out)
    assert d["identical"] and sorted(r["robot"] for r in d["robots"]) == [0, 1, 2, 3, 65534]
    # the files are what a lab capture writes: log stats reads them as complete
    assert main(["log", "stats", os.path.join(rec, "robot-2.mcap")]) == 0
    stats = capsys.readouterr().out
    assert re.search(r"^complete\s+yes$", stats, re.M), stats
    assert re.search(r"^lost\s+0\b", stats, re.M), stats


def test_record_arguments(capsys):
    for argv, msg in [(["--record-robots", "1"], "go with --record DIR"),
                      (["--record", "x", "--record-robots", "99"], "no robot has id 99"),
                      (["--record", "x", "--record-robots", "a-b"], "is not a robot id")]:
        rc = main(["sim", "--env", "hardware16", "--emulate", "--policy", "lrv-v", "--robots", "1",
                   "--rounds", "10", "--move-rounds", "2", *argv])
        err = capsys.readouterr().err
        assert rc == 2 and msg in err, (argv, err)


def test_the_experiment_from_its_logs_equals_the_emulators(tmp_path):
    # synchronous rounds: the logs' clock is the emulator's, so the
    # reconstruction must give exactly its visits and refresh times
    from tripatrol.env import resolve
    from tripatrol.replay.experiment import reconstruct
    from tripatrol.sim.emulator import run_emulated
    env = resolve("hardware16")
    rec = str(tmp_path / "rec")
    res = run_emulated(env, "lfv-e", robots=2, rounds=260, move_rounds=2, record=rec, add=[(130, 1)],
                       record_robots=[65532, 65533, 65534, 4])
    tapes = []
    for f in sorted(os.listdir(rec)):
        log = read_log(os.path.join(rec, f))
        tapes.append(read_tape(log))
    ex = reconstruct(tapes, n=env.n, window=res.window)
    assert sorted(x for tr in ex.patrollers.values() for x in tr) == \
        sorted((int(t), int(tri)) for t, _, tri in res.arrivals)
    assert ex.max_refresh == res.max_refresh and ex.mean_refresh == res.mean_refresh
    assert ex.per_triangle_max_refresh.tolist() == res.per_vertex_max_refresh.tolist()
    assert ex.visits.tolist() == res.visits.tolist()
    assert len(ex.patrollers) == 3


def test_replay_dir_prints_the_experiment_and_draws_it(tmp_path, capsys):
    d = os.path.join(HERE, "replay", "hardware16-lfv-e")
    png = str(tmp_path / "heat.png")
    rc, out, err = run_main(["replay", d, "--env", "hardware16", "-o", png], capsys)
    assert rc == 0 and err == ""
    assert "the experiment, from the logs: 1 patroller, " in out
    assert re.search(r"max refresh \d+ rounds, mean [\d.]+ rounds, over \(0, \d+\]", out)
    with open(png, "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    rc, out, err = run_main(["replay", d, "-o", png], capsys)
    assert rc == 2 and "give its environment with --env" in err
    rc, out, err = run_main(["replay", FILE, "--env", "hardware16"], capsys)
    assert rc == 2 and "for a directory" in err
    rc, out, _ = run_main(["replay", d, "--json", "--env", "hardware16"], capsys)
    exp = json.loads(out)["experiment"]
    assert exp["triangles"] == 19 and len(exp["per_triangle_max_refresh"]) == 19


def test_what_if_another_setting(capsys):
    kill = os.path.join(HERE, "replay", "hardware16-random-kill", "robot-4.mcap")
    rc, out, _ = run_main(["replay", kill, "--set", "nbr_timeout=6"], capsys)
    # robot 5 falls silent: with a longer timeout robot 4 notices it later
    assert rc == 1 and out.startswith("what-if nbr_timeout=6: robot 4 goes differently in ")
    from tripatrol._core import ffi, lib
    snap = read_tape(read_log(kill)).snapshots[0].data
    node = ffi.new("tp_node *")
    assert lib.tp_snap_decode(node, snap, len(snap)) == 0
    rc, out, _ = run_main(["replay", kill, "--set", f"nbr_timeout={node.cfg.nbr_timeout}"], capsys)  # what it ran with
    assert rc == 0 and "decides the same in all" in out
    for bad, msg in [("nbr_timeout=0", "must be at least 1"), ("bogus=1", "not a setting of the node"),
                     ("backoff=256", "out of range 0..255"), ("backoff", "give KEY=VALUE")]:
        rc, out, err = run_main(["replay", kill, "--set", bad], capsys)
        assert rc == 2 and msg in err, (bad, err)
