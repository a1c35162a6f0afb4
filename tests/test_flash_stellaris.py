"""The host end of the Stellaris serial boot loader protocol
(tripatrol.flash.stellaris): packets and replies against fixed bytes made
from boot.json's values, byte-level fakes (NAKs, silence, XMODEM's NAK, a
status, a receiver that drains big packets), and end to end against the
project's loader as a host program (build/boot/tpboot-host), both
protocols, over TCP."""
from __future__ import annotations

import os
import subprocess
import time

import pytest

from helpers.build_needs import make
from helpers.flashpeers import BytePeer, StellarisResponder
from test_image import LM3S, QEMU, image_bytes
from tripatrol.errors import RunFailure, TripatrolError
from tripatrol.flash import port as port_mod, session, stellaris
from tripatrol.image import trailer
from tripatrol.protocol import boot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
S = boot.get().sflash
CMD = S.commands
SUCCESS = S.status["success"].code


# ---- packets ------------------------------------------------------------------------------
def test_packets_as_bytes():
    assert stellaris.packet(stellaris.command("ping", S), S) == bytes([3, CMD["ping"], CMD["ping"]])
    d = stellaris.command("download", S, 0x4000, 0x1234)
    assert d == bytes([CMD["download"], 0, 0, 0x40, 0, 0, 0, 0x12, 0x34])     # big-endian
    assert stellaris.packet(d, S) == bytes([11, (CMD["download"] + 0x40 + 0x12 + 0x34) & 0xFF]) + d
    sd = stellaris.command("send_data", S, data=b"\xff" * 8)
    assert stellaris.packet(sd, S)[:2] == bytes([11, (CMD["send_data"] + 8 * 0xFF) & 0xFF])
    with pytest.raises(ValueError):
        stellaris.packet(bytes(S.max_packet - 1), S)


def test_reply_parser():
    assert stellaris.parse_reply(b"\x00\x00\x03\x40\x40rest") == (b"\x40", 5)
    assert stellaris.parse_reply(b"\x03\x40") == (None, 0)            # incomplete
    assert stellaris.parse_reply(b"\x03\x41\x40") == (None, 3)        # damaged: skipped
    assert stellaris.parse_reply(b"\x00\x00") == (None, 0)


def test_data_size_rules():
    assert stellaris.check_data_size(S.data_default, S) == 76
    for bad in (0, 2, 77, S.data_max + 4):
        with pytest.raises(TripatrolError, match="multiple of 4 from 4 to 252") as e:
            stellaris.check_data_size(bad, S)
        assert not isinstance(e.value, RunFailure)  # bad input (exit 2), not the device's answer


# ---- fakes -----------------------------------------------------------------------------------
def _host(url, **kw):
    return stellaris.Host(port_mod.open_port(url), reply_timeout=kw.pop("reply_timeout", 0.2), **kw)


def test_silence():
    with BytePeer() as peer:
        h = _host(peer.url)
        with pytest.raises(stellaris.StellarisError,
                           match=rf"no answer to PING after {S.max_tries} tries .*in its boot loader"):
            h.flash(0x4000, b"\0" * 8)
        assert h.stats.retries == S.max_tries - 1 and h.stats.timeouts == S.max_tries


def test_naks_only():
    with BytePeer(answer=lambda _a, _n: S.nak) as peer:
        h = _host(peer.url)
        with pytest.raises(stellaris.StellarisError, match=rf"NAKed PING {S.max_tries} times in a row"):
            h.flash(0x4000, b"\0" * 8)


def test_a_nak_then_an_ack_is_a_retry():
    r = StellarisResponder(CMD, S.ack, S.nak, status=lambda n: SUCCESS, nak_first=1)
    data = bytes(range(200))
    with BytePeer(answer=r) as peer:
        h = _host(peer.url)
        st = h.flash(0x4000, data)
    assert st.retries == 1 and st.naks == 1 and bytes(r.data) == data
    assert r.host_acks == r.statuses == 1 + 3, "each status reply was ACKed by the host"
    assert r.packets[-1] == stellaris.command("run", S, 0x4000)


def test_an_xmodem_device_is_named():
    with BytePeer(idle=lambda: b"\x15", period=0.05) as peer:
        with pytest.raises(stellaris.StellarisError, match="XMODEM's NAK.*try --protocol xmodem"):
            _host(peer.url).flash(0x4000, b"\0" * 8)


@pytest.mark.parametrize("name", [n for n in S.status if n != "success"])
def test_every_status_is_a_clear_line(name):
    st = S.status[name]
    r = StellarisResponder(CMD, S.ack, S.nak, status=lambda n: st.code)
    with BytePeer(answer=r) as peer:
        with pytest.raises(stellaris.StellarisError) as e:
            _host(peer.url).flash(0x4000, b"\0" * 8)
    assert str(e.value) == (f"after DOWNLOAD(0x00004000, 8) the device reports {name.upper()} "
                            f"(0x{st.code:02X}): {st.doc}")


def test_a_failed_final_check():
    flash_fail = S.status["flash_fail"].code
    r = StellarisResponder(CMD, S.ack, S.nak, status=lambda n: SUCCESS if n < 3 else flash_fail)
    with BytePeer(answer=r) as peer:
        with pytest.raises(stellaris.StellarisError, match="after SEND_DATA of bytes 76..100 the device "
                                                           "reports FLASH_FAIL .*did not verify"):
            _host(peer.url).flash(0x4000, b"\0" * 100)


def test_a_small_receive_buffer_suggests_a_smaller_data_size():
    r = StellarisResponder(CMD, S.ack, S.nak, status=lambda n: SUCCESS, limit=64)
    with BytePeer(answer=r) as peer:
        with pytest.raises(stellaris.StellarisError, match="no answer to SEND_DATA .*smaller --data-size"):
            _host(peer.url).flash(0x4000, b"\0" * 200)
    r = StellarisResponder(CMD, S.ack, S.nak, status=lambda n: SUCCESS, limit=64)
    with BytePeer(answer=r) as peer:
        st = _host(peer.url, data_size=64).flash(0x4000, bytes(range(200)), run=False)
    assert bytes(r.data) == bytes(range(200)) and st.blocks == 4
    assert all(p[0] != CMD["run"] for p in r.packets), "--no-run: no RUN"


def test_autobaud():
    def answer(allb, new):
        return S.ack if new == S.autobaud else b""
    with BytePeer(answer=answer) as peer:
        h = _host(peer.url)
        h.autobaud()
        assert peer.received == S.autobaud


# ---- against the project's loader (tpboot-host) ---------------------------------------------------
TPB = os.path.join(ROOT, "build", "boot", "tpboot-host")


@pytest.fixture(scope="module")
def tpboot_host():
    make("tpboot-host")
    return TPB


class Loader:
    """One tpboot-host run on a free TCP port; its stdout lines kept."""

    def __init__(self, exe: str, flash: str, map_name: str, *extra: str):
        self.proc = subprocess.Popen([exe, "--flash", flash, "--map", map_name, "--listen", "0", *extra],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        first = self.proc.stdout.readline().split()
        assert first[:2] == ["listening", "on"], first
        self.url = f"socket://127.0.0.1:{first[2]}"
        self.lines = []

    def wait_for(self, word: str, timeout: float = 10.0) -> list:
        deadline = time.monotonic() + timeout
        while not any(line.startswith(word) for line in self.lines):
            if time.monotonic() > deadline:
                raise AssertionError(f"no {word!r} from tpboot-host: {self.lines}")
            line = self.proc.stdout.readline()
            if not line:
                raise AssertionError(f"tpboot-host ended: {self.lines} {self.proc.stderr.read()}")
            self.lines.append(line.strip())
        return self.lines

    def close(self):
        self.proc.terminate()
        self.proc.wait(timeout=5)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@pytest.mark.parametrize("proto", ["stellaris", "xmodem"])
@pytest.mark.parametrize("fmap", [LM3S, QEMU], ids=lambda m: m.name)
def test_flash_the_loader(tpboot_host, tmp_path, proto, fmap):
    raw = image_bytes(fmap, size=5001)
    path = tmp_path / "img.bin"
    path.write_bytes(raw)
    sealed = trailer.seal(raw, fmap, fmap.run.base, 7)
    t = trailer.parse(sealed)
    with Loader(tpboot_host, str(tmp_path / "flash"), fmap.name.split("-")[1]) as ld:
        res = session.flash(str(path), ld.url, protocol=proto, image_version=7)
        lines = ld.wait_for("run")
    assert res["bytes"] == len(sealed) and res["sealed"] and res["target"] == fmap.name
    assert "staged" in lines and "install" in lines
    assert f"run version=7 len={t.image_len} crc={t.image_crc:08x}" in lines


def test_no_run_stages_without_running(tpboot_host, tmp_path):
    raw = image_bytes(LM3S, size=3000)
    (tmp_path / "img.bin").write_bytes(raw)
    with Loader(tpboot_host, str(tmp_path / "flash"), "lm3s8962") as ld:
        res = session.flash(str(tmp_path / "img.bin"), ld.url, protocol="stellaris", no_run=True)
        lines = ld.wait_for("staged")
        time.sleep(0.3)
    assert res["ran"] is False and not any(line.startswith("run") for line in lines)


def test_the_loader_refuses_a_bad_address_and_a_bad_image(tpboot_host, tmp_path):
    sealed = bytearray(trailer.seal(image_bytes(LM3S, size=2000), LM3S, LM3S.run.base))
    with Loader(tpboot_host, str(tmp_path / "flash"), "lm3s8962") as ld:
        with port_mod.open_port(ld.url) as p:
            with pytest.raises(stellaris.StellarisError, match=r"reports INVALID_ADR \(0x43\)"):
                stellaris.Host(p).flash(LM3S.stage.base, bytes(sealed))
        sealed[100] ^= 0xFF                                  # the body no longer matches its CRC
        with port_mod.open_port(ld.url) as p:
            with pytest.raises(stellaris.StellarisError, match=r"reports FLASH_FAIL \(0x44\): .*did not verify"):
                stellaris.Host(p).flash(LM3S.run.base, bytes(sealed))
        ld.wait_for("failed stellaris")


def test_a_small_loader_buffer_and_data_size(tpboot_host, tmp_path):
    raw = image_bytes(LM3S, size=2000)
    (tmp_path / "img.bin").write_bytes(raw)
    with Loader(tpboot_host, str(tmp_path / "flash"), "lm3s8962", "--sf-buffer", "40") as ld:
        with pytest.raises(stellaris.StellarisError, match="smaller --data-size"):
            session.flash(str(tmp_path / "img.bin"), ld.url, protocol="stellaris")
    with Loader(tpboot_host, str(tmp_path / "flash2"), "lm3s8962", "--sf-buffer", "40") as ld:
        res = session.flash(str(tmp_path / "img.bin"), ld.url, protocol="stellaris", data_size=40)
        ld.wait_for("run")
    assert res["blocks"] == -(-res["bytes"] // 40)


def test_xmodem_naks_of_a_loader_that_serves_both_are_not_a_refusal():
    # tpboot NAKs for XMODEM while idle; a Stellaris host must ride over those NAKs
    r = StellarisResponder(CMD, S.ack, S.nak, status=lambda n: SUCCESS)
    peer = BytePeer(answer=r, idle=lambda: b"\x15" if not peer.received else b"", period=0.02)
    with peer:
        import time as _t
        _t.sleep(0.1)            # some NAKs are waiting when the host starts
        st = _host(peer.url).flash(0x4000, bytes(range(100)))
    assert bytes(r.data) == bytes(range(100)) and st.retries == 0
