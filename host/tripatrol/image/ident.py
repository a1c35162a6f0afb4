"""The image identity block (boot.json "image_id"): which protocol the
firmware speaks and which board it is for, read from the file alone.

It is a constant somewhere in the image on a 4-byte boundary, found by its
magic.  None, or more than one, is reported as such: the host does not
guess which one the robot would send.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from ..protocol import boot as bootdesc


@dataclass(frozen=True)
class Identity:
    offset: int          # from the image's first byte
    address: int
    format: int
    proto_version: int
    proto_hash: int
    board: str
    reserved: int

    def as_dict(self) -> dict:
        return {"address": f"0x{self.address:08X}", "format": self.format,
                "proto_version": self.proto_version, "proto_hash": f"0x{self.proto_hash:08X}",
                "board": self.board}


def find_all(data: bytes, base: int = 0, boot: Optional[bootdesc.Boot] = None) -> list:
    """Every identity block in data (magic on a 4-byte boundary of the address)."""
    lay = (boot or bootdesc.get()).image_id
    magic = lay.magic_bytes
    found = []
    i = data.find(magic)
    while i >= 0:
        if (base + i) % 4 == 0 and i + lay.size <= len(data):
            v = lay.unpack(data, i)
            board = v["board"].split(b"\0", 1)[0].decode("ascii", "replace")
            found.append(Identity(i, base + i, v["format"], v["proto_version"], v["proto_hash"],
                                  board, v["reserved"]))
        i = data.find(magic, i + 1)
    return found


def identify(data: bytes, base: int = 0, boot: Optional[bootdesc.Boot] = None) -> tuple:
    """(Identity, None) when there is exactly one block, else (None, why)."""
    found = find_all(data, base, boot)
    if len(found) == 1:
        return found[0], None
    if not found:
        return None, "no identity block (an image built before identity blocks, or not a tripatrol image)"
    where = ", ".join(f"0x{f.address:08X}" for f in found)
    return None, f"{len(found)} identity blocks (at {where}): cannot tell which one the firmware reports"
