"""Serving one robot's log stream: the emulator's (and the stand-in's) side.

A robot's log records (bytes made by the firmware's C encoder) go out as
the real robot would send them: COBS frames on a byte stream, or CAN frames
of the firmware's own mapping.  Targets:

  tcp:HOST:PORT          listen, wait for one client (as QEMU's
                         ``-serial tcp:...,server=on`` does), then stream;
                         PORT 0 picks a free port (see ``LogStream.where``)
  pty                    a pseudo-terminal; its path is announced, streaming
                         starts once a reader opens it
  can:INTERFACE:CHANNEL  python-can (``virtual:NAME``, ``udp_multicast:ADDR``,
                         ``socketcan:can0``, ...)

Pacing: ``realtime=True`` sends round k no earlier than k * round_ms after
the first; ``baud=B`` (byte streams) holds the bytes to B/10 per second, as
a UART would.  Host commands a client sends back (framed records: PING,
SET_LOG, HELLO_REQ) are handed to ``on_command``.

Use from the emulator (one LogStream per streamed robot):

    s = LogStream("tcp:127.0.0.1:5000", robot=3, realtime=True, round_ms=500,
                  announce=print)
    s.open()                 # binds / opens; announces where
    s.wait_ready()           # a client connected (pty: a reader opened it)
    for each round: s.send_round(records_of_robot_3_this_round)
    s.close()

``send_round`` raises StreamClosed when the client went away.

The end: ``close()`` sends one last record for the robot, a TEXT record
saying how many records it sent (logs/records.py ``end_marker``), so that a
capture knows it saw the whole stream and what it lacks; then it lets the
reader take what is still on its way (a pty drops what the reader has not
read when its other side closes; a TCP close is a shutdown, then the
reader's close) before closing.  ``end_marker=False`` sends none.
"""
from __future__ import annotations

import os
import select
import socket
import struct
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Optional

from ..errors import RunFailure, TripatrolError
from ..link.can import open_bus, parse_can_spec, to_messages
from ..link.framing import FrameDecoder, encode_frame
from ..protocol import get
from .records import end_marker


class StreamClosed(RunFailure):
    """The reader of a log stream went away."""


@dataclass
class Target:
    kind: str            # "tcp", "pty" or "can"
    host: str = ""
    port: int = 0
    interface: str = ""
    channel: str = ""

    def __str__(self) -> str:
        if self.kind == "tcp":
            return f"tcp:{self.host}:{self.port}"
        if self.kind == "can":
            return f"can:{self.interface}:{self.channel}"
        return "pty"


def parse_target(text: str) -> Target:
    """'tcp:HOST:PORT', 'pty' or 'can:INTERFACE:CHANNEL'."""
    kind, _, rest = text.partition(":")
    if kind == "pty" and not rest:
        return Target("pty")
    if kind == "tcp":
        host, sep, port = rest.rpartition(":")
        try:
            p = int(port)
            if not sep or not host or not 0 <= p <= 65535:
                raise ValueError
        except ValueError:
            raise TripatrolError(f"{text!r}: a TCP target is tcp:HOST:PORT (e.g. tcp:127.0.0.1:5000)") from None
        return Target("tcp", host=host.strip("[]"), port=p)
    if kind == "can":
        iface, chan = parse_can_spec(rest)
        return Target("can", interface=iface, channel=chan)
    raise TripatrolError(f"{text!r}: a log stream target is tcp:HOST:PORT, pty or can:INTERFACE:CHANNEL")


def parse_log_stream(text: str) -> tuple[int, Target]:
    """'ROBOT=TARGET' (the --log-stream argument) -> (robot id, target)."""
    robot, sep, target = text.partition("=")
    try:
        rid = int(robot)
        if not sep or not 0 <= rid <= 65534:
            raise ValueError
    except ValueError:
        raise TripatrolError(f"{text!r}: a log stream is ROBOT=TARGET, ROBOT a robot id "
                             "(e.g. 3=tcp:127.0.0.1:5000, 3=pty, 3=can:udp_multicast:239.74.163.2)") from None
    return rid, parse_target(target)


class LogStream:
    """One robot's log stream served on one target."""

    def __init__(self, target, *, robot: Optional[int] = None, realtime: bool = False,
                 round_ms: float = 500.0, baud: Optional[int] = None,
                 announce: Optional[Callable[[str], None]] = None,
                 on_command: Optional[Callable[[bytes], None]] = None,
                 mangle: Optional[Callable[[bytes], bytes]] = None, end_marker: bool = True):
        self.target = parse_target(target) if isinstance(target, str) else target
        self.robot = robot
        self.realtime = realtime
        self.round_ms = float(round_ms)
        self.baud = baud
        self.announce = announce
        self.on_command = on_command
        self.mangle = mangle
        self.end_marker = end_marker
        self.where = ""
        self._last: Optional[tuple[int, int, int]] = None  # (robot, round16, seq) last sent
        self.rounds = 0
        self.records = 0
        self.bytes = 0
        self.frames = 0
        self._listener: Optional[socket.socket] = None
        self._conn: Optional[socket.socket] = None
        self._master: Optional[int] = None
        self._bus = None
        self._t0: Optional[float] = None
        self._cmd = FrameDecoder()
        self._ended = False

    # ---- set-up ------------------------------------------------------------------
    def open(self) -> str:
        """Bind, open the pty or the bus.  Returns (and announces) where."""
        t = self.target
        if t.kind == "tcp":
            try:
                info = socket.getaddrinfo(t.host, t.port, type=socket.SOCK_STREAM)[0]
                s = socket.socket(info[0], socket.SOCK_STREAM)
                s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
                s.bind(info[4])
                s.listen(1)
            except OSError as e:
                raise TripatrolError(f"cannot listen on {t}: {e.strerror or e}") from None
            self._listener = s
            host, port = s.getsockname()[:2]
            self.where = f"tcp:{host}:{port}"
        elif t.kind == "pty":
            import tty
            master, slave = os.openpty()
            tty.setraw(slave)  # bytes pass unchanged (no CR/LF translation, no echo)
            self.where = os.ttyname(slave)
            os.close(slave)  # the reader's open is what we wait for
            os.set_blocking(master, False)
            self._master = master
        else:
            self._bus = open_bus(f"{t.interface}:{t.channel}")
            self.where = str(t)
        if self.announce is not None:
            who = f"robot {self.robot} " if self.robot is not None else ""
            self.announce(f"{who}log stream on {self.where}")
        return self.where

    def wait_ready(self, timeout: Optional[float] = None) -> None:
        """tcp: accept one client; pty: wait until a reader opens it."""
        deadline = time.monotonic() + timeout if timeout is not None else None
        if self._listener is not None and self._conn is None:
            self._listener.settimeout(timeout)
            try:
                conn, _ = self._listener.accept()
            except socket.timeout:
                raise RunFailure(f"no client connected to {self.where} within {timeout} s") from None
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            conn.settimeout(None)
            self._conn = conn
        elif self._master is not None:
            p = select.poll()
            p.register(self._master, select.POLLHUP)
            while p.poll(0) and p.poll(0)[0][1] & select.POLLHUP:
                if deadline is not None and time.monotonic() >= deadline:
                    raise RunFailure(f"nobody opened {self.where} within {timeout} s")
                time.sleep(0.01)
        self._t0 = time.monotonic()

    # ---- streaming -------------------------------------------------------------------
    def _pace_round(self) -> None:
        if self._t0 is None:
            self._t0 = time.monotonic()
        if self.realtime:
            due = self._t0 + self.rounds * self.round_ms / 1000.0
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def _pace_bytes(self) -> None:
        if self.baud and self._t0 is not None:
            due = self._t0 + self.bytes * 10.0 / self.baud
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def send_round(self, records: Iterable[bytes]) -> None:
        """Send one round's records (paced as configured)."""
        self._pace_round()
        records = list(records)
        self._send(records)
        self.records += len(records)
        self.rounds += 1
        for rec in reversed(records):
            if len(rec) >= 6:  # the record header: type, robot u16, round u16, seq
                self._last = (int.from_bytes(rec[1:3], "big"), int.from_bytes(rec[3:5], "big"), rec[5])
                break

    def _send(self, records: list[bytes]) -> None:
        if self._bus is not None:
            for rec in records:
                for msg in to_messages(rec, timestamp=time.time()):
                    try:
                        self._bus.send(msg)
                    except Exception as e:  # python-can raises several kinds
                        raise StreamClosed(f"CAN send on {self.where} failed: {e}") from None
                    self.frames += 1
        else:
            data = b"".join(encode_frame(r) for r in records)
            if self.mangle is not None:
                data = self.mangle(data)
            self.send_bytes(data)
            self._poll_commands()

    def send_bytes(self, data: bytes) -> None:
        """Raw bytes on a byte-stream target (framed already, or damaged)."""
        if not data:
            return
        if self.baud:
            # a UART's pace: send in slices so the rate holds within a round
            step = max(1, self.baud // 200)
            for i in range(0, len(data), step):
                self._write(data[i:i + step])
                self.bytes += len(data[i:i + step])
                self._pace_bytes()
        else:
            self._write(data)
            self.bytes += len(data)

    def _write(self, data: bytes) -> None:
        try:
            if self._conn is not None:
                self._conn.sendall(data)
            elif self._master is not None:
                self._write_pty(data)
            else:
                raise StreamClosed(f"the log stream on {self.where or self.target} is not open")
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError) as e:
            raise StreamClosed(f"the reader of {self.where} went away ({e.strerror or e})") from None
        except OSError as e:
            raise StreamClosed(f"writing to {self.where} failed ({e.strerror or e})") from None

    def _write_pty(self, data: bytes) -> None:
        # non-blocking writes under poll: a reader that closed the pty is
        # seen (POLLHUP) instead of blocking for ever on a full buffer
        p = select.poll()
        p.register(self._master, select.POLLOUT | select.POLLHUP)
        view = memoryview(data)
        while view:
            ev = p.poll(1000)
            if ev and ev[0][1] & select.POLLHUP:
                raise StreamClosed(f"the reader of {self.where} closed it")
            if not ev:
                continue
            try:
                n = os.write(self._master, view)
            except BlockingIOError:
                continue
            view = view[n:]

    def _poll_commands(self) -> None:
        """Host commands sent back by the reader."""
        fd = self._conn.fileno() if self._conn is not None else self._master
        if fd is None:
            return
        while True:
            r, _, _ = select.select([fd], [], [], 0)
            if not r:
                return
            try:
                data = self._conn.recv(4096) if self._conn is not None else os.read(fd, 4096)
            except OSError:
                return  # pty without a reader right now
            if not data:
                if self._conn is not None:
                    raise StreamClosed(f"the reader of {self.where} went away")
                return
            for rec in self._cmd.feed(data):
                if self.on_command is not None:
                    self.on_command(rec)

    def reader_gone(self) -> bool:
        """pty: nobody has it open any more."""
        if self._master is None:
            return False
        p = select.poll()
        p.register(self._master, select.POLLHUP)
        ev = p.poll(0)
        return bool(ev and ev[0][1] & select.POLLHUP)

    def send_end(self) -> bool:
        """Send the end-of-stream record (once); False when there is no reader."""
        if not self.end_marker or self._ended:
            return False
        self._ended = True
        if self._conn is None and self._master is None and self._bus is None:
            return False
        if self._master is not None and self.reader_gone():
            return False
        robot, round16, seq = self._last if self._last is not None else (self.robot, 0, -1)
        if robot is None:
            return False
        if self.robot is not None:
            robot = self.robot
        try:
            self._send([end_marker(get(), robot, round16, seq + 1, self.records)])
        except StreamClosed:
            return False
        return True

    def _drain_pty(self, timeout: float = 10.0) -> None:
        """Wait until the reader has read what is in the pty (closing the
        master side throws that away), while it keeps reading."""
        import fcntl
        import termios
        try:
            probe = os.open(self.where, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        except OSError:
            return
        try:
            buf = bytearray(4)
            last, still, t_last = -1, 0, time.monotonic()
            deadline = time.monotonic() + timeout
            time.sleep(0.02)  # bytes just written may not have reached the reader's queue yet
            while time.monotonic() < deadline:
                fcntl.ioctl(probe, termios.FIONREAD, buf)
                left = struct.unpack("i", buf)[0]
                if left == 0:
                    still += 1
                    if still >= 3:
                        return
                else:
                    still = 0
                    if left != last:
                        last, t_last = left, time.monotonic()
                    elif time.monotonic() - t_last > 2.0:
                        return  # the reader stopped reading
                time.sleep(0.01)
        except OSError:
            return
        finally:
            os.close(probe)

    def _finish_tcp(self, timeout: float = 5.0) -> None:
        """A TCP close with unread input resets the connection (the reader
        may lose what was on its way): shut our side, read until the reader
        closes, then close."""
        conn = self._conn
        try:
            conn.shutdown(socket.SHUT_WR)
            conn.settimeout(0.2)
            deadline = time.monotonic() + timeout
            while time.monotonic() < deadline:
                try:
                    data = conn.recv(4096)
                except socket.timeout:
                    continue
                if not data:
                    return
        except OSError:
            return

    def close(self) -> None:
        if self.where and (self._conn is not None or self._master is not None or self._bus is not None):
            sent = self.send_end()
            if self._master is not None and (sent or self.records):
                self._drain_pty()
            if self._conn is not None:
                self._finish_tcp()
        for s in (self._conn, self._listener):
            if s is not None:
                try:
                    s.close()
                except OSError:
                    pass
        self._conn = self._listener = None
        if self._master is not None:
            os.close(self._master)
            self._master = None
        if self._bus is not None:
            self._bus.shutdown()
            self._bus = None

    def __enter__(self) -> "LogStream":
        if not self.where:
            self.open()
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def serve(stream: LogStream, rounds: Iterable[list[bytes]], *, ready_timeout: Optional[float] = None) -> int:
    """Open, wait for the reader, send every round, close.  Returns the
    number of rounds sent (fewer when the reader went away)."""
    if not stream.where:
        stream.open()
    try:
        stream.wait_ready(ready_timeout)
        for recs in rounds:
            try:
                stream.send_round(recs)
            except StreamClosed:
                break
        return stream.rounds
    finally:
        stream.close()
