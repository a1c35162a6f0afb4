"""The LM3S robot image really boots: the lm3s8962-qemu variant of the
lm3s8962 board (same start-up, linker script, clock, SysTick rounds, UART
driver and robot loop; no radio, no CAN) under QEMU's lm3s6965evb.

Its UART0 stream is decoded with the host's own decoder (COBS frames,
then the protocol's records): a HELLO, then ROUND records with rising
rounds.  The fault variant (a UsageFault after 3 rounds) must give the
fault TEXT record at level ERROR and a reset (a new HELLO); the hang
variant (the main loop stops after 2 rounds) must be reset by the watchdog.  One run under
-icount shift=0 measures the instructions of a round of a mapping robot
with no neighbours.

Builds with `make firmware-qemu-images` (mk/boards.mk).
"""
from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import time

import pytest

from helpers.build_needs import make
from tripatrol import protocol
from tripatrol.link.framing import FrameDecoder

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
QEMU = shutil.which("qemu-system-arm")
ARM_CC = shutil.which("arm-none-eabi-gcc")
OUT = os.path.join(ROOT, "build", "firmware")
QEMU_ID = 0x56  # the last byte of QEMU's default NIC MAC, 52:54:00:12:34:56

pytestmark = [
    pytest.mark.skipif(QEMU is None, reason="needs qemu-system-arm (Debian package qemu-system-arm)"),
    pytest.mark.skipif(ARM_CC is None, reason="needs arm-none-eabi-gcc "
                       "(Debian packages gcc-arm-none-eabi libnewlib-arm-none-eabi)"),
]


@pytest.fixture(scope="module")
def images():
    if ARM_CC is not None and subprocess.run(
            [ARM_CC, "--specs=nano.specs", "-print-file-name=libc_nano.a"],
            capture_output=True, text=True).stdout.strip() == "libc_nano.a":
        pytest.skip("needs newlib (Debian package libnewlib-arm-none-eabi)")
    make("firmware-qemu-images")
    return {name: os.path.join(OUT, name, "tripatrol.elf")
            for name in ("lm3s8962-qemu", "lm3s8962-qemu-fault", "lm3s8962-qemu-hang")}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Board:
    """One QEMU run; its UART0 over a TCP socket, decoded as log records."""

    def __init__(self, elf: str, extra: tuple[str, ...] = ()):
        self.port = _free_port()
        self.proc = subprocess.Popen(
            [QEMU, "-M", "lm3s6965evb", "-nographic", "-monitor", "none", *extra,
             "-serial", f"tcp:127.0.0.1:{self.port},server=on,wait=on", "-kernel", elf],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        self.sock = self._connect()
        self.decoder = FrameDecoder()
        self.proto = protocol.get()
        self.records = []

    def _connect(self) -> socket.socket:
        deadline = time.monotonic() + 10
        while True:
            try:
                return socket.create_connection(("127.0.0.1", self.port), timeout=1)
            except OSError:
                if time.monotonic() > deadline or self.proc.poll() is not None:
                    raise
                time.sleep(0.05)

    def read_until(self, done, timeout: float):
        """Decode records until done(records) holds; returns the records."""
        deadline = time.monotonic() + timeout
        self.sock.settimeout(0.2)
        while not done(self.records):
            if time.monotonic() > deadline:
                raise AssertionError("timed out; records so far: "
                                     + "; ".join(_show(r) for r in self.records))
            try:
                chunk = self.sock.recv(4096)
            except socket.timeout:
                continue
            if not chunk:
                raise AssertionError("QEMU closed the serial port; records: "
                                     + "; ".join(_show(r) for r in self.records))
            for raw in self.decoder.feed(chunk):
                self.records.append(self.proto.decode(raw))
        return self.records

    def close(self):
        self.sock.close()
        self.proc.kill()
        self.proc.wait(timeout=5)


def _show(r) -> str:
    if r.name == "text":
        return f"text[{r.values['level']}] {r.values['text']!r}"
    return f"{r.name} round={r.round}"


def _rounds(records):
    return [r.round for r in records if r.name == "round"]


def test_boots_and_runs_rounds(images):
    b = Board(images["lm3s8962-qemu"])
    try:
        recs = b.read_until(lambda rs: len(_rounds(rs)) >= 4, timeout=10)
    finally:
        b.close()
    assert all(r.ok for r in recs), [(r.name, r.error, r.detail) for r in recs if not r.ok]
    assert b.decoder.stats.bad_frames == 0
    assert recs[0].name == "hello"
    hello = recs[0].values
    assert recs[0].robot == QEMU_ID and hello["round_ms"] == 500 and hello["role"] == "mapping"
    boot = [r for r in recs if r.name == "text" and r.values["text"].startswith("boot ")]
    assert boot and "sysclk=50000000" in boot[0].values["text"]
    rounds = _rounds(recs)
    assert rounds == list(range(rounds[0], rounds[0] + len(rounds))) and rounds[0] == 1
    seqs = [r.seq for r in recs]
    assert seqs == list(range(len(seqs))), "no record lost"


def test_fault_record_and_reset(images):
    b = Board(images["lm3s8962-qemu-fault"])

    def rebooted(rs):
        err = [k for k, r in enumerate(rs) if r.name == "text" and r.values["level"] == "error"]
        return bool(err) and any(r.name == "hello" for r in rs[err[0]:])

    try:
        recs = b.read_until(rebooted, timeout=12)
    finally:
        b.close()
    fault = [r for r in recs if r.name == "text" and r.values["level"] == "error"]
    assert fault, "the fault record"
    text = fault[0].values["text"]
    # UsageFault (exception 6), CFSR.UNDEFINSTR, the PC of the udf in main
    assert text.startswith("fault exc=0x00000006 pc=0x"), text
    fields = dict(kv.split("=") for kv in text.split()[1:])
    assert int(fields["cfsr"], 16) & 0x00010000
    assert set(fields) >= {"exc", "pc", "lr", "psr", "sp", "cfsr", "hfsr", "mmfar", "bfar"}
    assert fault[0].round == 3 and fault[0].robot == QEMU_ID
    i = recs.index(fault[0])
    assert _rounds(recs[:i]) == [1, 2, 3]
    assert recs[i + 1].name == "hello" and recs[i + 1].round == 0  # rebooted


def test_watchdog_resets_a_hung_loop(images):
    """The main loop stops after round 2 (no more feeding): WDT0 (load = 1 s
    of the 50 MHz clock, reset at the second time-out) resets within 2 s."""
    b = Board(images["lm3s8962-qemu-hang"])
    try:
        recs = b.read_until(lambda rs: [r.name for r in rs].count("hello") >= 2, timeout=12)
    finally:
        b.close()
    i = [k for k, r in enumerate(recs) if r.name == "hello"][1]
    assert _rounds(recs[:i]) == [1, 2]
    assert not any(r.name == "text" and r.values["level"] == "error" for r in recs), "no fault: a reset"


def test_instructions_per_round(images, capsys):
    """-icount shift=0: one instruction per virtual ns; SysTick counts the
    50 MHz clock, one count per 20 ns, so a round of N cycles is 20 N
    instructions (within one SysTick count)."""
    b = Board(images["lm3s8962-qemu"], ("-icount", "shift=0,sleep=off"))
    try:
        recs = b.read_until(lambda rs: any(r.name == "text" and r.values["text"].startswith("prof rounds=20")
                                           for r in rs), timeout=15)
    finally:
        b.close()
    prof = [r.values["text"] for r in recs if r.name == "text" and r.values["text"].startswith("prof ")]
    last = dict(kv.split("=") for kv in prof[-1].split()[1:])
    cmin, cmax = int(last["cycles_min"]), int(last["cycles_max"])
    assert 0 < cmin <= int(last["cycles_last"]) <= cmax
    assert int(last["beacons"]) >= 19, "a beacon went out in (nearly) every round"
    assert int(last["stack_unused"]) > 0, "the stack reserve was never exhausted"
    with capsys.disabled():
        print(f"\n[board] mapping robot, no neighbours, -icount shift=0: a round (tp_robot_poll: step, "
              f"ROUND record, log drain) {cmin * 20} instructions; the heaviest of rounds 2..20 "
              f"(round 20 adds HELLO and DROPS) {cmax * 20}; stack never used "
              f"{last['stack_unused']} of 2048 bytes")
    assert re.match(r"\d+", last["ms"])
