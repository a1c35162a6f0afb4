"""One robot's C logger (tp_logger, firmware/log/include/tripatrol/logrec.h),
held from Python: what the emulator attaches to a streamed robot's node.

    lg = RobotLogger(robot=3, role=0, round_ms=500)
    # in the node's configuration (C side or through cffi):
    #   cfg.events.event = lg.event_hook   cfg.events.ctx = lg.ctx
    lg.hello(now)                          # at boot
    every round, after tp_node_step:
        lg.end_round(node_ptr)             # HELLO / ROUND / DROPS as their periods say
        stream.send_round(lg.take())       # the records, as the robot sends them
"""
from __future__ import annotations

from .._core import ffi, lib


class RobotLogger:
    def __init__(self, robot: int, role: int = 0, round_ms: int = 500):
        self.ptr = ffi.new("tp_logger *")
        lib.tp_logger_init(self.ptr, robot, role, round_ms)
        self._buf = ffi.new("uint8_t[]", lib.TP_LOG_MAX_LEN)
        self._taken: list[bytes] = []  # records taken early (between snapshot parts)

    def black_box(self, snap_period: int = int(lib.TP_LOG_DEFAULT_SNAP_PERIOD)) -> None:
        """Record the robot's rounds too (INPUT, OUTPUT, SNAP records), with a
        snapshot at once and then every snap_period rounds (0: only the first)."""
        self.ptr.en_bbox = 1
        self.ptr.snap_period = int(snap_period)
        self.ptr.bb_snapped = 0

    def snapshot_if_due(self, node) -> None:
        """Before the node's step: its snapshot, if one is due (the parts are
        taken out of the ring one by one, as a robot drains them)."""
        if not lib.tp_logger_snap_due(self.ptr, node):
            return
        for k in range(lib.tp_logger_snap_parts(node)):
            if lib.tp_logger_snap_part(self.ptr, node, k) != 0:
                lib.tp_logger_snap_cut(self.ptr)
                return
            self._taken.extend(self._pop_all())
        lib.tp_logger_snap_done(self.ptr)

    @property
    def ctx(self):
        """The events.ctx to give the node (a void *)."""
        return ffi.cast("void *", self.ptr)

    @property
    def event_hook(self):
        """The events.event function pointer (tp_logger_on_event)."""
        return ffi.addressof(lib, "tp_logger_on_event")

    def hello(self, now: int) -> None:
        lib.tp_logger_hello(self.ptr, now & 0xFFFF)

    def text(self, now: int, text: str, level: int = 1) -> None:
        data = text.encode("utf-8")
        lib.tp_logger_text(self.ptr, now & 0xFFFF, level, data, len(data))

    def end_round(self, node) -> None:
        """node: a `struct tp_node *` (cdata)."""
        lib.tp_logger_end_round(self.ptr, node)

    def command(self, now: int, record: bytes) -> int:
        return lib.tp_logger_command(self.ptr, now & 0xFFFF, record, len(record))

    def _pop_all(self) -> list[bytes]:
        out = []
        while True:
            n = lib.tp_logger_pop(self.ptr, self._buf, lib.TP_LOG_MAX_LEN)
            if n == 0:
                return out
            out.append(bytes(ffi.buffer(self._buf, n)))

    def take(self) -> list[bytes]:
        """Every queued record, oldest first (the ring is emptied)."""
        out, self._taken = self._taken, []
        out.extend(self._pop_all())
        return out

    @property
    def lost(self) -> int:
        return int(self.ptr.lost)
