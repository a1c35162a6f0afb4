"""The serial port a flash goes through: any pyserial URL (/dev/ttyUSB0,
socket://HOST:PORT, loop://, rfc2217://...), with one-line errors.

``Port.read(timeout)`` returns what came within `timeout` seconds (maybe
nothing) and raises PortGone when the other end went away; ``write``
raises PortGone as well, so a transfer never reports success over a port
that is not there any more.
"""
from __future__ import annotations

import time

from ..errors import TripatrolError
from ..link.uart import PortGone, open_error, open_serial, read_some

__all__ = ["Port", "PortError", "PortGone", "open_port"]


class PortError(TripatrolError):
    """The port cannot be opened."""


class Port:
    def __init__(self, serial_port, url: str):
        self.serial = serial_port
        self.url = url
        self.sent = 0       # bytes written and read, for the wire-time baseline
        self.received = 0

    def read(self, timeout: float) -> bytes:
        """What arrives within `timeout` seconds (b"" if nothing)."""
        self.serial.timeout = max(0.0, timeout)
        try:
            data = read_some(self.serial)
        except PortGone as e:
            raise PortGone(f"{self.url}: the port went away ({_gone(e)})") from None
        self.received += len(data)
        return data

    def read_until_quiet(self, quiet: float, limit: float) -> bytes:
        """Read until `quiet` seconds pass without a byte (at most `limit` s)."""
        out = bytearray()
        end = time.monotonic() + limit
        while time.monotonic() < end:
            chunk = self.read(min(quiet, max(0.0, end - time.monotonic())))
            if not chunk:
                break
            out += chunk
        return bytes(out)

    def drain(self) -> bytes:
        """Whatever is already waiting, without waiting for more."""
        out = bytearray()
        while True:
            chunk = self.read(0)
            if not chunk:
                return bytes(out)
            out += chunk

    def write(self, data: bytes) -> None:
        import serial
        try:
            self.serial.write(data)
            self.serial.flush()
            self.sent += len(data)
        except (serial.SerialException, OSError) as e:
            raise PortGone(f"{self.url}: the port went away while writing ({open_error(e)})") from None

    def close(self) -> None:
        try:
            self.serial.close()
        except Exception:  # closing a port that is gone already
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _gone(e: Exception) -> str:
    text = str(e)
    return text.split(": ", 1)[1] if ": " in text else text


def open_port(url: str, baud: int = 230400, timeout: float = 1.0, connect_wait: float = 0.0) -> Port:
    """Open `url` (tripatrol.link.uart.open_serial); a PortError names the
    problem in one line.  A socket:// URL may be retried for `connect_wait`
    seconds (a server starting up)."""
    try:
        sp = open_serial(url, baud, timeout=timeout, connect_wait=connect_wait, write_timeout=5.0)
    except TripatrolError as e:
        raise PortError(str(e)) from None
    return Port(sp, url)
