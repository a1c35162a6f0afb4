"""The XMODEM-1K sender (tripatrol.flash.xmodem) against lrzsz's `rx -X`,
an independent receiver (8-bit checksum mode), over socket://, with a
proxy in between that damages blocks and answers; and against byte-level
fakes for what rx cannot do (the other protocol's answers, a cancel)."""
from __future__ import annotations

import random

import pytest

from helpers.flashpeers import CAN, NAK, BytePeer, FaultProxy, RxPeer, rx_available
from tripatrol.errors import TripatrolError
from tripatrol.flash import port as port_mod, xmodem
from tripatrol.protocol import boot

C = boot.get().xmodem
needs_rx = pytest.mark.skipif(not rx_available(), reason="needs lrzsz's rx (Debian package lrzsz)")


def _data(n: int, seed: int = 1) -> bytes:
    return random.Random(seed).randbytes(n)


def _expected(data: bytes, tail_small: bool = True) -> bytes:
    """What the receiver writes: the data padded with SUB as the blocks are."""
    return b"".join(xmodem.split(data, C, tail_small))


def _send(url: str, data: bytes, **kw):
    with port_mod.open_port(url) as p:
        return xmodem.send(p, data, **kw)


# ---- blocks -----------------------------------------------------------------
def test_frame_layout_from_boot_json():
    payload = bytes(range(128))
    f = xmodem.frame(1, payload, C)
    assert f[:3] == bytes([C.soh, 1, 254]) and f[3:-1] == payload and f[-1] == sum(payload) & 0xFF
    f = xmodem.frame(256 + 7, bytes([0xAA]) * C.block_large, C)
    assert f[:3] == bytes([C.stx, 7, 248]) and len(f) == 3 + 1024 + 1
    assert f[-1] == (0xAA * 1024) & 0xFF
    with pytest.raises(ValueError):
        xmodem.frame(1, b"short", C)


def test_split_pads_with_sub_and_uses_small_blocks_for_the_tail():
    blocks = xmodem.split(b"\x01" * (2048 + 300), C)
    assert [len(b) for b in blocks] == [1024, 1024, 128, 128, 128]
    assert blocks[-1] == b"\x01" * 44 + bytes([C.pad]) * 84
    # a tail of more than 896 bytes: one 1 K block is no longer than 128-byte ones
    assert [len(b) for b in xmodem.split(b"\x01" * 1000, C)] == [1024]
    assert [len(b) for b in xmodem.split(b"\x01" * 300, C, tail_small=False)] == [1024]
    assert xmodem.padded_size(300, C) == 384 and xmodem.padded_size(1024, C) == 1024


# ---- against lrzsz rx ------------------------------------------------------------
@needs_rx
@pytest.mark.parametrize("size,tail_small", [(5000, True), (3 * 1024, True), (700, False), (1, True)])
def test_rx_receives_the_data(tmp_path, size, tail_small):
    out = str(tmp_path / "got.bin")
    data = _data(size)
    with RxPeer(out) as rx:
        st = _send(rx.url, data, tail_small=tail_small)
    assert rx.returncode == 0, rx.stderr
    assert open(out, "rb").read() == _expected(data, tail_small)
    assert st.bytes == size and st.blocks == len(xmodem.split(data, C, tail_small))
    assert st.retries == 0


@needs_rx
def test_a_corrupted_block_is_sent_again(tmp_path):
    out = str(tmp_path / "got.bin")
    data = _data(6000)
    with RxPeer(out) as rx, FaultProxy(rx.port, corrupt={3}) as px:
        st = _send(px.url, data)
    assert ("corrupt", 3) in px.hits
    assert rx.returncode == 0, rx.stderr
    assert open(out, "rb").read() == _expected(data)
    assert st.retries >= 1 and st.naks >= 1


@needs_rx
def test_dropped_bytes_are_recovered(tmp_path):
    out = str(tmp_path / "got.bin")
    data = _data(4096)
    with RxPeer(out) as rx, FaultProxy(rx.port, drop={2: 10}) as px:
        st = _send(px.url, data)
    assert ("drop", 2, 10) in px.hits
    assert rx.returncode == 0, rx.stderr
    assert open(out, "rb").read() == _expected(data)
    assert st.retries >= 1


@needs_rx
def test_a_swallowed_ack_resends_the_block_and_rx_acks_the_repeat(tmp_path):
    out = str(tmp_path / "got.bin")
    data = _data(5 * 1024)
    with RxPeer(out) as rx, FaultProxy(rx.port, swallow_ack={2}) as px:
        st = _send(px.url, data)
    assert ("swallow", 2) in px.hits
    assert rx.returncode == 0, rx.stderr
    assert open(out, "rb").read() == _expected(data), "the repeat was not written twice"
    assert st.retries >= 1 and st.timeouts >= 1 and st.blocks == 5


@needs_rx
def test_a_short_nak_storm_is_ridden_out(tmp_path):
    out = str(tmp_path / "got.bin")
    data = _data(3000)
    with RxPeer(out) as rx, FaultProxy(rx.port, nak_for={2: 3}) as px:
        st = _send(px.url, data)
    assert px.hits.count(("nak", 2)) == 3
    assert rx.returncode == 0, rx.stderr
    assert open(out, "rb").read() == _expected(data)
    assert st.retries == 3 and st.naks == 3


@needs_rx
def test_an_endless_nak_storm_gives_up_after_max_tries(tmp_path):
    out = str(tmp_path / "got.bin")
    with RxPeer(out) as rx, FaultProxy(rx.port, nak_for={2: 1000}) as px:
        with pytest.raises(xmodem.XmodemError, match=rf"NAKed block 2 of 3 {C.max_tries} times"):
            _send(px.url, _data(2100))


@needs_rx
def test_the_connection_closed_mid_transfer(tmp_path):
    out = str(tmp_path / "got.bin")
    with RxPeer(out) as rx, FaultProxy(rx.port, close_after=2) as px:
        with pytest.raises(TripatrolError, match="went away"):
            _send(px.url, _data(8000))


# ---- byte-level fakes ----------------------------------------------------------------
def test_silence_is_one_clear_line():
    with BytePeer() as peer:
        with pytest.raises(xmodem.XmodemError, match=r"no XMODEM NAK .* within 0.5 s: the device is silent"):
            _send(peer.url, b"x" * 10, start_timeout=0.5)


def test_stellaris_answers_are_recognised():
    with BytePeer(idle=lambda: b"\x00\xcc", period=0.05) as peer:
        with pytest.raises(xmodem.XmodemError, match="Stellaris protocol.*--protocol stellaris"):
            _send(peer.url, b"x" * 10, start_timeout=0.6)


def test_text_is_recognised():
    with BytePeer(idle=lambda: b"hello, I am a shell\r\n", period=0.05) as peer:
        with pytest.raises(xmodem.XmodemError, match="sends text, not XMODEM .*shell"):
            _send(peer.url, b"x" * 10, start_timeout=0.5)


def test_a_cancel_from_the_receiver():
    # NAKs to start, then CAN CAN as the answer to the first block
    def answer(_all, new):
        return bytes([CAN, CAN]) if new[:1] in (b"\x01", b"\x02") else b""
    sent = {"n": 0}

    def idle():
        sent["n"] += 1
        return bytes([NAK]) if sent["n"] == 1 else b""
    with BytePeer(answer=answer, idle=idle, period=0.05) as peer:
        with pytest.raises(xmodem.XmodemError, match="cancelled the transfer \\(CAN CAN\\) at block 1"):
            _send(peer.url, b"x" * 100)


def test_an_eot_refused_with_can_means_the_image_did_not_verify():
    # ACK every block, CAN CAN on EOT (what tpboot does when the image fails its check)
    def answer(_all, new):
        return bytes([CAN, CAN]) if new == bytes([C.eot]) else bytes([C.ack])
    with BytePeer(answer=answer, idle=lambda: bytes([NAK]) if not peer.received else b"",
                  period=0.05) as peer:
        with pytest.raises(xmodem.XmodemError, match="after EOT .* did not verify"):
            _send(peer.url, b"x" * 100)


def test_a_nak_to_the_first_eot_is_answered_with_eot_again():
    eots = {"n": 0}

    def answer(_all, new):
        if new == bytes([C.eot]):
            eots["n"] += 1
            return bytes([C.nak if eots["n"] == 1 else C.ack])
        return bytes([C.ack])
    with BytePeer(answer=answer, idle=lambda: bytes([NAK]) if not peer.received else b"",
                  period=0.05) as peer:
        st = _send(peer.url, b"x" * 100)
    assert eots["n"] == 2 and st.retries == 0 and st.blocks == 1


def test_progress_reports_every_block():
    seen = []

    def answer(_all, new):
        return bytes([C.ack])
    with BytePeer(answer=answer, idle=lambda: bytes([NAK]) if not peer.received else b"",
                  period=0.05) as peer:
        _send(peer.url, b"x" * 2500, progress=lambda d, t: seen.append((d, t)))
    assert seen[0] == (1024, 2500) and seen[-1] == (2500, 2500) and len(seen) == 2 + 4
