"""Serial links through pyserial: any URL serial_for_url opens.

``/dev/ttyUSB0`` (the r-one's USB serial, 230400 baud), ``socket://HOST:PORT``
(QEMU's ``-serial tcp:...,server=on``, the emulator's log stream),
``loop://`` (tests), ``spy://...`` and the rest of pyserial's handlers.
"""
from __future__ import annotations

import errno
import os
import re
import select
import socket
import time

from ..errors import RunFailure, TripatrolError

R_ONE_BAUD = 230400
#: seconds `open_serial` keeps trying to connect a socket:// URL (a server,
#: the emulator or QEMU, may not be listening yet)
CONNECT_WAIT = 5.0


class PortGone(RunFailure):
    """The port failed while open (unplugged, closed by the other end)."""


def open_serial(url: str, baud: int = R_ONE_BAUD, timeout: float = 0.05,
                connect_wait: float = CONNECT_WAIT, write_timeout: float = 1.0):
    """Open `url` for reading and writing; a TripatrolError names the problem
    in one line.  A socket:// URL is retried for `connect_wait` seconds (the
    server may not be listening yet); other ports fail at once."""
    import serial
    deadline = time.monotonic() + max(0.0, connect_wait)
    retry = url.startswith("socket://")
    while True:
        try:
            port = serial.serial_for_url(url, baudrate=baud, timeout=timeout,
                                         write_timeout=write_timeout, do_not_open=True)
            # pyserial's open() discards input already there (reset_input_buffer):
            # on socket:// that is the first bytes a server sends right after
            # accepting (QEMU, the emulator, a boot loader's first NAK).  A
            # capture keeps everything; the framing copes with a partial first frame.
            port.reset_input_buffer = lambda: None
            port.open()
            sock = getattr(port, "_socket", None)
            if sock is not None:
                # stop-and-wait exchanges (flashing) are a few bytes each way:
                # Nagle's algorithm would hold each one back
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            return port
        except (serial.SerialException, ValueError, OSError) as e:
            if retry and isinstance(e, (serial.SerialException, OSError)) and time.monotonic() < deadline:
                time.sleep(0.1)
                continue
            tried = f" (retried for {connect_wait:g} s)" if retry and connect_wait > 0 else ""
            raise TripatrolError(f"cannot open serial port {url}: {open_error(e)}{tried}") from None


_OPEN_ERRORS = (
    (errno.ECONNREFUSED, ("Connection refused",), "connection refused (nothing listens there)"),
    (errno.EACCES, ("Permission denied",), "permission denied (is the user in the dialout group?)"),
    (errno.EBUSY, ("Device or resource busy",), "the device is busy (another program has it open)"),
    (errno.EHOSTUNREACH, ("No route to host",), "no route to host"),
    (errno.ETIMEDOUT, ("timed out",), "the connection timed out"),
    (errno.ENOTTY, ("Inappropriate ioctl",), "not a serial port"),
)


def open_error(e: Exception) -> str:
    """Why a port did not open, in a few words (pyserial's text, trimmed)."""
    text = _reason(e)
    code = getattr(e, "errno", None)
    m = re.search(r"\[Errno (\d+)\]", text)
    if code is None and m:
        code = int(m.group(1))
    for num, words, say in _OPEN_ERRORS:
        if code == num or any(w in text for w in words):
            return say
    if code == errno.ENOENT or "No such file" in text:
        return "no such device"
    # pyserial's "Could not open port URL: [Errno -2] ...": keep the reason
    text = re.sub(r"^(?i:could not open port) \S+: ", "", text)
    return re.sub(r"^\[Errno -?\d+\] ", "", text)


def _reason(e: Exception) -> str:
    text = str(e).strip() or type(e).__name__
    return text.splitlines()[0]


def is_pty(port) -> bool:
    """True for the reading end of a pseudo-terminal (/dev/pts/N)."""
    name = getattr(port, "port", None) or ""
    if not isinstance(name, str) or "://" in name:
        return False
    try:
        path = os.path.realpath(name)
        if path.startswith("/dev/pts/"):
            return True
        return 136 <= os.major(os.stat(path).st_rdev) <= 143  # Linux: Unix98 pty slaves
    except (OSError, ValueError):
        return False


def read_some(port, size: int = 4096) -> bytes:
    """What the port has (waits up to its timeout for the first byte).

    pyserial's read(n) drops the bytes it already has when the stream ends
    inside the call (socket:// peer closed, device unplugged), so this never
    asks for more than is there: on socket:// it reads the socket directly,
    elsewhere one byte and then what in_waiting reports.  Raises PortGone,
    with ``closed_by_peer`` set when a socket:// peer closed the connection
    (the normal end of a TCP stream) or the other side of a pty closed it
    (``hung_up`` also set: a pty hang-up, where the kernel drops what the
    reader had not read yet)."""
    import serial
    name = getattr(port, "portstr", None) or port.port or "port"
    sock = getattr(port, "_socket", None)
    try:
        if sock is not None:
            ready, _, _ = select.select([sock], [], [], port.timeout)
            if not ready:
                return b""
            data = sock.recv(size)
            if not data:
                gone = PortGone(f"{name}: the other end closed the connection")
                gone.closed_by_peer = True
                raise gone
            return data
        first = port.read(1)
        if not first:
            return b""
        waiting = port.in_waiting
        if waiting > 0:
            return first + port.read(min(waiting, size - 1))
        return first
    except PortGone:
        raise
    except (serial.SerialException, OSError) as e:
        if is_pty(port):
            # the other side closed the pty: reads fail (EIO) or come back
            # empty once what it wrote has been read
            gone = PortGone(f"{name}: the other end closed the pty")
            gone.closed_by_peer = gone.hung_up = True
            raise gone from None
        gone = PortGone(f"{name} went away ({_reason(e)})")
        gone.closed_by_peer = False
        raise gone from None
