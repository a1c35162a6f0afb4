"""What the tests of tripatrol's boot loader (tests/test_tpboot_host.py,
tests/test_tpboot_qemu.py) send and check, written from protocol/boot.json
alone (no constant restated, no host package code): sealing an image,
XMODEM-1K blocks and Stellaris packets as raw bytes, reading a slot, and
running tpboot-host itself (Loader)."""
from __future__ import annotations

import hashlib
import json
import os
import queue
import random
import signal
import socket
import struct
import subprocess
import threading
import time
import zlib
from typing import Optional

from . import ROOT

with open(os.path.join(ROOT, "protocol", "boot.json"), encoding="utf-8") as _f:
    BOOT = json.load(_f)

XM = {k: int(v, 16) for k, v in BOOT["xmodem"].items() if k in ("soh", "stx", "eot", "ack", "nak", "can", "pad")}
SF = BOOT["sflash"]
SF_ACK = bytes(int(b, 16) for b in SF["ack"])
SF_NAK = bytes(int(b, 16) for b in SF["nak"])
SF_CMD = {k: int(v, 16) for k, v in SF["commands"].items()}
SF_STATUS = {k: int(v["code"], 16) for k, v in SF["status"].items()}
TRAILER = BOOT["trailer"]
SEAL = {k: int(v, 16) for k, v in BOOT["seal"].items() if k != "doc"}


class Map:
    """A tpboot flash map of boot.json."""

    def __init__(self, name: str):
        m = BOOT["maps"][name]
        self.name, self.code, self.page = name, m["code"], m["page"]
        self.run_base, self.slot = int(m["run"]["base"], 16), int(m["run"]["size"], 16)
        self.stage_base = int(m["stage"]["base"], 16)
        self.ram_base, self.ram_size = int(m["ram"]["base"], 16), int(m["ram"]["size"], 16)
        self.image_max = self.slot - self.page


def _field(name: str) -> dict:
    return next(f for f in TRAILER["fields"] if f["name"] == name)


def seal(image: bytes, m: Map, version: int) -> bytes:
    """The image padded to 4 with 0xFF, its length in vector word 7, then
    the trailer (boot.json "trailer")."""
    body = bytearray(image) + b"\xff" * (-len(image) % 4)
    w7 = TRAILER["length_vector_offset"]
    assert body[w7:w7 + 4] == b"\0\0\0\0", "vector word 7 must be free"
    struct.pack_into("<I", body, w7, len(body))
    body = bytes(body)
    t = bytearray(TRAILER["size"])
    values = {"magic": int(TRAILER["magic"], 16), "format": TRAILER["format"], "size": TRAILER["size"],
              "image_len": len(body), "load_addr": m.run_base, "target": m.code, "version": version,
              "flags": 0, "image_crc": zlib.crc32(body), "sha256": hashlib.sha256(body).digest(),
              "reserved": 0}
    for f in TRAILER["fields"]:
        if f["name"] == "trailer_crc":
            continue
        v, off = values[f["name"]], f["offset"]
        if f["type"] == "u32":
            struct.pack_into("<I", t, off, v)
        elif f["type"] == "u16":
            struct.pack_into("<H", t, off, v)
        else:
            t[off:off + len(v)] = v
    crc = _field("trailer_crc")
    struct.pack_into("<I", t, crc["offset"], zlib.crc32(bytes(t[:crc["offset"]])))
    return body + bytes(t)


def fake_image(m: Map, size: int, seed: int) -> bytes:
    """An unsealed image that passes the loader's vector checks: the stack
    at the top of the map's RAM, the reset vector inside the image, word 7
    free; then random bytes."""
    rnd = random.Random(seed)
    vt = struct.pack("<8I", m.ram_base + m.ram_size, m.run_base + 0x101, *([0] * 6))
    return vt + bytes(rnd.getrandbits(8) for _ in range(size - len(vt)))


def crc_of(sealed: bytes) -> int:
    return zlib.crc32(sealed[:struct.unpack_from("<I", sealed, TRAILER["length_vector_offset"])[0]])


# ---- the wire ----------------------------------------------------------------

class Wire:
    """A socket with a receive buffer and deadlines."""

    def __init__(self, sock: socket.socket):
        self.sock = sock
        self.buf = bytearray()

    @classmethod
    def connect(cls, port: int, timeout: float = 10.0) -> "Wire":
        deadline = time.monotonic() + timeout
        while True:
            try:
                s = socket.create_connection(("127.0.0.1", port), timeout=1)
                # stop-and-wait: no small write may wait for an earlier one's ACK
                s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                return cls(s)
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.05)

    def fill(self, timeout: float) -> bool:
        self.sock.settimeout(max(timeout, 0.001))
        try:
            chunk = self.sock.recv(4096)
        except (socket.timeout, BlockingIOError):
            return False
        if not chunk:
            raise ConnectionError("the loader closed the connection")
        self.buf += chunk
        return True

    def drain(self):
        """Forget what came so far."""
        while self.fill(0.001):
            pass
        self.buf.clear()

    def byte(self, timeout: float) -> int:
        deadline = time.monotonic() + timeout
        while not self.buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no byte from the loader")
            self.fill(left)
        b = self.buf[0]
        del self.buf[0]
        return b

    def send(self, data: bytes):
        self.sock.sendall(data)

    def close(self):
        self.sock.close()


def xmodem_block(n: int, chunk: bytes, size: int) -> bytes:
    chunk = chunk + bytes([XM["pad"]]) * (size - len(chunk))
    head = XM["stx"] if size == BOOT["xmodem"]["block_large"] else XM["soh"]
    return bytes([head, n & 0xFF, 0xFF - (n & 0xFF)]) + chunk + bytes([sum(chunk) & 0xFF])


def xmodem_send(w: Wire, data: bytes, timeout: float = 10.0, blocks_max: int | None = None) -> str:
    """Send data as XMODEM-1K (the last part in 128-byte blocks when it is
    short).  Returns "ack" when EOT was ACKed, "can" when the loader
    cancelled, "stopped" after blocks_max blocks."""
    large, small = BOOT["xmodem"]["block_large"], BOOT["xmodem"]["block_small"]
    # a fresh start NAK, so that no older one is taken as a reply
    w.drain()
    deadline = time.monotonic() + timeout
    while w.byte(max(deadline - time.monotonic(), 0.001)) != XM["nak"]:
        pass
    parts, off = [], 0
    while off < len(data):
        size = large if len(data) - off > 3 * small else small
        parts.append((data[off:off + size], size))
        off += size
    for i, (chunk, size) in enumerate(parts):
        if blocks_max is not None and i >= blocks_max:
            return "stopped"
        block = xmodem_block(i + 1, chunk, size)
        for _ in range(BOOT["xmodem"]["max_tries"]):
            w.send(block)
            r = w.byte(timeout)
            if r == XM["ack"]:
                break
            if r == XM["can"]:
                return "can"
        else:
            raise AssertionError(f"block {i + 1} never ACKed")
    w.send(bytes([XM["eot"]]))
    r = w.byte(timeout)
    return "ack" if r == XM["ack"] else "can" if r == XM["can"] else f"0x{r:02x}"


def sf_packet(data: bytes) -> bytes:
    return bytes([len(data) + 2, sum(data) & 0xFF]) + data


def sf_reply(w: Wire, timeout: float) -> bytes:
    """The next ACK or NAK (XMODEM's start NAKs sent before the host spoke
    are skipped)."""
    deadline = time.monotonic() + timeout
    while True:
        b = w.byte(max(deadline - time.monotonic(), 0.001))
        if b == 0x00:
            r = bytes([0, w.byte(timeout)])
            if r in (SF_ACK, SF_NAK):
                return r


def sf_command(w: Wire, data: bytes, timeout: float | None = None) -> bytes:
    """A packet and its ACK/NAK; sent again when no answer came in the
    reply time-out (the loader forgets a packet cut short by then)."""
    timeout = SF["reply_timeout_ms"] / 1000 * 1.5 if timeout is None else timeout
    for _ in range(SF["max_tries"]):
        w.send(sf_packet(data))
        try:
            return sf_reply(w, timeout)
        except TimeoutError:
            pass
    raise TimeoutError(f"no answer to command 0x{data[0]:02x}")


def sf_status(w: Wire, timeout: float = 5.0) -> int:
    assert sf_command(w, bytes([SF_CMD["get_status"]]), timeout) == SF_ACK
    size = w.byte(timeout)
    assert size == 3, size
    check, status = w.byte(timeout), w.byte(timeout)
    assert check == status
    w.send(SF_ACK)
    return status


def sf_autobaud(w: Wire):
    """0x55 0x55 until ACKed (bytes sent before the loader set its UART up
    are lost, so the host tries again, as TI's sflash does)."""
    for _ in range(SF["max_tries"]):
        w.send(bytes(int(b, 16) for b in SF["autobaud"]))
        try:
            if sf_reply(w, SF["reply_timeout_ms"] / 1000) == SF_ACK:
                return
        except TimeoutError:
            pass
    raise AssertionError("auto-baud never ACKed")


def sf_download(w: Wire, m: Map, data: bytes, chunk: int = 252, address: int | None = None,
                fresh: bool = True) -> int:
    """autobaud, PING, DOWNLOAD, SEND_DATA..., as TI's sflash does; returns
    the last status.  fresh: the loader is idle (not yet spoken to)."""
    if fresh:
        # the loader is up once it sent a start NAK (bytes sent before it
        # set its UART up would be lost)
        w.drain()
        deadline = time.monotonic() + 10
        while w.byte(max(deadline - time.monotonic(), 0.001)) != XM["nak"]:
            pass
    sf_autobaud(w)
    assert sf_command(w, bytes([SF_CMD["ping"]])) == SF_ACK
    addr = m.run_base if address is None else address
    assert sf_command(w, bytes([SF_CMD["download"]]) + struct.pack(">II", addr, len(data)),
                      timeout=SF["download_timeout_ms"] / 1000 * 2) == SF_ACK
    st = sf_status(w)
    if st != SF_STATUS["success"]:
        return st
    for off in range(0, len(data), chunk):
        assert sf_command(w, bytes([SF_CMD["send_data"]]) + data[off:off + chunk]) == SF_ACK
        st = sf_status(w)
        if st != SF_STATUS["success"]:
            return st
    return st


def sf_run(w: Wire, m: Map) -> bytes:
    return sf_command(w, bytes([SF_CMD["run"]]) + struct.pack(">I", m.run_base))


# ---- the flash ---------------------------------------------------------------

def slot_holds(flash: bytes, base: int, addr: int, sealed: bytes) -> bool:
    return flash[addr - base:addr - base + len(sealed)] == sealed


def seal_words(flash: bytes, base: int, m: Map) -> tuple:
    end = m.stage_base + m.slot - base
    return struct.unpack_from("<II", flash, end - 8)


def run_slot_image(flash: bytes, base: int, m: Map):
    """The sealed image the run slot holds if its trailer and CRC verify
    (as the loader checks it), else None."""
    off = m.run_base - base
    n = struct.unpack_from("<I", flash, off + TRAILER["length_vector_offset"])[0]
    if n < 32 or n % 4 or n > m.image_max - TRAILER["size"]:
        return None
    t = flash[off + n:off + n + TRAILER["size"]]
    crc = _field("trailer_crc")["offset"]
    if struct.unpack_from("<I", t, 0)[0] != int(TRAILER["magic"], 16):
        return None
    if zlib.crc32(t[:crc]) != struct.unpack_from("<I", t, crc)[0]:
        return None
    if zlib.crc32(flash[off:off + n]) != struct.unpack_from("<I", t, _field("image_crc")["offset"])[0]:
        return None
    return bytes(flash[off:off + n + TRAILER["size"]])


# ---- the program ---------------------------------------------------------------------------------

class Loader:
    """One run of build/boot/tpboot-host --listen; its stdout lines in a queue
    (tests/test_tpboot_host.py, tests/test_image_sign.py)."""

    def __init__(self, exe: str, flash: str, *args: str, pubkeys: Optional[list] = None):
        """pubkeys: the loader's own public keys, given on its standard input
        (--pubkeys-stdin)."""
        from .keyed_hosts import popen_with_keys
        more = ["--pubkeys-stdin"] if pubkeys is not None else []
        self.proc = popen_with_keys([exe, "--flash", flash, "--listen", "0", *more, *args], pubkeys or [],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        self.q: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        first = self.expect(lambda l: l.startswith("listening on "), 10)
        self.port = int(first.split()[-1])

    def _read(self):
        for line in self.proc.stdout:
            self.q.put(line.rstrip("\n"))
        self.q.put(None)

    def expect(self, pred, timeout: float = 20) -> str:
        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self.q.get(timeout=max(deadline - time.monotonic(), 0.01))
            except queue.Empty:
                raise AssertionError(f"timed out; lines: {self.lines}") from None
            if line is None:
                raise AssertionError(f"the loader exited ({self.proc.wait()}); lines: {self.lines}; "
                                     f"stderr: {self.proc.stderr.read()}")
            self.lines.append(line)
            if pred(line):
                return line

    def connect(self) -> "Wire":
        return Wire.connect(self.port)

    def wait(self, timeout: float = 20) -> int:
        rc = self.proc.wait(timeout=timeout)
        for line in self.proc.stdout:
            self.lines.append(line.rstrip("\n"))
        while True:  # what the reader thread already took
            try:
                line = self.q.get_nowait()
            except queue.Empty:
                break
            if line is not None and line not in self.lines[-50:]:
                self.lines.append(line)
        return rc

    def kill(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(timeout=10)

    def close(self):
        if self.proc.poll() is None:
            self.proc.terminate()
        self.proc.wait(timeout=10)
