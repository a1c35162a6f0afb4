"""Sealing: the image's length in vector-table word 7, then the trailer
(boot.json "trailer"), so that the project's boot loader can tell a
complete, intact image for its map from anything else.

    sealed = seal(image_bytes, flash_map, version)
    t = parse(sealed)     # None: not sealed; t.ok / t.problems: the check

A signed image (sign.py) is a sealed one with flags bit 0 set and a block
after the trailer (then the reflash block): sealing keeps it whole, and
refuses to change what its signature covers.
"""
from __future__ import annotations

import hashlib
import struct
import zlib
from dataclasses import dataclass, field
from typing import Optional

from ..errors import TripatrolError
from ..protocol import boot as bootdesc

FILL = 0xFF


class SealError(TripatrolError):
    """An image that cannot be sealed as it is."""


@dataclass
class Trailer:
    offset: int           # where the trailer starts (== image_len)
    magic: int
    format: int
    size: int
    image_len: int
    load_addr: int
    target: int
    version: int
    flags: int
    image_crc: int
    sha256: bytes
    reserved: int
    trailer_crc: int
    problems: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems

    # (the signature's layout is read from boot.json here, not through
    # sign.py, which builds on this module)
    def signed(self, boot: Optional[bootdesc.Boot] = None) -> bool:
        """The trailer says a signature block follows it."""
        return bool(self.flags & (boot or bootdesc.get()).signature.flag_signed)

    def end(self, boot: Optional[bootdesc.Boot] = None) -> int:
        """Where the sealed image ends: after the trailer, or after the
        signature block when signed."""
        sig = (boot or bootdesc.get()).signature
        return self.offset + self.size + (sig.size if self.signed(boot) else 0)

    def as_dict(self, boot: Optional[bootdesc.Boot] = None) -> dict:
        m = (boot or bootdesc.get()).map_by_code(self.target)
        return {"image_len": self.image_len, "load_addr": f"0x{self.load_addr:08X}",
                "target": self.target, "target_name": m.name if m else None,
                "version": self.version, "flags": self.flags,
                "image_crc": f"0x{self.image_crc:08X}", "sha256": self.sha256.hex(),
                "trailer_crc": f"0x{self.trailer_crc:08X}", "ok": self.ok,
                "problems": list(self.problems)}


def _word7(boot: bootdesc.Boot) -> int:
    return boot.trailer.length_vector_offset


def parse(data: bytes, boot: Optional[bootdesc.Boot] = None) -> Optional[Trailer]:
    """The trailer at the length word 7 names, or None when there is none
    (word 7 zero, unaligned, past the data, or no trailer magic there).
    Bytes after the trailer (XMODEM's padding) are allowed."""
    boot = boot or bootdesc.get()
    lay = boot.trailer
    w7 = _word7(boot)
    if len(data) < w7 + 4:
        return None
    n = struct.unpack_from("<I", data, w7)[0]
    if n == 0 or n % 4 or n < w7 + 4 or n + lay.size > len(data):
        return None
    if data[n:n + 4] != lay.magic_bytes:
        return None
    v = lay.unpack(data, n)
    t = Trailer(offset=n, **v)
    t.sha256 = bytes(v["sha256"])
    body = data[:n]
    crc_field = lay.field("trailer_crc")
    if v["format"] != lay.format:
        t.problems.append(f"trailer format {v['format']}, this host knows {lay.format}")
    if v["size"] != lay.size:
        t.problems.append(f"trailer size {v['size']}, not {lay.size}")
    if v["image_len"] != n:
        t.problems.append(f"the trailer's image_len {v['image_len']} differs from word 7 ({n})")
    if zlib.crc32(data[n:n + crc_field.offset]) != v["trailer_crc"]:
        t.problems.append("the trailer's own CRC-32 does not match")
    if zlib.crc32(body) != v["image_crc"]:
        t.problems.append(f"the image's CRC-32 is 0x{zlib.crc32(body):08X}, the trailer says "
                          f"0x{v['image_crc']:08X}")
    if hashlib.sha256(body).digest() != t.sha256:
        t.problems.append("the image's SHA-256 does not match the trailer")
    return t


def cut_short(data: bytes, boot: Optional[bootdesc.Boot] = None) -> Optional[str]:
    """Why `data` is a sealed image cut short, or None.

    A sealed image says how long it is: word 7 holds where its trailer
    starts, the trailer where it ends (with the signature block when
    signed).  A file that ends before that lost part of its image, its
    trailer or its signature, and is not to be read as a shorter image (or
    sealed again on the fly).  Word 7 counts as such a length when it is a
    multiple of 4 past the vector table's word 7 and within the largest run
    slot, and either points past the end of the file or at the start of a
    trailer (its magic, or as much of it as the file holds)."""
    boot = boot or bootdesc.get()
    lay = boot.trailer
    w7 = _word7(boot)
    if len(data) < w7 + 4:
        return None
    t = parse(data, boot)
    if t is not None:
        end = t.end(boot)
        if end > len(data):
            return (f"the trailer says a signature block follows it, to byte {end}; the file ends "
                    f"at byte {len(data)}")
        rb = boot.reflash_block
        after = bytes(data[end:end + 4])
        if t.signed(boot) and after and rb.magic_bytes.startswith(after) and len(data) < end + rb.size:
            return (f"the reflash block at byte {end} is cut: the file ends at byte {len(data)}, the "
                    f"block at byte {end + rb.size}")
        return None
    n = struct.unpack_from("<I", data, w7)[0]
    largest = max(m.run.size for m in boot.maps.values())
    if n == 0 or n % 4 or n < w7 + 4 or n > largest:
        return None
    if n > len(data):
        return (f"vector-table word 7 says the sealed image's trailer starts at byte {n}; the "
                f"file ends at byte {len(data)}")
    if n == len(data):
        return (f"the file ends at byte {n}, where vector-table word 7 says the sealed image's "
                "trailer starts: the trailer was cut off")
    if lay.magic_bytes.startswith(bytes(data[n:n + 4])):
        return (f"the trailer at byte {n} (word 7) is cut: the file ends at byte {len(data)}, "
                f"the trailer at byte {n + lay.size}")
    return None


def build_trailer(body: bytes, load_addr: int, target: int, version: int,
                  boot: Optional[bootdesc.Boot] = None, flags: int = 0) -> bytes:
    boot = boot or bootdesc.get()
    lay = boot.trailer
    t = bytearray(lay.size)
    values = {"magic": lay.magic, "format": lay.format, "size": lay.size, "image_len": len(body),
              "load_addr": load_addr, "target": target, "version": version, "flags": flags,
              "image_crc": zlib.crc32(body), "sha256": hashlib.sha256(body).digest(), "reserved": 0}
    for f in lay.fields:
        if f.name != "trailer_crc":
            f.put(t, values[f.name])
    crc = lay.field("trailer_crc")
    crc.put(t, zlib.crc32(bytes(t[:crc.offset])))
    return bytes(t)


def seal(data: bytes, fmap: bootdesc.FlashMap, load_addr: int, version: Optional[int] = None,
         boot: Optional[bootdesc.Boot] = None) -> bytes:
    """The sealed image for `fmap`, linked for `load_addr`.

    An image that is sealed already is kept as it is when its trailer
    verifies and names this map and address (and `version`, if given);
    otherwise its body is sealed again.  A trailer that does not verify is
    refused: the bytes before it may be damaged.  A signed image is kept
    with its signature block and its reflash block, and never sealed again
    (that would need the key: sign.sign)."""
    boot = boot or bootdesc.get()
    if version is not None and not 0 <= version <= 0xFFFFFFFF:
        raise SealError(f"version {version} does not fit the trailer's 32 bits")
    w7 = _word7(boot)
    old = parse(data, boot)
    if old is not None:
        if not old.ok:
            raise SealError("the image carries a trailer that does not verify ("
                            + "; ".join(old.problems) + "): refusing to seal it again")
        # (a key update runs nowhere: its load address is 0, wherever it is sent)
        keys = bool(old.flags & boot.signature.flag_keys)
        same = old.target == fmap.code and old.load_addr == (0 if keys else load_addr) and \
            version in (None, old.version)
        if old.signed(boot):
            if not same:
                raise SealError(f"the image is signed (version {old.version}, target {old.target}, "
                                f"0x{old.load_addr:08X}): changing what its signature covers needs "
                                "the key (tripatrol image sign, or --key)")
            return bytes(data[:signed_end(data, old, boot)])
        if same:
            return bytes(data[:old.offset + old.size])
        body = bytes(data[:old.offset])
        return body + build_trailer(body, load_addr, fmap.code, version or 0, boot)
    if len(data) < w7 + 4:
        raise SealError(f"{len(data)} bytes: too short for a vector table with word 7 "
                        f"(offset 0x{w7:X})")
    why = word7_taken(data, boot)
    if why:
        raise SealError(why)
    body = bytearray(data)
    body += bytes([FILL]) * (-len(body) % 4)
    n = len(body)
    struct.pack_into("<I", body, w7, n)
    body = bytes(body)
    return body + build_trailer(body, load_addr, fmap.code, version or 0, boot)


def signed_end(data: bytes, t, boot: Optional[bootdesc.Boot] = None) -> int:
    """Where the signed file ends: after its signature block, and after its
    reflash block when it has one."""
    boot = boot or bootdesc.get()
    end = t.end(boot)
    if t.signed(boot) and len(data) >= end + boot.reflash_block.size and \
            data[end:end + 4] == boot.reflash_block.magic_bytes:
        end += boot.reflash_block.size
    return end


def word7_taken(data: bytes, boot: Optional[bootdesc.Boot] = None) -> Optional[str]:
    """Why an unsealed image cannot be sealed as it is (its word 7 holds
    something else than 0 or its own length), or None."""
    boot = boot or bootdesc.get()
    w7 = _word7(boot)
    if len(data) < w7 + 4:
        return None
    n = len(data) + (-len(data) % 4)
    w = struct.unpack_from("<I", data, w7)[0]
    if w not in (0, n):
        return (f"vector-table word 7 (offset 0x{w7:X}) holds 0x{w:08X}, neither 0 nor the image's "
                f"length 0x{n:08X}: it is not free for the seal")
    return None


def sealed_size(size: int, boot: Optional[bootdesc.Boot] = None) -> int:
    """Bytes of an unsealed image of `size` bytes once sealed."""
    boot = boot or bootdesc.get()
    return size + (-size % 4) + boot.trailer.size
