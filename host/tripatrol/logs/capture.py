"""Capturing a log stream from a serial port or a CAN bus into a log file.

    cap = Capture(writer, proto)                 # one per capture
    capture_serial(port, cap, duration=..., max_records=...)
    capture_can(bus, cap, can_log="raw.blf")

The loop reads what arrives, keeps the raw bytes or frames, decodes frames
into records (the firmware's own C decoders), writes both to the file and
flushes at least twice a second.  On a terminal a status line shows
records per second, robots seen and bad frames.  Damage costs the damaged
frames only: each is counted by reason, and the reader resynchronises at
the next frame.  A record of a type this host does not know is kept raw
and reported, never fatal.

The end: a socket:// stream closed by the other end, or a pty whose other
side closed it, is the normal end of a capture (exit 0, everything read
first).  A stream server ends each robot's stream with a record saying how
many records it sent (logs/records.py ``end_marker``): the capture keeps it
apart (``Capture.ends``), counts what it lacks as lost, and on CAN, where a
bus has no end, stops once every robot heard from has ended its stream.
"""
from __future__ import annotations

import os
import signal
import sys
import time
from contextlib import contextmanager
from typing import Callable, Optional

from ..errors import TripatrolError
from ..link.can import CanDecoder
from ..link.framing import FrameDecoder
from ..link.uart import PortGone, read_some
from ..outputs import check
from ..protocol import Protocol
from .mcapio import LogWriter
from .records import LogRecord, RobotBook, end_marker_sent

#: how a capture ended: the other end closed a socket (TCP: every byte
#: before the close arrived), or a pty's other side closed it
END_CLOSED = "closed by the other end"
END_HUNG_UP = "the other end closed the pty"
#: a CAN capture ends by itself once every robot heard from has ended its
#: stream and the bus has been quiet this long (seconds)
CAN_QUIET = 1.0


class Capture:
    """The decoding and bookkeeping of one capture (no I/O of its own but
    the writer's), so that it can be fed from any source."""

    def __init__(self, writer: LogWriter, proto: Protocol, *, status_out=None, status_every: float = 0.5,
                 on_record: Optional[Callable[[LogRecord], None]] = None):
        self.writer = writer
        self.proto = proto
        self.book = RobotBook()
        self.frames = FrameDecoder()
        self.can = None  # a CanDecoder once CAN frames arrive
        self.records = 0
        self.unknown: dict[int, int] = {}
        self.malformed = 0
        self.bytes = 0
        self.can_frames = 0
        self.hashes: set[int] = set()
        self.ends: dict[int, int] = {}  # robot -> records sent, from its end-of-stream record
        try:
            self._text_code = proto.message("text").code  # an end-of-stream record is a TEXT record
        except Exception:  # a description without TEXT: no end records
            self._text_code = None
        self.last_input = time.monotonic()
        self.status_out = status_out
        self.status_every = status_every
        self.on_record = on_record
        self._t0 = time.monotonic()
        self._last_status = self._t0
        self._last_count = 0
        self._line = False

    # ---- input --------------------------------------------------------------
    def feed_bytes(self, data: bytes, t: Optional[int] = None) -> None:
        if not data:
            return
        t = t if t is not None else time.time_ns()
        self.last_input = time.monotonic()
        self.bytes += len(data)
        self.writer.raw_serial(t, data)
        for raw in self.frames.feed(data):
            self._record(t, raw)

    def feed_can(self, msg, t: Optional[int] = None) -> None:
        if self.can is None:
            self.can = CanDecoder()
        t = t if t is not None else (int(msg.timestamp * 1e9) if msg.timestamp else time.time_ns())
        self.can_frames += 1
        self.last_input = time.monotonic()
        ext = msg.is_extended_id and not msg.is_remote_frame and not msg.is_error_frame
        self.writer.raw_can(t, msg.arbitration_id, ext, bytes(msg.data))
        raw = self.can.feed(msg)
        if raw is not None:
            self._record(t, raw)

    def _record(self, t: int, raw: bytes) -> None:
        if raw and raw[0] == self._text_code:
            d = self.proto.decode(raw)
            sent = end_marker_sent(d)
            if sent is not None and d.robot is not None:
                # the stream's own end, not one of the robot's records
                self.ends[d.robot] = sent
                self.writer.stream_end(t, d.robot, sent)
                return
        rec = self.book.add(self.proto, t, raw)
        if rec.ok:
            self.records += 1
            if rec.name == "hello":
                self.hashes.add(int(rec.values.get("hash", 0)))
        elif rec.error == "unknown_type":
            self.unknown[rec.code] = self.unknown.get(rec.code, 0) + 1
        else:
            self.malformed += 1
        self.writer.record(rec)
        if self.on_record is not None:
            self.on_record(rec)

    # ---- counters ------------------------------------------------------------
    def lost(self) -> dict[int, int]:
        """Records lost per robot: the gaps in its sequence numbers, or, once
        its stream ended, what it sent and the capture did not get."""
        return lost_per_robot(self.book, self.ends)

    def all_ended(self) -> bool:
        """Every robot heard from has ended its stream (and one has)."""
        return bool(self.ends) and all(r in self.ends for r in self.book.robots)

    @property
    def bad_frames(self) -> int:
        n = self.frames.stats.bad_frames
        if self.can is not None:
            n += self.can.bad_frames
        return n

    def stats(self) -> dict:
        s = {
            "records": self.records,
            "unknown": sum(self.unknown.values()),
            "unknown_types": {str(k): v for k, v in sorted(self.unknown.items())},
            "malformed": self.malformed,
            "bad_frames": self.bad_frames,
            "frame_drops": self.frames.stats.dropped,
            "bytes": self.bytes,
            "can_frames": self.can_frames,
            "robots": self.book.robots,
            "lost": sum(self.lost().values()),
            "ended": sorted(self.ends),
            "elapsed": round(time.monotonic() - self._t0, 3),
        }
        if self.can is not None:
            s["can_drops"] = self.can.dropped
        return s

    def tick(self, now: Optional[float] = None) -> None:
        """Flush and refresh the status line when due."""
        now = now if now is not None else time.monotonic()
        if self.writer.due(now):
            self.writer.status(time.time_ns(), self.stats())
            self.writer.flush()
        if self.status_out is not None and now - self._last_status >= self.status_every:
            rate = (self.records - self._last_count) / max(now - self._last_status, 1e-9)
            self._last_status, self._last_count = now, self.records
            line = (f"{rate:8.0f} rec/s  {self.records} records  {len(self.book.robots)} robots  "
                    f"{self.bad_frames} bad frames  {now - self._t0:6.1f} s")
            self.status_out.write("\r" + line + "\x1b[K")
            self.status_out.flush()
            self._line = True

    def finish(self, end: str = "stopped") -> dict:
        """Close the file with its summary; returns the final stats."""
        if self.can is not None:
            self.can.flush()
        stats = self.stats()
        stats["end"] = end
        if self._line and self.status_out is not None:
            self.status_out.write("\n")
            self.status_out.flush()
        self.writer.status(time.time_ns(), stats)
        self.writer.close(summary_metadata(stats, self.hashes))
        return stats


def summary_metadata(stats: dict, hashes) -> dict:
    """A file's "tripatrol.summary" metadata, from its capture's final
    stats (Capture.stats, with its "end") and the firmware hashes its
    robots' HELLOs gave."""
    return {
        "robots_seen": ",".join(map(str, stats["robots"])),
        "records": stats["records"],
        "unknown": stats["unknown"],
        "malformed": stats["malformed"],
        "bad_frames": stats["bad_frames"],
        "lost": stats["lost"],
        "firmware_hashes": ",".join(f"0x{h:08X}" for h in sorted(hashes)),
        "end": stats["end"],
        "end_time_ns": time.time_ns(),
    }


def lost_per_robot(book: RobotBook, ends: dict[int, int]) -> dict[int, int]:
    out = {r: n for r, n in book.lost.items() if n}
    for r, sent in ends.items():
        short = sent - book.records.get(r, 0)
        if short > out.get(r, 0):
            out[r] = short
    return out


def status_stream():
    """stderr when it is a terminal (the live status line), else None."""
    return sys.stderr if sys.stderr.isatty() else None


@contextmanager
def _sigterm_as_interrupt():
    """SIGTERM ends a capture as cleanly as Ctrl-C does."""
    def handler(signum, frame):
        raise KeyboardInterrupt
    try:
        old = signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


class _Limits:
    def __init__(self, cap: Capture, duration: Optional[float], max_records: Optional[int],
                 stop: Optional[Callable[[], bool]]):
        self.cap, self.stop = cap, stop
        self.deadline = time.monotonic() + duration if duration else None
        self.max_records = max_records

    def reached(self) -> Optional[str]:
        if self.max_records is not None and self.cap.records >= self.max_records:
            return "max-records"
        if self.deadline is not None and time.monotonic() >= self.deadline:
            return "duration"
        if self.stop is not None and self.stop():
            return "stopped"
        return None


def capture_serial(port, cap: Capture, *, duration: Optional[float] = None,
                   max_records: Optional[int] = None, stop: Optional[Callable[[], bool]] = None,
                   read_size: int = 4096) -> dict:
    """Capture from an open pyserial port until a limit, Ctrl-C/SIGTERM, or
    the end of the stream.  Returns the final stats; raises PortGone (after
    closing the file with what was captured) when the port fails."""
    limits = _Limits(cap, duration, max_records, stop)
    end = "stopped"
    with _sigterm_as_interrupt():
        try:
            while True:
                why = limits.reached()
                if why:
                    end = why
                    break
                cap.feed_bytes(read_some(port, read_size))
                cap.tick()
        except KeyboardInterrupt:
            end = "interrupted"
        except PortGone as e:
            if getattr(e, "closed_by_peer", False):
                end = END_HUNG_UP if getattr(e, "hung_up", False) else END_CLOSED
            else:
                stats = cap.finish(end="port went away")
                raise PortGone(f"{e}; kept {stats['records']} records in {cap.writer.path}") from None
    return cap.finish(end=end)


def _open_can_log(path: str, force: bool = False):
    import can
    ext = os.path.splitext(path)[1].lower()
    if ext not in (".log", ".asc", ".blf", ".csv", ".trc"):
        raise TripatrolError(f"--can-log {path}: use .log (can-utils candump), .asc, .blf, .csv or .trc")
    check(path, force, "--can-log")
    try:
        if os.path.lexists(path):
            os.unlink(path)  # (force) python-can's writer would follow a link there
        return can.Logger(path)
    except (OSError, ValueError) as e:
        raise TripatrolError(f"cannot write {path}: {e}") from None


def _flush_can_log(logger) -> None:
    f = getattr(logger, "file", None)
    if f is not None and hasattr(f, "flush"):
        try:
            f.flush()
        except (OSError, ValueError):
            pass


def capture_can(bus, cap: Capture, *, can_log: Optional[str] = None, force: bool = False,
                duration: Optional[float] = None,
                max_records: Optional[int] = None, stop: Optional[Callable[[], bool]] = None) -> dict:
    """Capture from an open python-can bus; optionally also write the raw
    frames to a python-can log file chosen by extension (.log, .asc, .blf),
    refused when it exists unless `force`."""
    import can
    logger = _open_can_log(can_log, force) if can_log else None
    blf = bool(can_log) and can_log.lower().endswith(".blf")
    limits = _Limits(cap, duration, max_records, stop)
    end = "stopped"
    try:
        with _sigterm_as_interrupt():
            try:
                while True:
                    why = limits.reached()
                    if why:
                        end = why
                        break
                    if cap.all_ended() and time.monotonic() - cap.last_input >= CAN_QUIET:
                        end = "every stream ended"
                        break
                    msg = bus.recv(timeout=0.05)
                    while msg is not None:
                        cap.feed_can(msg)
                        if logger is not None:
                            if blf and not isinstance(msg.channel, int):
                                msg.channel = None  # BLF channels are numbers (default 1)
                            logger(msg)
                        if cap.writer.due() or (max_records is not None and cap.records >= max_records):
                            break
                        msg = bus.recv(timeout=0)
                    if logger is not None and cap.writer.due():
                        _flush_can_log(logger)
                    cap.tick()
            except KeyboardInterrupt:
                end = "interrupted"
            except (can.CanError, OSError) as e:
                stats = cap.finish(end="bus went away")
                text = (str(e).strip() or type(e).__name__).splitlines()[0]
                raise PortGone(f"the CAN bus went away ({text}); kept {stats['records']} records "
                               f"in {cap.writer.path}") from None
    finally:
        if logger is not None:
            logger.stop()
    return cap.finish(end=end)
