"""No clean verdict from an incomplete input, no verdict from a mix.

Every command that reports a verdict on a log is given an incomplete one
(cut at many places, records dropped, no end of stream) and must not give
the clean verdict: `replay FILE` and `replay DIR` exit 3 ("identical as far
as the log goes"), say so on stderr and in --json, and DIR's last line does
not read as a clean one; `log stats` says "complete no" and neither it nor
`log show` crashes.  A directory that mixes two runs' recordings, or
--env of another environment, is refused in one line naming them; so are
--from past the end and a reversed --window."""
from __future__ import annotations

import json
import os
import shutil

import pytest

from helpers.clirun import run_main
from tripatrol.cli import main
from tripatrol.link.framing import encode_frame
from tripatrol.logs.capture import Capture
from tripatrol.logs.mcapio import LogWriter, read_log
from tripatrol.protocol import load

HERE = os.path.dirname(os.path.abspath(__file__))
RUN = os.path.join(HERE, "replay", "hardware16-lfv-e")
FILE = os.path.join(RUN, "robot-3.mcap")
OTHER_RUN = os.path.join(HERE, "replay", "hardware16-random-kill")


def _one_error(rc, err, *words):
    assert rc == 2, (rc, err)
    lines = [x for x in err.splitlines() if x.startswith("tripatrol: error: ")]
    assert len(lines) == 1 and "Traceback" not in err, err
    for w in words:
        assert w in lines[0], (w, err)


def _cuts(size: int) -> list:
    return sorted({size * k // 23 for k in range(1, 23)} | {size - 1, size - 50, size - 300})


@pytest.mark.parametrize("at", _cuts(os.path.getsize(FILE)))
def test_replay_of_a_cut_file_is_never_a_clean_verdict(tmp_path, capsys, at):
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(open(FILE, "rb").read()[:at])
    rc, out, err = run_main(["replay", str(cut), "--json"], capsys)
    assert rc in (2, 3), (rc, out, err)  # too short for a snapshot: an error; else incomplete
    assert "Traceback" not in err
    if rc == 3:
        d = json.loads(out)
        assert d["complete"] is False and d["verdict"] == "incomplete" and d["incomplete"]
        assert "incomplete" in err and "the file ends early" in err
        rc, out, err = run_main(["replay", str(cut)], capsys)
        assert rc == 3 and "INCOMPLETE" in out and "identical (" in out
    # log stats agrees, and neither it nor show crashes
    rc, out, err = run_main(["log", "stats", str(cut), "--json"], capsys)
    assert rc == 0 and json.loads(out)["complete"] is False, err
    rc, out, err = run_main(["log", "stats", str(cut)], capsys)
    assert rc == 0 and "complete       no" in out and "Traceback" not in err
    assert run_main(["log", "show", str(cut)], capsys)[0] == 0


def _rewrite(dst, change=lambda k, raw: raw, end=True):
    """FILE's records into dst, each through change(k, raw) (None: dropped);
    with `end`, the stream's end marker too (as the recorder writes it)."""
    proto = load()
    log = read_log(FILE)
    cap = Capture(LogWriter(str(dst), proto, "test rewrite"), proto)
    for k, rec in enumerate(log.records):
        raw = change(k, rec.raw)
        if raw is not None:
            cap.feed_bytes(encode_frame(raw), rec.t)
    if end:
        from tripatrol.logs.records import end_marker
        last = log.records[-1]
        cap.feed_bytes(encode_frame(end_marker(proto, 3, last.round16, (last.seq + 1) & 0xFF,
                                               log.ends[3])), last.t)
    cap.finish("closed by the other end" if end else "stopped")


def test_the_rewrite_itself_is_clean(tmp_path, capsys):
    _rewrite(tmp_path / "same.mcap")
    rc, out, err = run_main(["replay", str(tmp_path / "same.mcap")], capsys)
    assert rc == 0 and err == "" and "INCOMPLETE" not in out


@pytest.mark.parametrize("what, change, end, says", [
    ("records dropped", lambda k, raw: None if k in (5, 300, 301) else raw, True, "records lost"),
    ("the tail dropped", lambda k, raw: raw if k < 400 else None, True, "records lost"),
    ("no end of stream", lambda k, raw: raw, False, "the end of the stream was not seen"),
])
def test_replay_of_an_incomplete_log_exits_3(tmp_path, capsys, what, change, end, says):
    p = tmp_path / "r.mcap"
    _rewrite(p, change, end)
    rc, out, err = run_main(["replay", str(p), "--json"], capsys)
    d = json.loads(out)
    assert rc in (1, 3) and d["complete"] is False and says in " ".join(d["incomplete"]), (what, d)
    assert rc == 1 or (d["verdict"] == "incomplete" and says in err)
    rc2, out, _ = run_main(["log", "stats", str(p), "--json"], capsys)
    assert json.loads(out)["complete"] is False


def test_replay_dir_with_an_incomplete_file(tmp_path, capsys):
    d = tmp_path / "run"
    shutil.copytree(RUN, d)
    data = (d / "robot-2.mcap").read_bytes()
    (d / "robot-2.mcap").write_bytes(data[:len(data) * 2 // 3])
    rc, out, err = run_main(["replay", str(d)], capsys)
    last = [x for x in out.splitlines() if "robots identical" in x]
    assert rc == 3 and len(last) == 1
    assert "INCOMPLETE (robot 2)" in last[0] and "no verdict on the whole recording" in last[0]
    assert "robot-2.mcap: robot 2's log is incomplete" in err
    assert "rebuilt from incomplete logs (robot 2)" in out
    rc, out, err = run_main(["replay", str(d), "--json"], capsys)
    j = json.loads(out)
    assert rc == 3 and j["verdict"] == "incomplete" and j["identical"] is False and j["complete"] is False
    assert [r["robot"] for r in j["robots"] if not r["complete"]] == [2]
    # whole again: clean
    shutil.copy(os.path.join(RUN, "robot-2.mcap"), d / "robot-2.mcap")
    rc, out, err = run_main(["replay", str(d), "--json"], capsys)
    assert rc == 0 and json.loads(out)["verdict"] == "identical" and json.loads(out)["run"]["env"] == "hardware16"


# ---- which run ------------------------------------------------------------------------------------
def test_every_recording_says_its_run(capsys):
    runs = [read_log(os.path.join(RUN, f)).metadata["tripatrol.run"] for f in sorted(os.listdir(RUN))]
    assert len({r["run"] for r in runs}) == 1 and len(runs[0]["run"]) == 32
    from tripatrol.env import resolve
    assert {r["env"] for r in runs} == {"hardware16"}
    assert {r["env_digest"] for r in runs} == {resolve("hardware16").digest()}
    assert {r["protocol_hash"] for r in runs} == {f"0x{load().hash:08X}"}
    other = read_log(os.path.join(OTHER_RUN, "robot-4.mcap")).metadata["tripatrol.run"]
    assert other["run"] != runs[0]["run"] and other["policy"] == "random"


def test_a_directory_mixing_two_runs_is_refused(tmp_path, capsys):
    d = tmp_path / "mixed"
    shutil.copytree(RUN, d)
    shutil.copy(os.path.join(OTHER_RUN, "robot-4.mcap"), d / "robot-4.mcap")
    rc, out, err = run_main(["replay", str(d)], capsys)
    _one_error(rc, err, "mixes the recordings of 2 runs", "lfv-e seed 1", "random seed 3", "robot-4.mcap")
    assert "identical" not in out
    # a file that says no run among files that say one is a mix too
    os.unlink(d / "robot-4.mcap")
    _rewrite(d / "robot-9.mcap")
    rc, out, err = run_main(["replay", str(d), "--json"], capsys)
    _one_error(rc, err, "2 runs", "no run id")


def test_sim_record_twice_into_one_directory_cannot_mix(tmp_path, capsys):
    d = tmp_path / "rec"
    base = ["sim", "--emulate", "--env", "hardware16", "--robots", "1", "--rounds", "40", "--move-rounds", "2",
            "--record", str(d)]
    assert run_main([*base, "--policy", "lfv-e", "--record-robots", "2,65534"], capsys)[0] == 0
    rc, _, err = run_main([*base, "--policy", "random", "--record-robots", "3"], capsys)
    _one_error(rc, err, "holds 2 recording(s)", "--force")
    assert run_main([*base, "--policy", "random", "--record-robots", "3", "--force"], capsys)[0] == 0
    assert sorted(os.listdir(d)) == ["robot-3.mcap"]
    rc, out, err = run_main(["replay", str(d)], capsys)
    assert rc == 0, err


def test_replay_env_of_another_environment_is_refused(capsys):
    rc, out, err = run_main(["replay", RUN, "--env", "paper193"], capsys)
    _one_error(rc, err, "recorded on hardware16", "not on --env paper193", "wrong region")
    rc, out, err = run_main(["replay", RUN, "--env", "hardware16"], capsys)
    assert rc == 0, err


def test_files_that_say_no_run_are_replayed_with_a_warning(tmp_path, capsys):
    d = tmp_path / "old"
    d.mkdir()
    _rewrite(d / "robot-3.mcap")
    rc, out, err = run_main(["replay", str(d)], capsys)
    assert rc == 0 and "do not say which run" in err


# ---- arguments that ask for nothing ----------------------------------------------------------------
def test_from_past_the_end_and_to_before_the_snapshot(capsys):
    rc, out, err = run_main(["replay", FILE, "--from", "100000"], capsys)
    _one_error(rc, err, "--from 100000 is past the end", "0..211")
    assert "identical" not in out
    rc, out, err = run_main(["replay", FILE, "--from", "210", "--to", "210"], capsys)
    assert rc == 0 and "replayed 1 rounds" in out


@pytest.mark.parametrize("argv", [
    ["replay", RUN, "--window", "5:1"], ["replay", RUN, "--window", "5:5"], ["replay", RUN, "--window=-3:4"],
    ["sim", "--env", "hardware16", "--policy", "lfv-e", "--robots", "1", "--steps", "9", "--window", "5:1"],
    ["sim", "--env", "hardware16", "--policy", "lfv-e", "--robots", "1", "--steps", "9", "--window", "5:5"],
])
def test_an_empty_or_reversed_window_is_refused_by_every_command(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and err.count("\n") == 1 and "--window" in err and ("A < B" in err or "A >= 0" in err)


def test_replay_help_documents_the_exit_statuses(capsys):
    with pytest.raises(SystemExit):
        main(["replay", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "exit status: 0" in out and "1 a robot diverges" in out and "3 identical as far as the logs go" in out


def test_an_mcap_of_another_program(tmp_path, capsys):
    """A valid MCAP file that tripatrol did not write: counted, shown and
    refused for replay, each without a traceback."""
    import json as _json

    from mcap.writer import Writer
    p = tmp_path / "other.mcap"
    with open(p, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2", library="another program")
        cid = w.register_channel("/pose", "json", w.register_schema("pose", "jsonschema", b"{}"))
        for i in range(10):
            w.add_message(cid, log_time=i, publish_time=i, data=_json.dumps({"x": i}).encode())
        w.finish()
    rc, out, err = run_main(["log", "stats", str(p)], capsys)
    assert rc == 0 and "Traceback" not in err and "complete       no" in out and "protocol       -" in out
    rc, out, err = run_main(["log", "stats", str(p), "--json"], capsys)
    assert rc == 0 and json.loads(out)["protocol_hash"] is None and json.loads(out)["complete"] is False
    assert run_main(["log", "show", str(p)], capsys)[0] == 0
    rc, out, err = run_main(["replay", str(p)], capsys)
    _one_error(rc, err, "no black-box records")


def _record_boundaries(raw: bytes) -> list:
    """The offsets where each top-level MCAP record starts (and the end of
    the magic), from its opcode and length."""
    at, out = 8, [8]
    while at + 9 <= len(raw):
        at += 9 + int.from_bytes(raw[at + 1:at + 9], "little")
        out.append(at)
    return [x for x in out if x < len(raw)]


def test_a_recording_cut_at_every_record_boundary(tmp_path, capsys):
    raw = open(FILE, "rb").read()
    cuts = _record_boundaries(raw)
    assert len(cuts) > 20
    for n in cuts:
        p = tmp_path / "c.mcap"
        p.write_bytes(raw[:n])
        rc, out, err = run_main(["replay", str(p), "--json"], capsys)
        assert rc in (2, 3) and "Traceback" not in err, (n, rc, err)
        if rc == 3:
            assert json.loads(out)["complete"] is False
        rc, out, err = run_main(["log", "stats", str(p), "--json"], capsys)
        assert rc == 0 and json.loads(out)["complete"] is False, n


def test_a_ros_graph_cut_at_every_token_is_refused(tmp_path):
    from tripatrol.env import load_env_file
    from tripatrol.errors import TripatrolError
    src = os.path.join(HERE, "data", "tiny.graph")
    text = open(src).read()
    full = load_env_file(src)
    ends = [i for i in range(1, len(text)) if text[i - 1].strip() and not text[i].strip()]
    for n in ends[:-1]:
        p = tmp_path / "c.graph"
        p.write_text(text[:n])
        try:
            env = load_env_file(str(p))
        except TripatrolError:
            continue
        assert env.graph.adjacency() == full.graph.adjacency(), f"a cut at {n} was read as another graph"


def test_the_pytest_plugin_gives_no_clean_verdict_either(tmp_path):
    """tripatrol.testing.assert_replay_identical, a lab's CI check, fails on
    an incomplete log (unless allow_incomplete) and on a mix of runs."""
    from tripatrol.testing import assert_replay_identical
    assert len(assert_replay_identical(RUN)) == 3
    cut = tmp_path / "cut.mcap"
    raw = open(FILE, "rb").read()
    cut.write_bytes(raw[:len(raw) * 3 // 4])
    with pytest.raises(AssertionError, match="its log is incomplete .*the file ends early"):
        assert_replay_identical(str(cut))
    assert assert_replay_identical(str(cut), allow_incomplete=True)[0].complete is False
    d = tmp_path / "mixed"
    shutil.copytree(RUN, d)
    shutil.copy(os.path.join(OTHER_RUN, "robot-4.mcap"), d / "robot-4.mcap")
    with pytest.raises(AssertionError, match="mixes the recordings of 2 runs"):
        assert_replay_identical(str(d))
