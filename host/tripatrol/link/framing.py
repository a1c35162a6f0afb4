"""COBS + CRC-16 framing of log records, by the firmware's own C code.

The host decodes with the same functions the robot encodes with
(firmware/log/src/frame.c, through cffi), so the two cannot disagree.
Wire format: protocol/framing.md.
"""
from __future__ import annotations

from dataclasses import dataclass

from .._core import ffi, lib
from ..cnames import names
from ..errors import TripatrolError

MAX_RECORD = lib.TP_FRAME_MAX_RECORD
DROP_REASONS = names(lib.tp_frame_drop_name, lib.TP_FRAME_DROP_COUNT)  # tp_frame_drop


def crc16(data: bytes) -> int:
    """The frame check, CRC-16/GENIBUS."""
    return lib.tp_frame_crc(data, len(data))


def encode_frame(record: bytes) -> bytes:
    """One record as it goes on the wire, ending in the 0x00 delimiter."""
    if len(record) > MAX_RECORD:
        raise TripatrolError(f"a record is at most {MAX_RECORD} bytes (got {len(record)})")
    out = ffi.new("uint8_t[]", MAX_RECORD + 8)
    n = lib.tp_frame_encode(record, len(record), out, len(out))
    return bytes(ffi.buffer(out, n))


def command_frame(record: bytes) -> bytes:
    """A host command as a host sends it: a 0x00 first, so that console text
    typed before it never runs into the frame (tripatrol/console.h), then
    the frame."""
    return b"\x00" + encode_frame(record)


@dataclass
class FrameStats:
    frames: int
    dropped: dict[str, int]

    @property
    def bad_frames(self) -> int:
        return sum(self.dropped.values())


class FrameDecoder:
    """Streaming decoder: ``feed(chunk)`` returns the records completed by it.
    Damaged frames are dropped and counted by reason; the decoder picks up
    again at the next 0x00."""

    def __init__(self) -> None:
        self._d = ffi.new("tp_frame_decoder *")
        lib.tp_frame_decoder_init(self._d)
        self._record = ffi.new("uint8_t[]", MAX_RECORD)
        self._consumed = ffi.new("size_t *")

    def feed(self, data: bytes) -> list[bytes]:
        records = []
        view = ffi.from_buffer(data)
        offset, total = 0, len(data)
        while offset < total:
            n = lib.tp_frame_decoder_push(self._d, view + offset, total - offset,
                                          self._consumed, self._record)
            offset += self._consumed[0]
            if n >= 0:
                records.append(bytes(ffi.buffer(self._record, n)))
        return records

    @property
    def stats(self) -> FrameStats:
        return FrameStats(frames=int(self._d.frames),
                          dropped={r: int(self._d.dropped[i]) for i, r in enumerate(DROP_REASONS)})
