"""Signed images (boot.json "signature"): a sealed image whose trailer has
flags bit 0 set, then a block {magic 'TPSG', key id, Ed25519 signature of
the image and its trailer}, then (for a swarm re-flash) the reflash block
{magic 'TPRF', the Ed25519 signature of the re-flash announcement's
statement}.  Loaders hold public keys only: whoever reads a robot's flash
or records a re-flash on the air learns nothing that signs.

    seed = read_private("lab.key")            # keyfile.py: PEM, Ed25519
    pubs = read_publics("lab.key.pub,old.pub")
    signed = sign(sealed, seed)               # a sealed image: map, address, version kept
    signed = sign(data, seed, fmap, base, version)
    ok, why = verify(signed, pubs)
    update = key_update(pubs, seq, seed, fmap)  # a signed key update (a new list)

The signature is pure Ed25519 (RFC 8032) over signed_range(t): bytes
[0, image_len + 72) of the file, so any Ed25519 library checks it with the
public key.  Keys and signatures come from `cryptography`.
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Optional

from .. import outputs
from ..errors import TripatrolError
from ..protocol import boot as bootdesc
from . import keyfile, trailer as trailer_mod


class KeyFileError(TripatrolError):
    """A key file that cannot be read or is not the key asked for."""


class SignError(TripatrolError):
    """An image that cannot be signed as it is."""


SigLayout = bootdesc.SigLayout


def layout(boot: Optional[bootdesc.Boot] = None) -> SigLayout:
    """boot.json's "signature" section."""
    return (boot or bootdesc.get()).signature


# ---- keys ---------------------------------------------------------------------------------------

def key_id(pub: bytes, boot: Optional[bootdesc.Boot] = None) -> bytes:
    """The first key_id_len (8) bytes of SHA-256 of the 32-byte public key."""
    return hashlib.sha256(pub).digest()[:layout(boot).key_id_len]


def key_id_text(kid: bytes) -> str:
    return kid.hex()


def _read(path: str) -> bytes:
    try:
        with open(path, "rb") as f:
            return f.read(keyfile.MAX_FILE + 1)
    except FileNotFoundError:
        raise KeyFileError(f"{path}: no such key file") from None
    except IsADirectoryError:
        raise KeyFileError(f"{path}: is a directory, not a key file") from None
    except OSError as e:
        raise KeyFileError(f"{path}: cannot read the key ({e.strerror or e})") from None


def parse_private(raw: bytes, name: str) -> bytes:
    """The 32-byte seed of a private key file's bytes (keyfile.py)."""
    try:
        return keyfile.parse_private(raw, name)
    except keyfile.KeyFormatError as e:
        raise KeyFileError(str(e)) from None


def parse_public(raw: bytes, name: str) -> bytes:
    """The 32-byte public key of a public key file's bytes (keyfile.py)."""
    try:
        return keyfile.parse_public(raw, name)
    except keyfile.KeyFormatError as e:
        raise KeyFileError(str(e)) from None


def read_private(path: str) -> bytes:
    return parse_private(_read(path), path)


def read_public(path: str) -> bytes:
    return parse_public(_read(path), path)


def read_publics(spec: str, boot: Optional[bootdesc.Boot] = None) -> list:
    """The public keys of FILE[,FILE...]: at most a loader's keys_max, none twice."""
    boot = boot or bootdesc.get()
    paths = [p for p in spec.split(",") if p]
    if not paths:
        raise KeyFileError("no public key file given")
    if len(paths) > boot.keys_max:
        raise KeyFileError(f"{len(paths)} public keys: a loader holds at most {boot.keys_max}")
    keys = []
    for p in paths:
        k = read_public(p)
        if k in keys:
            raise KeyFileError(f"{p}: the same public key twice (key id {key_id_text(key_id(k, boot))})")
        keys.append(k)
    return keys


def _private_key(seed: bytes):
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
    return Ed25519PrivateKey.from_private_bytes(seed)


def public_of(seed: bytes) -> bytes:
    """The 32-byte public key of a private key's seed."""
    from cryptography.hazmat.primitives import serialization
    return _private_key(seed).public_key().public_bytes(serialization.Encoding.Raw,
                                                       serialization.PublicFormat.Raw)


def generate() -> bytes:
    """A new private key's 32-byte seed (from `cryptography`)."""
    from cryptography.hazmat.primitives import serialization
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
    return Ed25519PrivateKey.generate().private_bytes(serialization.Encoding.Raw,
                                                      serialization.PrivateFormat.Raw,
                                                      serialization.NoEncryption())


def pub_path(path: str) -> str:
    """Where keygen writes the public key of the private key at path."""
    return path + ".pub"


def keygen(path: str, force: bool = False) -> tuple:
    """A new key pair: the private key at `path` (mode 0600), its public key
    at path + ".pub"; each written beside its name and renamed over it
    (tripatrol.outputs.write), so a symbolic link there is replaced, never
    followed, and an existing file only with `force` (both are checked
    before either is written).  Returns (seed, public key)."""
    pub_file = pub_path(path)
    for p in (path, pub_file):
        try:
            outputs.check(p, force)
        except outputs.OutputExists:
            raise KeyFileError(f"{p} exists: refusing to overwrite a key (--force)") from None
    seed = generate()
    pub = public_of(seed)
    outputs.write(path, keyfile.private_text(seed), force=force, mode=0o600)
    outputs.write(pub_file, keyfile.public_text(pub), force=force, mode=0o644)
    return seed, pub


# ---- the blocks ---------------------------------------------------------------------------------

@dataclass
class Block:
    """The signature block after a signed image's trailer."""
    offset: int
    magic: Optional[int]
    key_id: Optional[bytes]
    signature: bytes
    problems: list = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


@dataclass
class ReflashBlock:
    """The re-flash announcement's signature, after the signature block."""
    offset: int
    magic: Optional[int]
    signature: bytes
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
    b = Block(at, v["magic"], bytes(v["key_id"]), bytes(v["signature"]))
    if v["magic"] != lay.magic:
        b.problems.append(f"no signature magic after the trailer (0x{v['magic']:08X})")
    return b


def reflash_block(data: bytes, boot: Optional[bootdesc.Boot] = None) -> Optional[ReflashBlock]:
    """The reflash block after a signed image's signature block, or None
    when the file ends at the signature block (an image signed without
    one cannot go out over the radio)."""
    boot = boot or bootdesc.get()
    t = trailer_mod.parse(data, boot)
    if t is None or not t.signed(boot):
        return None
    lay = boot.reflash_block
    at = t.end(boot)
    if len(data) <= at:
        return None
    if len(data) < at + lay.size:
        return ReflashBlock(at, None, b"", [f"the reflash block is cut short ({len(data) - at} of "
                                            f"{lay.size} bytes)"])
    v = lay.unpack(data, at)
    r = ReflashBlock(at, v["magic"], bytes(v["signature"]))
    if v["magic"] != lay.magic:
        r.problems.append(f"no reflash magic after the signature block (0x{v['magic']:08X})")
    return r


def signed_range(t) -> tuple:
    """[start, end) of the bytes the image's signature covers: the image and
    its trailer."""
    return 0, t.offset + t.size


def _sign_bytes(seed: bytes, message: bytes) -> bytes:
    return _private_key(seed).sign(message)


def _verifies(pub: bytes, sig: bytes, message: bytes) -> bool:
    from cryptography.exceptions import InvalidSignature
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PublicKey
    try:
        Ed25519PublicKey.from_public_bytes(pub).verify(sig, message)
        return True
    except (InvalidSignature, ValueError):
        return False


def statement(sent: bytes, t, boot: Optional[bootdesc.Boot] = None) -> bytes:
    """The 36 bytes the re-flash announcement's signature covers, for the
    bytes a re-flash sends (image, trailer, signature block): computed by
    the firmware's own page chain (tp_rw_statement), never restated here."""
    from .._core import ffi, lib
    boot = boot or bootdesc.get()
    kind = lib.TP_RF_KIND_KEYS if t.flags & layout(boot).flag_keys else lib.TP_RF_KIND_IMAGE
    out = ffi.new("uint8_t[]", lib.TP_RF_STATEMENT_SIZE)
    if lib.tp_rw_statement(ffi.from_buffer(sent), len(sent), t.version, kind, t.target, out) < 0:
        raise SignError(f"the image is {len(sent)} bytes: more pages than a re-flash session carries")
    return bytes(ffi.buffer(out, lib.TP_RF_STATEMENT_SIZE))


def _blocks(signed_part: bytes, t, seed: bytes, boot: bootdesc.Boot) -> bytes:
    """The signature block, then the reflash block."""
    lay = layout(boot)
    b = bytearray(lay.size)
    values = {"magic": lay.magic, "key_id": key_id(public_of(seed), boot),
              "signature": _sign_bytes(seed, signed_part)}
    for f in lay.layout.fields:
        f.put(b, values[f.name])
    sent = signed_part + bytes(b)
    r = bytearray(boot.reflash_block.size)
    values = {"magic": boot.reflash_block.magic, "signature": _sign_bytes(seed, statement(sent, t, boot))}
    for f in boot.reflash_block.fields:
        f.put(r, values[f.name])
    return bytes(b) + bytes(r)


def sign(data: bytes, seed: bytes, fmap: Optional[bootdesc.FlashMap] = None,
         load_addr: Optional[int] = None, version: Optional[int] = None,
         boot: Optional[bootdesc.Boot] = None) -> bytes:
    """The image sealed with flags bit 0 set and signed with the private key
    of seed, then the reflash block.  A sealed (or signed) image keeps its
    body, and its target, address, version and kind unless fmap, load_addr
    or version say otherwise; an old signature is replaced.  An image not
    sealed yet needs fmap and load_addr."""
    boot = boot or bootdesc.get()
    lay = layout(boot)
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
        flags = lay.flag_signed | (old.flags & lay.flag_keys)
    else:
        if fmap is None or load_addr is None:
            raise SignError("the image is not sealed: signing it needs its flash map and address")
        sealed = trailer_mod.seal(data, fmap, load_addr, version, boot)
        body = sealed[:len(sealed) - boot.trailer.size]
        v, target, flags = version or 0, fmap.code, lay.flag_signed
    tr = trailer_mod.build_trailer(body, load_addr, target, v, boot, flags=flags)
    t = trailer_mod.parse(body + tr, boot)
    return body + tr + _blocks(body + tr, t, seed, boot)


def key_block(pubs: list, seq: int = 0, boot: Optional[bootdesc.Boot] = None) -> bytes:
    """A key block (boot.json "key_block") of the public keys `pubs` and seq."""
    boot = boot or bootdesc.get()
    kb = boot.key_block
    out = bytearray(kb.size)
    for f, v in (("magic", kb.magic), ("count", len(pubs)), ("seq", seq), ("reserved", 0)):
        kb.field(f).put(out, v)
    at, w = kb.field("keys").offset, layout(boot).pub_len
    for i, k in enumerate(pubs):
        out[at + w * i:at + w * (i + 1)] = k
    return bytes(out)


def key_update(pubs: list, seq: int, seed: bytes, fmap: bootdesc.FlashMap,
               boot: Optional[bootdesc.Boot] = None) -> bytes:
    """A key update (boot.json "key_update"): the list of `pubs` with its
    seq, sealed for fmap's loader (load address 0, flags keys) and signed
    with seed, which must be a key the loaders trust now."""
    boot = boot or bootdesc.get()
    if not 1 <= len(pubs) <= boot.keys_max:
        raise SignError(f"{len(pubs)} public keys: a key list holds 1..{boot.keys_max}")
    if not 0 <= seq <= 0xFFFFFFFF:
        raise SignError(f"seq {seq} does not fit 32 bits")
    if not fmap.key_pages:
        raise SignError(f"{fmap.name}'s loader keeps no key pages: it takes no key update")
    ku = boot.key_update
    keys = key_block(pubs, seq, boot)
    body = bytearray(ku.size)
    ku.field("magic").put(body, ku.magic)
    ku.field("length").put(body, ku.size)
    body[ku.field("keys").offset:ku.field("keys").offset + len(keys)] = keys
    lay = layout(boot)
    tr = trailer_mod.build_trailer(bytes(body), 0, fmap.code, seq, boot, flags=lay.flag_signed | lay.flag_keys)
    t = trailer_mod.parse(bytes(body) + tr, boot)
    return bytes(body) + tr + _blocks(bytes(body) + tr, t, seed, boot)


def is_key_update(t, boot: Optional[bootdesc.Boot] = None) -> bool:
    return bool(t.flags & layout(boot).flag_keys)


def verify(data: bytes, pubs: list, boot: Optional[bootdesc.Boot] = None) -> tuple:
    """(True, "") when the image is signed by one of the public keys `pubs`
    (the one its key id names), and so is its reflash block when it has
    one; else (False, why) in one line."""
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
    by_id = {key_id(k, boot): k for k in pubs}
    pub = by_id.get(b.key_id)
    if pub is None:
        return False, (f"the image is signed with key id {key_id_text(b.key_id)}, none of the "
                       f"public keys given ({', '.join(key_id_text(k) for k in by_id)})")
    start, end = signed_range(t)
    if not _verifies(pub, b.signature, bytes(data[start:end])):
        return False, (f"the signature does not verify under key {key_id_text(b.key_id)}: the image or "
                       "its trailer changed after signing")
    r = reflash_block(data, boot)
    if r is not None:
        if not r.ok:
            return False, "; ".join(r.problems)
        if not _verifies(pub, r.signature, statement(bytes(data[:t.end(boot)]), t, boot)):
            return False, (f"the re-flash announcement's signature does not verify under key "
                           f"{key_id_text(b.key_id)}: the image changed after signing")
    return True, ""


def announcement(data: bytes, boot: Optional[bootdesc.Boot] = None) -> tuple:
    """What a swarm re-flash sends of a signed image, and with what:
    (bytes sent: image, trailer, signature block; the announcement's key id
    and signature, 72 bytes), or SignError when it has no reflash block."""
    boot = boot or bootdesc.get()
    t = trailer_mod.parse(data, boot)
    b = block(data, boot)
    r = reflash_block(data, boot)
    if t is None or b is None or not b.ok:
        raise SignError("the image is not signed")
    if r is None or not r.ok:
        raise SignError("the image carries no re-flash announcement signature (sign it again with "
                        "tripatrol image sign)" if r is None else "; ".join(r.problems))
    return bytes(data[:t.end(boot)]), b.key_id + r.signature

