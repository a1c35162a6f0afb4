"""Key files: their one format, and the one strict reader of them.

A lab signs images with an Ed25519 key pair kept in two files, each in the
PEM form OpenSSL and `cryptography` write, so any Ed25519 tool reads them
too (`openssl pkey -in lab.key`):

    lab.key       the private key (mode 0600): exactly the three lines
                      -----BEGIN PRIVATE KEY-----
                      64 base64 characters: the PKCS#8 of the 32-byte seed
                      -----END PRIVATE KEY-----
    lab.key.pub   the public key: exactly the three lines
                      -----BEGIN PUBLIC KEY-----
                      60 base64 characters: the SubjectPublicKeyInfo of the
                      32-byte key
                      -----END PUBLIC KEY-----

each ended by a newline (the last may be left out).  Nothing else is a key
file: no carriage return, no other line, no other algorithm, no encrypted
key, no base64 a strict decoder would not give back the same way.  A typo
is refused with the place it is at, never read as another key.  A public
key given where the private one is needed (or the other way round) is
refused by name, and so is a lab key of the old kind (one line of hex,
an HMAC key that every loader held): loaders hold public keys only now.
(`tripatrol image keygen` writes both files this way.)

This module uses the standard library only: tools/gen_key_c.py, run by
make with the system's Python, loads this file by its path, so that the
loader's provisioning and the host read keys with the same code.
"""
from __future__ import annotations

import base64
import binascii

#: a key file is never larger than this
MAX_FILE = 4096
#: bytes of an Ed25519 seed (the private key) and of a public key
SEED_LEN = 32
PUB_LEN = 32
#: the DER before the 32 bytes: PKCS#8 for Ed25519 (RFC 8410), and the
#: SubjectPublicKeyInfo
PRIVATE_DER = bytes.fromhex("302e020100300506032b657004220420")
PUBLIC_DER = bytes.fromhex("302a300506032b6570032100")
PRIVATE_PEM = ("PRIVATE KEY", PRIVATE_DER, SEED_LEN)
PUBLIC_PEM = ("PUBLIC KEY", PUBLIC_DER, PUB_LEN)
NEW_KEY = "make a key pair with `tripatrol image keygen -o lab.key`"
_HEX = frozenset(b"0123456789abcdefABCDEF")


class KeyFormatError(ValueError):
    """Bytes that are not the key file asked for."""


def _what(c: int) -> str:
    return {0x0D: "a carriage return", 0x09: "a tab", 0x20: "a space"}.get(c) or (
        f"{chr(c)!r}" if 0x21 <= c < 0x7F else f"byte 0x{c:02X}")


def _pem(raw: bytes, name: str, kind: tuple, other: tuple, other_says: str) -> bytes:
    label, der, n = kind
    form = (f"three lines, -----BEGIN {label}-----, its base64, -----END {label}-----, "
            "as `tripatrol image keygen` writes it")

    def bad(why: str) -> KeyFormatError:
        return KeyFormatError(f"{name}: {why}: a key file here is {form}")

    if not raw:
        raise bad("empty")
    if len(raw) > MAX_FILE:
        raise bad(f"{len(raw)} bytes, more than a key file's {MAX_FILE}")
    for i, c in enumerate(raw):
        if c != 0x0A and not 0x20 <= c < 0x7F:
            raise bad(f"{_what(c)} at byte {i}")
    body = raw[:-1] if raw.endswith(b"\n") else raw
    if body and b"-----" not in raw and all(c in _HEX for c in body):
        raise KeyFormatError(
            f"{name}: one line of hex digits, a lab key of the old kind (an HMAC key that every "
            f"loader held): images are signed with Ed25519 now, and loaders hold only public keys: "
            f"{NEW_KEY}")
    lines = body.split(b"\n")
    if lines[0] == f"-----BEGIN {other[0]}-----".encode():
        raise KeyFormatError(f"{name}: {other_says}")
    if lines[0].startswith(b"-----BEGIN ") and lines[0] != f"-----BEGIN {label}-----".encode():
        raise bad(f"line 1 is {lines[0].decode('ascii')!r}"
                  + (" (an encrypted key: give it unencrypted)" if b"ENCRYPTED" in lines[0] else ""))
    if len(lines) != 3:
        raise bad(f"{len(lines)} line{'s' if len(lines) != 1 else ''}")
    if lines[0] != f"-----BEGIN {label}-----".encode():
        raise bad("line 1 is not the BEGIN line")
    if lines[2] != f"-----END {label}-----".encode():
        raise bad("line 3 is not the END line")
    try:
        data = base64.b64decode(lines[1], validate=True)
    except (binascii.Error, ValueError):
        raise bad("line 2 is not base64") from None
    if base64.b64encode(data) != lines[1]:
        raise bad("line 2 is not base64 as a strict encoder writes it")
    if len(data) != len(der) + n or not data.startswith(der):
        raise bad("its key is not an Ed25519 key (RFC 8410)")
    return data[len(der):]


def parse_private(raw: bytes, name: str) -> bytes:
    """The 32-byte seed of a private key file's bytes; KeyFormatError (one
    line naming `name` and what is wrong where) for anything else."""
    return _pem(raw, name, PRIVATE_PEM, PUBLIC_PEM,
                "a public key: signing needs the private key (lab.key, not lab.key.pub)")


def parse_public(raw: bytes, name: str) -> bytes:
    """The 32-byte public key of a public key file's bytes; KeyFormatError
    for anything else."""
    return _pem(raw, name, PUBLIC_PEM, PRIVATE_PEM,
                "a private key: give its public key (lab.key.pub): loaders and robots hold public "
                "keys only")


def _text(kind: tuple, key: bytes) -> bytes:
    label, der, n = kind
    if len(key) != n:
        raise ValueError(f"a key of {len(key)} bytes, not {n}")
    return (f"-----BEGIN {label}-----\n".encode() + base64.b64encode(der + key)
            + f"\n-----END {label}-----\n".encode())


def private_text(seed: bytes) -> bytes:
    """The private key file of a 32-byte seed (what parse_private reads back)."""
    return _text(PRIVATE_PEM, seed)


def public_text(pub: bytes) -> bytes:
    """The public key file of a 32-byte public key."""
    return _text(PUBLIC_PEM, pub)
