"""The firmware's SHA-256 and HMAC-SHA256 (firmware/crypto) against
Python's hashlib and hmac: build/crypto/crypto_vectors (built here by
`make build/crypto/crypto_vectors`, mk/crypto.mk, under ASan and UBSan)
hashes random keys and messages of 0..300 bytes, every length around the
64-byte block and the 56-byte padding limit among them, and must give
exactly Python's digests.  Input it cannot read gives one line and exit 2."""
from __future__ import annotations

import hashlib
import hmac
import os
import random
import subprocess

import pytest

from helpers.build_needs import make

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "build", "crypto", "crypto_vectors")
# where the padding spills into a second block (55/56), a block ends (63/64/65),
# two blocks' worth (119/120, 128); keys over 64 bytes are hashed first
BOUNDARIES = (0, 1, 55, 56, 57, 63, 64, 65, 119, 120, 127, 128, 129, 131, 300)


@pytest.fixture(scope="module")
def exe():
    make("build/crypto/crypto_vectors")
    return EXE


def run(exe: str, text: str) -> subprocess.CompletedProcess:
    return subprocess.run([exe], input=text, capture_output=True, text=True, timeout=120)


def hexfield(b: bytes) -> str:
    return b.hex() if b else "-"


def vectors() -> list[tuple[bytes, bytes]]:
    rng = random.Random(20261215)
    def rand(n: int) -> bytes:
        return bytes(rng.getrandbits(8) for _ in range(n))
    out = [(rand(k), rand(m)) for k in BOUNDARIES for m in BOUNDARIES]
    out += [(rand(rng.randint(0, 300)), rand(n)) for n in range(301)]  # every message length
    out += [(rand(n), rand(rng.randint(0, 300))) for n in range(301)]  # every key length
    out += [(rand(rng.randint(0, 300)), rand(rng.randint(0, 300))) for _ in range(400)]
    # bytes that a sign or a text bug would trip on
    out += [(b"\x00" * 64, b"\x00" * 64), (b"\xff" * 65, b"\xff" * 300), (b"\x80" * 56, b"\x80" * 55)]
    return out


def test_the_c_digests_are_pythons(exe):
    vs = vectors()
    r = run(exe, "".join(f"{hexfield(k)} {hexfield(m)}\n" for k, m in vs))
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == len(vs)
    wrong = []
    for (k, m), line in zip(vs, lines):
        want = f"{hmac.new(k, m, hashlib.sha256).hexdigest()} {hashlib.sha256(m).hexdigest()}"
        if line != want:
            wrong.append(f"key {len(k)} bytes, message {len(m)} bytes: {line} != {want}")
    assert not wrong, f"{len(wrong)} of {len(vs)} differ:\n" + "\n".join(wrong[:10])


def test_known_answers_through_the_program(exe):
    # RFC 4231 test case 2, and FIPS 180-4's "abc" under an empty key
    r = run(exe, f"{b'Jefe'.hex()} {b'what do ya want for nothing?'.hex()}\n- {b'abc'.hex()}\n")
    assert r.returncode == 0, r.stderr
    mac2, _, _, sha_abc = r.stdout.split()
    assert mac2 == "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"
    assert sha_abc == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"


@pytest.mark.parametrize("line", ["616", "zz 00", "00", "00 11 22", "- 0g",
                                  "00 " + "ab" * 4097, "ab" * 9000 + " 00"])
def test_unreadable_input_gives_one_line_and_exit_2(exe, line):
    r = run(exe, f"- 00\n{line}\n- 01\n")
    assert r.returncode == 2
    assert r.stdout.count("\n") == 1  # the good line before it was answered
    assert len(r.stderr.splitlines()) == 1 and "line 2" in r.stderr
