"""A slow, independent transcription of Ed25519's arithmetic (RFC 8032
sections 5.1.3-5.1.5) in Python integers, for the tests only: it builds
what no signing library hands out (forgeries for small-order and
non-canonical keys, keys of mixed order, signatures that hold only under
the cofactored equation) and says whether the cofactorless equation holds
for them, so a test can tell a rule's refusal from a broken equation.
Nothing here is the firmware's logic: the C verifier is
firmware/crypto/src/ed25519.c."""
from __future__ import annotations

import hashlib

P = 2**255 - 19
L = 2**252 + 27742317777372353535851937790883648493
D = -121665 * pow(121666, -1, P) % P
SQRT_M1 = pow(2, (P - 1) // 4, P)
IDENTITY = (0, 1, 1, 0)

Point = tuple  # (X, Y, Z, T), x = X/Z, y = Y/Z, xy = T/Z


def add(p: Point, q: Point) -> Point:
    x1, y1, z1, t1 = p
    x2, y2, z2, t2 = q
    a = (y1 - x1) * (y2 - x2) % P
    b = (y1 + x1) * (y2 + x2) % P
    c = 2 * D * t1 * t2 % P
    d = 2 * z1 * z2 % P
    e, f, g, h = b - a, d - c, d + c, b + a
    return (e * f % P, g * h % P, f * g % P, e * h % P)


def neg(p: Point) -> Point:
    x, y, z, t = p
    return (-x % P, y, z, -t % P)


def mul(k: int, p: Point) -> Point:
    q = IDENTITY
    while k > 0:
        if k & 1:
            q = add(q, p)
        p = add(p, p)
        k >>= 1
    return q


def affine(p: Point) -> tuple[int, int]:
    x, y, z, _ = p
    zi = pow(z, P - 2, P)
    return x * zi % P, y * zi % P


def same(p: Point, q: Point) -> bool:
    return affine(p) == affine(q)


def encode(p: Point) -> bytes:
    x, y = affine(p)
    return (y | (x & 1) << 255).to_bytes(32, "little")


def decode(s: bytes, strict: bool = True) -> Point | None:
    """The point s encodes, or None.  strict=False reads y mod p and lets
    x = 0 carry the sign bit, as a lax decoder would."""
    n = int.from_bytes(s, "little")
    sign, y = n >> 255, n & (2**255 - 1)
    if y >= P:
        if strict:
            return None
        y %= P
    u, v = (y * y - 1) % P, (D * y * y + 1) % P
    x = u * pow(v, 3, P) * pow(u * pow(v, 7, P), (P - 5) // 8, P) % P
    if v * x * x % P != u:
        if v * x * x % P != -u % P:
            return None
        x = x * SQRT_M1 % P
    if x == 0 and sign and strict:
        return None
    if x & 1 != sign:
        x = -x % P
    return (x, y, 1, x * y % P)


B = decode((4 * pow(5, -1, P) % P).to_bytes(32, "little"))


def small_order_points() -> list[Point]:
    """The eight points of order dividing 8."""
    out, seen = [], set()
    t = decode(bytes.fromhex("26e8958fc2b227b045c3f489f2ef98f0d5dfac05d3c63339b13802886d53fc05"))
    q = IDENTITY
    for _ in range(8):
        if affine(q) not in seen:
            seen.add(affine(q))
            out.append(q)
        q = add(q, t)
    assert len(out) == 8 and same(mul(8, t), IDENTITY)
    return out


def challenge(r: bytes, a: bytes, m: bytes) -> int:
    """k = SHA-512(R || A || M) mod L, over the bytes as given."""
    return int.from_bytes(hashlib.sha512(r + a + m).digest(), "little") % L


def cofactorless_holds(sig: bytes, pub: bytes, m: bytes, strict: bool = True) -> bool:
    """Whether [S]B = R + [k]A holds for the point the key decodes to (S < L
    required, R compared as bytes with the encoding of [S]B - [k]A)."""
    a = decode(pub, strict)
    s = int.from_bytes(sig[32:], "little")
    if a is None or s >= L:
        return False
    k = challenge(sig[:32], pub, m)
    return encode(add(mul(s, B), neg(mul(k, a)))) == sig[:32]


def cofactored_holds(sig: bytes, pub: bytes, m: bytes) -> bool:
    """Whether [8][S]B = [8]R + [8][k]A holds (R decoded, canonically)."""
    a, r = decode(pub), decode(sig[:32])
    s = int.from_bytes(sig[32:], "little")
    if a is None or r is None or s >= L:
        return False
    k = challenge(sig[:32], pub, m)
    return same(mul(8, mul(s, B)), mul(8, add(r, mul(k, a))))


def sign_with_torsion(a: int, t: Point, pub: bytes, m: bytes, r: int,
                      r_torsion: Point = IDENTITY) -> bytes | None:
    """A signature, under a key A = [a]B + T (T of small order, encoded as
    pub), that satisfies the cofactorless equation: R = [r]B + R_t - [j]T
    with j guessed for k mod 8 (k depends on R), S = r + k a.  None when no
    guess of j comes out (try another r).  With r_torsion not the identity
    the result holds only under the cofactored equation."""
    for j in range(8):
        rp = add(add(mul(r, B), r_torsion), neg(mul(j, t)))
        rb = encode(rp)
        k = challenge(rb, pub, m)
        if k % 8 == j or same(mul(k % 8, t), mul(j, t)):
            return rb + ((r + k * a) % L).to_bytes(32, "little")
    return None
