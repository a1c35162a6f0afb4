/* sha512.c - SHA-512 as FIPS 180-4 section 6.4 gives it.
 *
 * Built like sha256.c, small rather than fast: one loop of 80 rounds over a
 * 16-word rolling message schedule (128 bytes of stack, not the 640 of
 * W[0..79]), words assembled big-endian by shifts.  On the Cortex-M3 each
 * 64-bit operation is two or three 32-bit ones; the compiler does that. */
#include "tripatrol/sha512.h"

#include <string.h>

/* context.bytes of a context that may not be used until init */
#define SHA5_UNUSABLE UINT64_MAX

/* first 64 bits of the fractional parts of the cube roots of the first 80
 * primes (section 4.2.3) */
static const uint64_t sha5_k[80] = {
    UINT64_C(0x428A2F98D728AE22), UINT64_C(0x7137449123EF65CD), UINT64_C(0xB5C0FBCFEC4D3B2F),
    UINT64_C(0xE9B5DBA58189DBBC), UINT64_C(0x3956C25BF348B538), UINT64_C(0x59F111F1B605D019),
    UINT64_C(0x923F82A4AF194F9B), UINT64_C(0xAB1C5ED5DA6D8118), UINT64_C(0xD807AA98A3030242),
    UINT64_C(0x12835B0145706FBE), UINT64_C(0x243185BE4EE4B28C), UINT64_C(0x550C7DC3D5FFB4E2),
    UINT64_C(0x72BE5D74F27B896F), UINT64_C(0x80DEB1FE3B1696B1), UINT64_C(0x9BDC06A725C71235),
    UINT64_C(0xC19BF174CF692694), UINT64_C(0xE49B69C19EF14AD2), UINT64_C(0xEFBE4786384F25E3),
    UINT64_C(0x0FC19DC68B8CD5B5), UINT64_C(0x240CA1CC77AC9C65), UINT64_C(0x2DE92C6F592B0275),
    UINT64_C(0x4A7484AA6EA6E483), UINT64_C(0x5CB0A9DCBD41FBD4), UINT64_C(0x76F988DA831153B5),
    UINT64_C(0x983E5152EE66DFAB), UINT64_C(0xA831C66D2DB43210), UINT64_C(0xB00327C898FB213F),
    UINT64_C(0xBF597FC7BEEF0EE4), UINT64_C(0xC6E00BF33DA88FC2), UINT64_C(0xD5A79147930AA725),
    UINT64_C(0x06CA6351E003826F), UINT64_C(0x142929670A0E6E70), UINT64_C(0x27B70A8546D22FFC),
    UINT64_C(0x2E1B21385C26C926), UINT64_C(0x4D2C6DFC5AC42AED), UINT64_C(0x53380D139D95B3DF),
    UINT64_C(0x650A73548BAF63DE), UINT64_C(0x766A0ABB3C77B2A8), UINT64_C(0x81C2C92E47EDAEE6),
    UINT64_C(0x92722C851482353B), UINT64_C(0xA2BFE8A14CF10364), UINT64_C(0xA81A664BBC423001),
    UINT64_C(0xC24B8B70D0F89791), UINT64_C(0xC76C51A30654BE30), UINT64_C(0xD192E819D6EF5218),
    UINT64_C(0xD69906245565A910), UINT64_C(0xF40E35855771202A), UINT64_C(0x106AA07032BBD1B8),
    UINT64_C(0x19A4C116B8D2D0C8), UINT64_C(0x1E376C085141AB53), UINT64_C(0x2748774CDF8EEB99),
    UINT64_C(0x34B0BCB5E19B48A8), UINT64_C(0x391C0CB3C5C95A63), UINT64_C(0x4ED8AA4AE3418ACB),
    UINT64_C(0x5B9CCA4F7763E373), UINT64_C(0x682E6FF3D6B2B8A3), UINT64_C(0x748F82EE5DEFB2FC),
    UINT64_C(0x78A5636F43172F60), UINT64_C(0x84C87814A1F0AB72), UINT64_C(0x8CC702081A6439EC),
    UINT64_C(0x90BEFFFA23631E28), UINT64_C(0xA4506CEBDE82BDE9), UINT64_C(0xBEF9A3F7B2C67915),
    UINT64_C(0xC67178F2E372532B), UINT64_C(0xCA273ECEEA26619C), UINT64_C(0xD186B8C721C0C207),
    UINT64_C(0xEADA7DD6CDE0EB1E), UINT64_C(0xF57D4F7FEE6ED178), UINT64_C(0x06F067AA72176FBA),
    UINT64_C(0x0A637DC5A2C898A6), UINT64_C(0x113F9804BEF90DAE), UINT64_C(0x1B710B35131C471B),
    UINT64_C(0x28DB77F523047D84), UINT64_C(0x32CAAB7B40C72493), UINT64_C(0x3C9EBE0A15C9BEBC),
    UINT64_C(0x431D67C49C100D4C), UINT64_C(0x4CC5D4BECB3E42B6), UINT64_C(0x597F299CFC657E2A),
    UINT64_C(0x5FCB6FAB3AD6FAEC), UINT64_C(0x6C44198C4A475817),
};

/* the square roots of the first 8 primes, likewise (section 5.3.5) */
static const uint64_t sha5_h0[8] = {
    UINT64_C(0x6A09E667F3BCC908), UINT64_C(0xBB67AE8584CAA73B), UINT64_C(0x3C6EF372FE94F82B),
    UINT64_C(0xA54FF53A5F1D36F1), UINT64_C(0x510E527FADE682D1), UINT64_C(0x9B05688C2B3E6C1F),
    UINT64_C(0x1F83D9ABFB41BD6B), UINT64_C(0x5BE0CD19137E2179),
};

#define ROTR64(x, n) (((x) >> (n)) | ((x) << (64 - (n))))

static uint64_t sha5_load64(const uint8_t *p)
{
    uint64_t v = 0;
    unsigned i;
    for (i = 0; i < 8; i++)
        v = (v << 8) | p[i];
    return v;
}

static void sha5_store64(uint8_t *p, uint64_t v)
{
    unsigned i;
    for (i = 0; i < 8; i++)
        p[i] = (uint8_t)(v >> (56 - 8 * i));
}

/* one 128-byte block into the hash value (section 6.4.2).  The working
 * variables a..h stay where they are in s[] and the names move instead:
 * in round t, a is s[-t mod 8], b the next, and so on, so a round writes
 * two words (the new a and e) rather than shifting eight. */
static void sha5_block(uint64_t h[8], const uint8_t *p)
{
    uint64_t w[16], s[8];
    unsigned t, i;
#define SV(n) s[((n)-t) & 7u]
    memcpy(s, h, sizeof s);
    for (t = 0; t < 80; t++) {
        uint64_t x, t1, t2, a = SV(0), e = SV(4);
        if (t < 16) {
            x = sha5_load64(p + 8 * t);
        } else {
            /* W[t] = s1(W[t-2]) + W[t-7] + s0(W[t-15]) + W[t-16], mod 16 */
            uint64_t w2 = w[(t - 2) & 15u], w15 = w[(t - 15) & 15u];
            x = (ROTR64(w2, 19) ^ ROTR64(w2, 61) ^ (w2 >> 6)) + w[(t - 7) & 15u] +
                (ROTR64(w15, 1) ^ ROTR64(w15, 8) ^ (w15 >> 7)) + w[t & 15u];
        }
        w[t & 15u] = x;
        t1 = SV(7) + (ROTR64(e, 14) ^ ROTR64(e, 18) ^ ROTR64(e, 41)) +
             ((e & SV(5)) ^ (~e & SV(6))) + sha5_k[t] + x;
        t2 = (ROTR64(a, 28) ^ ROTR64(a, 34) ^ ROTR64(a, 39)) +
             ((a & SV(1)) ^ (a & SV(2)) ^ (SV(1) & SV(2)));
        SV(3) += t1;     /* the next round's e */
        SV(7) = t1 + t2; /* the next round's a */
    }
#undef SV
    /* 80 rounds turn the names a whole number of times: a is s[0] again */
    for (i = 0; i < 8; i++)
        h[i] += s[i];
}

void tp_sha512_init(tp_sha512_ctx *c)
{
    memcpy(c->h, sha5_h0, sizeof c->h);
    c->bytes = 0;
}

int tp_sha512_update(tp_sha512_ctx *c, const uint8_t *data, size_t n)
{
    size_t fill;
    if (c->bytes > TP_SHA512_MAX_BYTES)
        return -1;
    if ((uintmax_t)n > (uintmax_t)(TP_SHA512_MAX_BYTES - c->bytes)) {
        c->bytes = SHA5_UNUSABLE;
        return -1;
    }
    if (n == 0) /* data may be NULL: no arithmetic on it */
        return 0;
    fill = (size_t)(c->bytes % TP_SHA512_BLOCK);
    c->bytes += (uint64_t)n;
    if (fill) {
        size_t take = TP_SHA512_BLOCK - fill;
        if (take > n)
            take = n;
        memcpy(c->buf + fill, data, take);
        if (fill + take < TP_SHA512_BLOCK)
            return 0;
        sha5_block(c->h, c->buf);
        data += take;
        n -= take;
    }
    for (; n >= TP_SHA512_BLOCK; n -= TP_SHA512_BLOCK, data += TP_SHA512_BLOCK)
        sha5_block(c->h, data);
    if (n)
        memcpy(c->buf, data, n);
    return 0;
}

int tp_sha512_final(tp_sha512_ctx *c, uint8_t out[TP_SHA512_LEN])
{
    size_t fill;
    unsigned i;
    if (c->bytes > TP_SHA512_MAX_BYTES) {
        memset(out, 0, TP_SHA512_LEN);
        return -1;
    }
    /* section 5.1.2: a 1 bit, zeros, the length in bits as 128 bits */
    fill = (size_t)(c->bytes % TP_SHA512_BLOCK);
    c->buf[fill++] = 0x80u;
    if (fill > TP_SHA512_BLOCK - 16) {
        memset(c->buf + fill, 0, TP_SHA512_BLOCK - fill);
        sha5_block(c->h, c->buf);
        fill = 0;
    }
    memset(c->buf + fill, 0, TP_SHA512_BLOCK - 16 - fill);
    sha5_store64(c->buf + TP_SHA512_BLOCK - 16, c->bytes >> 61);
    sha5_store64(c->buf + TP_SHA512_BLOCK - 8, c->bytes << 3);
    sha5_block(c->h, c->buf);
    for (i = 0; i < 8; i++)
        sha5_store64(out + 8 * i, c->h[i]);
    c->bytes = SHA5_UNUSABLE;
    return 0;
}

int tp_sha512(const uint8_t *data, size_t n, uint8_t out[TP_SHA512_LEN])
{
    tp_sha512_ctx c;
    tp_sha512_init(&c);
    (void)tp_sha512_update(&c, data, n); /* a refusal leaves c unusable: final says so */
    return tp_sha512_final(&c, out);
}
