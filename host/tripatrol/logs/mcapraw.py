"""Reading a log file's /records fast: the raw records of a plain MCAP file.

``PlainWalk`` walks a file that is plain (every chunk's CRC checks, every
message's channel is defined before it, the file ends with its footer or
is cut at its end) with struct, the decompressor and, inside the chunks, a
C walk (tp_mcap_walk) that notes where each record is and steps over the
other channels' messages by their channel id.  Anything else (a damaged
chunk, unreadable bytes, a record the walk does not expect) raises
``NotPlain`` (or the parser's own error): ``mcapio.read_raw`` then reads
the file again through ``iter_mcap``, whose rules decide what a damaged
file holds.  The records come as a ``RawLog``: undecoded, left in the
chunks' bytes, no Python object per record.
"""
from __future__ import annotations

import json
import struct
import zlib
from io import BytesIO
from typing import Optional

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Metadata

from .._core import ffi, lib
from .mcaplayout import END_TOPIC, MAGIC, RECORD_SCHEMA, RECORD_SCHEMA_ENCODING, RECORDS_TOPIC

#: the smallest MCAP Message record (opcode, length, its head): the most a chunk can hold
MSG_RECORD_MIN = 9 + 22
#: a Message record's head: channel id u16, sequence u32, log time u64, publish time u64 (the MCAP spec)
MSG_HEAD = 22

_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
_TOP = struct.Struct("<BQ").unpack_from  # a record's opcode and length
_KNOWN = frozenset(int(o) for o in Opcode)
OP_CHUNK, OP_MESSAGE, OP_CHANNEL, OP_SCHEMA = (int(Opcode.CHUNK), int(Opcode.MESSAGE), int(Opcode.CHANNEL),
                                               int(Opcode.SCHEMA))
OP_FOOTER, OP_HEADER, OP_DATA_END = int(Opcode.FOOTER), int(Opcode.HEADER), int(Opcode.DATA_END)
OP_MESSAGE_INDEX, OP_METADATA = int(Opcode.MESSAGE_INDEX), int(Opcode.METADATA)


class NotPlain(Exception):
    """The fast walk meets what iter_mcap must decide."""


def end_of(data) -> Optional[tuple[int, int]]:
    """A /capture/end message's (robot, sent), or None."""
    try:
        end = json.loads(bytes(data))
        return int(end["robot"]), int(end["sent"])
    except (ValueError, KeyError, TypeError, RecursionError):
        return None


class RawLog:
    """What ``read_raw`` reads of a log file: its records undecoded, and
    what says whether the file is whole (as ``read_log`` has it).

    The records are kept as the file's chunks hold them: record i is
    ``data[off[i]:off[i] + size[i]]``, logged at ``t[i]`` (numpy arrays),
    so that a reader of a robot's hour (some 20,000 records) makes no
    Python object per record; ``records`` gives them as (log time, bytes)."""

    def __init__(self, path: str, records=(), schema: Optional[bytes] = None):
        self.path = path
        self.schema = schema                  # the first records.json schema's data
        self.metadata: dict = {}              # name -> {key: value}
        self.truncation = ""                  # why the file ends early ("" when it does not)
        self.damaged = 0                      # chunks or byte runs skipped as unreadable
        self.ends: dict = {}                  # robot -> records sent (its end marker)
        self._store = RecordStore()
        for t, b in records:
            self._store.add(t, b)

    @property
    def truncated(self) -> bool:
        return bool(self.truncation)

    @property
    def data(self) -> bytes:
        """The bytes the records sit in."""
        return self._store.data

    @property
    def off(self):
        return self._store.off[:self._store.n]

    @property
    def size(self):
        return self._store.size[:self._store.n]

    @property
    def t(self):
        return self._store.t[:self._store.n]

    def __len__(self) -> int:
        return self._store.n

    @property
    def records(self) -> list:
        """(log time, record bytes) of every record, in file order."""
        d, off, size, t = self._store.data, self.off.tolist(), self.size.tolist(), self.t.tolist()
        return [(t[i], bytes(d[off[i]:off[i] + size[i]])) for i in range(len(off))]

    def add(self, t: int, record) -> None:
        """One record more (the slow reader's way in)."""
        self._store.add(t, record)


class RecordStore:
    """The records of a RawLog as read: the bytes they sit in (the chunks'
    contents, one after the other) and where each is."""

    def __init__(self) -> None:
        import numpy as np  # (numpy only once records are read: the command line starts lighter)
        self._parts: list = []   # the bytes, in pieces (decompressed chunks, single records)
        self._size = 0           # their total length
        self._data = None        # the pieces joined, once asked for
        self.n = 0
        self.off = np.zeros(1024, dtype=np.uint64)
        self.size = np.zeros(1024, dtype=np.uint32)
        self.t = np.zeros(1024, dtype=np.int64)
        self.kind = None         # the C walk's channel table (PlainWalk's)

    @property
    def data(self) -> bytes:
        if self._data is None or len(self._parts) > 1:
            self._data = b"".join(self._parts)
            self._parts = [self._data]
        return self._data

    def _piece(self, buf) -> int:
        """buf appended to the bytes; where it starts."""
        base = self._size
        self._parts.append(buf)
        self._size += len(buf)
        return base

    def room(self, more: int) -> None:
        """Arrays for `more` records beyond those held."""
        import numpy as np
        if self.n + more > len(self.off):
            cap = max(2 * len(self.off), self.n + more)
            self.off, self.size, self.t = (np.resize(a, cap) for a in (self.off, self.size, self.t))

    def add(self, t: int, record) -> None:
        self.room(1)
        self.off[self.n], self.size[self.n], self.t[self.n] = self._piece(bytes(record)), len(record), t
        self.n += 1

    def chunk(self, buf: bytes, walk_stop) -> None:
        """A decompressed chunk's records: its /records messages noted by
        the C walk (tp_mcap_walk, with `kind` the channel table), every
        other record handed to walk_stop(buf, at, end) -> the offset after
        it."""
        first, end, at = self.n, len(buf), 0
        self.room(end // MSG_RECORD_MIN + 1)  # as many as the chunk can hold
        n = ffi.new("size_t *", self.n)
        cbuf, kind = ffi.from_buffer("uint8_t[]", buf), ffi.from_buffer("uint8_t[]", self.kind)
        off, size, t = (ffi.from_buffer(c, a) for c, a in (("uint64_t[]", self.off), ("uint32_t[]", self.size),
                                                          ("int64_t[]", self.t)))
        while at < end:
            got = lib.tp_mcap_walk(cbuf, end, at, kind, off, size, t, len(self.off), n)
            if got < 0 or (got < end and n[0] == len(self.off)):
                raise NotPlain("a record cut short inside a chunk")
            at = walk_stop(buf, got, end) if got < end else got
        self.n = n[0]
        self.off[first:self.n] += self._piece(buf)  # (the walk's offsets are the chunk's)


class PlainWalk:
    """One walk over the bytes of a file that starts with MCAP's magic.
    ``read()`` returns its RawLog, or raises NotPlain (or a parser's or a
    decompressor's error) where iter_mcap must read the file instead."""

    def __init__(self, path: str, data: bytes):
        self.data, self.size, self.view = data, len(data), memoryview(data)
        self.raw = RawLog(path)
        self.store = self.raw._store
        self.store.kind = bytearray(65536)  # channel id -> what the C walk does with its messages (TP_MCAP_*)
        self.record_ids: set[int] = set()  # channels of /records
        self.end_ids: set[int] = set()     # channels of the end markers
        self.seen_ids: set[int] = set()    # every channel defined so far
        self._zstd = None                  # one decompressor for all chunks

    def read(self) -> RawLog:
        data, size = self.data, self.size
        at = len(MAGIC)
        data_end = False
        cut = None  # why the walk stopped before the footer (iter_mcap's words)
        while True:
            if at + 9 > size:  # cut at the end; iter_mcap reads up to there too
                cut = ("the summary section at the end is cut (all data was read)" if data_end
                       else "no end of data" if at == size else "a record cut short")
                break
            op, end = _TOP(data, at)
            end += at + 9
            if op == OP_MESSAGE_INDEX and end <= size:
                at = end  # (what it says is not needed: the chunk's messages are read one by one)
                continue
            misplaced = ((op == OP_FOOTER and end + len(MAGIC) != size) or (op == OP_HEADER and at != len(MAGIC))
                         or (op == OP_DATA_END and end - at - 9 != 4))
            if op not in _KNOWN or end > size or misplaced:
                if data_end:
                    cut = "the summary section at the end is cut or damaged (all data was read)"
                    break
                if op in _KNOWN and end > size and not self._good_chunk_after(at):
                    cut = "a chunk cut short" if op == OP_CHUNK else "a record cut short"
                    break  # the last record cut short: nothing after it
                raise NotPlain(f"unreadable bytes at offset {at}")
            if op == OP_CHUNK:
                if data_end:
                    raise NotPlain("a chunk after the end of data")
                self.store.chunk(self._chunk(at + 9, end), self._walk_stop)
            elif op == OP_MESSAGE or op == OP_CHANNEL or op == OP_SCHEMA:
                if data_end and op == OP_MESSAGE:
                    raise NotPlain("a message after the end of data")
                self._record(data, op, at + 9, end)
            elif op == OP_METADATA:
                m = Metadata.read(ReadDataStream(BytesIO(data[at + 9:end])))
                self.raw.metadata[m.name] = dict(m.metadata)
            elif op == OP_DATA_END:
                data_end = True
            elif op == OP_FOOTER:
                break
            at = end
        self.raw.truncation = cut or ""
        return self.raw

    @staticmethod
    def _string(buf, p: int, end: int) -> tuple[str, int]:
        n = _U32.unpack_from(buf, p)[0]
        if p + 4 + n > end:
            raise NotPlain("a string past its record")
        return bytes(buf[p + 4:p + 4 + n]).decode("utf-8"), p + 4 + n

    def _record(self, buf, op: int, p: int, end: int) -> None:
        """A message, channel or schema record, its body from p to end."""
        if op == OP_MESSAGE:
            if end - p < MSG_HEAD:
                raise NotPlain("a message cut short")
            cid = _U16.unpack_from(buf, p)[0]
            if cid in self.record_ids:
                self.store.add(_U64.unpack_from(buf, p + 6)[0], bytes(buf[p + MSG_HEAD:end]))
            elif cid in self.end_ids:
                e = end_of(buf[p + MSG_HEAD:end])
                if e is None:
                    raise NotPlain("an end marker that does not read")
                self.raw.ends[e[0]] = e[1]
            elif cid not in self.seen_ids:
                raise NotPlain("a message of a channel not defined before it")
        elif op == OP_CHANNEL:
            cid = _U16.unpack_from(buf, p)[0]
            topic, _ = self._string(buf, p + 4, end)
            self.seen_ids.add(cid)
            self.record_ids.discard(cid)
            self.end_ids.discard(cid)
            if topic == RECORDS_TOPIC:
                self.record_ids.add(cid)
            elif topic == END_TOPIC[0]:
                self.end_ids.add(cid)
            self.store.kind[cid] = (lib.TP_MCAP_TAKE if topic == RECORDS_TOPIC else
                                    lib.TP_MCAP_STOP if topic == END_TOPIC[0] else lib.TP_MCAP_SKIP)
        elif op == OP_SCHEMA:
            name, q = self._string(buf, p + 2, end)
            encoding, q = self._string(buf, q, end)
            n = _U32.unpack_from(buf, q)[0]
            if q + 4 + n > end:
                raise NotPlain("a schema cut short")
            if self.raw.schema is None and name == RECORD_SCHEMA and encoding == RECORD_SCHEMA_ENCODING:
                self.raw.schema = bytes(buf[q + 4:q + 4 + n])

    def _chunk(self, p: int, end: int):
        """The records of the chunk record whose body runs from p to end
        (its CRC checked)."""
        data = self.data
        if end - p < 40:
            raise NotPlain("a chunk record too short")
        usize = _U64.unpack_from(data, p + 16)[0]
        crc = _U32.unpack_from(data, p + 24)[0]
        compression, q = self._string(data, p + 28, end)
        n = _U64.unpack_from(data, q)[0]
        if q + 8 + n != end or not crc:
            raise NotPlain("a chunk of another length, or without a CRC")
        body = self.view[q + 8:end]
        if compression == "zstd":
            if self._zstd is None:
                import zstandard  # (the decompressors load only for a file that needs one)
                self._zstd = zstandard.ZstdDecompressor()
            buf = self._zstd.decompress(body, max_output_size=usize)
        elif compression == "lz4":
            import lz4.frame
            buf = lz4.frame.decompress(body)
        elif compression == "":
            buf = bytes(body)
        else:
            raise NotPlain(f"compression {compression!r}")
        if zlib.crc32(buf) != crc:
            raise NotPlain("a chunk's CRC does not check")
        return buf

    def _walk_stop(self, buf, at: int, end: int) -> int:
        """A record of a chunk the C walk left to Python (a channel, a
        schema, a message of the end markers' channel or of no channel
        defined before it); the offset after it."""
        op, length = _TOP(buf, at)
        self._record(buf, op, at + 9, at + 9 + length)
        return at + 9 + length

    def _good_chunk_after(self, at: int) -> bool:
        """Whether a chunk whose CRC checks starts after `at` (where
        iter_mcap, meeting bytes it cannot read, would go on)."""
        data, size = self.data, self.size
        p = data.find(bytes([OP_CHUNK]), at + 1)
        while p != -1:
            if p + 9 <= size:
                e = p + 9 + _U64.unpack_from(data, p + 1)[0]
                if e <= size:
                    try:
                        self._chunk(p + 9, e)
                        return True
                    except Exception:  # no good chunk there
                        pass
            p = data.find(bytes([OP_CHUNK]), p + 1)
        return False
