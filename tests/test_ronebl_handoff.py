"""The tripatrol images hand the robot over to the r-one's own boot loader,
under QEMU, with the loader's stand-in (build/ronebl/qemu/ronebl.elf,
host/ronebl/qemu) loaded at its address beside the image:

- the r-one image built for QEMU (lm3s8962-qemu), told `bx` on its
  console, writes the state page (the last KB of SRAM under QEMU: QEMU
  models no flash writes) and lands in the stand-in, which prints its
  XMODEM banner and NAKs; the watchdog the image had running does not
  reset the robot while the loader waits;
- `tripatrol flash IMAGE --target rone --verify` flashes a running image
  end to end: `bx`, XMODEM in ronebl's terms, the power cycle (a reset
  here), the HELLO of the image that then runs, its image CRC checked;
- the host command ENTER_LOADER (`tripatrol robot enter-loader`) does what
  the console does, its ACK first;
- the QEMU tether image, handed the loader's radio PROGRAM_TIME as a raw
  packet over its tether, enters RECEIVE when its id is in the range,
  LIMBO when it is not.
"""
from __future__ import annotations

import json
import os
import socket
import subprocess
import time
import zlib

import pytest

from helpers.build_needs import make
from helpers.clirun import cli
from helpers.qemu_needs import QemuBoard, needs_qemu
from tripatrol import protocol
from tripatrol.link.framing import FrameDecoder
from tripatrol.protocol import boot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STANDIN = os.path.join(ROOT, "build", "ronebl", "qemu", "ronebl.elf")
R1_QEMU = os.path.join(ROOT, "build", "firmware", "lm3s8962-qemu", "tripatrol")
RB = boot.get().ronebl
QEMU_ID = 0x56  # the robot id QEMU's MAC gives the image

pytestmark = needs_qemu("the hand-over to the r-one's loader under QEMU")


@pytest.fixture(scope="module", autouse=True)
def built():
    make("ronebl-qemu", "firmware-qemu-images", "qemu-image")


def Robot(elf: str = R1_QEMU + ".elf") -> QemuBoard:
    """QEMU with the r-one image and the loader's stand-in, the monitor on
    to read the state page."""
    return QemuBoard(elf, extra=[STANDIN], monitor=True)


def _read(s: socket.socket, until, timeout: float, got: bytearray) -> bytes:
    deadline = time.monotonic() + timeout
    while not until(bytes(got)):
        assert time.monotonic() < deadline, f"timed out; got {bytes(got)[-300:]!r}"
        try:
            data = s.recv(4096)
        except socket.timeout:
            continue
        assert data, "the robot's UART0 closed"
        got += data
    return bytes(got)


def _records(raw: bytes) -> list:
    proto = protocol.get()
    return [proto.decode(r) for r in FrameDecoder().feed(raw)]


def _has(name: str, text: str = ""):
    def check(raw: bytes) -> bool:
        return any(d.ok and d.name == name and text in str(d.values.get("text", "")) for d in _records(raw))
    return check


def _state_page(robot: Robot) -> tuple[int, int]:
    """(state word, subnet word) as the image left them."""
    subnet, state = robot.words(RB.qemu_state_page + (RB.subnet_word - RB.state_page), 2)
    return state, subnet


def test_bx_lands_in_the_loader_with_its_state_and_no_watchdog_reset():
    with Robot() as robot:
        s = robot.connect()
        got = bytearray()
        raw = _read(s, _has("hello"), 10, got)
        hello = next(d for d in _records(raw) if d.ok and d.name == "hello")
        with open(R1_QEMU + ".bin", "rb") as f:
            image = f.read()
        assert hello.robot == QEMU_ID
        assert (hello.values["image_len"], hello.values["image_crc"]) == (len(image), zlib.crc32(image))
        s.sendall(b"bx\r")
        banner = RB.console.banners["xmodem"].encode()
        raw = _read(s, lambda b: banner in b, 10, got)
        # the image said why it left, whole, before the loader spoke
        cut = raw.index(banner)
        assert _has("text", "loader mode=xmodem by=console")(raw[:cut])
        assert _state_page(robot) == (RB.states["xmodem"], RB.console.app_subnet_default)
        # the loader waits, NAKing every half second, and nothing else: the
        # image's watchdog (a reset 2 s after its last feed) must not start
        # the image again
        time.sleep(4.0)
        try:
            while True:
                got += s.recv(4096)
        except socket.timeout:
            pass
        # after the banner: its two line ends (ronebl sends LF as LF CR),
        # which may come in a read of their own, then NAKs only
        rest = bytes(got[bytes(got).index(banner) + len(banner):])
        assert rest.startswith(b"\n\r\n\r"), rest[:80]
        after = rest[4:]
        nak = boot.get().xmodem.nak
        assert len(after) >= 6 and after == bytes([nak]) * len(after), after[:80]
        s.close()


def test_tripatrol_flash_target_rone_flashes_a_running_image_end_to_end():
    """bx, XMODEM into the stand-in (its RAM: QEMU writes no flash), the
    reset, the HELLO of the image then running, whose CRC of its flash is
    the CRC of the bytes sent (the same image: QEMU's flash kept it)."""
    with Robot() as robot:
        s = robot.connect()
        _read(s, _has("hello"), 10, bytearray())
        s.close()
        r = cli("flash", R1_QEMU + ".bin", "--port", robot.url, "--target", "rone", "--verify", "--json",
                "--timeout", "15")
        assert r.returncode == 0, r.stderr
        res = json.loads(r.stdout)
        stages = [st["stage"] for st in res["stages"]]
        assert stages[:4] == ["listen", "command", "banner", "xmodem"], stages
        with open(R1_QEMU + ".bin", "rb") as f:
            image = f.read()
        assert res["verified"] and res["image_checked"]
        assert res["image_len"] == len(image) and res["image_crc"] == f"0x{zlib.crc32(image):08X}"
        assert res["hello"]["robot"] == QEMU_ID


def test_enter_loader_command_answers_then_hands_over():
    with Robot() as robot:
        s = robot.connect()
        _read(s, _has("hello"), 10, bytearray())
        s.close()
        r = subprocess.run([os.path.join(os.path.dirname(__import__("sys").executable), "tripatrol"),
                            "robot", "enter-loader", "host", "--robot", str(QEMU_ID), "--port", robot.url,
                            "--timeout", "5", "--json"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
        out = json.loads(r.stdout)
        assert out["ok"] and out["answers"][0]["status"] == "ok"
        assert RB.console.banners["host"] in out["answers"][0]["text"]
        assert _state_page(robot) == (RB.states["host"], RB.console.app_subnet_default)


# ---- the tether image and the loader's radio PROGRAM_TIME ------------------------------
def _tether_robot():
    from tripatrol.sim.qemu import QemuRobot
    bot = QemuRobot(0, QEMU_ID, "robot 86", os.path.join(ROOT, "build", "firmware", "qemu-lm3s6965",
                                                         "tripatrol.elf"),
                    icount=None, extra_images=[STANDIN])
    from tripatrol._core import ffi, lib
    bot.spawn()
    bot.connect(time.monotonic() + 20)
    bot.tap_log()
    P = protocol.get("tether.json")
    cfg = ffi.new("tp_node_cfg *")
    lib.tp_node_cfg_default(cfg, QEMU_ID, lib.TP_ROLE_MAPPING)
    values = {}
    for f in P.message("setup").fields:
        values[f.name] = {"seed_hi": 0, "seed_lo": 1, "round_ms": 500}.get(f.name) \
            if f.name in ("seed_hi", "seed_lo", "round_ms") else int(getattr(cfg, f.name))
    bot.deploy_call("setup", values, "at its setup")
    return bot, P


def _program_time(lo: int, hi: int, subnet: int = 0) -> bytes:
    r = RB.radio
    return bytes([r.types["program_time"] | (subnet << r.subnet_shift), lo, hi, 42]) + bytes(28)


@pytest.mark.parametrize("lo,hi,mode,banner", [
    (80, 90, "receive", "receive"),   # robot 86 is in the range: it is to be programmed
    (1, 20, "limbo", "limbo"),        # it is not: it waits out of the way for the REBOOT
])
def test_program_time_over_the_tether(lo, hi, mode, banner):
    from tripatrol.link.framing import encode_frame
    bot, P = _tether_robot()
    try:
        # a packet that is not the loader's is counted and changes nothing
        bot.send(encode_frame(P.encode("packet", {"data": bytes([12, 0x51]) + bytes(30)})), "a foreign packet")
        assert bot.query()["foreign"] == 1
        bot.send(encode_frame(P.encode("packet", {"data": _program_time(lo, hi)})), "PROGRAM_TIME")
        want = RB.console.banners[banner].encode()
        deadline = time.monotonic() + 10
        raw = b""
        while want not in raw:
            assert time.monotonic() < deadline, raw[-200:]
            time.sleep(0.05)
            raw += bot.take_log_bytes()
        assert _has("text", f"loader mode={mode} by=radio")(raw[:raw.index(want)])
    finally:
        bot.close()
