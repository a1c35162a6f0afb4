"""Read a firmware image: .elf (PT_LOAD segments at their load address),
.hex (Intel HEX) or .bin (raw, at an address given or inferred) -> Image.

An Image is one contiguous run of bytes from its lowest address (where the
vector table is), gaps between segments filled with 0xFF as erased flash
reads.  Overlapping segments, or a gap larger than MAX_GAP, are refused:
such a file is not one flash image.

A file cut short is refused, never read as a shorter image: a .hex must end
with its end-of-file record (and hold nothing after it); an .elf must be a
32-bit little-endian ARM executable (checked before anything else) holding
every byte its headers point at (program headers, segments, sections,
section headers); and an image of any format whose vector table says it is
sealed (word 7) must hold its whole trailer, and its signature block when
the trailer says it is signed (trailer.cut_short).  A raw .bin that is not
sealed carries no length: a cut there shows only if it loses the vector
table or the code the reset vector points at (fit.problems).
"""
from __future__ import annotations

import os
import struct
from dataclasses import dataclass, field
from typing import Optional

from ..errors import TripatrolError
from ..protocol import boot as bootdesc

#: the largest hole between two segments filled with 0xFF
MAX_GAP = 64 * 1024
FILL = 0xFF


class ImageError(TripatrolError):
    """A file that is not a usable firmware image."""


@dataclass(frozen=True)
class Segment:
    addr: int
    data: bytes

    @property
    def end(self) -> int:
        return self.addr + len(self.data)


@dataclass
class Image:
    base: int
    data: bytes
    segments: list = field(default_factory=list)
    entry: Optional[int] = None      # the ELF's or HEX's entry point, if it names one
    path: str = ""
    kind: str = "bin"                # elf | hex | bin
    address_from: str = "file"       # file | option | target | reset vector | trailer

    @property
    def size(self) -> int:
        return len(self.data)

    @property
    def end(self) -> int:
        return self.base + len(self.data)

    def word(self, offset: int) -> Optional[int]:
        if offset + 4 > len(self.data):
            return None
        return struct.unpack_from("<I", self.data, offset)[0]

    @property
    def initial_sp(self) -> Optional[int]:
        return self.word(0)

    @property
    def reset_vector(self) -> Optional[int]:
        return self.word(4)

    @property
    def name(self) -> str:
        return os.path.basename(self.path) if self.path else "the image"


def _join(segments: list, path: str) -> tuple:
    segs = sorted((s for s in segments if s.data), key=lambda s: s.addr)
    if not segs:
        raise ImageError(f"{path}: no bytes to flash (no loadable segment with data)")
    out = bytearray(segs[0].data)
    base = segs[0].addr
    for prev, s in zip(segs, segs[1:]):
        if s.addr < prev.end:
            raise ImageError(f"{path}: segments overlap: 0x{prev.addr:08X}..0x{prev.end:08X} "
                             f"and 0x{s.addr:08X}..0x{s.end:08X}")
        gap = s.addr - (base + len(out))
        if gap > MAX_GAP:
            raise ImageError(f"{path}: a gap of {gap} bytes between 0x{base + len(out):08X} and "
                             f"0x{s.addr:08X} (more than {MAX_GAP}): not one flash image")
        out += bytes([FILL]) * gap + s.data
    return base, bytes(out), segs


def _read(path: str) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read()
    except FileNotFoundError:
        raise ImageError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise ImageError(f"{path}: is a directory, not an image") from None
    except OSError as e:
        raise ImageError(f"{path}: cannot read ({e.strerror or e})") from None


#: what a robot image is: ELFCLASS32, ELFDATA2LSB, ET_EXEC, EM_ARM
ELF_CLASS32, ELF_DATA_LE, ELF_EXEC, ELF_ARM = 1, 1, 2, 40
_ELF_TYPES = {0: "no file type", 1: "a relocatable object (.o)", 3: "a shared object", 4: "a core dump"}
_SHT_NOBITS = 8


def _elf_machine(code: int) -> str:
    from elftools.elf.descriptions import describe_e_machine
    from elftools.elf.enums import ENUM_E_MACHINE
    name = next((k for k, v in ENUM_E_MACHINE.items() if v == code and k != "_default_"), None)
    what = describe_e_machine(name) if name else ""
    return f"{what} (e_machine {code})" if what and not what.startswith("<") else f"e_machine {code}"


def _check_elf_header(path: str, raw: bytes) -> None:
    """Refuse an ELF that is not a 32-bit little-endian ARM executable,
    from its first bytes alone (before anything reads its vector table)."""
    if raw[:4] != b"\x7fELF":
        raise ImageError(f"{path}: not a readable ELF file (no ELF magic at its start)")
    if len(raw) < 52:
        raise ImageError(f"{path}: not a readable ELF file (cut short: {len(raw)} bytes, less than "
                         "the 52-byte ELF header)")
    cls, order = raw[4], raw[5]
    fmt = "<" if order == ELF_DATA_LE else ">"
    etype, machine = struct.unpack_from(fmt + "HH", raw, 16)
    if machine != ELF_ARM or order not in (1, 2):
        raise ImageError(f"{path}: an ELF file for {_elf_machine(machine)}, not for ARM: not a robot image")
    if cls != ELF_CLASS32:
        raise ImageError(f"{path}: a 64-bit ELF file (EI_CLASS {cls}), not a 32-bit ARM one: not a robot image")
    if order != ELF_DATA_LE:
        raise ImageError(f"{path}: a big-endian ARM ELF file: the Cortex-M3 image is little-endian")
    if etype != ELF_EXEC:
        raise ImageError(f"{path}: an ELF file of type {etype} ({_ELF_TYPES.get(etype, 'unknown')}), "
                         "not a linked executable")


def _check_elf_extents(path: str, elf, size: int) -> None:
    """Every byte the headers point at is in the file (a cut copy is refused,
    wherever it was cut, when it loses any of them)."""
    h = elf.header
    need = [("the program headers", h["e_phoff"], h["e_phnum"] * h["e_phentsize"])]
    if h["e_shoff"]:
        need.append(("the section headers", h["e_shoff"], h["e_shnum"] * h["e_shentsize"]))
    for what, off, n in need:
        if off + n > size:
            raise ImageError(f"{path}: cut short: {what} end at byte {off + n}, the file has {size}")
    for seg in elf.iter_segments():
        end = seg["p_offset"] + seg["p_filesz"]
        if seg["p_filesz"] and end > size:
            raise ImageError(f"{path}: cut short: the segment at 0x{seg['p_paddr']:08X} ends at byte "
                             f"{end}, the file has {size}")
    if h["e_shoff"]:
        for sec in elf.iter_sections():
            end = sec["sh_offset"] + sec["sh_size"]
            if sec["sh_type"] != "SHT_NOBITS" and sec["sh_size"] and end > size:
                raise ImageError(f"{path}: cut short: section {sec.name or '?'} ends at byte {end}, "
                                 f"the file has {size}")


def _load_elf(path: str, raw: bytes) -> Image:
    import io

    from elftools.elf.elffile import ELFFile
    _check_elf_header(path, raw)
    try:
        elf = ELFFile(io.BytesIO(raw))
        _check_elf_extents(path, elf, len(raw))
        segs = []
        for seg in elf.iter_segments():
            if seg["p_type"] != "PT_LOAD" or seg["p_filesz"] == 0:
                continue
            data = seg.data()[:seg["p_filesz"]]
            if len(data) != seg["p_filesz"]:
                raise ImageError(f"{path}: a segment at 0x{seg['p_paddr']:08X} is cut short")
            segs.append(Segment(int(seg["p_paddr"]), bytes(data)))
        entry = int(elf.header["e_entry"])
    except ImageError:
        raise
    except Exception as e:  # pyelftools on a damaged file: ELFError, struct or construct errors, ...
        what = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ImageError(f"{path}: not a readable ELF file ({what})") from None
    base, data, segs = _join(segs, path)
    return Image(base, data, segs, entry, path, "elf")


#: Intel HEX record types
HEX_EOF = 0x01


def _check_hex_end(path: str, text: str) -> None:
    """An Intel HEX file ends with its one end-of-file record: without it
    the file was cut (a copy, a download) and is refused; anything after
    it would be ignored by a reader, so it is refused too."""
    lines = [(i + 1, ln.strip()) for i, ln in enumerate(text.splitlines()) if ln.strip()]
    eof = [i for i, ln in lines if len(ln) >= 9 and ln[0] == ":" and ln[7:9] == f"{HEX_EOF:02X}"]
    if not eof:
        last = f" (its last record is on line {lines[-1][0]})" if lines else ""
        raise ImageError(f"{path}: no end-of-file record: the Intel HEX file is cut short{last}")
    if len(eof) > 1 or eof[0] != lines[-1][0]:
        after = next(i for i, _ in lines if i > eof[0]) if eof[0] != lines[-1][0] else eof[1]
        raise ImageError(f"{path}: a record on line {after} after the end-of-file record on line "
                         f"{eof[0]}: not one Intel HEX file")


def _load_hex(path: str, raw: bytes) -> Image:
    import io

    from intelhex import IntelHex, IntelHexError
    ih = IntelHex()
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError:
        raise ImageError(f"{path}: not an Intel HEX file (non-ASCII bytes)") from None
    try:
        ih.loadhex(io.StringIO(text))
    except (IntelHexError, ValueError) as e:
        raise ImageError(f"{path}: not a valid Intel HEX file ({str(e).splitlines()[0]})") from None
    _check_hex_end(path, text)
    ranges = ih.segments()
    segs = [Segment(a, ih.tobinstr(start=a, size=b - a)) for a, b in ranges]
    entry = None
    sa = ih.start_addr or {}
    if "EIP" in sa:
        entry = int(sa["EIP"])
    elif "CS" in sa and "IP" in sa:
        entry = (int(sa["CS"]) << 4) + int(sa["IP"])
    base, data, segs = _join(segs, path)
    return Image(base, data, segs, entry, path, "hex")


def _infer_base(path: str, data: bytes, maps) -> tuple:
    """The run base of the one map that makes the .bin's reset vector point
    into the image; a sealed image names its own load address."""
    from ..protocol import boot as bootdesc
    from . import trailer
    t = trailer.parse(data)
    if t is not None and t.ok:
        boot = bootdesc.get()
        m = boot.map_by_code(t.target)
        if t.flags & boot.signature.flag_keys and m is not None:
            return m.run.base, "trailer"  # a key update runs nowhere: it is sent as images are
        return t.load_addr, "trailer"
    if len(data) < 8:
        raise ImageError(f"{path}: {len(data)} bytes, too short for a vector table: give --address")
    reset = struct.unpack_from("<I", data, 4)[0] & ~1
    fits = {}
    for m in maps:
        if m.run.base <= reset < m.run.base + len(data):
            fits.setdefault(m.run.base, []).append(m.name)
    if len(fits) == 1:
        return next(iter(fits)), "reset vector"
    if not fits:
        raise ImageError(f"{path}: the reset vector 0x{reset | 1:08X} points into no flash map's run "
                         "slot for an image of this size: give --address")
    which = ", ".join(f"{'/'.join(n)} (0x{b:08X})" for b, n in sorted(fits.items()))
    raise ImageError(f"{path}: the reset vector 0x{reset | 1:08X} fits more than one load address: "
                     f"{which}; give --address or --target")


def _check_sealed_whole(path: str, data: bytes, boot: bootdesc.Boot) -> None:
    from . import trailer
    why = trailer.cut_short(data, boot)
    if why:
        raise ImageError(f"{path}: cut short: {why}")


def kind_of(path: str, raw: bytes) -> str:
    if raw[:4] == b"\x7fELF":
        return "elf"
    ext = os.path.splitext(path)[1].lower()
    if ext in (".hex", ".ihex", ".ihx"):
        return "hex"
    if ext in (".elf", ".axf", ".out"):
        return "elf"   # named ELF but without its magic: _load_elf says so
    return "bin"


def load(path: str, address: Optional[int] = None, target: Optional[str] = None,
         boot: Optional[bootdesc.Boot] = None) -> Image:
    """Read `path`.  address: where a .bin goes (else the --target's run
    base, else inferred); for .elf and .hex it must agree with the file."""
    boot = boot or bootdesc.get()
    raw = _read(path)
    if not raw:
        raise ImageError(f"{path}: empty file")
    kind = kind_of(path, raw)
    if kind == "elf":
        img = _load_elf(path, raw)
    elif kind == "hex":
        img = _load_hex(path, raw)
    else:
        _check_sealed_whole(path, raw, boot)
        if address is not None:
            base, how = address, "option"
        elif target is not None:
            base, how = boot.map(target).run.base, "target"
        else:
            base, how = _infer_base(path, raw, boot.maps.values())
        return Image(base, raw, [Segment(base, raw)], None, path, "bin", how)
    _check_sealed_whole(path, img.data, boot)
    if address is not None and address != img.base:
        raise ImageError(f"{path}: the file places the image at 0x{img.base:08X}, not at "
                         f"--address 0x{address:08X} (only a .bin takes an address)")
    return img
