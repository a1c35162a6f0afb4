"""`tripatrol log show / stats / export` on a captured file, as a user runs them."""
import csv
import io
import json

import pytest

from helpers.logutil import standin_rounds, wire
from tripatrol import protocol
from tripatrol.cli import main
from tripatrol.logs.capture import Capture
from tripatrol.logs.mcapio import LogWriter
from tripatrol.logs.records import end_marker


@pytest.fixture(scope="module")
def logfile(tmp_path_factory):
    """Two robots, 30 rounds each, one record of an unknown type, one bad
    frame; both streams end (their end-of-stream records)."""
    path = str(tmp_path_factory.mktemp("log") / "two.mcap")
    ra, pa = standin_rounds(robot=1, n=30, seed=1)
    rb, pb = standin_rounds(robot=2, n=30, seed=2, first_round=100)
    p = protocol.get()
    writer = LogWriter(path, p, "test")
    cap = Capture(writer, p)
    for a, b in zip(ra, rb):
        cap.feed_bytes(wire(a))
        cap.feed_bytes(wire(b))
    seq = (p.decode(pa[-1]).seq + 1) & 0xFF
    cap.feed_bytes(wire([bytes([0x30, 0, 1, 0, 29, seq]) + b"?"]))
    cap.feed_bytes(b"\x05\x01\x02\x03\x04\x00")  # a frame with a bad CRC
    cap.feed_bytes(wire([end_marker(p, 1, 29, seq + 1, len(pa) + 1),
                         end_marker(p, 2, 129, p.decode(pb[-1]).seq + 1, len(pb))]))
    cap.finish()
    return path, pa, pb


def test_stats_json_has_the_documented_keys(logfile, capsys):
    path, pa, pb = logfile
    assert main(["log", "stats", path, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["records"] == len(pa) + len(pb)
    assert s["bad_frames"] == 1
    assert s["robots"] == [1, 2]
    assert (s["first_round"], s["last_round"]) == (0, 129)
    assert s["unknown"] == 1 and s["unknown_types"] == {"48": 1}
    assert s["complete"] is True and s["protocol_hash"] == f"0x{protocol.get().hash:08X}"
    assert s["per_robot"]["2"]["first_round"] == 100
    assert s["protocol_differs"] == []


def test_a_robot_speaking_another_protocol_is_named(tmp_path, capsys):
    p = protocol.get()
    hello = p.encode("hello", {"robot": 5, "round": 0, "seq": 0, "version": 1, "hash": p.hash ^ 1,
                               "role": 0, "nbr_max": 12, "tri_max": 24, "owned_max": 8, "round_ms": 500,
                               "image_len": 0, "image_crc": 0})
    path = str(tmp_path / "other.mcap")
    writer = LogWriter(path, p, "test")
    cap = Capture(writer, p)
    cap.feed_bytes(wire([hello]))
    cap.finish()
    assert main(["log", "stats", path, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["protocol_differs"] == [5]
    assert main(["log", "stats", path]) == 0
    assert "robots 5 speak another" in capsys.readouterr().out


def test_stats_table(logfile, capsys):
    assert main(["log", "stats", logfile[0]]) == 0
    out = capsys.readouterr().out
    assert "records" in out and "bad frames" in out
    assert "robot ids      1, 2" in out and "complete       yes" in out
    assert "robots " not in out  # robot ids, not a count of robots


def test_show_filters(logfile, capsys):
    path = logfile[0]
    assert main(["log", "show", path, "--robot", "2", "--type", "round", "--from", "110", "--to", "112"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 3 and all("robot     2" in l and " round  " in l for l in lines)
    assert main(["log", "show", path, "--type", "unknown"]) == 0
    out = capsys.readouterr().out
    assert "unknown type: 300001001d" in out
    assert main(["log", "show", path, "--type", "bogus"]) == 2
    assert main(["log", "show", path, "--limit", "2"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2


def test_export_jsonl(logfile, tmp_path):
    path, pa, pb = logfile
    out = tmp_path / "out.jsonl"
    assert main(["log", "export", path, "--jsonl", "-o", str(out), "--robot", "1"]) == 0
    rows = [json.loads(l) for l in out.read_text().splitlines()]
    assert len(rows) == len(pa) + 1  # the unknown record is robot 1's too
    d = protocol.get().decode(pa[4])
    row = rows[4]
    assert (row["robot"], row["round16"], row["seq"], row["type"]) == (1, d.round, d.seq, d.name)
    assert {k: row[k] for k in d.values} == d.values


def test_export_csv(logfile, capsys):
    path, pa, pb = logfile
    assert main(["log", "export", path, "--csv", "--type", "event"]) == 0
    rows = list(csv.DictReader(io.StringIO(capsys.readouterr().out)))
    assert rows and all(r["type"] == "event" for r in rows)
    assert {"t", "robot", "round", "seq", "kind", "arg", "subject", "tri", "tri2"} <= set(rows[0])


def test_missing_file_is_one_line(tmp_path, capsys):
    assert main(["log", "stats", str(tmp_path / "nope.mcap")]) == 2
    assert capsys.readouterr().err.count("\n") == 1


def test_the_file_opens_with_the_mcap_library(logfile):
    """The official reader (with the summary section) sees the channels."""
    from mcap.reader import make_reader
    with open(logfile[0], "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        topics = {c.topic for c in summary.channels.values()}
        assert {"/records", "/raw/serial", "/log/event", "/log/round", "/log/unknown",
                "/capture/status"} <= topics
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
        assert meta["tripatrol.summary"]["robots_seen"] == "1,2"
        for schema, _channel, message in reader.iter_messages(topics=["/log/hello"]):
            assert schema.encoding == "jsonschema" and json.loads(message.data)["type"] == "hello"
