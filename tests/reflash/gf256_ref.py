"""A pure-Python reference of tripatrol/rlnc.h, independent of the C.

The field is built by carry-less multiplication reduced by 0x11D (no
tables), the coefficient generator and the encoder follow the header's
words, and a plain Gauss-Jordan solver decodes.  tests/test_reflash_codec.py
compares the C codec's output (build/ctest/reflash/rlnc_vectors) with it.
"""
from __future__ import annotations

POLY = 0x11D
MASK32 = 0xFFFFFFFF


def gf_mul(a: int, b: int) -> int:
    r = 0
    while b:
        if b & 1:
            r ^= a
        b >>= 1
        a <<= 1
        if a & 0x100:
            a ^= POLY
    return r


def gf_inv(a: int) -> int:
    if a == 0:
        return 0
    r = 1  # a^254 = 1/a
    for _ in range(254):
        r = gf_mul(r, a)
    return r


def coeffs(seed: int, k: int) -> list[int]:
    if seed < k:
        return [1 if i == seed else 0 for i in range(k)]
    out = []
    for i in range(k):
        h = ((seed << 16) + i) & MASK32
        h ^= h >> 16
        h = (h * 0x85EBCA6B) & MASK32
        h ^= h >> 13
        h = (h * 0xC2B2AE35) & MASK32
        h ^= h >> 16
        out.append(h >> 24)
    return out


def encode(page: bytes, k: int, payload: int, seed: int) -> bytes:
    """One coded packet; bytes past the end of `page` read as 0xFF."""
    padded = bytes(page) + b"\xff" * (k * payload - len(page))
    out = [0] * payload
    for i, c in enumerate(coeffs(seed, k)):
        if c:
            for j in range(payload):
                out[j] ^= gf_mul(c, padded[i * payload + j])
    return bytes(out)


def decode(k: int, packets: list[tuple[list[int], bytes]]) -> list[bytes] | None:
    """Source packets from (coefficients, payload) pairs, or None below rank k."""
    rows = [list(c) + list(p) for c, p in packets]
    rank = 0
    for col in range(k):
        piv = next((r for r in range(rank, len(rows)) if rows[r][col]), None)
        if piv is None:
            return None
        rows[rank], rows[piv] = rows[piv], rows[rank]
        inv = gf_inv(rows[rank][col])
        rows[rank] = [gf_mul(inv, v) for v in rows[rank]]
        for r in range(len(rows)):
            if r != rank and rows[r][col]:
                f = rows[r][col]
                rows[r] = [a ^ gf_mul(f, b) for a, b in zip(rows[r], rows[rank])]
        rank += 1
    return [bytes(rows[i][k:]) for i in range(k)]
