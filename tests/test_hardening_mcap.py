"""A damaged MCAP chunk is found (its CRC), skipped, reported, and what it
held is counted as lost; reading goes on past it, and `log stats` does not
call the log complete."""
import json
import random
import struct

import pytest

from helpers.logutil import standin_rounds, wire
from tripatrol import protocol
from tripatrol.cli import main
from tripatrol.logs.analyze import stats
from tripatrol.logs.capture import Capture
from tripatrol.logs.mcapio import LogWriter, read_log

CHUNK = 0x06


def chunks(data: bytes) -> list[tuple[int, int]]:
    """(start, end) of the body of every chunk record of an MCAP file."""
    out, at = [], 8
    while at + 9 <= len(data):
        op, length = data[at], struct.unpack_from("<Q", data, at + 1)[0]
        if op == CHUNK:
            out.append((at + 9, at + 9 + length))
        if op == 0x02:  # footer
            break
        at += 9 + length
    return out


@pytest.fixture(scope="module", params=["zstd", "none"])
def clean(request, tmp_path_factory):
    path = str(tmp_path_factory.mktemp("crc") / f"clean-{request.param}.mcap")
    rounds, produced = standin_rounds(robot=4, n=120, seed=3)
    writer = LogWriter(path, protocol.get(), "test", chunk_size=2048, compression=request.param)
    cap = Capture(writer, protocol.get())
    data = wire(produced)
    for i in range(0, len(data), 700):
        cap.feed_bytes(data[i:i + 700])
    cap.finish(end="closed by the other end")  # a socket closed by the server: a clean end
    return path, produced, request.param


def test_the_clean_file_is_complete(clean):
    path, produced, _ = clean
    log = read_log(path)
    assert [r.raw for r in log.records] == produced
    assert not log.damaged and stats(log)["complete"] is True


def test_no_flipped_bit_in_a_chunk_passes_for_good_data(clean, tmp_path):
    """150 single-bit flips inside chunks (the tester's count) of the
    default (zstd) file, 50 of the uncompressed one: each is either harmless
    or found, and the chunks after it are read."""
    path, produced, compression = clean
    full = open(path, "rb").read()
    spans = chunks(full)
    assert len(spans) > 5
    rng = random.Random(7)
    for k in range(150 if compression == "zstd" else 50):
        a, b = spans[rng.randrange(1, len(spans) - 1)]  # a chunk in the middle
        at = rng.randrange(a - 9, b)                    # anywhere in the chunk record
        bad = bytearray(full)
        bad[at] ^= 1 << rng.randrange(8)
        cut = tmp_path / "flip.mcap"
        cut.write_bytes(bytes(bad))
        log = read_log(str(cut))
        s = stats(log)
        got = [r.raw for r in log.records]
        if got == produced:
            continue  # a bit nobody reads (e.g. padding): the data is right
        assert s["complete"] is False, (k, at)
        assert log.damaged, (k, at)
        # what was read is the records in order, less the damaged chunk's
        assert all(g in produced for g in got)
        assert s["lost"] >= len(produced) - len(got) > 0
        # the chunks after the damaged one were read
        assert got[-1] == produced[-1]


def test_stats_and_show_name_the_damage(clean, tmp_path, capsys):
    path, produced, _ = clean
    full = bytearray(open(path, "rb").read())
    a, b = chunks(bytes(full))[2]
    full[b - 5] ^= 0x10
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(full))
    assert main(["log", "stats", str(bad), "--json"]) == 0
    cap = capsys.readouterr()
    s = json.loads(cap.out)
    assert s["complete"] is False and len(s["damaged_chunks"]) == 1
    assert s["lost_in_file"] == s["damaged_chunks"][0]["messages"]["/records"] > 0
    assert s["lost"] >= s["lost_in_file"]
    assert s["records"] == len(produced) - s["lost_in_file"]
    assert "damaged chunk" in cap.err and cap.err.count("\n") == 1
    assert main(["log", "stats", str(bad)]) == 0
    out = capsys.readouterr().out
    assert "complete       no (1 damaged chunk(s) skipped" in out
