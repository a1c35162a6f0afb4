"""The firmware's Ed25519 verifier and SHA-512 (firmware/crypto) against the
`cryptography` package (OpenSSL) and hashlib.

build/crypto/ed25519_vectors (`make build/crypto/ed25519_vectors`,
mk/crypto.mk, under ASan and UBSan) reads "PUBLIC SIGNATURE MESSAGE" lines
and answers "VERIFY PUBKEY_OK SHA512"; it verifies every line a second time
through the incremental calls and fails if the two disagree.

- 1,000 random keys and messages (seeded; 0 to 4 KB, the SHA-512 block
  edges among them): every genuine signature accepted; a random one-bit
  change in the key, in R, in S and in the message, and S + L, refused; the
  C's verdict on every line the same as cryptography's; the digests
  hashlib's.
- Every one-bit change of key, signature and message of a few short cases.
- The cases a signing library never produces, built with
  tests/ed25519_ref.py: forgeries under small-order keys and under
  non-canonical encodings of a key (the C refuses them all, by rule: the
  reference shows the cofactorless equation holds for each, and
  cryptography accepts them), keys of mixed order and a small-order R
  (accepted, as cryptography does), a signature that holds only under the
  cofactored equation and a non-canonical R (refused by both).
"""
from __future__ import annotations

import hashlib
import os
import random
import subprocess

import pytest
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives import serialization
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey, Ed25519PublicKey

import ed25519_ref as ref
from helpers.build_needs import make

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "build", "crypto", "ed25519_vectors")
SEED = 20261216
CASES = 1000
# message lengths where SHA-512 of R || A || M crosses a block edge or its
# padding spills (64 bytes of R and A come first: 48/112, 64/128, ...)
EDGES = (0, 1, 47, 48, 49, 63, 64, 65, 111, 112, 127, 128, 129, 175, 176, 191, 192, 4096)
L_BYTES = ref.L.to_bytes(32, "little")


@pytest.fixture(scope="module")
def exe():
    make("build/crypto/ed25519_vectors")
    return EXE


def raw_public(key: Ed25519PrivateKey) -> bytes:
    return key.public_key().public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)


def openssl_verdict(pub: bytes, sig: bytes, msg: bytes) -> int:
    """cryptography's verdict: 1 valid, 0 refused (also a key it will not load)."""
    try:
        Ed25519PublicKey.from_public_bytes(pub).verify(sig, msg)
    except (InvalidSignature, ValueError):
        return 0
    return 1


def run(exe: str, cases: list[tuple[bytes, bytes, bytes]]) -> list[tuple[int, int, str]]:
    text = "".join(f"{p.hex()} {s.hex()} {m.hex() or '-'}\n" for p, s, m in cases)
    r = subprocess.run([exe], input=text, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    out = []
    for line in r.stdout.splitlines():
        v, k, d = line.split()
        out.append((int(v), int(k), d))
    assert len(out) == len(cases)
    return out


def flip(b: bytes, bit: int) -> bytes:
    a = bytearray(b)
    a[bit // 8] ^= 1 << (bit % 8)
    return bytes(a)


def plus_l(sig: bytes) -> bytes:
    s = int.from_bytes(sig[32:], "little") + ref.L
    return sig[:32] + s.to_bytes(32, "little")


def random_cases(rng: random.Random):
    """(what, pub, sig, msg) for each of CASES keys: the genuine signature,
    then one random bit flipped in the key, R, S and the message, then S + L."""
    for i in range(CASES):
        key = Ed25519PrivateKey.from_private_bytes(rng.randbytes(32))
        n = EDGES[i] if i < len(EDGES) else rng.choice((rng.randrange(0, 200), rng.randrange(0, 4097)))
        msg = rng.randbytes(n)
        pub, sig = raw_public(key), key.sign(msg)
        yield "genuine", pub, sig, msg
        yield "key bit", flip(pub, rng.randrange(256)), sig, msg
        yield "R bit", pub, flip(sig, rng.randrange(256)), msg
        yield "S bit", pub, flip(sig, 256 + rng.randrange(256)), msg
        if msg:
            yield "message bit", pub, sig, flip(msg, rng.randrange(8 * n))
        yield "S + L", pub, plus_l(sig), msg


def test_random_keys_and_forgeries_agree_with_cryptography(exe):
    cases = list(random_cases(random.Random(SEED)))
    got = run(exe, [(p, s, m) for _, p, s, m in cases])
    counts: dict[str, list[int]] = {}
    disagree, wrong = [], []
    for (what, pub, sig, msg), (v, _k, digest) in zip(cases, got):
        want = openssl_verdict(pub, sig, msg)
        c = counts.setdefault(what, [0, 0])
        c[v] += 1
        if v != want:
            disagree.append(f"{what}: C {v}, cryptography {want}: {pub.hex()} {sig.hex()} ({len(msg)} bytes)")
        if v != (what == "genuine"):
            wrong.append(f"{what}: {v}")
        assert digest == hashlib.sha512(msg).hexdigest(), f"SHA-512 of {len(msg)} bytes"
    print(f"\n  seed {SEED}: {len(cases)} verifications of {CASES} keys")
    for what, (refused, accepted) in counts.items():
        print(f"  {what:12s} accepted {accepted:5d}, refused {refused:5d}")
    assert not disagree, f"{len(disagree)} verdicts differ from cryptography's:\n" + "\n".join(disagree[:10])
    assert not wrong, "\n".join(wrong[:10])
    assert counts["genuine"] == [0, CASES]


def test_every_bit_flip_of_short_cases_is_refused(exe):
    rng = random.Random(SEED + 1)
    cases = []
    for n in (0, 3, 64):
        key = Ed25519PrivateKey.from_private_bytes(rng.randbytes(32))
        msg = rng.randbytes(n)
        pub, sig = raw_public(key), key.sign(msg)
        cases += [(flip(pub, b), sig, msg) for b in range(256)]
        cases += [(pub, flip(sig, b), msg) for b in range(512)]
        cases += [(pub, sig, flip(msg, b)) for b in range(8 * n)]
    got = run(exe, cases)
    accepted = [i for i, (v, _, _) in enumerate(got) if v]
    print(f"\n  {len(cases)} one-bit changes of 3 keys, signatures and messages, {len(accepted)} accepted")
    assert not accepted
    # and cryptography refuses them too
    assert not any(openssl_verdict(*c) for c in cases[::7])


def small_order_forgery(t, pub: bytes, msg: bytes, rng: random.Random) -> bytes:
    """A signature valid under the cofactorless equation for a key of small
    order (a = 0: A = T)."""
    while True:
        sig = ref.sign_with_torsion(0, t, pub, msg, rng.randrange(1, ref.L))
        if sig:
            return sig


def test_small_order_and_non_canonical_keys_are_refused_though_the_equation_holds(exe):
    """Every key of small order, in every encoding that decodes to one (the
    canonical ones and those with y >= p or x = 0 with the sign bit), gets
    a forgery that satisfies [S]B = R + [k]A: the C refuses each on its key
    alone (tp_ed25519_pubkey_ok 0); cryptography accepts them."""
    rng = random.Random(SEED + 2)
    msg = b"an image nobody signed"
    cases, names = [], []
    for t in ref.small_order_points():
        pub = ref.encode(t)
        encodings = [("canonical", pub)]
        y = int.from_bytes(pub, "little") & (2**255 - 1)
        sign = pub[31] >> 7
        if y + ref.P < 2**255:
            encodings.append(("y + p", (y + ref.P | sign << 255).to_bytes(32, "little")))
        if ref.affine(t)[0] == 0:
            encodings.append(("x = 0, sign set", (y | 1 << 255).to_bytes(32, "little")))
            if y + ref.P < 2**255:
                encodings.append(("y + p, sign set", (y + ref.P | 1 << 255).to_bytes(32, "little")))
        for how, enc in encodings:
            assert ref.same(ref.decode(enc, strict=False), t)
            sig = small_order_forgery(t, enc, msg, rng)
            assert ref.cofactorless_holds(sig, enc, msg, strict=False), (how, enc.hex())
            cases.append((enc, sig, msg))
            names.append(f"{how} {enc.hex()}")
    got = run(exe, cases)
    lines = []
    for name, (pub, sig, m), (v, k, _) in zip(names, cases, got):
        lines.append(f"  {name}: C {v} (key ok {k}), cryptography {openssl_verdict(pub, sig, m)}")
        assert (v, k) == (0, 0), name
    print(f"\n  {len(cases)} forgeries under small-order keys:\n" + "\n".join(lines))
    assert len(cases) >= 8 + 3  # 8 points, y + p for y < 19 (y = 0, 1), x = 0 with the sign


def mixed_key(rng: random.Random):
    """(a, T, pub): a key [a]B + T with T of order 8."""
    t = next(p for p in ref.small_order_points() if not ref.same(ref.mul(4, p), ref.IDENTITY))
    a = rng.randrange(1, ref.L)
    return a, t, ref.encode(ref.add(ref.mul(a, ref.B), t))


def test_mixed_order_keys_and_small_order_r_agree_with_cryptography(exe):
    """Accepted by both: keys of mixed order with signatures satisfying the
    cofactorless equation, and among them signatures whose R is of small
    order (r = 0).  Refused by both: the same keys' signatures that hold
    only under the cofactored equation, and a non-canonical R."""
    rng = random.Random(SEED + 3)
    cases, kinds = [], []
    for _ in range(40):
        a, t, pub = mixed_key(rng)
        msg = rng.randbytes(rng.randrange(100))
        sig = None
        while sig is None:
            sig = ref.sign_with_torsion(a, t, pub, msg, rng.randrange(1, ref.L))
        assert ref.cofactorless_holds(sig, pub, msg)
        cases.append((pub, sig, msg))
        kinds.append(("mixed key", 1))
        # R of small order: r = 0, R = -[j]T
        for _ in range(64):
            sig0 = ref.sign_with_torsion(a, t, pub, msg, 0)
            if sig0:
                break
            msg += b"."
        if sig0:
            assert ref.decode(sig0[:32]) is not None and ref.same(ref.mul(8, ref.decode(sig0[:32])), ref.IDENTITY)
            cases.append((pub, sig0, msg))
            kinds.append(("small-order R", 1))
        # holds only cofactored: R carries a torsion part the equation lacks
        sig8 = ref.sign_with_torsion(a, t, pub, msg, rng.randrange(1, ref.L), r_torsion=t)
        if sig8 and ref.cofactored_holds(sig8, pub, msg) and not ref.cofactorless_holds(sig8, pub, msg):
            cases.append((pub, sig8, msg))
            kinds.append(("cofactored only", 0))
    # a non-canonical R: R = the identity written as y = p + 1, under a key
    # for which [S]B - [k]A is the identity (a mixed key, r = 0, j = 0)
    rnc = (ref.P + 1).to_bytes(32, "little")
    found = 0
    for i in range(400):
        a, t, pub = mixed_key(random.Random(SEED + 100 + i))
        msg = b"R written long %d" % i
        k = ref.challenge(rnc, pub, msg)
        if ref.same(ref.mul(k, t), ref.IDENTITY):
            sig = rnc + (k * a % ref.L).to_bytes(32, "little")
            s_pt = ref.add(ref.mul(k * a % ref.L, ref.B), ref.neg(ref.mul(k, ref.decode(pub))))
            assert ref.same(s_pt, ref.IDENTITY)  # the equation holds for the point R names
            cases.append((pub, sig, msg))
            kinds.append(("non-canonical R", 0))
            found += 1
            if found == 3:
                break
    got = run(exe, cases)
    tally: dict[str, int] = {}
    for (kind, want), (pub, sig, msg), (v, k, _) in zip(kinds, cases, got):
        assert k == 1, "a mixed-order key is a key"
        assert v == want, f"{kind}: C {v}"
        assert openssl_verdict(pub, sig, msg) == want, f"{kind}: cryptography differs"
        tally[kind] = tally.get(kind, 0) + 1
    print("\n  " + ", ".join(f"{n} {kind}" for kind, n in tally.items()))
    assert tally.get("mixed key") == 40 and tally.get("small-order R", 0) >= 10
    assert tally.get("cofactored only", 0) >= 10 and tally.get("non-canonical R") == 3


def test_rfc8032_vectors_through_the_program(exe):
    # TEST 1 and TEST 3 (section 7.1), and TEST 1 with S + L
    t1 = (bytes.fromhex("d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a"),
          bytes.fromhex("e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e065224901555fb8821590a33bac"
                        "c61e39701cf9b46bd25bf5f0595bbe24655141438e7a100b"), b"")
    t3 = (bytes.fromhex("fc51cd8e6218a1a38da47ed00230f0580816ed13ba3303ac5deb911548908025"),
          bytes.fromhex("6291d657deec24024827e69c3abe01a30ce548a284743a445e3680d7db5ac3ac18ff9b538d16f290"
                        "ae67f760984dc6594a7c15e9716ed28dc027beceea1ec40a"), bytes.fromhex("af82"))
    got = run(exe, [t1, t3, (t1[0], plus_l(t1[1]), b"")])
    assert [g[:2] for g in got] == [(1, 1), (1, 1), (0, 1)]
    assert got[0][2] == hashlib.sha512(b"").hexdigest()


@pytest.mark.parametrize("line", ["00", "zz 00 00", "00" * 32 + " " + "00" * 63 + " -",
                                  "00" * 32 + " " + "00" * 64, "00" * 32 + " " + "00" * 64 + " 0",
                                  "00" * 32 + " " + "00" * 64 + " - extra",
                                  "00" * 32 + " " + "00" * 64 + " " + "ab" * 8193])
def test_unreadable_input_gives_one_line_and_exit_2(exe, line):
    good = "00" * 32 + " " + "00" * 64 + " -"
    r = subprocess.run([exe], input=f"{good}\n{line}\n{good}\n", capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stdout.count("\n") == 1  # the good line before it was answered
    assert len(r.stderr.splitlines()) == 1 and "line 2" in r.stderr
