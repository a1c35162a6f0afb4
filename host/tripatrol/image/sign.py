"""Signed images (boot.json "signature"): a sealed image whose trailer has
flags bit 0 set, then a block {magic 'TPSG', key id, HMAC-SHA256 under the
lab's key over the image and its trailer}.  A loader provisioned with the
key runs only images whose block verifies under it.

    key = read_key("lab.key")            # one line of hex, 16..64 bytes (keyfile.py)
    signed = sign(sealed, key)            # a sealed image: its map, address, version kept
    signed = sign(data, key, fmap, base, version)
    ok, why = verify(signed, key)
"""
from __future__ import annotations

import hashlib
import hmac
import secrets
import struct
from dataclasses import dataclass, field
from typing import Optional

from .. import outputs
from ..errors import TripatrolError
from ..protocol import boot as bootdesc
from . import keyfile, trailer as trailer_mod

#: bytes of a key `tripatrol image keygen` makes
KEYGEN_BYTES = 32


class KeyFileError(TripatrolError):
    """A key file that cannot be read or is not a key."""


class SignError(TripatrolError):
    """An image that cannot be signed as it is."""


SigLayout = bootdesc.SigLayout


def layout(boot: Optional[bootdesc.Boot] = None) -> SigLayout:
    """boot.json's "signature" section."""
    return (boot or bootdesc.get()).signature


def key_id(key: bytes) -> int:
    """The first 4 bytes of SHA-256 of the key, little-endian."""
    return struct.unpack("<I", hashlib.sha256(key).digest()[:4])[0]


def parse_key(raw: bytes, name: str, boot: Optional[bootdesc.Boot] = None) -> bytes:
    """A key from a key file's bytes, in its one format (keyfile.py):
    anything else is refused."""
    lay = layout(boot)
    try:
        return keyfile.parse(raw, name, lay.key_min, lay.key_max)
    except keyfile.KeyFormatError as e:
        raise KeyFileError(str(e)) from None


def read_key(path: str, boot: Optional[bootdesc.Boot] = None) -> bytes:
    try:
        with open(path, "rb") as f:
            raw = f.read(keyfile.MAX_FILE + 1)
    except FileNotFoundError:
        raise KeyFileError(f"{path}: no such key file") from None
    except IsADirectoryError:
        raise KeyFileError(f"{path}: is a directory, not a key file") from None
    except OSError as e:
        raise KeyFileError(f"{path}: cannot read the key ({e.strerror or e})") from None
    return parse_key(raw, path, boot)


def generate_key() -> bytes:
    """A new random key of KEYGEN_BYTES."""
    return secrets.token_bytes(KEYGEN_BYTES)


def keygen(path: str, force: bool = False) -> bytes:
    """A new random key written to `path` as its key file, mode 0600:
    written beside it and renamed over it (tripatrol.outputs.write), so a
    symbolic link at `path` is replaced, never followed, and an existing
    file only with `force`."""
    key = generate_key()
    try:
        outputs.write(path, keyfile.text(key), force=force, mode=0o600)
    except outputs.OutputExists:
        raise KeyFileError(f"{path} exists: refusing to overwrite a key (--force)") from None
    return key


@dataclass
class Block:
    """The signature block after a signed image's trailer."""
    offset: int
    magic: Optional[int]
    key_id: Optional[int]
    mac: bytes
    problems: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


def block(data: bytes, boot: Optional[bootdesc.Boot] = None) -> Optional[Block]:
    """The block of a signed image (None when not sealed, or not signed);
    problems name a block that is cut short or lacks its magic."""
    boot = boot or bootdesc.get()
    t = trailer_mod.parse(data, boot)
    if t is None or not t.signed(boot):
        return None
    lay = layout(boot)
    at = t.offset + t.size
    if len(data) < at + lay.size:
        return Block(at, None, None, b"", [f"the signature block is cut short ({max(0, len(data) - at)} "
                                           f"of {lay.size} bytes)"])
    v = lay.layout.unpack(data, at)
    b = Block(at, v["magic"], v["key_id"], bytes(v["mac"]))
    if v["magic"] != lay.magic:
        b.problems.append(f"no signature magic after the trailer (0x{v['magic']:08X})")
    return b


def mac_of(signed_part: bytes, key: bytes) -> bytes:
    return hmac.new(key, signed_part, hashlib.sha256).digest()


def make_block(signed_part: bytes, key: bytes, boot: Optional[bootdesc.Boot] = None) -> bytes:
    lay = layout(boot)
    out = bytearray(lay.size)
    values = {"magic": lay.magic, "key_id": key_id(key), "mac": mac_of(signed_part, key)}
    for f in lay.layout.fields:
        f.put(out, values[f.name])
    return bytes(out)


def sign(data: bytes, key: bytes, fmap: Optional[bootdesc.FlashMap] = None,
         load_addr: Optional[int] = None, version: Optional[int] = None,
         boot: Optional[bootdesc.Boot] = None) -> bytes:
    """The image sealed with flags bit 0 set and signed under key.  A sealed
    (or signed) image keeps its body, and its target, address and version
    unless fmap, load_addr or version say otherwise; an old signature is
    replaced.  An image not sealed yet needs fmap and load_addr."""
    boot = boot or bootdesc.get()
    if version is not None and not 0 <= version <= 0xFFFFFFFF:
        raise SignError(f"version {version} does not fit the trailer's 32 bits")
    old = trailer_mod.parse(data, boot)
    if old is not None:
        if not old.ok:
            raise SignError("the image carries a trailer that does not verify ("
                            + "; ".join(old.problems) + "): refusing to sign it")
        body = bytes(data[:old.offset])
        v = old.version if version is None else version
        target = fmap.code if fmap is not None else old.target
        load_addr = old.load_addr if load_addr is None else load_addr
    else:
        if fmap is None or load_addr is None:
            raise SignError("the image is not sealed: signing it needs its flash map and address")
        sealed = trailer_mod.seal(data, fmap, load_addr, version, boot)
        body = sealed[:len(sealed) - boot.trailer.size]
        v, target = version or 0, fmap.code
    t = trailer_mod.build_trailer(body, load_addr, target, v, boot, flags=layout(boot).flag_signed)
    return body + t + make_block(body + t, key, boot)


def verify(data: bytes, key: bytes, boot: Optional[bootdesc.Boot] = None) -> tuple:
    """(True, "") when the image is signed and its block verifies under
    key, else (False, why) in one line."""
    boot = boot or bootdesc.get()
    t = trailer_mod.parse(data, boot)
    if t is None:
        return False, "the image is not sealed (no trailer), so not signed"
    if not t.ok:
        return False, "the trailer does not verify: " + "; ".join(t.problems)
    b = block(data, boot)
    if b is None:
        return False, "the image is not signed (trailer flags bit 0 clear)"
    if not b.ok:
        return False, "; ".join(b.problems)
    want = key_id(key)
    if b.key_id != want:
        return False, f"the image is signed with key id 0x{b.key_id:08X}, the key's id is 0x{want:08X}"
    if not hmac.compare_digest(b.mac, mac_of(data[:b.offset], key)):
        return False, (f"the signature does not verify under key 0x{want:08X}: the image or its "
                       "trailer changed after signing, or another key with the same id signed it")
    return True, ""


def key_id_text(k: int) -> str:
    return f"0x{k:08X}"
