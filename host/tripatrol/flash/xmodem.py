"""The sending end of XMODEM-1K with the 8-bit checksum (boot.json "xmodem").

The receiver starts the transfer with NAK; each block goes out and is sent
again on NAK or silence, up to max_tries, and never out of order (bytes
that arrive while nobody asked, e.g. a late ACK, are discarded before a
block goes out, so an old answer is never taken for a new block's).
CAN CAN from the receiver ends the transfer; EOT is sent again until it is
ACKed.  Nothing is reported as sent unless every block and the EOT were
ACKed.

ronebl mode (the r-one's own loader, boot.json "ronebl" "xmodem"): ronebl
erases the page under every block and writes a block sent again at the
next address, so only 1024-byte blocks go out and a block is sent again
only on a NAK that can be ronebl's verdict on that block: one that comes
before ronebl could have ACKed the block, waited its start_nak_ms and
NAKed the silence.  A later NAK, or silence, may follow a block ronebl
took (its ACK lost): the transfer fails (XmodemError.partial) instead of
risking a doubled block.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional

from ..errors import RunFailure
from ..protocol import boot as bootdesc
from .port import Port

#: seconds the first NAK may take by default (a board being reset into its loader)
START_TIMEOUT = 10.0


#: seconds ronebl's ACK may take in ronebl mode: a page erase and 1 KB
#: programmed are tens of milliseconds, and its silence NAK comes at 0.5 s
RONEBL_ACK_TIMEOUT = 3.0
#: how much sooner than ronebl's silence NAK (start_nak_ms after its ACK)
#: a NAK must come to be its verdict on the block
RONEBL_NAK_MARGIN = 0.1


class XmodemError(RunFailure):
    """The transfer failed; the message says where and why.  partial: it
    failed after the first block went out, so the device may hold part
    of the image."""

    def __init__(self, message: str, partial: bool = False):
        super().__init__(message)
        self.partial = partial


@dataclass
class XmodemStats:
    bytes: int = 0        # image bytes ACKed
    wire_bytes: int = 0   # block bytes written, retransmissions included
    blocks: int = 0       # blocks ACKed
    retries: int = 0      # retransmissions (blocks and EOT)
    naks: int = 0
    timeouts: int = 0
    ignored: int = 0      # bytes that answered nothing (line noise, a banner)
    seconds: float = 0.0
    late_naks: int = 0    # ronebl mode: NAKs too late to be a block's verdict
    unprompted: bool = False  # the first block went out without a NAK (plain receivers)


def split(data: bytes, c: bootdesc.XmodemConsts, tail_small: bool = True) -> list:
    """The payloads of the blocks: 1024-byte blocks, the tail in 128-byte
    blocks when that sends fewer bytes (tail_small), padded with SUB."""
    out = []
    i = 0
    while i < len(data):
        rest = len(data) - i
        small = -(-rest // c.block_small) * c.block_small
        size = c.block_small if tail_small and rest < c.block_large and small < c.block_large \
            else c.block_large
        chunk = data[i:i + size]
        out.append(chunk + bytes([c.pad]) * (size - len(chunk)))
        i += size
    return out


def frame(number: int, payload: bytes, c: bootdesc.XmodemConsts) -> bytes:
    """[SOH|STX, n, 255-n, payload, sum(payload) & 0xFF]"""
    if len(payload) == c.block_small:
        head = c.soh
    elif len(payload) == c.block_large:
        head = c.stx
    else:
        raise ValueError(f"an XMODEM block holds {c.block_small} or {c.block_large} bytes, not {len(payload)}")
    n = number & 0xFF
    return bytes([head, n, 0xFF - n]) + payload + bytes([sum(payload) & 0xFF])


def padded_size(size: int, c: bootdesc.XmodemConsts, tail_small: bool = True) -> int:
    return sum(len(b) for b in split(bytes(size), c, tail_small))


class Sender:
    def __init__(self, port: Port, boot: Optional[bootdesc.Boot] = None, *,
                 start_timeout: float = START_TIMEOUT, block_timeout: Optional[float] = None,
                 max_tries: Optional[int] = None, tail_small: bool = True,
                 progress: Optional[Callable[[int, int], None]] = None, ronebl: bool = False,
                 unprompted_after: Optional[float] = None):
        self.port = port
        # plain receivers (lrzsz's rx): start without a NAK after this much
        # silence, as XMODEM senders do; the receiver's first NAK may have
        # gone before the port was open, and rx repeats it only after ~14 s
        self.unprompted_after = None if ronebl else unprompted_after
        boot = boot or bootdesc.get()
        self.c = boot.xmodem
        self._sflash = boot.sflash
        self.start_timeout = start_timeout
        self.ronebl = ronebl
        wire = _wire_time(port, self.c.block_large + 4)
        if ronebl:
            # silence is never answered with a resend, so the wait is long
            self.block_timeout = block_timeout if block_timeout is not None else RONEBL_ACK_TIMEOUT + wire
            self.nak_window = boot.ronebl.xmodem.start_nak_ms / 1000 - RONEBL_NAK_MARGIN + wire
        else:
            # longer than the receiver's own block timeout, so that a block cut
            # short is NAKed by the receiver before it is sent again
            self.block_timeout = (block_timeout if block_timeout is not None
                                  else 2 * self.c.block_timeout_ms / 1000 + wire)
        self.max_tries = max_tries or self.c.max_tries
        self.tail_small = tail_small and not ronebl
        self.progress = progress
        self.stats = XmodemStats()
        self._pending = bytearray()

    # ---- receiving answers ------------------------------------------------
    def _next_byte(self, deadline: float) -> Optional[int]:
        while not self._pending:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self._pending += self.port.read(min(left, 0.25))
        return self._pending.pop(0)

    def _answer(self, timeout: float) -> str:
        """'ack', 'nak', 'can' (CAN CAN) or 'timeout'; anything else is ignored.
        self.answered_at: when it came (time.monotonic())."""
        deadline = time.monotonic() + timeout
        c = self.c
        while True:
            b = self._next_byte(deadline)
            self.answered_at = time.monotonic()
            if b is None:
                return "timeout"
            if b == c.ack:
                return "ack"
            if b == c.nak:
                return "nak"
            if b == c.can:
                b2 = self._next_byte(time.monotonic() + 1.0)
                if b2 == c.can:
                    return "can"
                if b2 is not None:
                    self._pending.insert(0, b2)
            self.stats.ignored += 1

    def prime(self, data: bytes) -> None:
        """Bytes already read from the port that belong to this transfer
        (e.g. the receiver's first NAK, read while looking for a banner)."""
        self._pending += data

    def leftover(self) -> bytes:
        """Bytes read after the last answer (the booted image's first output)."""
        out = bytes(self._pending)
        self._pending.clear()
        return out

    def _discard_stale(self) -> None:
        stale = bytes(self._pending) + self.port.drain()
        self._pending.clear()
        c = self.c
        if c.can in stale and stale.count(bytes([c.can, c.can])):
            raise XmodemError("the receiver cancelled the transfer (CAN CAN)")
        self.stats.ignored += len(stale)

    # ---- the transfer --------------------------------------------------------
    def _wait_start(self) -> None:
        c = self.c
        seen = bytearray()
        t0 = time.monotonic()
        deadline = t0 + self.start_timeout
        while True:
            quiet = self.unprompted_after is not None and not seen
            b = self._next_byte(min(deadline, t0 + self.unprompted_after) if quiet else deadline)
            if b is None and quiet and time.monotonic() < deadline:
                self.stats.unprompted = True  # nothing but silence: go first
                return
            if b is None:
                raise XmodemError(_no_start(self.port.url, self.start_timeout, bytes(seen), self._sflash))
            if b == c.nak:
                return
            if b == c.can and self._next_byte(time.monotonic() + 1.0) == c.can:
                raise XmodemError("the receiver cancelled (CAN CAN) before the transfer started")
            if len(seen) < 4096:
                seen.append(b)

    def send(self, data: bytes) -> XmodemStats:
        c = self.c
        t0 = time.monotonic()
        blocks = split(bytes(data), c, self.tail_small)
        if not blocks:
            raise XmodemError("nothing to send (an empty image)")
        self._wait_start()
        # the transfer starts at the receiver's NAK: the wait for it is the
        # receiver's pacing (it NAKs every start_nak_ms), not the line's
        t1 = time.monotonic()
        self.stats.start_wait = t1 - t0
        sent0, received0 = self.port.sent, self.port.received - 1
        total = len(data)
        done = 0
        for k, payload in enumerate(blocks, start=1):
            pkt = frame(k, payload, c)
            tries = 0
            while True:
                self._discard_stale()
                sent_at = time.monotonic()
                self.port.write(pkt)
                self.stats.wire_bytes += len(pkt)
                tries += 1
                a = self._answer(self.block_timeout)
                if a == "ack":
                    break
                if a == "can":
                    raise XmodemError(f"the receiver cancelled the transfer (CAN CAN) at block {k} of "
                                      f"{len(blocks)}" + _cancel_hint(k), partial=k > 1)
                if a == "nak":
                    self.stats.naks += 1
                else:
                    self.stats.timeouts += 1
                if self.ronebl and (a != "nak" or self.answered_at - sent_at > self.nak_window):
                    self.stats.late_naks += a == "nak"
                    raise XmodemError(_ronebl_unsure(k, len(blocks), a, self.answered_at - sent_at),
                                      partial=True)
                if tries >= self.max_tries:
                    raise XmodemError(_gave_up(k, len(blocks), tries, a), partial=k > 1 or self.ronebl)
                self.stats.retries += 1
            self.stats.blocks += 1
            done = min(total, done + len(payload))
            self.stats.bytes = done
            if self.progress:
                self.progress(done, total)
        self._finish()
        self.stats.seconds = time.monotonic() - t1
        self.stats.wire_sent = self.port.sent - sent0
        self.stats.wire_received = self.port.received - received0
        return self.stats

    def _finish(self) -> None:
        c = self.c
        naks = 0
        for _ in range(self.max_tries):
            self._discard_stale()
            self.port.write(bytes([c.eot]))
            a = self._answer(self.block_timeout)
            if a == "ack":
                return
            if a == "can":
                raise XmodemError("the receiver refused the complete image after EOT (CAN CAN): "
                                  "it did not verify on the device (its trailer, CRC-32 or target; with public keys: "
                                  "its signature, or a version older than the one it runs; a key update "
                                  "not newer than the list it holds)")
            if a == "nak":
                # a receiver may NAK the first EOT to make sure of it
                naks += 1
                self.stats.naks += 1
                if naks > 1:
                    self.stats.retries += 1
            else:
                self.stats.timeouts += 1
                self.stats.retries += 1
        raise XmodemError(f"no ACK for EOT after {self.max_tries} tries: the receiver may not "
                          "have the complete image")


def _wire_time(port: Port, nbytes: int) -> float:
    """Seconds `nbytes` take on the line (10 bits a byte at the port's baud rate)."""
    baud = getattr(port.serial, "baudrate", 0) or 0
    return 10 * nbytes / baud if baud > 0 else 0.0


def send(port: Port, data: bytes, boot: Optional[bootdesc.Boot] = None, **kw) -> XmodemStats:
    return Sender(port, boot, **kw).send(data)


def _gave_up(k: int, n: int, tries: int, last: str) -> str:
    if last == "nak":
        return (f"the receiver NAKed block {k} of {n} {tries} times in a row: giving up (a noisy line, "
                "a wrong baud rate, or a receiver that refuses the data)")
    return f"no answer to block {k} of {n} after {tries} tries: the receiver went silent"


def _ronebl_unsure(k: int, n: int, answer: str, after: float) -> str:
    what = (f"no answer to block {k} of {n} within {after:.1f} s" if answer == "timeout" else
            f"block {k} of {n} was NAKed only {after:.2f} s after it went out, when ronebl's NAK "
            "means silence, not a bad block")
    return (f"{what}: ronebl may have written it (its ACK lost), and would write it again one block "
            "further on, so it is not sent again; the robot may hold a partial image")


def _cancel_hint(k: int) -> str:
    return (": the device refused the data (out of its slot, a flash error) or ended the transfer"
            if k > 1 else "")


def _no_start(url: str, timeout: float, seen: bytes, sf: bootdesc.SflashConsts) -> str:
    base = f"no XMODEM NAK from {url} within {timeout:g} s"
    if not seen:
        return (base + ": the device is silent (not in its boot loader? a Stellaris loader only "
                "answers packets: try --protocol stellaris)")
    if sf.ack in seen or sf.nak in seen:
        return (base + f": the device answers the Stellaris protocol ({sf.ack.hex(' ').upper()} / "
                f"{sf.nak.hex(' ').upper()}): try --protocol stellaris")
    if set(seen) == {ord("C")}:
        return base + ": the receiver asks for XMODEM-CRC ('C'); this sender uses the 8-bit checksum"
    printable = sum(32 <= b < 127 or b in (9, 10, 13) for b in seen)
    if printable >= 0.8 * len(seen):
        text = seen.decode("ascii", "replace").strip().splitlines()
        sample = (text[-1] if text else "")[:60]
        return base + f": the device sends text, not XMODEM ({sample!r})"
    return base + f": the device does not speak XMODEM ({len(seen)} other bytes came, e.g. {seen[:8].hex(' ')})"
