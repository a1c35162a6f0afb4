"""Experiment log files: MCAP (https://mcap.dev; opens in Foxglove).

Channels (topic: message encoding, schema):
  /raw/serial      tripatrol.bytes   the bytes as read from the port
  /raw/can         tripatrol.can     one frame: u32 id (bit 31: extended), u8 dlc, data
  /records         tripatrol.record  one good frame's record bytes; the schema
                                     (tripatrol.records, encoding
                                     tripatrol-protocol/1) is records.json itself
  /log/<type>      json              the decoded record (schema: jsonschema)
  /log/unknown     json              a record this host could not decode (kept raw)
  /capture/status  json              counters so far, written at every flush
  /capture/end     json              a robot's stream ended: {"robot", "sent"} (records
                                     it sent; see logs/records.py END_TEXT)
Metadata records: "tripatrol.capture" at the start (protocol version and
hash, host version, source, start time); "tripatrol.run" next, when the
recorder says which run the file is of (tripatrol.sim.record.run_metadata:
an id of the run, its environment and the protocol hash; `log capture
--run`); "tripatrol.summary" at a clean end (robots seen, records, bad
frames, firmware hashes seen).

Chunks are small and the writer flushes at least every `flush_every`
seconds (0.5 s by default), so killing a capture loses at most that much;
read_log reads a killed or truncated file up to its last complete chunk.
Every chunk's CRC is checked: a damaged chunk is skipped (reading goes on
past it), reported in ``LogFile.damaged`` with the messages it held, and
the records it held count as lost (``LogFile.lost_in_file``).
"""
from __future__ import annotations

import datetime as _dt
import io
import json
import mmap
import os
import struct
import time
from dataclasses import dataclass, field
from typing import Any, Iterator, Optional

from mcap.writer import CompressionType, Writer

from .. import __version__
from ..errors import TripatrolError
from ..outputs import open_stream
from ..protocol import Protocol, load as load_protocol
from .mcaplayout import (
    CAPTURE_METADATA,
    END_TOPIC,
    MAGIC,
    PROFILE,
    RECORD_ENCODING,
    RECORD_SCHEMA,
    RECORD_SCHEMA_ENCODING,
    RECORDS_TOPIC,
    RUN_METADATA,
    STATUS_TOPIC,
    SUMMARY_METADATA,
)
from .mcapraw import PlainWalk, RawLog, end_of
from .records import LogRecord, RobotBook

_CAN = struct.Struct(">IB")


def capture_metadata(proto: Protocol, source: str, start_ns: int, extra: Optional[dict] = None) -> dict:
    """The "tripatrol.capture" metadata of a file started at start_ns (ns
    since the epoch) by `source`, with `extra` keys (values as text)."""
    meta = {
        "protocol_version": str(proto.version),
        "protocol_hash": f"0x{proto.hash:08X}",
        "host": f"tripatrol {__version__}",
        "source": source,
        "start_time": _dt.datetime.fromtimestamp(start_ns / 1e9, _dt.timezone.utc).isoformat(),
        "start_time_ns": str(start_ns),
    }
    meta.update({k: str(v) for k, v in (extra or {}).items()})
    return meta


def _compression(name: str) -> CompressionType:
    try:
        return {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}[name]
    except KeyError:
        raise TripatrolError(f"compression {name!r}: use zstd, lz4 or none") from None


class LogWriter:
    """Writes one experiment log.  Call ``tick()`` often (it flushes when
    due) and ``close()`` at the end.  An existing file at `path` is refused
    unless `force` (tripatrol.outputs.open_stream)."""

    def __init__(self, path: str, proto: Protocol, source: str, *, flush_every: float = 0.5,
                 chunk_size: int = 64 * 1024, compression: str = "zstd", extra: Optional[dict] = None,
                 run: Optional[dict] = None, force: bool = False):
        self.path = path
        self.proto = proto
        self.flush_every = flush_every
        self._f = open_stream(path, force=force)
        self._w = Writer(self._f, chunk_size=chunk_size, compression=_compression(compression))
        self._w.start(profile=PROFILE, library=f"tripatrol {__version__}")
        self._channels: dict[str, int] = {}
        self._seq: dict[int, int] = {}
        self._last_flush = time.monotonic()
        self.start_ns = time.time_ns()
        self._w.add_metadata(CAPTURE_METADATA, capture_metadata(proto, source, self.start_ns, extra))
        if run is not None:
            self._w.add_metadata(RUN_METADATA, {k: str(v) for k, v in run.items()})
        rec_schema = self._w.register_schema(RECORD_SCHEMA, RECORD_SCHEMA_ENCODING, proto.records_json())
        self._channels[RECORDS_TOPIC] = self._w.register_channel(RECORDS_TOPIC, RECORD_ENCODING, rec_schema)
        self._closed = False
        self.flush()

    def _channel(self, topic: str, encoding: str, schema: Optional[dict] = None) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            sid = 0
            if schema is not None:
                sid = self._w.register_schema(schema.get("title", topic), "jsonschema",
                                              json.dumps(schema).encode())
            cid = self._w.register_channel(topic, encoding, sid)
            self._channels[topic] = cid
        return cid

    def _add(self, cid: int, t: int, data: bytes) -> None:
        s = self._seq.get(cid, 0)
        self._seq[cid] = s + 1
        self._w.add_message(cid, log_time=t, data=data, publish_time=t, sequence=s)

    def raw_serial(self, t: int, data: bytes) -> None:
        self._add(self._channel("/raw/serial", "tripatrol.bytes"), t, data)

    def raw_can(self, t: int, arbitration_id: int, extended: bool, data: bytes) -> None:
        cid = self._channel("/raw/can", "tripatrol.can")
        self._add(cid, t, _CAN.pack(arbitration_id | (0x80000000 if extended else 0), len(data)) + bytes(data))

    def record(self, rec: LogRecord) -> None:
        self._add(self._channels[RECORDS_TOPIC], rec.t, rec.raw)
        if rec.ok:
            topic = f"/log/{rec.name}"
            cid = self._channels.get(topic)
            if cid is None:
                cid = self._channel(topic, "json", self.proto.json_schema(rec.name))
        else:
            cid = self._channel("/log/unknown", "json", {"title": "tripatrol.unknown", "type": "object"})
        self._add(cid, rec.t, json.dumps(rec.as_json(), separators=(",", ":")).encode())

    def stream_end(self, t: int, robot: int, sent: int) -> None:
        """A robot's stream ended after `sent` records (its end marker)."""
        cid = self._channel(END_TOPIC[0], "json", {"title": END_TOPIC[1], "type": "object"})
        self._add(cid, t, json.dumps({"robot": robot, "sent": sent}, separators=(",", ":")).encode())

    def status(self, t: int, stats: dict) -> None:
        cid = self._channel(STATUS_TOPIC[0], "json", {"title": STATUS_TOPIC[1], "type": "object"})
        self._add(cid, t, json.dumps(stats, separators=(",", ":")).encode())

    def flush(self) -> None:
        self._w.flush()
        self._last_flush = time.monotonic()

    def due(self, now: Optional[float] = None) -> bool:
        return (now if now is not None else time.monotonic()) - self._last_flush >= self.flush_every

    def close(self, summary: Optional[dict] = None) -> None:
        if self._closed:
            return
        self._closed = True
        if summary is not None:
            self._w.add_metadata(SUMMARY_METADATA, {k: str(v) for k, v in summary.items()})
        self._w.finish()
        self._f.close()


# ---- reading ------------------------------------------------------------------------

@dataclass
class LogFile:
    """What a log file holds, decoded.  ``truncated`` is set when the file
    ends before its footer (a killed capture, a cut copy): everything up to
    the last complete chunk is read.  ``damaged``: the chunks skipped
    because their CRC (or their compression) did not check, each with the
    number of messages it held; ``lost_in_file``: the records lost with
    them.  ``ends``: robot -> records sent, for each robot whose stream
    was seen to end."""
    path: str
    protocol: Protocol
    metadata: dict[str, dict] = field(default_factory=dict)
    records: list[LogRecord] = field(default_factory=list)
    status: Optional[dict] = None           # the last /capture/status
    raw_bytes: int = 0
    can_frames: int = 0
    truncated: bool = False
    truncation: str = ""
    damaged: list[dict] = field(default_factory=list)
    lost_in_file: int = 0
    ends: dict[int, int] = field(default_factory=dict)
    book: RobotBook = field(default_factory=RobotBook)

    @property
    def summary(self) -> dict:
        return self.metadata.get(SUMMARY_METADATA, {})

    @property
    def capture(self) -> dict:
        return self.metadata.get(CAPTURE_METADATA, {})


def _reason(e: Exception) -> str:
    text = str(e).strip() or type(e).__name__
    return f"{type(e).__name__}: {text.splitlines()[0]}"


def iter_mcap(path: str) -> Iterator[tuple[str, Any]]:
    """The records of an MCAP file in order, as (kind, record).

    Chunks are opened here and their CRC checked: a damaged one gives
    ("damaged", info), info a dict {"chunk": its number from 1 (None for
    unreadable bytes between records), "offset", "reason", "messages":
    {channel id: count}} (the counts from the chunk's message indexes,
    filled in as they are read, after the chunk), and reading goes on with
    the next record; bytes that are no record are skipped up to the next
    chunk whose CRC checks.  Ends with ("truncated", reason) when the file
    stops before its footer."""
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import Channel, Chunk, DataEnd, Footer, Message, MessageIndex, Metadata, Schema
    from mcap.stream_reader import breakup_chunk

    known = {int(o) for o in Opcode}
    try:
        f = open(path, "rb")
    except OSError as e:
        raise TripatrolError(f"cannot read {path}: {e.strerror or e}") from None
    with f:
        size = os.fstat(f.fileno()).st_size
        head = f.read(len(MAGIC))
        if size == 0:
            raise TripatrolError(f"{path} is empty, not an MCAP log file")
        if head != MAGIC:
            if size < len(MAGIC) and MAGIC.startswith(head):
                yield "truncated", "no end of data"
                return
            raise TripatrolError(f"{path} is not an MCAP log file (no MCAP magic at the start)")
        if size == len(MAGIC):
            yield "truncated", "no end of data"
            return
        data = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        try:
            yield from _records(data, size, known, Opcode, ReadDataStream, io.BytesIO, breakup_chunk,
                                (Channel, Chunk, DataEnd, Footer, Message, MessageIndex, Metadata, Schema))
        finally:
            data.close()


def _records(data, size, known, Opcode, ReadDataStream, BytesIO, breakup_chunk, kinds):
    Channel, Chunk, DataEnd, Footer, Message, MessageIndex, Metadata, Schema = kinds
    at = len(MAGIC)
    chunks = 0
    damaged: Optional[dict] = None
    data_end = False  # past the data section: a cut in the summary loses no data

    def chunk_at(pos: int):
        """(chunk, inner records, bytes of the chunk record) of a chunk whose
        CRC checks at `pos`, else None."""
        if pos + 9 > size or data[pos] != Opcode.CHUNK:
            return None
        length = int.from_bytes(data[pos + 1:pos + 9], "little")
        if length < 40 or pos + 9 + length > size:
            return None
        stream = ReadDataStream(BytesIO(data[pos + 9:pos + 9 + length]))
        try:
            c = Chunk.read(stream)
            if not c.uncompressed_crc:
                return None
            return c, breakup_chunk(c, validate_crc=True), 9 + stream.count
        except Exception:  # not a good chunk
            return None

    def resync(pos: int) -> int:
        """The next offset after `pos` where a good chunk starts (or the end)."""
        p = data.find(bytes([Opcode.CHUNK]), pos + 1)
        while p != -1:
            if chunk_at(p) is not None:
                return p
            p = data.find(bytes([Opcode.CHUNK]), p + 1)
        return size

    while True:
        if at + 9 > size:
            yield "truncated", ("the summary section at the end is cut (all data was read)" if data_end
                                else "no end of data" if at == size else "a record cut short")
            return
        op = data[at]
        length = int.from_bytes(data[at + 1:at + 9], "little")
        end = at + 9 + length
        misplaced = ((op == Opcode.FOOTER and end + len(MAGIC) != size)  # the footer ends the file
                     or (op == Opcode.HEADER and at != len(MAGIC))
                     or (op == Opcode.DATA_END and length != 4))
        if op not in known or end > size or misplaced:
            if data_end:
                yield "truncated", "the summary section at the end is cut or damaged (all data was read)"
                return
            nxt = resync(at)
            if nxt >= size:
                if end > size and op in known and not misplaced:
                    yield "truncated", "a chunk cut short" if op == Opcode.CHUNK else "a record cut short"
                else:
                    yield "damaged", {"chunk": None, "offset": at, "messages": {},
                                      "reason": f"unreadable from offset {at}"}
                    yield "truncated", f"unreadable from offset {at}"
                return
            yield "damaged", {"chunk": None, "offset": at, "messages": {},
                              "reason": f"{nxt - at} unreadable bytes at offset {at}"}
            damaged = None
            at = nxt
            continue
        if op == Opcode.CHUNK:
            chunks += 1
            good = chunk_at(at)
            if good is None:
                damaged = {"chunk": chunks, "offset": at, "messages": {}, "reason": ""}
                try:
                    c = Chunk.read(ReadDataStream(BytesIO(data[at + 9:end])))
                    breakup_chunk(c, validate_crc=True)
                    damaged["reason"] = "the chunk has no CRC"
                except Exception as e:  # CRC, decompression, parsing
                    damaged["reason"] = _reason(e)
                yield "damaged", damaged
                at = end
                continue
            c, inner, used = good
            damaged = None
            for x in inner:
                if isinstance(x, Message):
                    yield "message", x
                elif isinstance(x, Channel):
                    yield "channel", x
                elif isinstance(x, Schema):
                    yield "schema", x
            if used != 9 + length:
                at = at + used  # a damaged record length: the chunk itself said where it ends
                continue
            at = end
            continue
        body = ReadDataStream(BytesIO(data[at + 9:end]))
        try:
            if op == Opcode.MESSAGE_INDEX:
                r = MessageIndex.read(body)
                if damaged is not None:
                    damaged["messages"][r.channel_id] = len(r.records)
            elif op == Opcode.MESSAGE:
                yield "message", Message.read(body, length)
            elif op == Opcode.CHANNEL:
                yield "channel", Channel.read(body)
            elif op == Opcode.SCHEMA:
                yield "schema", Schema.read(body)
            elif op == Opcode.METADATA:
                yield "metadata", Metadata.read(body)
            elif op == Opcode.DATA_END:
                data_end = True
            elif op == Opcode.FOOTER:
                return
        except Exception as e:  # a damaged record outside the chunks
            yield "damaged", {"chunk": None, "offset": at, "messages": {}, "reason": _reason(e)}
        if op != Opcode.MESSAGE_INDEX:
            damaged = None
        at = end


def _summary_channels(path: str) -> dict[int, Any]:
    """The channels of the summary section (a complete file repeats them
    there), so that messages whose channel record sat in a damaged chunk
    still find their topic.  Empty when the file has no readable summary."""
    try:
        from mcap.reader import make_reader
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
        return dict(summary.channels) if summary is not None else {}
    except Exception:  # a truncated or damaged summary: stream only
        return {}


def read_log(path: str) -> LogFile:
    """Read an experiment log.  Records are decoded with the protocol
    description stored in the file (so an older or newer host reads what
    the capturing host wrote), or this host's when the file has none."""
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = _summary_channels(path)
    proto: Optional[Protocol] = None
    out: Optional[LogFile] = None
    pending_meta: dict[str, dict] = {}
    book = RobotBook()
    damaged: list[dict] = []
    orphans = 0            # messages of a channel no readable record defines
    last_seq: Optional[int] = None  # the writer numbers each channel's messages 0, 1, ...
    seq_gaps = 0

    def start() -> LogFile:
        return LogFile(path=path, protocol=proto or load_protocol())

    for kind, r in iter_mcap(path):
        if kind == "schema":
            schemas[r.id] = r
            if r.name == RECORD_SCHEMA and r.encoding == RECORD_SCHEMA_ENCODING and proto is None:
                try:
                    proto = load_protocol(docs={"records.json": json.loads(r.data)})
                except Exception:  # fall back to this host's description
                    proto = None
        elif kind == "channel":
            channels[r.id] = r
        elif kind == "metadata":
            pending_meta[r.name] = dict(r.metadata)
        elif kind == "damaged":
            damaged.append(r)
        elif kind == "truncated":
            if out is None:
                out = start()
            out.truncated, out.truncation = True, r
        elif kind == "message":
            if out is None:
                out = start()
            ch = channels.get(r.channel_id)
            topic = ch.topic if ch else ""
            if topic == RECORDS_TOPIC:
                if last_seq is not None and r.sequence > last_seq + 1:
                    seq_gaps += r.sequence - last_seq - 1
                elif last_seq is None and damaged and r.sequence > 0:
                    seq_gaps += r.sequence
                last_seq = r.sequence if last_seq is None else max(last_seq, r.sequence)
                out.records.append(book.add(out.protocol, r.log_time, bytes(r.data)))
            elif topic == "/raw/serial":
                out.raw_bytes += len(r.data)
            elif topic == "/raw/can":
                out.can_frames += 1
            elif topic == STATUS_TOPIC[0]:
                try:
                    out.status = json.loads(r.data)
                except (ValueError, RecursionError):
                    pass
            elif topic == END_TOPIC[0]:
                try:
                    end = json.loads(r.data)
                    out.ends[int(end["robot"])] = int(end["sent"])
                except (ValueError, KeyError, TypeError, RecursionError):
                    pass
            elif not topic:
                orphans += 1
    if out is None:
        out = start()
    if proto is not None and out.protocol is not proto:
        out.protocol = proto
    out.metadata = pending_meta
    out.book = book
    # what the damaged chunks held: their message indexes say, the gaps in
    # the numbering of /records say, and so does the summary's count
    for d in damaged:
        d["messages"] = {(channels[c].topic if c in channels else str(c)): n
                         for c, n in d["messages"].items()}
    in_index = sum(d["messages"].get(RECORDS_TOPIC, 0) for d in damaged)
    summary = out.summary
    tail = 0
    try:
        written = sum(int(summary[k]) for k in ("records", "unknown", "malformed"))
        tail = max(0, written - (last_seq + 1 if last_seq is not None else 0))
    except (KeyError, ValueError):
        pass
    out.damaged = damaged
    out.lost_in_file = max(in_index, seq_gaps + tail) if damaged or orphans else seq_gaps + tail
    if orphans and not damaged:
        out.damaged.append({"chunk": None, "reason": f"{orphans} messages of undefined channels",
                            "messages": {}})
    return out



# ---- reading the raw records fast ------------------------------------------------------

def read_raw_records(path: str) -> tuple[list[tuple[int, bytes]], Optional[bytes]]:
    """``read_raw``'s records and schema."""
    r = read_raw(path)
    return r.records, r.schema


def read_raw(path: str) -> RawLog:
    """The /records messages of a log as (log time, record bytes), in file
    order and not decoded: exactly the records ``read_log`` decodes into
    ``LogFile.records``, in the same order; the data of the file's first
    records.json schema (None when it has none); the metadata records, the
    streams' end markers, and whether the file was cut or damaged, as
    read_log says.

    A plain file is walked fast (mcapraw.PlainWalk); anything else (a
    damaged chunk, unreadable bytes, a record the walk does not expect) is
    read again through ``iter_mcap`` with read_log's rules, so a damaged
    file gives what read_log gives."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise TripatrolError(f"cannot read {path}: {e.strerror or e}") from None
    if len(data) <= len(MAGIC) or not data.startswith(MAGIC):
        return _read_raw_exact(path)  # iter_mcap says what is wrong
    try:
        return PlainWalk(path, data).read()
    except Exception:  # NotPlain, struct.error, a decompressor's error: iter_mcap decides
        return _read_raw_exact(path)


def _read_raw_exact(path: str) -> RawLog:
    """read_raw through iter_mcap: slower, and what read_log reads of any file."""
    channels: dict[int, Any] = _summary_channels(path)
    out = RawLog(path)
    for kind, r in iter_mcap(path):
        if kind == "schema":
            if out.schema is None and r.name == RECORD_SCHEMA and r.encoding == RECORD_SCHEMA_ENCODING:
                out.schema = bytes(r.data)
        elif kind == "channel":
            channels[r.id] = r
        elif kind == "message":
            ch = channels.get(r.channel_id)
            if ch is not None and ch.topic == RECORDS_TOPIC:
                out.add(r.log_time, bytes(r.data))
            elif ch is not None and ch.topic == END_TOPIC[0]:
                e = end_of(r.data)
                if e is not None:
                    out.ends[e[0]] = e[1]
            elif ch is None:
                out.damaged = max(out.damaged, 1)  # a message of no readable channel
        elif kind == "metadata":
            out.metadata[r.name] = dict(r.metadata)
        elif kind == "damaged":
            out.damaged += 1
        elif kind == "truncated":
            out.truncation = r
    return out
