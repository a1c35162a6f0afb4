"""tripatrol's boot loader as a host program (build/boot/tpboot-host-asan:
the loader program's logic, firmware/boot/src/tpboot.c, over the simulated
flash kept in a file), driven with raw bytes over its TCP port: XMODEM-1K
blocks and Stellaris packets built here from protocol/boot.json, images
sealed here from boot.json too (tests/helpers/tpboot_wire.py).

What must hold: a transfer by either protocol ends with the image in the
run slot and "run"; a kill -9 in the middle of a transfer, a power cut at
any flash operation, or a reset in the middle leaves a loader that runs
the old image or the new one, complete and verified, or waits; never
anything else.  Built by `make tpboot-host` (mk/boot.mk)."""
from __future__ import annotations

import os
import shutil
import subprocess
import time

import pytest

from helpers import tpboot_wire as tw
from helpers.build_needs import firmware_images, make, needs_toolchain

ROOT = tw.ROOT
HOST = os.path.join(ROOT, "build", "boot", "tpboot-host-asan")
M = tw.Map("tpboot-lm3s8962")
MQ = tw.Map("tpboot-qemu")
FLASH_SIZE = M.stage_base + M.slot  # the lm3s8962 file: address k at offset k


@pytest.fixture(scope="module")
def host():
    make("tpboot-host")
    return HOST


@pytest.fixture(scope="module")
def images():
    """Two sealed images (old and new) and a damaged one."""
    a = tw.seal(tw.fake_image(M, 5000, 1), M, 1)
    b = tw.seal(tw.fake_image(M, 9000, 2), M, 2)
    bad = bytearray(tw.seal(tw.fake_image(M, 3000, 3), M, 3))
    bad[1000] ^= 0x40  # one bit of the body: the CRC no longer holds
    return {"a": a, "b": b, "bad": bytes(bad)}


def run_line(sealed: bytes) -> str:
    return f"crc={tw.crc_of(sealed):08x}"


def read_flash(path: str) -> bytes:
    with open(path, "rb") as f:
        return f.read()


def flash_with(host, tmp_path, sealed: bytes, name: str = "flash.bin") -> str:
    """A flash file holding `sealed` installed (an XMODEM transfer)."""
    path = str(tmp_path / name)
    ld = tw.Loader(host, path, "--once", "--wait-ms", "0")
    try:
        ld.expect(lambda l: l == "wait")
        w = ld.connect()
        assert tw.xmodem_send(w, sealed) == "ack"
        ld.expect(lambda l: l.startswith("run "))
        assert ld.wait() == 0
        w.close()
    finally:
        ld.kill()
    return path


def boot_outcome(host, path: str, *args: str) -> str:
    """Start the loader on the flash with nobody connected: "run ..." or "wait"."""
    ld = tw.Loader(host, path, "--once", "--wait-ms", "0", *args)
    try:
        return ld.expect(lambda l: l.startswith("run ") or l == "wait")
    finally:
        ld.kill()


# ---- the image check, the same in C and here --------------------------------

def test_check_verdicts(host, images, tmp_path):
    def check(data: bytes, *args):
        p = tmp_path / "img.bin"
        p.write_bytes(data)
        r = subprocess.run([host, "--check", str(p), *args], capture_output=True, text=True, timeout=20)
        return r.returncode, r.stdout.strip()

    assert check(images["a"]) == (0, "ok")
    assert check(images["bad"]) == (1, "bad crc")
    assert check(images["a"], "--map", "qemu")[0] == 1  # sealed for the other map
    assert check(tw.seal(tw.fake_image(MQ, 4000, 4), MQ, 1), "--map", "qemu") == (0, "ok")
    assert check(tw.fake_image(M, 4000, 5))[0] == 1  # never sealed: word 7 is 0
    t = bytearray(images["a"])
    t[-1] ^= 1  # the trailer's own CRC
    assert check(bytes(t)) == (1, "bad trailer")


@needs_toolchain("the real robot images")
def test_check_real_images(host, tmp_path):
    """The robot's images linked for the tpboot maps, sealed here, pass the C check."""
    firmware_images()
    for board, m, mp in (("lm3s8962-tpboot", M, "lm3s8962"), ("lm3s8962-qemu-tpboot", MQ, "qemu")):
        path = os.path.join(ROOT, "build", "firmware", board, "tripatrol.bin")
        with open(path, "rb") as f:
            sealed = tw.seal(f.read(), m, 5)
        p = tmp_path / "real.bin"
        p.write_bytes(sealed)
        r = subprocess.run([host, "--check", str(p), "--map", mp], capture_output=True, text=True)
        assert (r.returncode, r.stdout.strip()) == (0, "ok"), board


def test_bad_arguments(host, tmp_path):
    for args in (["--map", "nope", "--check", "x"], ["--flash", str(tmp_path / "f")],
                 ["--flash", str(tmp_path / "f"), "--listen", "x"], ["--bogus"],
                 ["--check", str(tmp_path / "missing.bin")]):
        r = subprocess.run([host, *args], capture_output=True, text=True, timeout=20)
        assert r.returncode == 2, (args, r.stdout, r.stderr)
        assert r.stderr.strip().count("\n") == 0 and r.stderr.startswith("tpboot-host: ")
    (tmp_path / "short.bin").write_bytes(b"\xff" * 100)  # not the map's size
    r = subprocess.run([host, "--flash", str(tmp_path / "short.bin"), "--listen", "0"],
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and "bytes" in r.stderr


# ---- transfers ---------------------------------------------------------------

def test_empty_flash_waits_and_naks(host, tmp_path):
    path = str(tmp_path / "flash.bin")
    ld = tw.Loader(host, path)
    try:
        ld.expect(lambda l: l == "wait")
        w = ld.connect()
        assert w.byte(2) == tw.XM["nak"] and w.byte(2) == tw.XM["nak"]
        w.close()
    finally:
        ld.kill()
    assert read_flash(path) == b"\xff" * FLASH_SIZE


def test_xmodem_transfer_runs(host, images, tmp_path):
    path = flash_with(host, tmp_path, images["a"])
    flash = read_flash(path)
    assert len(flash) == FLASH_SIZE
    assert tw.slot_holds(flash, 0, M.run_base, images["a"])
    assert tw.seal_words(flash, 0, M) == (tw.SEAL["staged"], tw.SEAL["installed"])
    assert boot_outcome(host, path).endswith(run_line(images["a"]))


def test_xmodem_events_and_version(host, images, tmp_path):
    path = flash_with(host, tmp_path, images["a"])
    ld = tw.Loader(host, path, "--once", "--wait-ms", "60000")
    try:
        ld.expect(lambda l: l == "window")
        w = ld.connect()
        assert tw.xmodem_send(w, images["b"]) == "ack"
        line = ld.expect(lambda l: l.startswith("run "))
        assert ld.wait() == 0
    finally:
        ld.kill()
    assert line == f"run version=2 len={len(images['b']) - 72} {run_line(images['b'])}"
    i = ld.lines.index
    assert i("heard") < i("staged") < i("install") < i(line)
    assert tw.slot_holds(read_flash(path), 0, M.run_base, images["b"])


def test_xmodem_bad_image_refused(host, images, tmp_path):
    path = flash_with(host, tmp_path, images["a"])
    ld = tw.Loader(host, path, "--once", "--wait-ms", "60000")
    try:
        w = ld.connect()
        assert tw.xmodem_send(w, images["bad"]) == "can"
        line = ld.expect(lambda l: l.startswith("failed "))
        assert ld.wait() == 1
    finally:
        ld.kill()
    assert line.startswith("failed xmodem") and "verdict=bad crc" in line
    assert boot_outcome(host, path).endswith(run_line(images["a"]))


@pytest.mark.parametrize("chunk,buffer", [(252, 252), (76, 76)])
def test_stellaris_transfer_runs(host, images, tmp_path, chunk, buffer):
    path = flash_with(host, tmp_path, images["a"])
    ld = tw.Loader(host, path, "--once", "--wait-ms", "60000", "--sf-buffer", str(buffer))
    try:
        w = ld.connect()
        assert tw.sf_download(w, M, images["b"], chunk) == tw.SF_STATUS["success"]
        ld.expect(lambda l: l == "staged")
        assert tw.sf_run(w, M) == tw.SF_ACK
        line = ld.expect(lambda l: l.startswith("run "))
        assert ld.wait() == 0
    finally:
        ld.kill()
    assert line.endswith(run_line(images["b"]))
    assert tw.slot_holds(read_flash(path), 0, M.run_base, images["b"])


def test_stellaris_refusals(host, images, tmp_path):
    path = flash_with(host, tmp_path, images["a"])
    ld = tw.Loader(host, path, "--wait-ms", "60000")
    try:
        w = ld.connect()
        # not the run slot's address: refused, nothing written
        assert tw.sf_download(w, M, images["b"], address=M.stage_base) == tw.SF_STATUS["invalid_adr"]
        # a damaged image: all its bytes taken, then FLASH_FAIL
        assert tw.sf_download(w, M, images["bad"], fresh=False) == tw.SF_STATUS["flash_fail"]
        ld.expect(lambda l: l.startswith("failed stellaris") and "bad crc" in l)
        # RUN now runs the old image, the only one that verifies
        assert tw.sf_run(w, M) == tw.SF_ACK
        line = ld.expect(lambda l: l.startswith("run "))
    finally:
        ld.kill()
    assert line.endswith(run_line(images["a"]))
    assert tw.slot_holds(read_flash(path), 0, M.run_base, images["a"])


def test_stellaris_reset(host, images, tmp_path):
    path = flash_with(host, tmp_path, images["a"])
    ld = tw.Loader(host, path, "--wait-ms", "60000")
    try:
        w = ld.connect()
        tw.sf_autobaud(w)
        assert tw.sf_command(w, bytes([tw.SF_CMD["reset"]])) == tw.SF_ACK
        ld.expect(lambda l: l == "reset")
        ld.expect(lambda l: l == "window")  # decided again: the image still runs
    finally:
        ld.kill()


def test_window_runs_without_a_host(host, images, tmp_path):
    path = flash_with(host, tmp_path, images["a"])
    ld = tw.Loader(host, path, "--wait-ms", "300")
    try:
        ld.expect(lambda l: l == "window")
        line = ld.expect(lambda l: l.startswith("run "), 10)
    finally:
        ld.kill()
    assert line.endswith(run_line(images["a"]))
    assert "heard" not in ld.lines


@pytest.mark.parametrize("proto", ["xmodem", "stellaris"])
def test_paced_transfer(host, images, tmp_path, proto):
    """--baud paces the wire; the transfer is the same, and --once still
    sends its last reply (RUN's ACK) before it exits."""
    path = flash_with(host, tmp_path, images["a"])
    ld = tw.Loader(host, path, "--once", "--wait-ms", "60000", "--baud", "921600")
    try:
        w = ld.connect()
        if proto == "xmodem":
            assert tw.xmodem_send(w, images["b"]) == "ack"
        else:
            assert tw.sf_download(w, M, images["b"]) == tw.SF_STATUS["success"]
            assert tw.sf_run(w, M) == tw.SF_ACK
        line = ld.expect(lambda l: l.startswith("run "))
        assert ld.wait() == 0
    finally:
        ld.kill()
    assert line.endswith(run_line(images["b"]))


def test_pty(host, tmp_path):
    link = str(tmp_path / "tty")
    proc = subprocess.Popen([host, "--flash", str(tmp_path / "f.bin"), "--pty", link],
                            stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == f"pty {link}"
        fd = os.open(link, os.O_RDWR | os.O_NOCTTY)
        try:
            import termios
            import tty
            tty.setraw(fd)
            termios.tcflush(fd, termios.TCIFLUSH)
            deadline = time.monotonic() + 5
            got = b""
            while tw.XM["nak"] not in got and time.monotonic() < deadline:
                got += os.read(fd, 16)
            assert bytes([tw.XM["nak"]]) in got
        finally:
            os.close(fd)
    finally:
        proc.kill()
        proc.wait()


# ---- losing power, being killed, resetting ----------------------------------

def test_kill_mid_transfer_keeps_the_old_image(host, images, tmp_path):
    path = flash_with(host, tmp_path, images["a"])
    for blocks in (1, 4, 8):
        ld = tw.Loader(host, path, "--wait-ms", "60000")
        try:
            w = ld.connect()
            assert tw.xmodem_send(w, images["b"], blocks_max=blocks) == "stopped"
        finally:
            ld.kill()  # SIGKILL, in the middle of the transfer
        assert boot_outcome(host, path).endswith(run_line(images["a"]))
        assert tw.slot_holds(read_flash(path), 0, M.run_base, images["a"])


def _ops_of_transfer(host, tmp_path, old: bytes, new: bytes) -> tuple:
    """Flash operations until STAGED, and in all (staged + install)."""
    path = flash_with(host, tmp_path, old, "count.bin")
    ld = tw.Loader(host, path, "--once", "--wait-ms", "60000")
    try:
        w = ld.connect()
        assert tw.xmodem_send(w, new) == "ack"
        ld.expect(lambda l: l == "staged")
        staged = int(ld.expect(lambda l: l.startswith("ops ")).split()[1])
        ld.expect(lambda l: l.startswith("run "))
        assert ld.wait() == 0
    finally:
        ld.kill()
    total = int([l for l in ld.lines if l.startswith("ops ")][-1].split()[1])
    return staged, total


@pytest.mark.parametrize("mode", ["low", "high"])
def test_power_cuts_never_run_a_bad_image(host, images, tmp_path, mode):
    old, new = images["a"], images["b"]
    staged, total = _ops_of_transfer(host, tmp_path, old, new)
    assert 0 < staged < total
    base = flash_with(host, tmp_path, old, "base.bin")
    cuts = sorted({1, 2, 3, 4, 5, 9, 50, staged // 2, staged - 2, staged - 1, staged, staged + 1,
                   staged + 2, staged + 3, (staged + total) // 2, total - 2, total - 1, total})
    seen = set()
    for n in cuts:
        path = str(tmp_path / f"cut{n}.bin")
        shutil.copy(base, path)
        ld = tw.Loader(host, path, "--wait-ms", "60000", "--cut-after-ops", str(n), "--cut-mode", mode)
        try:
            w = ld.connect()
            try:
                tw.xmodem_send(w, new, timeout=3)
            except (ConnectionError, TimeoutError, OSError):
                pass  # the loader died under the sender
            assert ld.wait() == 3, (n, ld.lines)
            assert "power cut" in ld.lines
        finally:
            ld.kill()
        # the reboot: possibly install again, then run old or new, complete
        ld = tw.Loader(host, path, "--once", "--wait-ms", "0")
        try:
            out = ld.expect(lambda l: l.startswith("run ") or l == "wait")
        finally:
            ld.kill()
        flash = read_flash(path)
        img = tw.run_slot_image(flash, 0, M)
        if out == "wait":
            assert img is None, n
            seen.add("wait")
        else:
            assert img in (old, new), n
            assert out.endswith(run_line(img)), (n, out)
            seen.add("old" if img == old else "new")
    # the cuts covered each outcome: before STAGED the old image; after it,
    # the new one (installed again at the reboot)
    assert {"old", "new"} <= seen, seen


def test_reset_mid_transfer(host, images, tmp_path):
    """--reset-after-bytes: the loader resets right after the second block
    came in, before its ACK left; the sender's retry meets a fresh loader
    (CAN); a new transfer completes."""
    path = flash_with(host, tmp_path, images["a"])
    block = 3 + 1024 + 1
    ld = tw.Loader(host, path, "--wait-ms", "60000", "--reset-after-bytes", str(2 * block))
    try:
        w = ld.connect()
        assert tw.xmodem_send(w, images["b"], timeout=3) == "can"
        ld.expect(lambda l: l == f"reset after {2 * block} bytes")
        ld.expect(lambda l: l == "window")  # the old image still verifies
        assert tw.xmodem_send(w, images["b"]) == "ack"
        line = ld.expect(lambda l: l.startswith("run "))
    finally:
        ld.kill()
    assert line.endswith(run_line(images["b"]))
    assert tw.slot_holds(read_flash(path), 0, M.run_base, images["b"])


def test_qemu_map(host, tmp_path):
    """The qemu map: its slots at their SRAM addresses, the file from 0x20000000."""
    sealed = tw.seal(tw.fake_image(MQ, 6000, 7), MQ, 9)
    path = str(tmp_path / "q.bin")
    ld = tw.Loader(host, path, "--map", "qemu", "--once", "--wait-ms", "0")
    try:
        w = ld.connect()
        assert tw.xmodem_send(w, sealed) == "ack"
        line = ld.expect(lambda l: l.startswith("run "))
    finally:
        ld.kill()
    assert line.endswith(run_line(sealed))
    flash = read_flash(path)
    assert len(flash) == MQ.stage_base + MQ.slot - MQ.ram_base
    assert tw.slot_holds(flash, MQ.ram_base, MQ.run_base, sealed)
    assert tw.slot_holds(flash, MQ.ram_base, MQ.stage_base, sealed)
