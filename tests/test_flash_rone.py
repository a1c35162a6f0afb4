"""`tripatrol flash --target rone` against a simulated r-one (rone-host:
ronebl's stand-in, its quirks, an application that answers bx and sends
HELLO), end to end through the command line."""
from __future__ import annotations

import json
import zlib

import pytest

from helpers.build_needs import make
from helpers.clirun import cli
from helpers.ronehost import RoneHost
from test_image import RONE, image_bytes
from tripatrol.protocol import boot

B = boot.get()
XM = B.xmodem


@pytest.fixture(scope="module", autouse=True)
def rone_host():
    make("build/boot/rone-host-asan")


def _image(tmp_path, name: str, size: int, salt: int = 0) -> tuple:
    img = bytearray(image_bytes(RONE, size=size))
    for i in range(0x200, size, 7):  # beyond the vectors and the identity block
        img[i] = (img[i] + salt) & 0xFF
    p = tmp_path / name
    p.write_bytes(bytes(img))
    return str(p), bytes(img)


def _padded(img: bytes) -> bytes:
    return img + bytes([XM.pad]) * (-len(img) % XM.block_large)


def _flash(path: str, url: str, *extra: str):
    r = cli("flash", path, "--port", url, "--target", "rone", "--json", "--timeout", "5", *extra)
    assert "Traceback" not in r.stderr, r.stderr
    return r, json.loads(r.stdout)


def _stage_names(res: dict) -> list:
    return [s["stage"] for s in res["stages"]]


def test_a_running_robot_is_told_bx_and_flashed_and_verified(tmp_path):
    old_path, old = _image(tmp_path, "old.bin", 6000, salt=1)
    new_path, new = _image(tmp_path, "new.bin", 9000, salt=2)
    with RoneHost(str(tmp_path / "flash.bin"), "--hello-ms", "200", flash=old) as robot:
        r, res = _flash(new_path, robot.url, "--verify")
        assert r.returncode == 0, r.stderr
        assert res["ok"] and res["verified"] and res["loader"] == "ronebl"
        assert _stage_names(res) == ["listen", "command", "banner", "xmodem", "hello", "verified"]
        assert res["stages"][1]["sent"] == "bx"
        assert res["blocks"] == 9 and res["retries"] == 0       # 1024-byte blocks only
        robot.wait_for("power cycle")
        got = robot.flash()
        assert got[:9 * 1024] == _padded(new)
        assert robot.lines().count("command bx") == 1
        assert res["image_checked"] and res["image_len"] == 9 * 1024
        assert res["image_crc"] == f"0x{zlib.crc32(_padded(new)):08X}"


def test_an_image_for_the_rone_map_goes_ronebl_s_way_without_target(tmp_path):
    """The r-one's map inferred from the image (a .bin at 0x0 with its
    vectors), no --target: the same exchange, never plain XMODEM (whose
    128-byte tail blocks ronebl's per-block erase would destroy)."""
    old_path, old = _image(tmp_path, "old.bin", 6000, salt=1)
    new_path, new = _image(tmp_path, "new.bin", 9100, salt=2)  # a tail shorter than a block
    with RoneHost(str(tmp_path / "flash.bin"), "--hello-ms", "200", flash=old) as robot:
        r = cli("flash", new_path, "--port", robot.url, "--json", "--timeout", "5")
        assert r.returncode == 0, r.stderr
        res = json.loads(r.stdout)
        assert res["target"] == "rone" and res["loader"] == "ronebl"
        assert _stage_names(res)[:4] == ["listen", "command", "banner", "xmodem"]
        assert res["blocks"] == 9  # 1024-byte blocks only, the tail padded
        robot.wait_for("power cycle")
        assert robot.flash()[:9 * 1024] == _padded(new)


def test_a_robot_already_in_xmodem_starts_at_once(tmp_path):
    new_path, new = _image(tmp_path, "new.bin", 3000)
    with RoneHost(str(tmp_path / "flash.bin"), "--state", "xmodem") as robot:
        r, res = _flash(new_path, robot.url)
        assert r.returncode == 0, r.stderr
        assert _stage_names(res) == ["listen", "xmodem"]
        assert "NAK" in res["stages"][0]["found"]
        robot.wait_for("xmodem done")
        assert "command bx" not in robot.lines()
        assert robot.flash()[:3072] == _padded(new)


def test_a_nakd_block_is_sent_again(tmp_path):
    new_path, new = _image(tmp_path, "new.bin", 5000)
    with RoneHost(str(tmp_path / "flash.bin"), "--state", "xmodem", "--nak-block", "2") as robot:
        r, res = _flash(new_path, robot.url)
        assert r.returncode == 0, r.stderr
        assert res["retries"] == 1 and res["blocks"] == 5
        robot.wait_for("xmodem done")
        assert "nak block 2" in robot.lines()
        assert robot.flash()[:5120] == _padded(new)   # block 2 once, in its place


# --drop-ack 2: block 2 written, its ACK lost (ronebl then NAKs the silence at
# 0.5 s); --mute-after 2: block 3 written, nothing heard after block 2's ACK
@pytest.mark.parametrize("fault, written", [("--drop-ack", 2), ("--mute-after", 3)])
def test_silence_after_a_block_fails_instead_of_sending_it_again(tmp_path, fault, written):
    new_path, new = _image(tmp_path, "new.bin", 5000)
    with RoneHost(str(tmp_path / "flash.bin"), "--state", "xmodem", fault, "2") as robot:
        r, res = _flash(new_path, robot.url)
        assert r.returncode == 4, (r.returncode, r.stderr)
        assert r.stderr.count("\n") == 1 and r.stderr.startswith("tripatrol: error:")
        assert "partial image" in r.stderr and "bx again" in r.stderr
        assert res["ok"] is False and res["exit_status"] == 4 and res["error"] in r.stderr
        assert res["stages"][-1] == {**res["stages"][-1], "stage": "xmodem", "ok": False}
        blocks = [ln for ln in robot.lines() if ln.startswith("block ")]
        assert blocks == [f"block {k + 1} addr=0x{k * 1024:05x}" for k in range(written)], robot.lines()
        assert robot.flash()[:written * 1024] == _padded(new)[:written * 1024]   # none twice


def test_a_doubled_block_is_caught_by_verify(tmp_path):
    old_path, old = _image(tmp_path, "old.bin", 6000, salt=1)
    new_path, new = _image(tmp_path, "new.bin", 6000, salt=2)
    with RoneHost(str(tmp_path / "flash.bin"), "--hello-ms", "200", "--double-block", "3",
                  flash=old) as robot:
        r, res = _flash(new_path, robot.url, "--verify")
        assert r.returncode == 5, (r.returncode, r.stderr)
        assert "a block twice" in r.stderr
        assert res["ok"] is False and _stage_names(res)[-1] == "hello"
        assert "double block 3" in robot.lines()


def test_an_image_reaching_ronebl_is_refused_before_a_byte(tmp_path):
    big_path, _ = _image(tmp_path, "big.bin", B.ronebl.base + 4)
    with RoneHost(str(tmp_path / "flash.bin"), "--state", "xmodem") as robot:
        r, res = _flash(big_path, robot.url)
        assert r.returncode == 2, r.stderr
        assert res["ok"] is False and res["stages"] == []
        assert "connected" not in robot.lines()


def test_a_blank_robot_cannot_be_reached(tmp_path):
    new_path, _ = _image(tmp_path, "new.bin", 2000)
    with RoneHost(str(tmp_path / "flash.bin")) as robot:
        r, res = _flash(new_path, robot.url)
        assert r.returncode == 3, r.stderr
        assert "JTAG" in r.stderr and "nothing was written" not in r.stderr
        assert _stage_names(res) == ["listen", "command"]
