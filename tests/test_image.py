"""Firmware images on the host (tripatrol.image) and protocol/boot.json as
Python objects (tripatrol.protocol.boot): loading .elf/.hex/.bin, the
identity block, sealing (golden-checked with zlib and hashlib, packed here
with struct independently of the layout code), and every refusal of the
fit check."""
from __future__ import annotations

import hashlib
import json
import os
import struct
import zlib

import pytest

from helpers.build_needs import firmware_images, needs_toolchain
from tripatrol.errors import TripatrolError
from tripatrol.image import fit, ident, info, load, trailer
from tripatrol.protocol import boot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REAL = os.path.join(ROOT, "build", "firmware", "lm3s8962")
B = boot.get()
DOC = json.load(open(os.path.join(ROOT, "protocol", "boot.json")))
QEMU = B.map("tpboot-qemu")
LM3S = B.map("tpboot-lm3s8962")
RONE = B.map("rone")


# ---- synthetic images -----------------------------------------------------------------
def vectors(base: int, sp: int, reset_offset: int = 0x101, words: int = 16) -> bytearray:
    """A vector table: SP, reset = base + reset_offset, other handlers the same, word 7 zero."""
    v = [sp, base + reset_offset] + [base + reset_offset] * (words - 2)
    for i in (7, 8, 9, 10):
        v[i] = 0
    return bytearray(struct.pack(f"<{words}I", *v))


def identity_block(board: str = "lm3s8962", proto_hash: int = 0x12345678, version: int = 3) -> bytes:
    return struct.pack("<IBBHI20s", 0x44495054, 1, version, 0, proto_hash, board.encode())


def image_bytes(fmap=QEMU, size: int = 0x400, ident_at: int = 0x100, sp=None) -> bytes:
    base = fmap.run.base
    img = vectors(base, sp if sp is not None else fmap.ram.end)
    img += bytes(range(256)) * (size // 256 + 1)
    img = img[:size]
    if ident_at is not None:
        img[ident_at:ident_at + 32] = identity_block()
    return bytes(img)


def make_elf(segments, entry: int) -> bytes:
    """ELF32 little-endian ARM with PT_LOAD segments (paddr, vaddr, data, memsz); no sections."""
    ehsize, phsize = 52, 32
    off = ehsize + phsize * len(segments)
    phdrs, blobs = b"", b""
    for paddr, vaddr, data, memsz in segments:
        phdrs += struct.pack("<8I", 1, off + len(blobs), vaddr, paddr, len(data), memsz, 5, 4)
        blobs += data
    hdr = (b"\x7fELF\x01\x01\x01" + bytes(9)
           + struct.pack("<HHIIIIIHHHHHH", 2, 40, 1, entry, ehsize, 0, 0x05000000,
                         ehsize, phsize, len(segments), 40, 0, 0))
    return hdr + phdrs + blobs


def write(tmp_path, name: str, data: bytes) -> str:
    p = tmp_path / name
    p.write_bytes(data)
    return str(p)


# ---- boot.json ------------------------------------------------------------------------------
def test_boot_json_as_objects():
    assert B.version == DOC["version"]
    assert B.xmodem.nak == int(DOC["xmodem"]["nak"], 16) and B.xmodem.block_large == 1024
    assert B.sflash.ack == bytes([0x00, 0xCC]) and B.sflash.command("download") == 0x21
    assert B.sflash.status_of(0x43).name == "invalid_adr"
    assert B.sflash.status_of(0x43).doc == DOC["sflash"]["status"]["invalid_adr"]["doc"]
    assert B.sflash.status_of(0x99) is None
    assert LM3S.run.base == 0x4000 and LM3S.stage.base == 0x22000 and LM3S.code == 2
    assert LM3S.image_max == 0x1E000 - 1024 and LM3S.trailer and LM3S.tpboot
    assert RONE.image_max == 0x3A000 and not RONE.trailer and RONE.stage is None
    assert [r.name for r in RONE.reserved] == ["the r-one's boot loader", "the state page"]
    assert RONE.protocols == ("xmodem",) and LM3S.protocols == ("xmodem", "stellaris")
    t = B.trailer
    assert t.size == 72 and t.length_vector_offset == 0x1C and t.format == 1
    assert t.field("sha256").offset == 32 and t.field("sha256").size == 32
    assert t.field("trailer_crc").offset == 68
    assert B.image_id.field("board").size == 20 and B.image_id.magic_bytes == b"TPID"
    assert B.seal_staged.to_bytes(4, "little") == b"STAG"
    with pytest.raises(TripatrolError, match="no flash map 'nope'"):
        B.map("nope")


def test_boot_json_missing_is_one_line(tmp_path):
    with pytest.raises(TripatrolError, match="cannot read the flashing description"):
        boot.load(str(tmp_path))
    (tmp_path / "boot.json").write_text('{"schema": "other"}')
    with pytest.raises(TripatrolError, match="schema"):
        boot.load(str(tmp_path))


# ---- loading -----------------------------------------------------------------------------------
def test_elf_segments_at_their_load_address(tmp_path):
    text = bytes(image_bytes(QEMU, 0x200))
    data = b"\x11\x22\x33\x44"
    base = QEMU.run.base
    # .data runs in RAM (vaddr) but is loaded after .text (paddr); .bss has no file bytes
    elf = make_elf([(base, base, text, len(text)), (base + 0x200, 0x20001000, data, 4),
                    (base + 0x204, 0x20001004, b"", 0x100)], entry=base + 0x101)
    img = load.load(write(tmp_path, "a.elf", elf))
    assert img.kind == "elf" and img.base == base and img.entry == base + 0x101
    assert img.data == text + data and [s.addr for s in img.segments] == [base, base + 0x200]


def test_elf_gap_filled_and_limits(tmp_path):
    a, b = b"\x01" * 16, b"\x02" * 8
    img = load.load(write(tmp_path, "g.elf", make_elf([(0x1000, 0x1000, a, 16), (0x1020, 0x1020, b, 8)], 0)))
    assert img.data == a + b"\xff" * 16 + b
    with pytest.raises(load.ImageError, match=r"a gap of 65537 bytes between 0x00001010 and 0x00011011"):
        load.load(write(tmp_path, "big.elf", make_elf([(0x1000, 0x1000, a, 16),
                                                        (0x1010 + 65537, 0, b, 8)], 0)))
    with pytest.raises(load.ImageError, match=r"segments overlap: 0x00001000..0x00001010 and 0x00001008"):
        load.load(write(tmp_path, "ov.elf", make_elf([(0x1000, 0x1000, a, 16), (0x1008, 0, b, 8)], 0)))
    with pytest.raises(load.ImageError, match="no bytes to flash"):
        load.load(write(tmp_path, "bss.elf", make_elf([(0x1000, 0x1000, b"", 16)], 0)))


def test_bad_files_are_one_line(tmp_path):
    with pytest.raises(load.ImageError, match="no such file"):
        load.load(str(tmp_path / "missing.elf"))
    with pytest.raises(load.ImageError, match="empty file"):
        load.load(write(tmp_path, "e.bin", b""))
    with pytest.raises(load.ImageError, match="not a readable ELF"):
        load.load(write(tmp_path, "x.elf", b"\x7fELF" + b"\x00" * 10))
    with pytest.raises(load.ImageError, match="not a readable ELF"):
        load.load(write(tmp_path, "y.elf", b"just text"))
    with pytest.raises(load.ImageError, match="not a valid Intel HEX"):
        load.load(write(tmp_path, "x.hex", b":0400000001020304F1\n"))  # bad checksum
    with pytest.raises(load.ImageError, match="is a directory"):
        load.load(str(tmp_path))


def test_hex_and_bin(tmp_path):
    from intelhex import IntelHex
    raw = image_bytes(QEMU)
    ih = IntelHex()
    ih.frombytes(raw, offset=QEMU.run.base)
    ih.start_addr = {"EIP": QEMU.run.base + 0x101}
    p = str(tmp_path / "a.hex")
    ih.write_hex_file(p)
    img = load.load(p)
    assert img.kind == "hex" and img.base == QEMU.run.base and img.data == raw
    assert img.entry == QEMU.run.base + 0x101
    # a .bin: its address inferred from the reset vector (one map fits)
    b = load.load(write(tmp_path, "a.bin", raw))
    assert b.base == QEMU.run.base and b.address_from == "reset vector" and b.data == raw
    assert load.load(write(tmp_path, "c.bin", raw), address=0x1234).base == 0x1234
    assert load.load(write(tmp_path, "d.bin", raw), target="tpboot-qemu").address_from == "target"
    with pytest.raises(load.ImageError, match="only a .bin takes an address"):
        load.load(p, address=0)


def test_bin_address_ambiguous_or_unknown(tmp_path):
    # linked at 0, 24 KB: the reset vector 0x43E1 also falls inside an image placed at 0x4000
    raw = bytes(vectors(0, 0x20010000, 0x43E1)) + bytes(0x6000 - 64)
    with pytest.raises(load.ImageError, match=r"0x000043E1 fits more than one load address: rone "
                                              r"\(0x00000000\), tpboot-lm3s8962 \(0x00004000\); "
                                              "give --address or --target"):
        load.load(write(tmp_path, "amb.bin", raw))
    raw = bytes(vectors(0x08000000, 0x20010000)) + bytes(64)
    with pytest.raises(load.ImageError, match=r"0x08000101 points into no flash map.*give --address"):
        load.load(write(tmp_path, "none.bin", raw))
    # a sealed .bin says where it goes
    sealed = trailer.seal(image_bytes(LM3S), LM3S, LM3S.run.base, 5)
    b = load.load(write(tmp_path, "s.bin", sealed))
    assert b.base == LM3S.run.base and b.address_from == "trailer"


@needs_toolchain("the real robot images")
def test_the_real_images_agree():
    firmware_images()
    elf = load.load(os.path.join(REAL, "tripatrol.elf"))
    hx = load.load(os.path.join(REAL, "tripatrol.hex"))
    bn = load.load(os.path.join(REAL, "tripatrol.bin"), address=elf.base)
    assert elf.data == hx.data == bn.data and elf.base == hx.base == 0
    assert len(elf.segments) >= 2, ".text and the .data image"
    assert fit.pick_map(elf) is RONE and fit.problems(elf, RONE) == []
    assert elf.reset_vector == elf.entry


@needs_toolchain("the real robot images")
def test_the_real_image_carries_one_identity_block():
    from tripatrol import protocol
    firmware_images()
    elf = load.load(os.path.join(REAL, "tripatrol.elf"))
    found, why = ident.identify(elf.data, elf.base)
    assert found is not None, why
    assert found.board == "lm3s8962" and found.format == 1
    p = protocol.get()
    assert found.proto_hash == p.hash and found.proto_version == p.version


# ---- the identity block ---------------------------------------------------------------------
def test_identity_found_once_none_or_many():
    raw = image_bytes(QEMU, ident_at=0x100)
    found, why = ident.identify(raw, QEMU.run.base)
    assert why is None and found.board == "lm3s8962" and found.proto_hash == 0x12345678
    assert found.proto_version == 3 and found.address == QEMU.run.base + 0x100
    _, why = ident.identify(image_bytes(QEMU, ident_at=None), QEMU.run.base)
    assert why.startswith("no identity block")
    two = bytearray(image_bytes(QEMU, ident_at=0x100))
    two[0x200:0x220] = identity_block("other")
    _, why = ident.identify(bytes(two), QEMU.run.base)
    assert why.startswith("2 identity blocks (at 0x20002100, 0x20002200)")
    off = bytearray(image_bytes(QEMU, ident_at=None))
    off[0x102:0x122] = identity_block()          # not on a 4-byte boundary: not one
    assert ident.find_all(bytes(off), QEMU.run.base) == []


# ---- sealing --------------------------------------------------------------------------------------
def test_seal_golden():
    raw = image_bytes(LM3S, size=0x3FE)          # not a multiple of 4
    sealed = trailer.seal(raw, LM3S, LM3S.run.base, 0x01020304)
    body = bytearray(raw) + b"\xff\xff"
    struct.pack_into("<I", body, 0x1C, 0x400)
    body = bytes(body)
    assert sealed[:0x400] == body and len(sealed) == 0x400 + 72
    head = struct.pack("<IHHIIIIII32sI", 0x52545054, 1, 72, 0x400, 0x4000, 2, 0x01020304, 0,
                       zlib.crc32(body), hashlib.sha256(body).digest(), 0)
    assert sealed[0x400:] == head + struct.pack("<I", zlib.crc32(head))
    t = trailer.parse(sealed)
    assert t.ok and t.image_len == 0x400 and t.load_addr == 0x4000 and t.target == 2
    assert t.version == 0x01020304 and t.sha256 == hashlib.sha256(body).digest()


def test_seal_parse_round_trip_and_padding():
    raw = image_bytes(QEMU, size=0x800)
    sealed = trailer.seal(raw, QEMU, QEMU.run.base)
    assert trailer.parse(raw) is None
    t = trailer.parse(sealed + b"\x1a" * 100)     # XMODEM's padding after the trailer
    assert t.ok and t.version == 0 and t.offset == 0x800
    # sealed again: kept as it is, or sealed cleanly with a new version
    assert trailer.seal(sealed, QEMU, QEMU.run.base) == sealed
    assert trailer.seal(sealed + b"\x1a" * 100, QEMU, QEMU.run.base) == sealed
    again = trailer.seal(sealed, QEMU, QEMU.run.base, 9)
    assert again[:0x800] == sealed[:0x800] and trailer.parse(again).version == 9
    assert trailer.seal(again, QEMU, QEMU.run.base, 9) == again


def test_seal_refusals():
    raw = bytearray(image_bytes(QEMU))
    struct.pack_into("<I", raw, 0x1C, 0x12345678)
    with pytest.raises(trailer.SealError, match=r"word 7 \(offset 0x1C\) holds 0x12345678, neither 0 "
                                                r"nor the image's length 0x00000400"):
        trailer.seal(bytes(raw), QEMU, QEMU.run.base)
    with pytest.raises(trailer.SealError, match="too short"):
        trailer.seal(b"\x00" * 16, QEMU, QEMU.run.base)
    sealed = bytearray(trailer.seal(image_bytes(QEMU), QEMU, QEMU.run.base))
    sealed[0x50] ^= 1                             # a damaged body
    t = trailer.parse(bytes(sealed))
    assert not t.ok and any("CRC-32" in p for p in t.problems) and any("SHA-256" in p for p in t.problems)
    with pytest.raises(trailer.SealError, match="does not verify.*refusing"):
        trailer.seal(bytes(sealed), QEMU, QEMU.run.base)
    sealed = bytearray(trailer.seal(image_bytes(QEMU), QEMU, QEMU.run.base))
    sealed[0x400 + 20] ^= 1                       # the trailer's version, not its CRC
    assert trailer.parse(bytes(sealed)).problems == ["the trailer's own CRC-32 does not match"]


# ---- fit ---------------------------------------------------------------------------------------------
def _img(data: bytes, base: int) -> load.Image:
    return load.Image(base, bytes(data), [load.Segment(base, bytes(data))], None, "t.bin", "bin")


def test_fit_accepts_good_images():
    for m in (QEMU, LM3S, RONE):
        im = _img(image_bytes(m), m.run.base)
        assert fit.problems(im, m) == [], m.name
        assert fit.pick_map(im) is m


def test_fit_refusals_one_line_each():
    base = QEMU.run.base
    good = image_bytes(QEMU)
    p = fit.problems(_img(good, base + 0x400), QEMU)
    assert "the image starts at 0x20002400, tpboot-qemu's run slot at 0x20002000" in p
    bad_sp = bytearray(good)
    struct.pack_into("<I", bad_sp, 0, 0x30000000)
    assert fit.problems(_img(bad_sp, base), QEMU) == [
        "the initial stack pointer 0x30000000 (at 0x20002000) is outside tpboot-qemu's RAM "
        "0x20000000..0x20002000: no vector table at the image's base"]
    even = bytearray(good)
    struct.pack_into("<I", even, 4, base + 0x100)
    assert fit.problems(_img(even, base), QEMU) == [
        "the reset vector 0x20002100 (at 0x20002004) is even: not Thumb code"]
    out = bytearray(good)
    struct.pack_into("<I", out, 4, base + 0x10001)
    assert fit.problems(_img(out, base), QEMU) == [
        "the reset vector 0x20012001 points outside the image 0x20002000..0x20002400"]
    big = image_bytes(QEMU, size=QEMU.image_max)          # too big once sealed
    assert fit.problems(_img(big, base), QEMU) == [
        f"the sealed image is {QEMU.image_max + 72} bytes (0x20002000..0x{base + QEMU.image_max + 72:08X}), "
        f"more than the {QEMU.image_max} bytes tpboot-qemu's run slot takes (slot 0x7000 - page 0x400)"]
    assert fit.problems(_img(b"\x00" * 4, base), QEMU)[0] == \
        "the image is 4 bytes, too short for a vector table at 0x20002000"
    # the rone: up to its loader, which must not be overwritten
    rone = image_bytes(RONE, size=0x3A000 + 0x10)
    assert fit.problems(_img(rone, 0), RONE) == [
        "the image is 237584 bytes (0x00000000..0x0003A010), more than the 237568 bytes rone's run slot takes",
        "the image 0x00000000..0x0003A010 overlaps the r-one's boot loader 0x0003A000..0x0003FC00"]
    # linked for 0 but sent to the tpboot map: over the boot loader
    at0 = image_bytes(RONE)
    assert "the sealed image 0x00000000..0x00000448 overlaps the boot loader 0x00000000..0x00004000" in \
        fit.problems(_img(at0, 0), LM3S)
    # sealed for another map
    sealed = trailer.seal(image_bytes(QEMU), QEMU, QEMU.run.base)
    assert fit.problems(_img(sealed, LM3S.run.base), LM3S)[-1] == \
        "the trailer says the image is linked for 0x20002000, it starts at 0x00004000"
    assert "the image is sealed for target 3 (tpboot-qemu), not tpboot-lm3s8962 (2)" in \
        fit.problems(_img(sealed, LM3S.run.base), LM3S)
    with pytest.raises(fit.FitError, match=r"^t.bin does not fit tpboot-qemu: the initial stack pointer"):
        fit.check(_img(bad_sp, base), QEMU)


def test_pick_map():
    with pytest.raises(fit.FitError, match=r"starts at 0x00001000, where no flash map runs images"):
        fit.pick_map(_img(image_bytes(QEMU), 0x1000))
    sealed = trailer.seal(image_bytes(QEMU), QEMU, QEMU.run.base)
    assert fit.pick_map(_img(sealed, QEMU.run.base)) is QEMU
    assert fit.pick_map(_img(image_bytes(QEMU), QEMU.run.base), "rone") is RONE


def test_info_describes_everything():
    sealed = trailer.seal(image_bytes(QEMU), QEMU, QEMU.run.base, 4)
    d = info.describe(_img(sealed, QEMU.run.base))
    assert d["target"] == "tpboot-qemu" and d["fits"] and d["sealed"] and d["board"] == "lm3s8962"
    assert d["proto_hash"] == "0x12345678" and d["trailer"]["version"] == 4 and d["trailer"]["ok"]
    assert d["map"]["image_max"] == QEMU.image_max and d["map"]["run"]["base"] == "0x20002000"
    assert d["crc32"] == f"0x{zlib.crc32(sealed):08X}"
    names = [k for k, _ in info.lines(d)]
    for k in ("board", "target", "run slot", "staging slot", "reserved", "base", "size", "entry",
              "initial SP", "reset vector", "CRC-32", "SHA-256", "sealed", "version", "fits"):
        assert k in names, k
