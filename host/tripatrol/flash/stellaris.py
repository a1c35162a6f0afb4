"""The host end of TI's Stellaris serial boot loader protocol (boot.json
"sflash"), as TI's sflash speaks it.

A packet is [size = len(data) + 2, checksum = sum(data) & 0xFF, data]; the
device answers each with ACK (00 CC) or NAK (00 33), zeros skipped.  A
NAK, or no answer, sends the packet again, up to max_tries.  The flash:
(autobaud) PING, DOWNLOAD(address, size) + GET_STATUS, then SEND_DATA
chunks each + GET_STATUS, then RUN(address) unless asked not to.  Nothing
is reported as done unless every packet was ACKed and every status was
SUCCESS.
"""
from __future__ import annotations

import struct
import time
from dataclasses import dataclass
from typing import Callable, Optional

from ..errors import RunFailure, TripatrolError
from ..protocol import boot as bootdesc
from .port import Port


class StellarisError(RunFailure):
    """The device refused, or never answered."""


@dataclass
class StellarisStats:
    bytes: int = 0        # image bytes the device took (SEND_DATA ACKed, status SUCCESS)
    packets: int = 0      # packets ACKed
    blocks: int = 0       # SEND_DATA packets ACKed
    retries: int = 0      # packets sent again (NAK or no answer)
    naks: int = 0
    timeouts: int = 0
    ignored: int = 0
    seconds: float = 0.0
    wire_sent: int = 0    # bytes each way during the session
    wire_received: int = 0


def packet(data: bytes, s: bootdesc.SflashConsts) -> bytes:
    """[size, checksum, data...]"""
    if not data or len(data) + 2 > s.max_packet:
        raise ValueError(f"a packet carries 1..{s.max_packet - 2} bytes, not {len(data)}")
    return bytes([len(data) + 2, sum(data) & 0xFF]) + bytes(data)


def command(name: str, s: bootdesc.SflashConsts, *words: int, data: bytes = b"") -> bytes:
    """A command's data: its code, 32-bit big-endian numbers, then bytes."""
    return bytes([s.command(name)]) + b"".join(struct.pack(">I", w) for w in words) + data


def check_data_size(n: int, s: bootdesc.SflashConsts) -> int:
    if not (s.data_multiple <= n <= s.data_max and n % s.data_multiple == 0):
        raise TripatrolError(f"--data-size {n}: need a multiple of {s.data_multiple} from "
                             f"{s.data_multiple} to {s.data_max}")
    return n


def parse_reply(buf: bytes) -> tuple:
    """A reply packet at the start of buf (zeros skipped): (data, used) when
    complete and its checksum holds; (None, used) for a damaged one;
    (None, 0) while incomplete."""
    i = 0
    while i < len(buf) and buf[i] == 0:
        i += 1
    if i + 2 > len(buf):
        return None, 0
    size, check = buf[i], buf[i + 1]
    if size < 3:
        return None, i + 1
    end = i + size
    if end > len(buf):
        return None, 0
    data = bytes(buf[i + 2:end])
    if sum(data) & 0xFF != check:
        return None, end
    return data, end


class Host:
    def __init__(self, port: Port, boot: Optional[bootdesc.Boot] = None, *,
                 data_size: Optional[int] = None, max_tries: Optional[int] = None,
                 reply_timeout: Optional[float] = None, download_timeout: Optional[float] = None,
                 progress: Optional[Callable[[int, int], None]] = None):
        self.port = port
        boot = boot or bootdesc.get()
        self.s = boot.sflash
        self._xmodem_nak = boot.xmodem.nak
        self.data_size = check_data_size(data_size or self.s.data_default, self.s)
        self.max_tries = max_tries or self.s.max_tries
        self.reply_timeout = reply_timeout if reply_timeout is not None else self.s.reply_timeout_ms / 1000
        self.download_timeout = (download_timeout if download_timeout is not None
                                 else self.s.download_timeout_ms / 1000)
        self.progress = progress
        self.stats = StellarisStats()
        self._buf = bytearray()

    # ---- one packet, acknowledged -------------------------------------------
    def _ack(self, timeout: float, what: str) -> str:
        """'ack', 'nak' or 'timeout'.  XMODEM's NAK (0x15) instead means the
        device speaks the other protocol."""
        ack, nak = self.s.ack[-1], self.s.nak[-1]
        deadline = time.monotonic() + timeout
        xnaks = 0
        while True:
            while self._buf:
                b = self._buf.pop(0)
                if b == 0:
                    continue
                if b == ack:
                    return "ack"
                if b == nak:
                    return "nak"
                if b == self._xmodem_nak:
                    # a loader that serves both protocols NAKs for XMODEM
                    # until it hears a packet: only a NAK with no ACK in
                    # time means the device speaks XMODEM alone
                    xnaks += 1
                self.stats.ignored += 1
            left = deadline - time.monotonic()
            if left <= 0:
                if xnaks and self.stats.packets == 0:
                    raise StellarisError(f"the device answers {what} with XMODEM's NAK (0x{self._xmodem_nak:02X}), "
                                         "not 00 CC: it speaks XMODEM: try --protocol xmodem")
                return "timeout"
            self._buf += self.port.read(min(left, 0.25))

    def send(self, data: bytes, what: str, timeout: Optional[float] = None) -> None:
        pkt = packet(data, self.s)
        timeout = self.reply_timeout if timeout is None else timeout
        last = "timeout"
        for tries in range(1, self.max_tries + 1):
            self._buf.clear()
            self.port.drain()
            self.port.write(pkt)
            last = self._ack(timeout, what)
            if last == "ack":
                self.stats.packets += 1
                return
            if last == "nak":
                self.stats.naks += 1
            else:
                self.stats.timeouts += 1
            if tries < self.max_tries:
                self.stats.retries += 1
        if last == "nak":
            raise StellarisError(f"the device NAKed {what} {self.max_tries} times in a row "
                                 "(a noisy line or a wrong baud rate?)")
        hint = ""
        if what.startswith("SEND_DATA"):
            hint = (f": a loader whose buffer is smaller than {len(data) - 1} bytes drops the packet "
                    "silently: try a smaller --data-size")
        elif self.stats.packets == 0:
            hint = ": is the device in its boot loader, at this baud rate?"
        raise StellarisError(f"no answer to {what} after {self.max_tries} tries "
                             f"({timeout:g} s each){hint}")

    def status(self, after: str, timeout: Optional[float] = None) -> int:
        """GET_STATUS: the device's 1-byte reply packet, which the host ACKs."""
        self.send(command("get_status", self.s), f"GET_STATUS after {after}", timeout)
        deadline = time.monotonic() + (self.reply_timeout if timeout is None else timeout)
        while True:
            data, used = parse_reply(bytes(self._buf))
            if used:
                del self._buf[:used]
                if data is not None:
                    self.port.write(self.s.ack)
                    if len(data) != 1:
                        raise StellarisError(f"the status after {after} is {len(data)} bytes, not 1")
                    return data[0]
                # a damaged reply: tell the device, which sends it again
                self.port.write(self.s.nak)
                self.stats.naks += 1
                continue
            left = deadline - time.monotonic()
            if left <= 0:
                raise StellarisError(f"no status packet after {after} (the device ACKed GET_STATUS, "
                                     "then said nothing)")
            self._buf += self.port.read(min(left, 0.25))

    def require_success(self, after: str, timeout: Optional[float] = None) -> None:
        code = self.status(after, timeout)
        st = self.s.status_of(code)
        if st is not None and st.name == "success":
            return
        if st is None:
            raise StellarisError(f"after {after} the device reports an unknown status 0x{code:02X}")
        raise StellarisError(f"after {after} the device reports {st.name.upper()} (0x{code:02X}): {st.doc}")

    def leftover(self) -> bytes:
        """Bytes read after the last answer (the booted image's first output)."""
        out = bytes(self._buf)
        self._buf.clear()
        return out

    # ---- the whole operation ---------------------------------------------------
    def autobaud(self) -> None:
        for tries in range(1, self.max_tries + 1):
            self.port.write(self.s.autobaud)
            if self._ack(self.reply_timeout, "the auto-baud bytes") == "ack":
                return
            self.stats.retries += tries < self.max_tries
        raise StellarisError(f"no ACK to the auto-baud bytes after {self.max_tries} tries")

    def ping(self) -> None:
        self.send(command("ping", self.s), "PING")

    def flash(self, address: int, data: bytes, run: bool = True, autobaud: bool = False) -> StellarisStats:
        t0 = time.monotonic()
        sent0, received0 = self.port.sent, self.port.received
        data = bytes(data)
        if autobaud:
            self.autobaud()
        self.ping()
        self.send(command("download", self.s, address, len(data)),
                  f"DOWNLOAD(0x{address:08X}, {len(data)})", self.download_timeout)
        self.require_success(f"DOWNLOAD(0x{address:08X}, {len(data)})")
        n = self.data_size
        for i in range(0, len(data), n):
            chunk = data[i:i + n]
            what = f"SEND_DATA of bytes {i}..{i + len(chunk)}"
            self.send(command("send_data", self.s, data=chunk), what)
            last = i + len(chunk) >= len(data)
            # the last data completes the image, which the device checks then
            self.require_success(what, self.download_timeout if last else None)
            self.stats.blocks += 1
            self.stats.bytes = i + len(chunk)
            if self.progress:
                self.progress(self.stats.bytes, len(data))
        if run:
            self.send(command("run", self.s, address), f"RUN(0x{address:08X})")
        self.stats.seconds = time.monotonic() - t0
        self.stats.wire_sent = self.port.sent - sent0
        self.stats.wire_received = self.port.received - received0
        return self.stats
