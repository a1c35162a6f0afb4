"""`tripatrol flash` and `tripatrol image` as a user runs them: exit
status, one line on stderr for every failure (never a traceback), the
--json keys, and the image really received (lrzsz's rx) or verified (a
fake device that sends a HELLO after the transfer)."""
from __future__ import annotations

import json
import os
import socket
import subprocess

import pytest

from helpers.build_needs import firmware_images, make, needs_toolchain
from helpers.clirun import cli, one_line_error
from helpers.flashpeers import ACK, EOT, NAK, BytePeer, FaultProxy, RxPeer, StellarisResponder, rx_available
from test_image import LM3S, QEMU, RONE, image_bytes
from tripatrol.errors import EXIT_RUN_FAILURE
from tripatrol.flash import xmodem
from tripatrol.image import trailer
from tripatrol.protocol import boot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REAL = os.path.join(ROOT, "build", "firmware", "lm3s8962", "tripatrol.elf")
TPB = os.path.join(ROOT, "build", "boot", "tpboot-host")
needs_rx = pytest.mark.skipif(not rx_available(), reason="needs lrzsz's rx (Debian package lrzsz)")
needs_real = needs_toolchain("the real robot image")


@pytest.fixture(scope="module")
def real():
    firmware_images()
    return REAL


@pytest.fixture(scope="module")
def tpb():
    make("tpboot-host")
    return TPB


JSON_KEYS = {"protocol", "target", "bytes", "blocks", "retries", "seconds", "verified", "sha256", "crc32"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def qemu_image(tmp_path):
    p = tmp_path / "q.bin"
    p.write_bytes(image_bytes(QEMU, size=3000))
    return str(p)


def _acking_device(**kw):
    """NAKs until the first block, then ACKs everything (EOT too)."""
    peer = BytePeer(answer=lambda _a, _n: bytes([ACK]),
                    idle=lambda: bytes([NAK]) if not peer.received else b"", period=0.05, **kw)
    return peer


# ---- failures ------------------------------------------------------------------------------------
def test_missing_file(tmp_path):
    one_line_error(cli("flash", str(tmp_path / "nope.elf"), "--port", "loop://"), "no such file")
    one_line_error(cli("image", "info", str(tmp_path / "nope.elf")), "no such file")


def test_bad_image(tmp_path):
    p = tmp_path / "bad.elf"
    p.write_bytes(b"\x7fELF garbage")
    one_line_error(cli("flash", str(p), "--port", "loop://"), "not a readable ELF")
    q = tmp_path / "odd.bin"
    q.write_bytes(bytes.fromhex("00000120" "01000008") + bytes(56))   # reset vector 0x08000001
    one_line_error(cli("flash", str(q), "--port", "loop://"), "points into no flash map", "give --address")


def test_port_that_does_not_exist(qemu_image):
    one_line_error(cli("flash", qemu_image, "--port", "/dev/ttyNOPE"),
                   "cannot open serial port /dev/ttyNOPE: no such device")


def test_refused_socket(qemu_image):
    port = _free_port()
    one_line_error(cli("flash", qemu_image, "--port", f"socket://127.0.0.1:{port}"),
                   "connection refused")


def test_no_answer_at_all(qemu_image):
    with BytePeer() as peer:
        one_line_error(cli("flash", qemu_image, "--port", peer.url, "--timeout", "0.5"),
                       "no XMODEM NAK", "within 0.5 s", status=EXIT_RUN_FAILURE)
    with BytePeer() as peer:
        one_line_error(cli("flash", qemu_image, "--port", peer.url, "--protocol", "stellaris",
                           "--timeout", "0.4"), "no answer to PING", status=EXIT_RUN_FAILURE)


def test_port_gone_mid_transfer(qemu_image):
    with _acking_device(close_after_bytes=2000) as peer:
        one_line_error(cli("flash", qemu_image, "--port", peer.url), "went away", status=EXIT_RUN_FAILURE)
    s = boot.get().sflash
    r = StellarisResponder(s.commands, s.ack, s.nak, status=lambda n: s.status["success"].code)
    with BytePeer(answer=r, close_after_bytes=700) as peer:
        one_line_error(cli("flash", qemu_image, "--port", peer.url, "--protocol", "stellaris"),
                       "went away", status=EXIT_RUN_FAILURE)


def test_option_conflicts(qemu_image, tmp_path):
    one_line_error(cli("flash", qemu_image, "--port", "loop://", "--no-run"),
                   "XMODEM cannot tell a loader not to run", "--protocol stellaris")
    one_line_error(cli("flash", qemu_image, "--port", "loop://", "--no-run", "--verify",
                       "--protocol", "stellaris"), "--verify", "--no-run")
    one_line_error(cli("flash", qemu_image, "--port", "loop://", "--data-size", "77"), "multiple of 4")
    one_line_error(cli("flash", qemu_image, "--port", "loop://", "--target", "nope"), "not a flash map")
    r = tmp_path / "r.bin"
    r.write_bytes(image_bytes(RONE))
    one_line_error(cli("flash", str(r), "--port", "loop://", "--protocol", "stellaris"),
                   "speaks xmodem, not stellaris")
    one_line_error(cli("flash", str(r), "--port", "loop://", "--image-version", "3"), "no trailer")
    nid = tmp_path / "noid.bin"
    nid.write_bytes(image_bytes(QEMU, ident_at=None))
    one_line_error(cli("flash", str(nid), "--port", "loop://", "--verify"), "no identity block")


def test_an_image_that_does_not_fit_is_refused_before_a_byte_is_sent(tmp_path):
    big = tmp_path / "big.bin"
    big.write_bytes(image_bytes(QEMU, size=QEMU.image_max))
    with _acking_device() as peer:
        one_line_error(cli("flash", str(big), "--port", peer.url), "does not fit tpboot-qemu",
                       "more than the")
    assert peer.received == b""


# ---- success ---------------------------------------------------------------------------------------
@needs_rx
@needs_real
def test_flash_the_real_image_to_rx_json(tmp_path, real):
    from tripatrol.image import load
    out = str(tmp_path / "got.bin")
    with RxPeer(out) as rx:
        r = cli("flash", REAL, "--port", rx.url, "--json", "--plain-xmodem")
    assert r.returncode == 0, r.stderr
    assert r.stderr == "", "no progress bar off a terminal"
    res = json.loads(r.stdout)
    assert JSON_KEYS <= set(res)
    img = load.load(REAL)
    assert res["protocol"] == "xmodem" and res["target"] == "rone" and res["bytes"] == img.size
    assert res["verified"] is None and res["retries"] == 0 and res["sealed"] is False
    c = boot.get().xmodem
    assert open(out, "rb").read() == b"".join(xmodem.split(img.data, c))
    assert res["blocks"] == len(xmodem.split(img.data, c))


@needs_rx
@needs_real
def test_plain_xmodem_starts_when_the_first_nak_was_lost(tmp_path, real):
    """A plain receiver whose first NAK was lost (opening a pty drops it;
    rx repeats it only after about 14 s): the first block goes out unasked
    after 2 s of silence, and the transfer completes within the default
    --timeout.  (Without --plain-xmodem an image for the r-one's map goes the
    r-one loader's way: tests/test_flash_rone.py.)"""
    from tripatrol.image import load
    out = str(tmp_path / "got.bin")
    with RxPeer(out) as rx, FaultProxy(rx.port, lose_first_nak=True) as px:
        r = cli("flash", REAL, "--port", px.url, "--json", "--plain-xmodem")
    assert r.returncode == 0, r.stderr
    assert ("lost NAK",) in px.hits and rx.returncode == 0, rx.stderr
    c = boot.get().xmodem
    img = load.load(REAL)
    assert open(out, "rb").read() == b"".join(xmodem.split(img.data, c))


@needs_rx
def test_sealed_on_the_fly_for_a_tpboot_map(tmp_path, qemu_image):
    out = str(tmp_path / "got.bin")
    with RxPeer(out) as rx:
        r = cli("flash", qemu_image, "--port", rx.url, "--image-version", "12")
    assert r.returncode == 0, r.stderr
    got = open(out, "rb").read()
    sealed = trailer.seal(open(qemu_image, "rb").read(), QEMU, QEMU.run.base, 12)
    assert got.rstrip(b"\x1a") == sealed.rstrip(b"\x1a") and trailer.parse(got).version == 12
    for word in ("tpboot-qemu", "xmodem", "version 12", "verified"):
        assert word in r.stdout


def _hello_frame(proto_hash: int) -> bytes:
    from tripatrol import protocol
    from tripatrol.link.framing import encode_frame
    rec = protocol.get().encode("hello", {"robot": 9, "round": 0, "seq": 0, "version": 1,
                                          "hash": proto_hash, "role": "mapping", "nbr_max": 12,
                                          "tri_max": 24, "owned_max": 8, "round_ms": 500,
                                          "image_len": 0, "image_crc": 0})
    return encode_frame(rec)


@pytest.mark.parametrize("same", [True, False])
def test_verify_compares_the_hello(qemu_image, same):
    # ACK blocks and EOT; after EOT some noise, then the booted image's HELLO
    hello = _hello_frame(0x12345678 if same else 0xDEADBEEF)

    def answer(_a, new):
        return bytes([ACK]) + (b"\x00garbage\x00" + hello if new.endswith(bytes([EOT])) else b"")
    peer = BytePeer(answer=answer, idle=lambda: bytes([NAK]) if not peer.received else b"", period=0.05)
    with peer:
        r = cli("flash", qemu_image, "--port", peer.url, "--verify", "--json", "--timeout", "3")
    if same:
        assert r.returncode == 0, r.stderr
        res = json.loads(r.stdout)
        assert res["verified"] is True and res["hello"] == {"robot": 9, "version": 1, "hash": "0x12345678"}
    else:
        one_line_error(r, "HELLO carries protocol hash 0xDEADBEEF, the image 0x12345678", status=EXIT_RUN_FAILURE)


def test_verify_without_a_hello(qemu_image):
    with _acking_device() as peer:
        one_line_error(cli("flash", qemu_image, "--port", peer.url, "--verify", "--timeout", "0.5"),
                       "no HELLO within 0.5 s", status=EXIT_RUN_FAILURE)


def test_flash_cli_against_the_loader_stellaris(tmp_path, qemu_image, tpb):
    p = subprocess.Popen([TPB, "--flash", str(tmp_path / "flash"), "--map", "qemu", "--listen", "0"],
                         stdout=subprocess.PIPE, text=True)
    try:
        port = p.stdout.readline().split()[2]
        r = cli("flash", qemu_image, "--port", f"socket://127.0.0.1:{port}", "--protocol", "stellaris",
                "--data-size", "128", "--json")
    finally:
        p.terminate()
        p.wait(timeout=5)
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)
    assert res["protocol"] == "stellaris" and res["blocks"] == -(-res["bytes"] // 128)


# ---- image info / seal ----------------------------------------------------------------------------
@needs_real
def test_image_info_real(real):
    r = cli("image", "info", REAL)
    assert r.returncode == 0, r.stderr
    for word in ("board", "lm3s8962", "rone", "0x00000000", "CRC-32", "SHA-256", "sealed", "fits"):
        assert word in r.stdout, word
    d = json.loads(cli("image", "info", REAL, "--json").stdout)
    assert d["target"] == "rone" and d["fits"] and d["format"] == "elf" and d["sealed"] is False


def test_image_info_that_does_not_fit(tmp_path):
    p = tmp_path / "x.bin"
    p.write_bytes(image_bytes(QEMU))
    # a .bin linked for the QEMU map, placed where the LM3S map runs images
    r = cli("image", "info", str(p), "--target", "tpboot-lm3s8962")
    one_line_error(r, "does not fit tpboot-lm3s8962", "the reset vector 0x20002101 points outside the image")
    assert "fits" in r.stdout and "NO" in r.stdout and "target        tpboot-lm3s8962" in r.stdout


def test_image_seal_bin_and_hex(tmp_path, tpb):
    src = tmp_path / "l.bin"
    src.write_bytes(image_bytes(LM3S, size=4001))
    out, outh = str(tmp_path / "s.bin"), str(tmp_path / "s.hex")
    r = cli("image", "seal", str(src), "-o", out, "--target", "tpboot-lm3s8962", "--version", "5")
    assert r.returncode == 0, r.stderr
    sealed = open(out, "rb").read()
    assert sealed == trailer.seal(src.read_bytes(), LM3S, LM3S.run.base, 5)
    assert cli("image", "seal", str(src), "-o", outh, "--address", "0x4000").returncode == 0
    from tripatrol.image import load
    h = load.load(outh)
    assert h.base == 0x4000 and trailer.parse(h.data).version == 0
    d = json.loads(cli("image", "info", out, "--json").stdout)
    assert d["sealed"] and d["trailer"]["ok"] and d["trailer"]["version"] == 5 and d["fits"]
    assert d["address_from"] == "trailer"
    c = subprocess.run([TPB, "--check", out], capture_output=True, text=True)  # the loader's own check
    assert c.stdout.strip() == "ok" and c.returncode == 0
    one_line_error(cli("image", "seal", str(src), "-o", str(tmp_path / "r.bin"), "--target", "rone"),
                   "takes no trailer")


# The loader under QEMU, flashed by this command and booting the image:
# tests/test_tpboot_qemu.py.


def test_port_errors_named():
    import errno

    import serial

    from tripatrol.link.uart import open_error
    for code, text, say in [
            (errno.EACCES, "could not open port /dev/ttyS9: [Errno 13] Permission denied: '/dev/ttyS9'",
             "permission denied"),
            (errno.EBUSY, "could not open port /dev/ttyS9: [Errno 16] Device or resource busy", "busy"),
            (errno.ENOENT, "could not open port /dev/ttyS9: [Errno 2] No such file or directory",
             "no such device"),
            (None, "Could not open port socket://h:1: [Errno 111] Connection refused", "connection refused")]:
        e = serial.SerialException(code, text) if code is not None else serial.SerialException(text)
        assert say in open_error(e), (text, open_error(e))
