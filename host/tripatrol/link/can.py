"""Log records on CAN, through python-can and the firmware's own mapping.

The identifier layout and the segmentation are implemented once, in C
(firmware/log/src/logcan.c, logcan.h; described in protocol/records.json
"can"): the robot segments with it and this module reassembles with the
same code through cffi.

    bus = open_bus("udp_multicast:239.74.163.2")   # INTERFACE:CHANNEL
    dec = CanDecoder()
    rec = dec.feed(msg)                       # a record when msg completes one
    for msg in to_messages(record): bus.send(msg)
"""
from __future__ import annotations

import os
import socket
from typing import Optional

from .._core import ffi, lib
from ..cnames import names
from ..errors import TripatrolError

DROP_REASONS = names(lib.tp_can_drop_name, lib.TP_CAN_DROP_COUNT)  # tp_can_drop
BAD_REASONS = DROP_REASONS[1:]  # foreign frames are other traffic, not damage
KINDS = names(lib.tp_can_kind_name, lib.TP_CAN_NEXT + 1)  # tp_can_kind


def parse_can_spec(text: str) -> tuple[str, str]:
    """'socketcan:can0' -> ('socketcan', 'can0').  The channel is everything
    after the first colon (udp_multicast addresses may hold colons)."""
    interface, sep, channel = text.partition(":")
    if not sep or not interface or not channel:
        raise TripatrolError(f"{text!r} is not INTERFACE:CHANNEL "
                             "(e.g. socketcan:can0, udp_multicast:239.74.163.2)")
    return interface, channel


#: python-can interfaces whose bus reaches only the process that opened it
IN_PROCESS_ONLY = ("virtual",)


def check_between_processes(spec: str, what: str) -> None:
    """A command line's bus must reach other processes: refuse python-can's
    `virtual` interface (frames never leave the process) and name the one
    that does the same job between processes."""
    interface, _ = parse_can_spec(spec)
    if interface in IN_PROCESS_ONLY:
        raise TripatrolError(f"{what} {spec}: python-can's {interface} bus reaches only its own process, "
                             "so nothing from another process arrives; between processes on one machine "
                             "use udp_multicast:239.74.163.2 (any IPv4 multicast group)")


#: bytes of receive buffer asked for on a bus that is a socket (udp_multicast,
#: socketcan): a stream sent in a burst would overflow the default one
RECEIVE_BUFFER = 8 << 20


def open_bus(spec: str, receive_buffer: Optional[int] = None, **kwargs):
    """A python-can bus for 'INTERFACE:CHANNEL'; `receive_buffer`: ask for
    that large a socket receive buffer (the kernel may give less)."""
    import can
    interface, channel = parse_can_spec(spec)
    try:
        bus = can.Bus(interface=interface, channel=channel, **kwargs)
    except (can.CanError, ValueError, OSError, ImportError, NotImplementedError) as e:
        text = (str(e).strip() or type(e).__name__).splitlines()[0]
        raise TripatrolError(f"cannot open CAN bus {spec}: {text}") from None
    if receive_buffer:
        _grow_receive_buffer(bus, receive_buffer)
    return bus


def _grow_receive_buffer(bus, size: int) -> None:
    try:
        fd = bus.fileno()
    except (NotImplementedError, AttributeError, OSError, ValueError):
        return
    if not isinstance(fd, int) or fd < 0:
        return
    try:
        s = socket.socket(fileno=os.dup(fd))
    except OSError:
        return  # not a socket
    try:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size)
    except OSError:
        pass
    finally:
        s.close()


def can_id(type_code: int, kind: int, index: int, robot: int) -> int:
    return lib.tp_can_id(type_code, kind, index, robot)


def split_id(arbitration_id: int) -> dict:
    """The fields of an identifier of this layout."""
    return {"type": (arbitration_id >> lib.TP_CAN_TYPE_SHIFT) & 0x3F,
            "kind": (arbitration_id >> lib.TP_CAN_KIND_SHIFT) & 0x3,
            "index": (arbitration_id >> lib.TP_CAN_INDEX_SHIFT) & 0x1F,
            "robot": arbitration_id & 0xFFFF}


def segment(record: bytes) -> list[tuple[int, bytes]]:
    """A record as CAN frames: [(29-bit id, data), ...]."""
    frames = ffi.new("tp_can_frame[]", lib.TP_CAN_MAX_FRAMES)
    n = lib.tp_can_segment(record, len(record), frames, lib.TP_CAN_MAX_FRAMES)
    if n == 0:
        raise TripatrolError(f"a record of {len(record)} bytes (type {record[:1].hex() or '-'}) "
                             "cannot go on CAN (type 1..63, 3..250 bytes)")
    return [(int(frames[i].id), bytes(ffi.buffer(frames[i].data, frames[i].dlc))) for i in range(n)]


def to_messages(record: bytes, timestamp: float = 0.0) -> list:
    import can
    return [can.Message(arbitration_id=i, is_extended_id=True, data=d, timestamp=timestamp)
            for i, d in segment(record)]


def robot_filter(robot: int) -> dict:
    """A python-can filter selecting one robot's frames."""
    return {"can_id": robot & 0xFFFF, "can_mask": 0xFFFF, "extended": True}


def type_filter(type_code: int) -> dict:
    """A python-can filter selecting one record type."""
    return {"can_id": (type_code & 0x3F) << lib.TP_CAN_TYPE_SHIFT,
            "can_mask": 0x3F << lib.TP_CAN_TYPE_SHIFT, "extended": True}


class CanDecoder:
    """Reassembles records from frames (the C reassembler; `slots` records
    may be in progress at once, one per (robot, type))."""

    def __init__(self, slots: int = 256):
        self._slots = ffi.new("tp_can_slot[]", slots)
        self._r = ffi.new("tp_can_reasm *")
        lib.tp_can_reasm_init(self._r, self._slots, slots)
        self._rec = ffi.new("uint8_t[]", lib.TP_FRAME_MAX_RECORD)
        self._feed = lib.tp_can_reasm_feed
        self.frames = 0

    def feed_frame(self, arbitration_id: int, extended: bool, data: bytes) -> Optional[bytes]:
        self.frames += 1
        n = self._feed(self._r, arbitration_id, 1 if extended else 0, data, len(data), self._rec)
        return bytes(ffi.buffer(self._rec, n)) if n >= 0 else None

    def feed(self, msg) -> Optional[bytes]:
        """One python-can Message."""
        ext = msg.is_extended_id and not msg.is_remote_frame and not msg.is_error_frame
        return self.feed_frame(msg.arbitration_id, ext, bytes(msg.data))

    def flush(self) -> int:
        """End of input: records in progress are dropped (counted)."""
        return lib.tp_can_reasm_flush(self._r)

    @property
    def records(self) -> int:
        return int(self._r.records)

    @property
    def dropped(self) -> dict[str, int]:
        return {r: int(self._r.dropped[i]) for i, r in enumerate(DROP_REASONS)}

    @property
    def bad_frames(self) -> int:
        d = self.dropped
        return sum(d[r] for r in BAD_REASONS)
