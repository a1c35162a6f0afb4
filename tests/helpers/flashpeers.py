"""Peers for the flashing tests: the other end of `tripatrol flash`.

- RxPeer: lrzsz's `rx -X` (an independent XMODEM receiver, checksum mode)
  on a TCP port, its stdin and stdout the accepted socket.
- FaultProxy: a TCP proxy between the host and a peer that damages the
  host's XMODEM blocks (corrupt, drop bytes) or the receiver's answers
  (swallow an ACK, turn ACKs into NAKs), or closes both ends after N blocks.
- BytePeer: a TCP peer whose answers come from a Python function of the
  bytes received (silence, NAKs, the other protocol's answers, a minimal
  packet-level Stellaris responder); it is no model of a boot loader.

Every peer serves one connection and is a context manager: `url` is the
socket:// URL to give `tripatrol flash --port`.
"""
from __future__ import annotations

import os
import shutil
import socket
import subprocess
import threading
import time

from .threadserver import ThreadServer

RX = shutil.which("rx")

SOH, STX, EOT, ACK, NAK, CAN = 0x01, 0x02, 0x04, 0x06, 0x15, 0x18


def _listener() -> socket.socket:
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    s.bind(("127.0.0.1", 0))
    s.listen(1)
    return s


class _Server(ThreadServer):
    """A peer on a TCP port of its own (`url` for the host): it takes one
    connection and serves it (serve_conn)."""

    def __init__(self):
        super().__init__()
        self.sock = _listener()
        self.port = self.sock.getsockname()[1]
        self.url = f"socket://127.0.0.1:{self.port}"

    def serve(self):
        self.sock.settimeout(0.1)
        while True:   # until a host connects, or close()
            try:
                conn, _ = self.sock.accept()
                break
            except socket.timeout:
                if self.stop.is_set():
                    return
            except OSError:
                return
        conn.settimeout(None)
        try:
            self.serve_conn(conn)
        finally:
            try:
                conn.close()
            except OSError:
                pass

    def serve_conn(self, conn):
        raise NotImplementedError

    def interrupt(self):
        try:
            self.sock.close()
        except OSError:
            pass


class RxPeer(_Server):
    """`rx -X` receiving into `out` (checksum mode: it starts with NAK)."""

    def __init__(self, out: str, timeout_tenths: int = 10, extra=("-q",)):
        super().__init__()
        self.out = out
        self.timeout_tenths = timeout_tenths
        self.extra = tuple(extra)
        self.returncode = None
        self.stderr = b""

    def serve_conn(self, conn):
        # rx refuses a path with directories (its restricted mode): run it there
        r = subprocess.run([RX, "-X", *self.extra, "-b", "-y", "-t", str(self.timeout_tenths),
                            os.path.basename(self.out)], cwd=os.path.dirname(os.path.abspath(self.out)),
                           stdin=conn.fileno(), stdout=conn.fileno(), stderr=subprocess.PIPE,
                           timeout=120)
        self.returncode, self.stderr = r.returncode, r.stderr


class FaultProxy(_Server):
    """Between the host (which connects here) and `upstream` (a peer's port).

    Faults, each given by the 1-based count of what it hits:
      corrupt={k, ...}   flip a data byte of the k-th block the host sends
      drop={k: n}        drop n bytes from the middle of the k-th block
      swallow_ack={k}    drop the k-th ACK the receiver sends
      nak_for={k: n}     turn n answers to the host's k-th distinct block into NAKs
      close_after=n      close both ends once n blocks went through
      lose_first_nak     drop the receiver's first NAK, as opening a pty does
                         to the NAK a receiver sent before the port was open
    Blocks are counted as sent (a retransmission is a new count), except
    nak_for, which counts block numbers."""

    def __init__(self, upstream_port: int, corrupt=(), drop=None, swallow_ack=(), nak_for=None,
                 close_after=None, lose_first_nak=False):
        super().__init__()
        self.lose_first_nak = lose_first_nak
        self.upstream_port = upstream_port
        self.corrupt, self.drop = set(corrupt), dict(drop or {})
        self.swallow_ack, self.nak_for = set(swallow_ack), dict(nak_for or {})
        self.close_after = close_after
        self.sent = 0           # blocks the host sent
        self.acks = 0           # ACKs the receiver sent
        self.block_no = None    # number of the block last sent
        self.hits = []          # what was done, for the test's asserts
        self._lock = threading.Lock()

    def serve_conn(self, host):
        up = socket.create_connection(("127.0.0.1", self.upstream_port), timeout=10)
        done = threading.Event()
        t = threading.Thread(target=self._down, args=(up, host, done), daemon=True)
        t.start()
        try:
            self._up(host, up)
        finally:
            done.set()
            for s in (up, host):
                try:
                    s.shutdown(socket.SHUT_RDWR)
                except OSError:
                    pass
            up.close()
            t.join(timeout=5)

    def _up(self, host, up):
        """host -> receiver, block by block"""
        buf = bytearray()
        while True:
            data = host.recv(4096)
            if not data:
                return
            buf += data
            while buf:
                head = buf[0]
                if head in (SOH, STX):
                    need = 3 + (128 if head == SOH else 1024) + 1
                    if len(buf) < need:
                        break
                    blk = bytearray(buf[:need])
                    del buf[:need]
                    with self._lock:
                        self.sent += 1
                        k = self.sent
                        self.block_no = blk[1]
                    if k in self.corrupt:
                        blk[10] ^= 0x5A
                        self.hits.append(("corrupt", k))
                    if k in self.drop:
                        n = self.drop[k]
                        del blk[20:20 + n]
                        self.hits.append(("drop", k, n))
                    up.sendall(bytes(blk))
                    if self.close_after is not None and k >= self.close_after:
                        self.hits.append(("close", k))
                        return
                else:
                    up.sendall(bytes(buf[:1]))
                    del buf[:1]

    def _down(self, up, host, done):
        """receiver -> host, answer by answer"""
        up.settimeout(0.2)
        while not done.is_set():
            try:
                data = up.recv(4096)
            except socket.timeout:
                continue
            except OSError:
                return
            if not data:
                return
            out = bytearray()
            for b in data:
                if b == NAK and self.lose_first_nak:
                    self.lose_first_nak = False
                    self.hits.append(("lost NAK",))
                    continue
                if b == ACK:
                    with self._lock:
                        self.acks += 1
                        k = self.acks
                        blk = self.block_no
                    if k in self.swallow_ack:
                        self.hits.append(("swallow", k))
                        continue
                    if blk is not None and self.nak_for.get(blk, 0) > 0:
                        self.nak_for[blk] -= 1
                        self.hits.append(("nak", blk))
                        out.append(NAK)
                        continue
                out.append(b)
            try:
                host.sendall(bytes(out))
            except OSError:
                return


class BytePeer(_Server):
    """answer(received_bytes_so_far, new_bytes) -> bytes to send back;
    every `period` seconds, `idle()` may send bytes of its own (a loader's
    start NAKs).  `close_after_bytes` hangs up once that many came."""

    def __init__(self, answer=None, idle=None, period: float = 0.2, close_after_bytes=None,
                 lifetime: float = 30.0):
        super().__init__()
        self.answer, self.idle, self.period = answer, idle, period
        self.close_after_bytes = close_after_bytes
        self.lifetime = lifetime
        self.received = bytearray()

    def serve_conn(self, conn):
        conn.settimeout(self.period)
        end = time.monotonic() + self.lifetime
        while time.monotonic() < end and not self.stop.is_set():
            try:
                data = conn.recv(4096)
            except socket.timeout:
                if self.idle:
                    out = self.idle()
                    if out:
                        conn.sendall(out)
                continue
            if not data:
                return
            self.received += data
            if self.close_after_bytes is not None and len(self.received) >= self.close_after_bytes:
                return
            if self.answer:
                out = self.answer(bytes(self.received), data)
                if out:
                    conn.sendall(out)


class StellarisResponder:
    """A packet-level responder for BytePeer: ACKs every packet whose
    checksum holds (NAKs others), answers GET_STATUS with `status(n)` for
    the n-th GET_STATUS, keeps what SEND_DATA carried; packets larger than
    `limit` data bytes are drained with no answer (as TI's loader does).
    It knows the packet format only, no flash and no image check."""

    def __init__(self, commands: dict, ack: bytes, nak: bytes, status, limit: int = 252,
                 nak_first: int = 0):
        self.c = commands
        self.ack, self.nak = ack, nak
        self.status = status
        self.limit = limit
        self.nak_first = nak_first
        self.buf = bytearray()
        self.packets = []
        self.data = bytearray()
        self.statuses = 0
        self.host_acks = 0
        self.pending_reply = False

    def __call__(self, _all: bytes, new: bytes) -> bytes:
        self.buf += new
        out = bytearray()
        while self.buf:
            if self.buf[0] == 0:
                del self.buf[0]
                continue
            if self.pending_reply and self.buf[0] == self.ack[-1]:
                self.host_acks += 1
                self.pending_reply = False
                del self.buf[0]
                continue
            size = self.buf[0]
            if len(self.buf) < 2 or len(self.buf) < size:
                break
            pkt = bytes(self.buf[:size])
            del self.buf[:size]
            check, data = pkt[1], pkt[2:]
            if size - 3 > self.limit:
                continue  # drained, no answer
            if sum(data) & 0xFF != check or self.nak_first > 0:
                self.nak_first = max(0, self.nak_first - 1)
                out += self.nak
                continue
            out += self.ack
            self.packets.append(data)
            if data[0] == self.c["send_data"]:
                self.data += data[1:]
            if data[0] == self.c["get_status"]:
                self.statuses += 1
                code = self.status(self.statuses)
                out += bytes([3, code, code])
                self.pending_reply = True
        return bytes(out)


def rx_available() -> bool:
    return RX is not None and os.access(RX, os.X_OK)
