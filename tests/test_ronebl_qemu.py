"""The ronebl stand-in under QEMU (build/ronebl/qemu/ronebl.elf at 0x3A000,
loaded beside a test application at 0x0, build/ronebl/qemu/testapp.elf;
host/ronebl/qemu/rbq.h for the memory): the test application hands over
on bx/bh as an r-one's does, the stand-in's XMODEM takes an image into
its RAM window, writes NORMAL and resets the processor, and the test
application then reports the image it finds there in a HELLO; the HOST
mode's dialogue and its progress lines.  QEMU models no flash writes and
no radio: what reaches flash on a robot reaches SRAM here, and the host's
packets reach nobody."""
from __future__ import annotations

import json
import os
import socket
import time
import zlib

import pytest

from helpers.build_needs import make
from helpers.clirun import cli
from helpers.qemu_needs import QemuBoard, needs_qemu
from test_image import RONE, image_bytes
from tripatrol.protocol import boot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "build", "ronebl", "qemu")
RB = boot.get().ronebl

pytestmark = needs_qemu("the ronebl stand-in under QEMU")


@pytest.fixture(scope="module", autouse=True)
def built():
    make("ronebl-qemu")


def Robot() -> QemuBoard:
    """QEMU with the test application and the stand-in."""
    return QemuBoard(os.path.join(OUT, "testapp.elf"), extra=[os.path.join(OUT, "ronebl.elf")])


def _until(s: socket.socket, text: bytes, timeout: float, got: bytearray) -> bytes:
    deadline = time.monotonic() + timeout
    while text not in got:
        assert time.monotonic() < deadline, f"no {text!r}; got {bytes(got)!r}"
        try:
            got += s.recv(4096)
        except socket.timeout:
            pass
    return bytes(got)


def test_xmodem_through_tripatrol_flash_then_the_image_is_reported(tmp_path):
    img = image_bytes(RONE, size=7000)
    path = tmp_path / "img.bin"
    path.write_bytes(img)
    with Robot() as robot:
        # the guest starts once UART0 has a client: connect, see the app, let go
        s = robot.connect()
        _until(s, b"testapp", 10, bytearray())
        s.close()
        r = cli("flash", str(path), "--port", robot.url, "--target", "rone", "--verify", "--json",
                "--timeout", "10")
        assert r.returncode == 0, r.stderr
        res = json.loads(r.stdout)
        assert [st["stage"] for st in res["stages"]][:4] == ["listen", "command", "banner", "xmodem"]
        assert res["verified"] and res["blocks"] == 7
        sent = img + bytes([boot.get().xmodem.pad]) * (-len(img) % 1024)
        assert res["image_checked"]
        assert res["image_len"] == len(sent) and res["image_crc"] == f"0x{zlib.crc32(sent):08X}"


def test_host_dialogue_and_progress_lines(tmp_path):
    lines = RB.lines
    with Robot() as robot:
        s = robot.connect()
        got = bytearray()
        _until(s, b"testapp", 10, got)
        s.sendall(b"bh\r")
        _until(s, (lines["subnet_input"]).encode(), 10, got)
        assert (RB.console.banners["host"] + "\n\r" + lines["id"].format(RB.radio.id_default)).encode() in got
        s.sendall(b"\r7\r7\r")     # the default subnet (the application's), robot 7 only
        text = _until(s, (lines["rebooting"] + "\n\rtestapp").encode(), 30, got).decode("ascii", "replace")
        for key in ("local_crc", "program_time", "crc_table", "reboot", "rebooting"):
            assert lines[key] + "\n\r" in text, key
        assert lines["querying"].format(7) + "." * RB.radio.query_attempts + "\n\r" in text
        assert "default = 1)" in text  # the subnet word the application wrote
        s.close()
