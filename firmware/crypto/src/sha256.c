/* sha256.c - SHA-256 as FIPS 180-4 section 6.2 gives it.
 *
 * Small rather than fast: one loop of 64 rounds over a 16-word rolling
 * message schedule (64 bytes of stack instead of the 256 of W[0..63]), the
 * words assembled big-endian by shifts, so the code runs unchanged on any
 * byte order. */
#include "tripatrol/sha256.h"

#include <string.h>

/* context.bytes of a context that may not be used until init (finished,
 * or grown past the limit) */
#define SHA_UNUSABLE UINT64_MAX

/* first 32 bits of the fractional parts of the cube roots of the first 64
 * primes (section 4.2.2) */
static const uint32_t sha_k[64] = {
    0x428A2F98u, 0x71374491u, 0xB5C0FBCFu, 0xE9B5DBA5u, 0x3956C25Bu, 0x59F111F1u, 0x923F82A4u,
    0xAB1C5ED5u, 0xD807AA98u, 0x12835B01u, 0x243185BEu, 0x550C7DC3u, 0x72BE5D74u, 0x80DEB1FEu,
    0x9BDC06A7u, 0xC19BF174u, 0xE49B69C1u, 0xEFBE4786u, 0x0FC19DC6u, 0x240CA1CCu, 0x2DE92C6Fu,
    0x4A7484AAu, 0x5CB0A9DCu, 0x76F988DAu, 0x983E5152u, 0xA831C66Du, 0xB00327C8u, 0xBF597FC7u,
    0xC6E00BF3u, 0xD5A79147u, 0x06CA6351u, 0x14292967u, 0x27B70A85u, 0x2E1B2138u, 0x4D2C6DFCu,
    0x53380D13u, 0x650A7354u, 0x766A0ABBu, 0x81C2C92Eu, 0x92722C85u, 0xA2BFE8A1u, 0xA81A664Bu,
    0xC24B8B70u, 0xC76C51A3u, 0xD192E819u, 0xD6990624u, 0xF40E3585u, 0x106AA070u, 0x19A4C116u,
    0x1E376C08u, 0x2748774Cu, 0x34B0BCB5u, 0x391C0CB3u, 0x4ED8AA4Au, 0x5B9CCA4Fu, 0x682E6FF3u,
    0x748F82EEu, 0x78A5636Fu, 0x84C87814u, 0x8CC70208u, 0x90BEFFFAu, 0xA4506CEBu, 0xBEF9A3F7u,
    0xC67178F2u,
};

/* the square roots of the first 8 primes, likewise (section 5.3.3) */
static const uint32_t sha_h0[8] = {
    0x6A09E667u, 0xBB67AE85u, 0x3C6EF372u, 0xA54FF53Au,
    0x510E527Fu, 0x9B05688Cu, 0x1F83D9ABu, 0x5BE0CD19u,
};

#define ROTR(x, n) (((x) >> (n)) | ((x) << (32 - (n))))

static uint32_t sha_load32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

/* one 64-byte block into the hash value (section 6.2.2) */
static void sha_block(uint32_t h[8], const uint8_t *p)
{
    uint32_t w[16];
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], k = h[7];
    unsigned t;
    for (t = 0; t < 64; t++) {
        uint32_t x, t1, t2;
        if (t < 16) {
            x = sha_load32(p + 4 * t);
        } else {
            /* W[t] = s1(W[t-2]) + W[t-7] + s0(W[t-15]) + W[t-16], mod 16 */
            uint32_t w2 = w[(t - 2) & 15u], w15 = w[(t - 15) & 15u];
            x = (ROTR(w2, 17) ^ ROTR(w2, 19) ^ (w2 >> 10)) + w[(t - 7) & 15u] +
                (ROTR(w15, 7) ^ ROTR(w15, 18) ^ (w15 >> 3)) + w[t & 15u];
        }
        w[t & 15u] = x;
        t1 = k + (ROTR(e, 6) ^ ROTR(e, 11) ^ ROTR(e, 25)) + ((e & f) ^ (~e & g)) + sha_k[t] + x;
        t2 = (ROTR(a, 2) ^ ROTR(a, 13) ^ ROTR(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
        k = g;
        g = f;
        f = e;
        e = d + t1;
        d = c;
        c = b;
        b = a;
        a = t1 + t2;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
    h[4] += e;
    h[5] += f;
    h[6] += g;
    h[7] += k;
}

void tp_sha256_init(tp_sha256_ctx *c)
{
    memcpy(c->h, sha_h0, sizeof c->h);
    c->bytes = 0;
}

int tp_sha256_update(tp_sha256_ctx *c, const uint8_t *data, size_t n)
{
    size_t fill;
    if (c->bytes > TP_SHA256_MAX_BYTES)
        return -1;
    /* (uintmax_t: a size_t is never cut, whatever its width) */
    if ((uintmax_t)n > (uintmax_t)(TP_SHA256_MAX_BYTES - c->bytes)) {
        c->bytes = SHA_UNUSABLE;
        return -1;
    }
    if (n == 0) /* data may be NULL: no arithmetic on it */
        return 0;
    fill = (size_t)(c->bytes % TP_SHA256_BLOCK);
    c->bytes += (uint64_t)n;
    if (fill) {
        size_t take = TP_SHA256_BLOCK - fill;
        if (take > n)
            take = n;
        memcpy(c->buf + fill, data, take);
        if (fill + take < TP_SHA256_BLOCK)
            return 0;
        sha_block(c->h, c->buf);
        data += take;
        n -= take;
    }
    for (; n >= TP_SHA256_BLOCK; n -= TP_SHA256_BLOCK, data += TP_SHA256_BLOCK)
        sha_block(c->h, data);
    if (n)
        memcpy(c->buf, data, n);
    return 0;
}

int tp_sha256_final(tp_sha256_ctx *c, uint8_t out[TP_SHA256_LEN])
{
    uint64_t bits;
    size_t fill;
    unsigned i;
    if (c->bytes > TP_SHA256_MAX_BYTES) {
        memset(out, 0, TP_SHA256_LEN);
        return -1;
    }
    /* section 5.1.1: a 1 bit, zeros, the length in bits as 64 bits */
    bits = c->bytes << 3;
    fill = (size_t)(c->bytes % TP_SHA256_BLOCK);
    c->buf[fill++] = 0x80u;
    if (fill > TP_SHA256_BLOCK - 8) {
        memset(c->buf + fill, 0, TP_SHA256_BLOCK - fill);
        sha_block(c->h, c->buf);
        fill = 0;
    }
    memset(c->buf + fill, 0, TP_SHA256_BLOCK - 8 - fill);
    for (i = 0; i < 8; i++)
        c->buf[TP_SHA256_BLOCK - 1 - i] = (uint8_t)(bits >> (8 * i));
    sha_block(c->h, c->buf);
    for (i = 0; i < 8; i++) {
        out[4 * i] = (uint8_t)(c->h[i] >> 24);
        out[4 * i + 1] = (uint8_t)(c->h[i] >> 16);
        out[4 * i + 2] = (uint8_t)(c->h[i] >> 8);
        out[4 * i + 3] = (uint8_t)c->h[i];
    }
    /* an HMAC's contexts hold what the key makes: leave none of it (through
     * volatile, which the compiler may not drop even for a dying context) */
    {
        volatile uint8_t *v = (volatile uint8_t *)c;
        size_t n = sizeof *c;
        while (n--)
            *v++ = 0;
    }
    c->bytes = SHA_UNUSABLE;
    return 0;
}

int tp_sha256(const uint8_t *data, size_t n, uint8_t out[TP_SHA256_LEN])
{
    tp_sha256_ctx c;
    tp_sha256_init(&c);
    (void)tp_sha256_update(&c, data, n); /* a refusal leaves c unusable: final says so */
    return tp_sha256_final(&c, out);
}
