"""The fast raw reader (tripatrol.logs.mcapraw.PlainWalk) against the mcap
library reading the same files: the same /records messages, in the same
order, with the same bytes and log times; the same first records schema,
metadata and end markers.  On the recorder's files (the replay corpus), on
the capture's files (LogWriter, each compression, many small chunks), and
on those files cut at many places (a killed capture), where the library
stops at the first record it cannot read and the walk must have read just
as much, without handing the file to the slow reader."""
from __future__ import annotations

import glob
import os
import random
import struct

import pytest
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader

from tripatrol.logs.capture import Capture
from tripatrol.logs.mcapio import LogWriter, read_log, read_raw
from tripatrol.logs.mcaplayout import END_TOPIC, RECORD_SCHEMA, RECORD_SCHEMA_ENCODING, RECORDS_TOPIC
from tripatrol.logs.mcapraw import NotPlain, PlainWalk, end_of
from tripatrol.protocol import get

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = sorted(glob.glob(os.path.join(ROOT, "tests", "replay", "*", "*.mcap")))


def by_library(data: bytes) -> dict:
    """What the mcap library reads of `data`, record by record in file
    order, up to the first record it cannot read (and whether it got to the
    end without one)."""
    import io
    got = {"records": [], "schema": None, "metadata": {}, "ends": {}, "whole": True}
    topics: dict[int, str] = {}
    try:
        for r in StreamReader(io.BytesIO(data), validate_crcs=True).records:
            if isinstance(r, Schema):
                if got["schema"] is None and r.name == RECORD_SCHEMA and r.encoding == RECORD_SCHEMA_ENCODING:
                    got["schema"] = bytes(r.data)
            elif isinstance(r, Channel):
                topics[r.id] = r.topic
            elif isinstance(r, Message):
                topic = topics[r.channel_id]
                if topic == RECORDS_TOPIC:
                    got["records"].append((r.log_time, bytes(r.data)))
                elif topic == END_TOPIC[0]:
                    robot, sent = end_of(r.data)
                    got["ends"][robot] = sent
            elif isinstance(r, Metadata):
                got["metadata"][r.name] = dict(r.metadata)
    except (McapError, EOFError, struct.error, ValueError, KeyError, IndexError) as e:  # where it stops
        got["whole"] = False
        got["error"] = e
    return got


def by_walk(path: str, data: bytes):
    """PlainWalk's reading of `data` (never the slow reader's: a plain
    file must not need it)."""
    return PlainWalk(path, data).read()


def same(raw, lib: dict) -> None:
    assert raw.records == lib["records"]
    assert raw.schema == lib["schema"]
    assert raw.metadata == lib["metadata"]
    assert raw.ends == lib["ends"]


@pytest.fixture(scope="module")
def captures(tmp_path_factory):
    """Capture files of a stand-in robot, one per compression: raw bytes,
    decoded logs, status lines and an end marker among the records, chunks
    of a few KB."""
    from helpers.logutil import standin_rounds, wire
    d = tmp_path_factory.mktemp("captures")
    _, produced = standin_rounds(robot=4, n=400, seed=3)
    data = wire(produced)
    out = {}
    for compression in ("zstd", "lz4", "none"):
        path = str(d / f"{compression}.mcap")
        w = LogWriter(path, get(), "test", chunk_size=4096, compression=compression)
        cap = Capture(w, get())
        rng = random.Random(compression)
        t = 1_000_000
        for i in range(0, len(data), 97):
            t += rng.randrange(1, 10_000)
            cap.feed_bytes(data[i:i + 97], t)  # the bytes on /raw/serial, the records they hold
            if i % 2000 < 97:
                w.status(t, {"bytes": i})
        w.stream_end(t + 1, 4, len(produced))
        w.close({"records": len(produced)})
        out[compression] = path
    return out


@pytest.mark.parametrize("path", CORPUS, ids=[os.path.relpath(p, os.path.join(ROOT, "tests", "replay"))
                                              for p in CORPUS])
def test_the_recorders_files_read_as_the_library_reads_them(path):
    data = open(path, "rb").read()
    lib = by_library(data)
    assert lib["whole"] and lib["records"], lib.get("error")
    raw = by_walk(path, data)
    same(raw, lib)
    assert not raw.truncated and raw.damaged == 0
    assert read_raw(path).records == lib["records"]


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_the_captures_files_read_as_the_library_reads_them(captures, compression):
    path = captures[compression]
    data = open(path, "rb").read()
    lib = by_library(data)
    assert lib["whole"], lib.get("error")
    assert len(lib["records"]) > 100 and lib["ends"] == {4: len(lib["records"])}
    raw = by_walk(path, data)
    same(raw, lib)
    assert not raw.truncated
    # and read_log (the decoding reader, on iter_mcap) holds the same records
    assert [(r.t, r.raw) for r in read_log(path).records] == lib["records"]


def _cuts(size: int, seed: int, n: int = 60) -> list[int]:
    rng = random.Random(seed)
    return sorted({8, 9, 17, size - 1, size - 8, size - 9} | {rng.randrange(9, size) for _ in range(n)})


@pytest.mark.parametrize("which", ["zstd", "none", "corpus"])
def test_a_cut_file_reads_as_far_as_the_library_reads_it(captures, tmp_path, which):
    path = CORPUS[0] if which == "corpus" else captures[which]
    whole = open(path, "rb").read()
    cut_path = str(tmp_path / "cut.mcap")
    shorter = 0
    for at in _cuts(len(whole), seed=len(whole)):
        data = whole[:at]
        with open(cut_path, "wb") as f:
            f.write(data)
        lib = by_library(data)
        assert not lib["whole"], at
        raw = by_walk(cut_path, data)
        assert raw.truncated, at
        assert raw.records == lib["records"], at
        assert raw.ends == lib["ends"] and raw.metadata == lib["metadata"], at
        assert read_raw(cut_path).records == lib["records"], at
        shorter += len(lib["records"]) < len(by_library(whole)["records"])
    assert shorter > 10  # the cuts did fall among the records


def test_a_damaged_chunk_is_not_plain_and_read_raw_reads_what_read_log_reads(captures, tmp_path):
    whole = bytearray(open(captures["none"], "rb").read())
    before = by_library(bytes(whole))["records"]
    _, rec = before[100]
    whole[whole.index(rec) + 3] ^= 0xFF  # a byte of a record in an uncompressed chunk: its CRC fails
    path = str(tmp_path / "damaged.mcap")
    with open(path, "wb") as f:
        f.write(whole)
    with pytest.raises(NotPlain, match="CRC"):
        by_walk(path, bytes(whole))
    raw = read_raw(path)
    assert raw.damaged >= 1 and 100 <= len(raw.records) < len(before)  # that chunk's records lost, no more
    assert not by_library(bytes(whole))["whole"]  # the library, checking CRCs, stops there
    assert raw.records == [(r.t, r.raw) for r in read_log(path).records]
