"""Every image reader refuses a file cut short, wherever it was cut: a
.hex at every record boundary (and at every byte), an .elf at every
boundary its headers name (and at every byte of a small one), a sealed or
signed .bin at every field of its trailer and signature block and along
its body.  A cut either raises ImageError or loses nothing (the same
image, byte for byte): never a shorter image read as a good one.  And the
ELF's machine is checked before its vector table; a boot loader's own
image fits no map."""
from __future__ import annotations

import io
import os
import struct
import sys

import pytest

from helpers.build_needs import ROOT, firmware_images, make, needs_toolchain
from helpers.clirun import cli, one_line_error
from test_image import LM3S, QEMU, RONE, image_bytes, make_elf, vectors, write
from tripatrol.image import fit, load, sign, trailer
from tripatrol.protocol import boot

B = boot.get()


def same_or_refused(path: str, full: load.Image, **kw) -> bool:
    """True when the cut file is refused; asserts it is the same image otherwise."""
    try:
        img = load.load(path, **kw)
    except load.ImageError:
        return True
    assert (img.base, img.data) == (full.base, full.data), f"{path}: read as another image"
    return False


# ---- Intel HEX ------------------------------------------------------------------------------
def hex_text(data: bytes, base: int, start=None) -> str:
    from intelhex import IntelHex
    ih = IntelHex()
    ih.frombytes(data, offset=base)
    if start is not None:
        ih.start_addr = {"EIP": start}
    out = io.StringIO()
    ih.write_hex_file(out)
    return out.getvalue()


@pytest.mark.parametrize("fmap", [QEMU, LM3S], ids=lambda m: m.name)
def test_hex_cut_at_every_record_boundary_is_refused(tmp_path, fmap):
    # QEMU's base needs an extended linear address record, the LM3S's not;
    # the start address record too
    text = hex_text(image_bytes(fmap, 0x300), fmap.run.base, start=fmap.run.base + 0x101)
    full = load.load(write(tmp_path, "full.hex", text.encode()))
    lines = text.splitlines(keepends=True)
    assert lines[-1].startswith(":00000001FF")
    for k in range(len(lines)):  # the first k records only: no end-of-file record
        p = write(tmp_path, f"cut{k}.hex", "".join(lines[:k]).encode())
        with pytest.raises(load.ImageError, match="no end-of-file record|empty file"):
            load.load(p)
    # the end-of-file record without its final newline is the whole file
    assert load.load(write(tmp_path, "nonl.hex", text.rstrip("\n").encode())).data == full.data


def test_hex_cut_at_every_byte_is_refused_or_the_same(tmp_path):
    text = hex_text(image_bytes(QEMU, 0x80), QEMU.run.base).encode()
    full = load.load(write(tmp_path, "full.hex", text))
    kept = [n for n in range(len(text)) if not same_or_refused(write(tmp_path, "c.hex", text[:n]), full)]
    # only cuts of the final newline keep the file whole
    assert all(text[n:].strip() == b"" for n in kept)


def test_hex_records_after_the_end_are_refused(tmp_path):
    text = hex_text(image_bytes(QEMU, 0x40), QEMU.run.base)
    more = text + ":10000000000102030405060708090A0B0C0D0E0F78\n"
    with pytest.raises(load.ImageError, match="after the end-of-file record"):
        load.load(write(tmp_path, "more.hex", more.encode()))
    with pytest.raises(load.ImageError, match="after the end-of-file record"):
        load.load(write(tmp_path, "twice.hex", (text + ":00000001FF\n").encode()))
    # blank lines after it are nothing
    full = load.load(write(tmp_path, "full.hex", text.encode()))
    assert load.load(write(tmp_path, "blank.hex", (text + "\n\n").encode())).data == full.data


def test_image_info_refuses_a_cut_hex(tmp_path):
    text = hex_text(image_bytes(LM3S, 0x400), LM3S.run.base)
    lines = text.splitlines(keepends=True)
    p = write(tmp_path, "cut.hex", "".join(lines[:len(lines) // 2]).encode())
    r = cli("image", "info", p)
    one_line_error(r, "no end-of-file record")
    assert "fits" not in r.stdout


# ---- ELF --------------------------------------------------------------------------------------
def elf_with_sections(text: bytes, base: int) -> bytes:
    """ELF32 ARM: one PT_LOAD of `text` and section headers (null, .text,
    .bss, .shstrtab) after it, as a linker lays them out."""
    names = b"\0.text\0.bss\0.shstrtab\0"
    eh, ph = 52, 32
    text_off = eh + ph
    str_off = text_off + len(text)
    sh_off = (str_off + len(names) + 3) & ~3
    hdr = (b"\x7fELF\x01\x01\x01" + bytes(9)
           + struct.pack("<HHIIIIIHHHHHH", 2, 40, 1, base + 0x101, eh, sh_off, 0x05000000,
                         eh, ph, 1, 40, 4, 3))
    phdr = struct.pack("<8I", 1, text_off, base, base, len(text), len(text), 5, 4)
    sh = bytes(40)
    sh += struct.pack("<10I", 1, 1, 6, base, text_off, len(text), 0, 0, 4, 0)         # .text
    sh += struct.pack("<10I", 7, 8, 3, 0x20000000, str_off, 0x400, 0, 0, 4, 0)        # .bss (no bytes)
    sh += struct.pack("<10I", 12, 3, 0, 0, str_off, len(names), 0, 0, 1, 0)           # .shstrtab
    body = hdr + phdr + text + names
    return body + bytes(sh_off - len(body)) + sh


def elf_boundaries(raw: bytes) -> list:
    """Every offset the ELF's headers name: where each header table, segment
    and section starts and ends."""
    from elftools.elf.elffile import ELFFile
    elf = ELFFile(io.BytesIO(raw))
    h = elf.header
    out = {52, h["e_phoff"], h["e_phoff"] + h["e_phnum"] * h["e_phentsize"],
           h["e_shoff"], h["e_shoff"] + h["e_shnum"] * h["e_shentsize"]}
    for s in elf.iter_segments():
        out |= {s["p_offset"], s["p_offset"] + s["p_filesz"]}
    for s in elf.iter_sections():
        if s["sh_type"] != "SHT_NOBITS":
            out |= {s["sh_offset"], s["sh_offset"] + s["sh_size"]}
    return sorted(x for x in out if 0 < x < len(raw))


def test_elf_cut_at_every_boundary_and_byte_is_refused(tmp_path):
    raw = elf_with_sections(image_bytes(QEMU, 0x100), QEMU.run.base)
    full = load.load(write(tmp_path, "full.elf", raw))
    assert full.data == image_bytes(QEMU, 0x100)
    cuts = elf_boundaries(raw)
    assert len(cuts) >= 5
    for n in cuts:
        with pytest.raises(load.ImageError, match="cut short|not a readable ELF"):
            load.load(write(tmp_path, "b.elf", raw[:n]))
    # the section headers come last: every cut loses something the headers name
    for n in range(1, len(raw)):
        assert same_or_refused(write(tmp_path, "c.elf", raw[:n]), full), f"a cut at {n} was read"


def test_elf_without_sections_cut_inside_a_segment(tmp_path):
    text = image_bytes(QEMU, 0x100)
    raw = make_elf([(QEMU.run.base, QEMU.run.base, text, len(text))], QEMU.run.base + 0x101)
    full = load.load(write(tmp_path, "full.elf", raw))
    for n in range(1, len(raw)):
        # with no section headers after it, a cut exactly at the segment's end loses nothing
        refused = same_or_refused(write(tmp_path, "c.elf", raw[:n]), full)
        assert refused or n == len(raw)


@needs_toolchain("the real robot images")
def test_the_real_elf_cut_at_every_boundary_is_refused(tmp_path):
    path = os.path.join(firmware_images(), "lm3s8962", "tripatrol.elf")
    raw = open(path, "rb").read()
    full = load.load(path)
    for n in elf_boundaries(raw) + list(range(1, len(raw), max(1, len(raw) // 97))):
        assert same_or_refused(write(tmp_path, "c.elf", raw[:n]), full), f"a cut at {n} was read"


def _elf_header(machine: int, cls: int = 1, order: int = 1, etype: int = 2) -> bytes:
    fmt = "<" if order == 1 else ">"
    return (b"\x7fELF" + bytes([cls, order, 1]) + bytes(9)
            + struct.pack(fmt + "HHI", etype, machine, 1) + bytes(64))


@pytest.mark.parametrize("raw, said", [
    (_elf_header(62, cls=2), r"X86-64 \(e_machine 62\), not for ARM"),
    (_elf_header(3), r"Intel 80386 \(e_machine 3\), not for ARM"),
    (_elf_header(183, cls=2), r"e_machine 183\), not for ARM"),
    (_elf_header(40, cls=2), "a 64-bit ELF file"),
    (_elf_header(40, order=2), "big-endian"),
    (_elf_header(40, etype=1), "relocatable object"),
])
def test_elf_machine_checked_first(tmp_path, raw, said):
    # the bytes after the header would be read as a vector table
    with pytest.raises(load.ImageError, match=said) as e:
        load.load(write(tmp_path, "x.elf", raw))
    assert "stack pointer" not in str(e.value) and "0x464C457F" not in str(e.value)


def test_a_host_program_is_refused_by_its_machine(tmp_path):
    r = cli("image", "info", sys.executable)
    assert r.returncode == 2 and "not for ARM" in r.stderr and "initial SP" not in r.stderr + r.stdout


# ---- sealed and signed .bin ---------------------------------------------------------------------
def _field_cuts(start: int, layout) -> list:
    return sorted({start + f.offset for f in layout.fields} | {start + f.offset + f.size for f in layout.fields})


def test_sealed_bin_cut_anywhere_is_refused(tmp_path):
    sealed = trailer.seal(image_bytes(LM3S, 0x400), LM3S, LM3S.run.base, 7)
    t = trailer.parse(sealed)
    full = load.load(write(tmp_path, "full.bin", sealed))
    assert full.address_from == "trailer"
    cuts = _field_cuts(t.offset, B.trailer) + list(range(32, t.offset, 4)) + [t.offset]
    for n in cuts:
        if n >= len(sealed):
            continue
        p = write(tmp_path, "c.bin", sealed[:n])
        for kw in ({}, {"target": "tpboot-lm3s8962"}, {"address": LM3S.run.base}):
            with pytest.raises(load.ImageError, match="cut short"):
                load.load(p, **kw)
    # padding after the trailer (XMODEM's) is not a cut
    assert load.load(write(tmp_path, "pad.bin", sealed + b"\x1a" * 100)).data[:len(sealed)] == sealed


def test_signed_bin_cut_in_its_signature_block_is_refused(tmp_path):
    seed = bytes(range(32))
    signed = sign.sign(image_bytes(LM3S, 0x400), seed, LM3S, LM3S.run.base, 3)
    t = trailer.parse(signed)
    at = t.offset + t.size
    assert load.load(write(tmp_path, "full.bin", signed)).data == signed
    # a file that ends with its signature block is whole (signed with no reflash block)
    assert load.load(write(tmp_path, "s.bin", signed[:t.end()])).data == signed[:t.end()]
    cuts = _field_cuts(at, B.signature.layout) + _field_cuts(t.offset, B.trailer) + \
        _field_cuts(t.end(), B.reflash_block)
    for n in cuts:
        if n >= len(signed) or n == t.end():
            continue
        with pytest.raises(load.ImageError, match="cut"):
            load.load(write(tmp_path, "c.bin", signed[:n]), target="tpboot-lm3s8962")


def test_sealed_hex_cut_is_refused_for_every_target(tmp_path):
    # a cut sealed .hex given an end-of-file record again: the trailer is still missing
    sealed = trailer.seal(image_bytes(LM3S, 0x400), LM3S, LM3S.run.base, 2)
    text = hex_text(sealed[:-40], LM3S.run.base)
    with pytest.raises(load.ImageError, match="trailer at byte .* is cut"):
        load.load(write(tmp_path, "s.hex", text.encode()))


def test_unsealed_bin_with_word7_zero_is_not_a_cut(tmp_path):
    raw = image_bytes(RONE, 0x200)
    assert struct.unpack_from("<I", raw, 28)[0] == 0
    assert trailer.cut_short(raw) is None
    assert load.load(write(tmp_path, "r.bin", raw), target="rone").size == 0x200


def test_flash_refuses_a_cut_sealed_image_before_opening_the_port(tmp_path):
    sealed = trailer.seal(image_bytes(LM3S, 0x400), LM3S, LM3S.run.base, 7)
    p = write(tmp_path, "cut.bin", sealed[:len(sealed) - 30])
    r = cli("flash", p, "--port", "socket://127.0.0.1:9", "--target", "tpboot-lm3s8962")
    assert r.returncode == 2 and "cut short" in r.stderr


# ---- a boot loader's own image ---------------------------------------------------------------------
KEY_AT = LM3S.key_block  # where the tpboot maps' loaders keep their key block


def loader_like(key_at: int = KEY_AT) -> bytes:
    img = bytearray(vectors(0, 0x20010000, 0x101)) + bytearray(0x4000 - 64)
    block = bytearray(B.key_block.size)
    block[:4] = B.key_block.magic_bytes
    img[key_at:key_at + len(block)] = block
    return bytes(img)


def test_an_image_holding_a_key_block_fits_no_map(tmp_path):
    img = load.load(write(tmp_path, "l.bin", loader_like()), target="rone")
    p = fit.problems(img, RONE)
    assert any(f"key block at 0x{KEY_AT:08X}" in x for x in p)
    assert not fit.problems(load.load(write(tmp_path, "a.bin", loader_like(KEY_AT - 0x100)), target="rone"), RONE)
    r = cli("image", "info", write(tmp_path, "l2.bin", loader_like()), "--target", "rone")
    assert r.returncode == 2 and "boot loader" in r.stderr and "fits          yes" not in r.stdout


@needs_toolchain("the boot loaders")
@pytest.mark.parametrize("name", ["tpboot-lm3s8962", "tpboot-qemu"])
def test_the_boot_loaders_own_elf_does_not_fit(name):
    make("tpboot-images")
    path = os.path.join(ROOT, "build", "firmware", name, "tpboot.elf")
    r = cli("image", "info", path)
    assert r.returncode == 2 and "key block" in r.stderr
    assert "fits          yes" not in r.stdout
