"""A log file written from chunks made elsewhere: the emulator's recorder.

``tripatrol sim --emulate --record`` captures its robots' records in C
(host/csrc/recorder.c), which lays each record out as an MCAP Message of
the file's /records channel in a chunk of the robot's own, with the
chunk's message index.  ``ChunkFile`` compresses such a chunk and writes
it with its index, so no record passes through Python on its way to the
file.

For a reader the file is what ``LogWriter`` writes: the same metadata
("tripatrol.capture", "tripatrol.run", "tripatrol.summary"), the /records
channel with its schema (records.json itself) and the same records, times
and sequence numbers, the /capture/end and /capture/status messages, a
summary section with the chunk and message indexes.  What it leaves out
is what a reader can make from /records: the decoded copies (/log/<type>:
`tripatrol log show`, `log export --jsonl` decode when they read) and the
byte stream (/raw/serial: an emulated robot has no serial line; its
frames would be the records' frames).

The file is written as it goes: a killed run leaves every chunk written
so far, which `read_log` reads as it reads a killed capture.
"""
from __future__ import annotations

import json
import struct
import time
import zlib
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from typing import Optional

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Message,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from .. import __version__
from ..errors import TripatrolError
from ..outputs import open_stream
from ..protocol import Protocol
from .mcapio import capture_metadata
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

#: a MessageIndex record's head: opcode, record length, channel id, the entries' byte length
_INDEX_HEAD = struct.Struct("<BQHI")
_ENTRY = struct.Struct("<QQ")
#: zstd level: 1 compresses these records a quarter faster than LogWriter's 3
#: (550 against 430 MB/s here), into 3 % more bytes
ZSTD_LEVEL = 1


class ChunkFile:
    """One robot's log file, its /records messages arriving as chunks
    (``chunk``).  An existing file at `path` is refused unless `force`."""

    def __init__(self, path: str, proto: Protocol, source: str, *, extra: Optional[dict] = None,
                 run: Optional[dict] = None, force: bool = False):
        import zstandard

        self.path, self.source = path, source
        self._f = open_stream(path, force=force)
        self._zstd = zstandard.ZstdCompressor(level=ZSTD_LEVEL)
        self._b = RecordBuilder()
        self._defs = RecordBuilder()  # schema and channel records not yet in a chunk
        self._pos = 0
        self._schemas: list[Schema] = []
        self._channels: dict[str, Channel] = {}
        self._metadata_index: list[MetadataIndex] = []
        self._chunks: list[ChunkIndex] = []
        self._counts: dict[int, int] = {}
        self._seq: dict[int, int] = {}
        self._start = self._end = None
        self._json: list[tuple[int, int, bytes]] = []  # (channel, time, data) not yet in a chunk
        self._closed = False
        self.start_ns = time.time_ns()
        self._emit(MAGIC)
        Header(PROFILE, f"tripatrol {__version__}").write(self._b)
        self._put()
        self._metadata(CAPTURE_METADATA, capture_metadata(proto, source, self.start_ns, extra))
        if run is not None:
            self._metadata(RUN_METADATA, {k: str(v) for k, v in run.items()})
        self.records_channel = self._channel(RECORDS_TOPIC, RECORD_ENCODING, RECORD_SCHEMA,
                                             RECORD_SCHEMA_ENCODING, proto.records_json())
        self._f.flush()

    # ---- records of the file ------------------------------------------------------
    def _emit(self, data) -> None:
        try:
            self._f.write(data)
        except OSError as e:
            raise TripatrolError(f"cannot write {self.path}: {e.strerror or e}") from None
        self._pos += len(data)

    def _put(self) -> int:
        """What the record builder holds, written; its length."""
        data = self._b.end()
        self._emit(data)
        return len(data)

    def _metadata(self, name: str, values: dict) -> None:
        at = self._pos
        Metadata(name=name, metadata=values).write(self._b)
        self._metadata_index.append(MetadataIndex(offset=at, length=self._put(), name=name))

    def _channel(self, topic: str, encoding: str, schema_name: str, schema_encoding: str,
                 schema_data: bytes) -> int:
        schema = Schema(id=len(self._schemas) + 1, name=schema_name, encoding=schema_encoding,
                        data=schema_data)
        self._schemas.append(schema)
        ch = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=encoding,
                     schema_id=schema.id, metadata={})
        self._channels[topic] = ch
        # into the next chunk, before its messages, as the mcap library's
        # Writer puts them (compressed with them; the summary repeats them)
        schema.write(self._defs)
        ch.write(self._defs)
        return ch.id

    def _json_channel(self, topic: tuple[str, str]) -> int:
        ch = self._channels.get(topic[0])
        if ch is not None:
            return ch.id
        return self._channel(topic[0], "json", topic[1], "jsonschema",
                             json.dumps({"title": topic[1], "type": "object"}).encode())

    # ---- chunks ---------------------------------------------------------------------
    def chunk(self, records, messages: int, start: int, end: int, index) -> None:
        """A chunk of /records messages: `records` the chunk's records (MCAP
        Message records, uncompressed), `messages` how many, `start` and
        `end` their least and greatest log time, `index` its message index
        entries (log time, offset; 16 bytes each, little-endian)."""
        self._chunk(records, start, end, {self.records_channel: (messages, index)})

    def _chunk(self, records, start: int, end: int, index: dict) -> None:
        if not index:
            return
        if self._defs.count:  # the definitions first: the index's offsets move by their length
            import numpy as np
            defs = self._defs.end()
            records = defs + bytes(records)
            moved = {}
            for cid, (n, entries) in index.items():
                e = np.frombuffer(entries, dtype="<u8").copy()
                e[1::2] += len(defs)
                moved[cid] = (n, e.tobytes())
            index = moved
        data = self._zstd.compress(records)
        chunk = Chunk(compression="zstd", data=data, message_start_time=start, message_end_time=end,
                      uncompressed_crc=zlib.crc32(records), uncompressed_size=len(records))
        at = self._pos
        chunk.write(self._b)
        length = self._put()
        offsets, first = {}, self._pos
        for cid, (n, entries) in index.items():
            offsets[cid] = self._pos
            self._emit(_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 6 + len(entries), cid, len(entries)))
            self._emit(entries)
            self._counts[cid] = self._counts.get(cid, 0) + n
        self._chunks.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=at, chunk_length=length,
            message_index_offsets=offsets, message_index_length=self._pos - first, compression="zstd",
            compressed_size=len(data), uncompressed_size=len(records)))
        self._start = start if self._start is None else min(self._start, start)
        self._end = end if self._end is None else max(self._end, end)

    def _json_chunk(self) -> None:
        """The JSON messages so far, in a chunk of their own."""
        if not self._json:
            return
        b, index = RecordBuilder(), {}
        for cid, t, data in self._json:
            seq = self._seq.get(cid, 0)
            self._seq[cid] = seq + 1
            n, entries = index.get(cid, (0, b""))
            index[cid] = (n + 1, entries + _ENTRY.pack(t, b.count))
            Message(channel_id=cid, sequence=seq, log_time=t, publish_time=t, data=data).write(b)
        times = [t for _, t, _ in self._json]
        self._json = []
        self._chunk(b.end(), min(times), max(times), index)

    def stream_end(self, t: int, robot: int, sent: int) -> None:
        """A robot's stream ended after `sent` records (as LogWriter.stream_end)."""
        self._json.append((self._json_channel(END_TOPIC), t,
                           json.dumps({"robot": robot, "sent": sent}, separators=(",", ":")).encode()))

    def status(self, t: int, stats: dict) -> None:
        """The counters so far (as LogWriter.status)."""
        self._json.append((self._json_channel(STATUS_TOPIC), t,
                           json.dumps(stats, separators=(",", ":")).encode()))

    # ---- flushing, the end ----------------------------------------------------------------
    def flush(self) -> None:
        """Everything so far, out to the file (a killed run keeps it)."""
        self._json_chunk()
        try:
            self._f.flush()
        except OSError as e:
            raise TripatrolError(f"cannot write {self.path}: {e.strerror or e}") from None

    def close(self, summary: Optional[dict] = None) -> None:
        """The summary metadata, then the summary section (as the mcap
        library's Writer.finish lays it out) and the footer."""
        if self._closed:
            return
        self._closed = True
        self._json_chunk()
        if summary is not None:
            self._metadata(SUMMARY_METADATA, {k: str(v) for k, v in summary.items()})
        DataEnd(data_section_crc=0).write(self._b)
        self._put()
        start = self._pos
        b, groups = RecordBuilder(), []

        def group(opcode, records) -> None:
            at = b.count
            for r in records:
                r.write(b)
            groups.append(SummaryOffset(group_opcode=opcode, group_start=start + at, group_length=b.count - at))

        channels = list(self._channels.values())
        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, channels)
        group(Opcode.STATISTICS, [Statistics(
            attachment_count=0, channel_count=len(channels), channel_message_counts=dict(self._counts),
            chunk_count=len(self._chunks), message_count=sum(self._counts.values()),
            message_start_time=self._start or 0, message_end_time=self._end or 0,
            metadata_count=len(self._metadata_index), schema_count=len(self._schemas))])
        group(Opcode.CHUNK_INDEX, self._chunks)
        group(Opcode.ATTACHMENT_INDEX, [])
        group(Opcode.METADATA_INDEX, self._metadata_index)
        offsets = start + b.count
        for g in groups:
            g.write(b)
        data = b.end()
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, start, offsets), zlib.crc32(data))
        self._emit(data)
        Footer(summary_start=start, summary_offset_start=offsets, summary_crc=crc).write(self._b)
        self._put()
        self._emit(MAGIC)
        try:
            self._f.close()
        except OSError as e:
            raise TripatrolError(f"cannot write {self.path}: {e.strerror or e}") from None


class WriterThread:
    """Chunks compressed and written beside the emulator: every call given
    to ``submit`` runs in one thread of its own, in the order given (so
    each file's records stay in order), while the caller goes on stepping
    the world (zstd, zlib and the file writes release the GIL).  At most
    `max_bytes` of submitted data wait at a time: past that, ``submit``
    waits for the oldest.  An error raised in the thread is raised again
    by the next ``submit`` or ``close``."""

    def __init__(self, max_bytes: int = 64 * 1024 * 1024):
        self._ex = ThreadPoolExecutor(max_workers=1, thread_name_prefix="tripatrol-chunks")
        self._pending: deque = deque()  # (future, bytes)
        self._bytes = 0
        self.max_bytes = max_bytes

    def _settle(self, wait: bool) -> None:
        while self._pending and (self._pending[0][0].done() or wait):
            f, size = self._pending.popleft()
            self._bytes -= size
            f.result()  # (raises what the call raised)

    def submit(self, fn, *args, size: int = 0) -> None:
        self._settle(False)
        while self._pending and self._bytes + size > self.max_bytes:
            f, n = self._pending.popleft()
            self._bytes -= n
            f.result()
        self._pending.append((self._ex.submit(fn, *args), size))
        self._bytes += size

    def close(self) -> None:
        """Everything submitted done (its first error raised), the thread ended."""
        try:
            self._settle(True)
        finally:
            self._ex.shutdown(wait=True)
