"""The lab key file: its one format, and the one strict reader of it.

A key file is exactly one line: the key's K bytes as 2K hexadecimal digits
(upper or lower case; K within protocol/boot.json's signature key_min ..
key_max), then one newline, which may be left out.  Nothing else is a key
file: no spaces, no second line, no carriage return, no raw bytes.  A typo
is refused with the place it is at, never read as another key.  (`tripatrol
image keygen` writes 32 bytes this way.)

This module uses the standard library only: tools/gen_key_c.py, run by
make with the system's Python, loads this file by its path, so that the
loader's provisioning and the host read keys with the same code.  When
signatures move to another kind of key, its format changes here.
"""
from __future__ import annotations

FORMAT = ("one line of hexadecimal digits, the key's bytes (an even number of digits), then a "
          "newline: as `tripatrol image keygen` writes it")
#: a key file is never larger than this (the largest key's line and more)
MAX_FILE = 4096
_HEX = frozenset(b"0123456789abcdefABCDEF")


class KeyFormatError(ValueError):
    """Bytes that are not a key file."""


def parse(raw: bytes, name: str, key_min: int, key_max: int) -> bytes:
    """The key a key file's bytes hold; KeyFormatError (one line naming
    `name` and what is wrong where) for anything else."""
    span = f"{key_min}..{key_max} bytes ({2 * key_min}..{2 * key_max} hex digits)"

    def bad(why: str) -> KeyFormatError:
        return KeyFormatError(f"{name}: {why}: a key file is {FORMAT}")

    if not raw:
        raise bad("empty")
    if len(raw) > MAX_FILE:
        raise bad(f"{len(raw)} bytes, more than a key file's {MAX_FILE}")
    line = raw[:-1] if raw.endswith(b"\n") else raw
    for i, c in enumerate(line):
        if c not in _HEX:
            what = {0x0A: "a second line", 0x0D: "a carriage return", 0x20: "a space",
                    0x09: "a tab"}.get(c) or (f"{chr(c)!r}" if 0x21 <= c < 0x7F else f"byte 0x{c:02X}")
            raise bad(f"{what} at byte {i}, not a hex digit")
    if not line:
        raise bad("an empty line")
    if len(line) % 2:
        raise bad(f"{len(line)} hex digits, an odd number")
    n = len(line) // 2
    if not key_min <= n <= key_max:
        raise bad(f"a key of {n} bytes; a key is {span}")
    return bytes.fromhex(line.decode("ascii"))


def text(key: bytes) -> bytes:
    """The key file of `key` (what parse reads back)."""
    return key.hex().encode("ascii") + b"\n"
