"""Read a firmware image: .elf (PT_LOAD segments at their load address),
.hex (Intel HEX) or .bin (raw, at an address given or inferred) -> Image.

An Image is one contiguous run of bytes from its lowest address (where the
vector table is), gaps between segments filled with 0xFF as erased flash
reads.  Overlapping segments, or a gap larger than MAX_GAP, are refused:
such a file is not one flash image.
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


def _load_elf(path: str, raw: bytes) -> Image:
    import io
    from elftools.elf.elffile import ELFFile
    try:
        elf = ELFFile(io.BytesIO(raw))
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


def _load_hex(path: str, raw: bytes) -> Image:
    import io
    from intelhex import IntelHex, IntelHexError
    ih = IntelHex()
    try:
        ih.loadhex(io.StringIO(raw.decode("ascii")))
    except UnicodeDecodeError:
        raise ImageError(f"{path}: not an Intel HEX file (non-ASCII bytes)") from None
    except (IntelHexError, ValueError) as e:
        raise ImageError(f"{path}: not a valid Intel HEX file ({str(e).splitlines()[0]})") from None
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
    from . import trailer
    t = trailer.parse(data)
    if t is not None and t.ok:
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
        if address is not None:
            base, how = address, "option"
        elif target is not None:
            base, how = boot.map(target).run.base, "target"
        else:
            base, how = _infer_base(path, raw, boot.maps.values())
        return Image(base, raw, [Segment(base, raw)], None, path, "bin", how)
    if address is not None and address != img.base:
        raise ImageError(f"{path}: the file places the image at 0x{img.base:08X}, not at "
                         f"--address 0x{address:08X} (only a .bin takes an address)")
    return img
