"""tripatrol's boot loader under QEMU (-M lm3s6965evb -kernel
build/firmware/tpboot-qemu/tpboot.elf): its slots are SRAM (QEMU models
no flash writes), its UART0 a TCP socket.

  - with nothing to run it only sends XMODEM's start NAKs;
  - END TO END: the robot's QEMU image linked for the run slot
    (build/firmware/lm3s8962-qemu-tpboot/tripatrol.bin), sealed, goes in
    by XMODEM or the Stellaris protocol (raw bytes built here from
    protocol/boot.json, and by `tripatrol flash`); the loader verifies it,
    installs it and runs it, and the same socket then carries the image's
    log stream: HELLO with the protocol hash of the image's identity
    block, ROUND records counting up;
  - a system reset (QEMU keeps RAM across it: the monitor's, or the
    image's own after a fault) boots the loader again, which runs the
    verified image from the RAM slot again;
  - a damaged image is refused and never runs.

Builds with `make tpboot-images firmware-qemu-images`."""
from __future__ import annotations

import json
import os
import socket
import struct
import subprocess
import time

import pytest

from helpers import tpboot_wire as tw
from helpers.build_needs import make
from helpers.qemu_needs import needs_qemu
from tripatrol import protocol
from tripatrol.link.framing import FrameDecoder

ROOT = tw.ROOT
LOADER = os.path.join(ROOT, "build", "firmware", "tpboot-qemu", "tpboot.elf")
IMAGE = os.path.join(ROOT, "build", "firmware", "lm3s8962-qemu-tpboot", "tripatrol.bin")
CLI = os.path.join(ROOT, ".venv", "bin", "tripatrol")
MQ = tw.Map("tpboot-qemu")

pytestmark = needs_qemu("the boot loader under QEMU")


@pytest.fixture(scope="module")
def built():
    make("tpboot-images", "firmware-qemu-images")
    with open(IMAGE, "rb") as f:
        raw = f.read()
    return raw


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def image_hash(raw: bytes) -> int:
    """The protocol hash of the image's identity block (boot.json "image_id")."""
    idd = tw.BOOT["image_id"]
    magic = struct.pack("<I", int(idd["magic"], 16))
    off = raw.index(magic)
    field = next(f for f in idd["fields"] if f["name"] == "proto_hash")
    return struct.unpack_from("<I", raw, off + field["offset"])[0]


class Qemu:
    """The loader under QEMU; UART0 and the monitor on TCP sockets.  The
    guest starts when the first client connects to UART0.  nodelay: QEMU
    writes UART bytes one by one, and a stop-and-wait protocol would wait
    on Nagle's algorithm for each reply's second byte."""

    def __init__(self):
        self.port, self.mport = _free_port(), _free_port()
        self.proc = subprocess.Popen(
            ["qemu-system-arm", "-M", "lm3s6965evb", "-nographic",
             "-monitor", f"tcp:127.0.0.1:{self.mport},server=on,wait=off",
             "-serial", f"tcp:127.0.0.1:{self.port},server=on,wait=on,nodelay=on", "-kernel", LOADER],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)

    def connect(self) -> tw.Wire:
        if self.proc.poll() is not None:
            raise AssertionError(f"QEMU exited: {self.proc.stdout.read()!r}")
        return tw.Wire.connect(self.port)

    def monitor(self, cmd: str):
        with socket.create_connection(("127.0.0.1", self.mport), timeout=5) as m:
            def prompt():
                got = b""
                while not got.endswith(b"(qemu) "):
                    chunk = m.recv(4096)
                    if not chunk:
                        raise AssertionError(f"the monitor closed: {got!r}")
                    got += chunk
            prompt()  # the banner: the monitor reads commands from now on
            m.sendall(cmd.encode() + b"\n")
            prompt()

    def close(self):
        self.proc.kill()
        self.proc.wait(timeout=5)


class Log:
    """The image's log stream on the socket, decoded as in test_board_boot."""

    def __init__(self, w: tw.Wire):
        self.w, self.dec, self.proto, self.records = w, FrameDecoder(), protocol.get(), []
        self.raw = bytearray()

    def until(self, done, timeout: float = 15):
        deadline = time.monotonic() + timeout
        pending, self.w.buf = bytes(self.w.buf), bytearray()
        while True:
            if pending:
                self.raw += pending
                for frame in self.dec.feed(pending):
                    self.records.append(self.proto.decode(frame))
                pending = b""
            if done(self.records):
                return self.records
            if time.monotonic() > deadline:
                raise AssertionError(f"timed out; records: {[(r.name, r.round) for r in self.records]}; "
                                     f"raw tail: {bytes(self.raw[-64:])!r}")
            if self.w.fill(0.2):
                pending, self.w.buf = bytes(self.w.buf), bytearray()


def rounds(records):
    return [r.round for r in records if r.name == "round"]


def check_running(log: Log, raw: bytes, hello_first: bool = True):
    """HELLO with the image's protocol hash, then rounds counting up."""
    recs = log.until(lambda rs: len(rounds(rs)) >= 3)
    assert all(r.ok for r in recs), [(r.name, r.error) for r in recs if not r.ok]
    hellos = [r for r in recs if r.name == "hello"]
    assert hellos, [r.name for r in recs]
    if hello_first:
        assert recs[0].name == "hello" and recs[0].round == 0
    assert hellos[0].values["hash"] == image_hash(raw) == protocol.get().hash
    rs = rounds(recs)
    assert rs == list(range(rs[0], rs[0] + len(rs))), rs
    return recs


def test_waits_with_nothing_to_run(built):
    q = Qemu()
    try:
        w = q.connect()
        deadline, got = time.monotonic() + 1.5, bytearray()
        while time.monotonic() < deadline:
            if w.fill(0.1):
                got += w.buf
                w.buf.clear()
        w.close()
    finally:
        q.close()
    assert len(got) >= 4, got  # a start NAK every 200 ms
    assert set(got) == {tw.XM["nak"]}, got  # and nothing else on UART0


def test_xmodem_end_to_end_and_reset(built):
    raw = built
    sealed = tw.seal(raw, MQ, 11)
    q = Qemu()
    try:
        w = q.connect()
        assert tw.xmodem_send(w, sealed) == "ack"
        log = Log(w)
        check_running(log, raw)
        # a system reset: RAM (the slots) survives, the loader starts
        # again, waits its window, then runs the verified image again
        n = len(log.records)
        q.monitor("system_reset")
        recs = log.until(lambda rs: any(r.name == "hello" for r in rs[n:])
                         and len(rounds(rs[n:])) >= 2)
        after = recs[n:]
        first = next(r for r in after if r.name == "hello")
        assert first.round == 0 and first.values["hash"] == image_hash(raw)
        assert rounds(after)[:2] == [1, 2]
        w.close()
    finally:
        q.close()


def test_image_fault_resets_through_the_loader(built):
    """The fault variant (a UsageFault after 3 rounds; its fault path
    resets with SYSRESETREQ): each reset goes through the loader, which
    runs the image from the RAM slot again."""
    path = os.path.join(ROOT, "build", "firmware", "lm3s8962-qemu-tpboot-fault", "tripatrol.bin")
    with open(path, "rb") as f:
        raw = f.read()
    q = Qemu()
    try:
        w = q.connect()
        assert tw.xmodem_send(w, tw.seal(raw, MQ, 14)) == "ack"
        log = Log(w)

        def two_boots(rs):
            err = [k for k, r in enumerate(rs) if r.name == "text" and r.values["level"] == "error"]
            return bool(err) and len(rounds(rs[err[0]:])) >= 2

        recs = log.until(two_boots, timeout=20)
        w.close()
    finally:
        q.close()
    fault = next(k for k, r in enumerate(recs) if r.name == "text" and r.values["level"] == "error")
    assert recs[fault].values["text"].startswith("fault exc=0x00000006")
    assert rounds(recs[:fault]) == [1, 2, 3]
    again = [r for r in recs[fault:] if r.name == "hello"]
    assert again and again[0].round == 0 and again[0].values["hash"] == image_hash(raw)
    assert rounds(recs[fault:])[:2] == [1, 2]


def test_stellaris_end_to_end(built):
    raw = built
    sealed = tw.seal(raw, MQ, 12)
    q = Qemu()
    try:
        w = q.connect()
        assert tw.sf_download(w, MQ, sealed) == tw.SF_STATUS["success"]
        assert tw.sf_run(w, MQ) == tw.SF_ACK
        check_running(Log(w), raw)
        w.close()
    finally:
        q.close()


def test_damaged_image_never_runs(built):
    raw = bytearray(tw.seal(built, MQ, 13))
    raw[2000] ^= 0x01
    q = Qemu()
    try:
        w = q.connect()
        assert tw.xmodem_send(w, bytes(raw)) == "can"
        # still the loader: start NAKs again, nothing of an image
        deadline, got = time.monotonic() + 1.0, bytearray()
        while time.monotonic() < deadline:
            if w.fill(0.1):
                got += w.buf
                w.buf.clear()
        got = got.lstrip(bytes([tw.XM["can"]]))  # the rest of the CAN CAN
        assert got and set(got) == {tw.XM["nak"]}, got
        w.close()
    finally:
        q.close()


@pytest.mark.skipif(not os.path.exists(CLI), reason="the tripatrol CLI is not installed in .venv")
@pytest.mark.parametrize("proto", ["xmodem", "stellaris"])
def test_tripatrol_flash_end_to_end(built, proto):
    """`tripatrol flash` over the socket (the guest starts when it
    connects), --verify waits for the image's HELLO; then the image's
    rounds go on counting on a new connection."""
    q = Qemu()
    try:
        r = subprocess.run([CLI, "flash", IMAGE, "--port", f"socket://127.0.0.1:{q.port}",
                            "--protocol", proto, "--target", "tpboot-qemu", "--verify", "--json"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stdout + r.stderr
        out = json.loads(r.stdout.strip().splitlines()[-1])
        assert isinstance(out, dict)
        w = q.connect()
        recs = Log(w).until(lambda rs: len(rounds(rs)) >= 3)
        rs = rounds(recs)
        assert rs == list(range(rs[0], rs[0] + len(rs))) and rs[0] >= 1, rs
        w.close()
    finally:
        q.close()
