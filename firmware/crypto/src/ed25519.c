/* ed25519.c - Ed25519 verification, written from RFC 8032 (sections 5.1.3
 * decoding, 5.1.4 point addition, 5.1.7 verification).
 *
 * Field elements mod p = 2^255 - 19 are eight 32-bit words, little-endian,
 * holding any value below 2^256 that is congruent to the element (reduced
 * to [0, p) only to be compared or encoded): a product is 64 32x32->64
 * multiplies (the Cortex-M3's UMULL/UMLAL) in short loops, and since
 * 2^256 = 38 (mod p) its high half folds onto the low one with one more
 * multiply per word.  Loops rather than unrolled code, and the same few
 * word routines for the field and the scalars, keep the code small; the
 * time goes into fe_mul.
 *
 * Nothing here is constant time, and need not be: a verifier holds no
 * secret.  Points are in extended coordinates (X:Y:Z:T), x = X/Z, y = Y/Z,
 * xy = T/Z, with the RFC's formulas, complete on this curve (no special
 * case for doubling or the identity). */
#include "tripatrol/ed25519.h"

#include <string.h>

/* The verification's big frames (the hash's, the points', the encoding's)
 * are kept apart, so that the deepest stack is one of them, not their sum. */
#if defined(__GNUC__)
#define ED_NOINLINE __attribute__((noinline))
#else
#define ED_NOINLINE
#endif

typedef uint32_t ed_fe[8];

typedef struct ed_pt {
    ed_fe x, y, z, t;
} ed_pt;

/* d = -121665/121666 and sqrt(-1) = 2^((p-1)/4), mod p */
static const uint32_t ed_d[8] = {0x135978A3u, 0x75EB4DCAu, 0x4141D8ABu, 0x00700A4Du,
                                 0x7779E898u, 0x8CC74079u, 0x2B6FFE73u, 0x52036CEEu};
static const uint32_t ed_sqrtm1[8] = {0x4A0EA0B0u, 0xC4EE1B27u, 0xAD2FE478u, 0x2F431806u,
                                      0x3DFBD7A7u, 0x2B4D0099u, 0x4FC1DF0Bu, 0x2B832480u};
/* the group order L = 2^252 + 27742317777372353535851937790883648493 */
static const uint32_t ed_l[8] = {0x5CF5D3EDu, 0x5812631Au, 0xA2F79CD6u, 0x14DEF9DEu,
                                 0x00000000u, 0x00000000u, 0x00000000u, 0x10000000u};
/* ---- eight-word numbers ---------------------------------------------------- */

/* r = a + b; the carry out of the top word */
static uint32_t ed_add8(uint32_t r[8], const uint32_t a[8], const uint32_t b[8])
{
    uint64_t c = 0;
    unsigned i;
    for (i = 0; i < 8; i++) {
        c += (uint64_t)a[i] + b[i];
        r[i] = (uint32_t)c;
        c >>= 32;
    }
    return (uint32_t)c;
}

/* r = a - b; the borrow out of the top word */
static uint32_t ed_sub8(uint32_t r[8], const uint32_t a[8], const uint32_t b[8])
{
    uint32_t borrow = 0;
    unsigned i;
    for (i = 0; i < 8; i++) {
        uint64_t d = (uint64_t)a[i] - b[i] - borrow;
        r[i] = (uint32_t)d;
        borrow = (uint32_t)(d >> 63);
    }
    return borrow;
}

static void ed_load8(uint32_t r[8], const uint8_t s[32])
{
    unsigned i;
    for (i = 0; i < 8; i++)
        r[i] = (uint32_t)s[4 * i] | (uint32_t)s[4 * i + 1] << 8 | (uint32_t)s[4 * i + 2] << 16 |
               (uint32_t)s[4 * i + 3] << 24;
}

/* ---- the field ---------------------------------------------------------------- */

/* r + c * 2^256, folded: 2^256 = 38 (mod p); c < 2^26.  The carry of
 * 38c seldom runs past a word or two: stop where it ends. */
static void fe_fold(ed_fe r, uint32_t c)
{
    while (c) {
        uint64_t s = (uint64_t)38u * c;
        unsigned i;
        for (i = 0; i < 8 && s; i++) {
            s += r[i];
            r[i] = (uint32_t)s;
            s >>= 32;
        }
        c = (uint32_t)s; /* a carry out of the top word: 2^256 again */
    }
}

static void fe_add(ed_fe r, const ed_fe a, const ed_fe b)
{
    fe_fold(r, ed_add8(r, a, b));
}

/* a borrow left a - b + 2^256, which is 38 too many (mod p): take 38
 * off, as far as its borrow runs (again if it runs out of the top) */
static void fe_sub(ed_fe r, const ed_fe a, const ed_fe b)
{
    uint32_t borrow = ed_sub8(r, a, b);
    while (borrow) {
        uint32_t take = 38u;
        unsigned i;
        for (i = 0; i < 8 && take; i++) {
            uint32_t x = r[i];
            r[i] = x - take;
            take = x < take;
        }
        borrow = take;
    }
}

static void fe_neg(ed_fe r, const ed_fe a)
{
    ed_fe zero = {0};
    fe_sub(r, zero, a);
}

/* r = a b; r may be a or b.  Rows of a[i] b[j] + t + carry, each below
 * 2^64 exactly ((2^32-1)^2 + 2 (2^32-1) = 2^64 - 1).  The first row has
 * no t to add: its own loop spares zeroing t (a memset was a quarter of
 * the time). */
static void fe_mul(ed_fe r, const ed_fe a, const ed_fe b)
{
    uint32_t t[16];
    uint64_t c = 0;
    unsigned i, j;
    for (j = 0; j < 8; j++) {
        c += (uint64_t)a[0] * b[j];
        t[j] = (uint32_t)c;
        c >>= 32;
    }
    t[8] = (uint32_t)c;
    for (i = 1; i < 8; i++) {
        c = 0;
        for (j = 0; j < 8; j++) {
            c += (uint64_t)a[i] * b[j] + t[i + j];
            t[i + j] = (uint32_t)c;
            c >>= 32;
        }
        t[i + 8] = (uint32_t)c;
    }
    c = 0;
    for (i = 0; i < 8; i++) {
        c += (uint64_t)t[i + 8] * 38u + t[i];
        r[i] = (uint32_t)c;
        c >>= 32;
    }
    fe_fold(r, (uint32_t)c);
}

static void fe_sq(ed_fe r, const ed_fe a)
{
    fe_mul(r, a, a);
}

/* r = a^(2^n) b; r may be a or b */
static void fe_sqmul(ed_fe r, const ed_fe a, unsigned n, const ed_fe b)
{
    ed_fe t;
    memcpy(t, a, sizeof t);
    while (n--)
        fe_sq(t, t);
    fe_mul(r, t, b);
}

/* r = z^((p-5)/8) = z^(2^252 - 3), through z^(2^k - 1) for k = 2, 4, 5,
 * 10, 20, 40, 50, 100, 200, 250: 251 squarings and 11 multiplications */
static void fe_pow2523(ed_fe r, const ed_fe z)
{
    ed_fe t, t10, t50;
    fe_sqmul(t, z, 1, z);
    fe_sqmul(t, t, 2, t);
    fe_sqmul(t, t, 1, z);
    fe_sqmul(t10, t, 5, t);
    fe_sqmul(t, t10, 10, t10);
    fe_sqmul(t, t, 20, t);
    fe_sqmul(t50, t, 10, t10);
    fe_sqmul(t, t50, 50, t50);
    fe_sqmul(t, t, 100, t);
    fe_sqmul(t, t, 50, t50);
    fe_sqmul(r, t, 2, z);
}

/* r = 1/z = z^(p-2) = (z^(2^252 - 3))^8 z^3; r must not be z */
static void fe_inv(ed_fe r, const ed_fe z)
{
    fe_pow2523(r, z);
    fe_sqmul(r, r, 3, z);
    fe_sqmul(r, z, 1, r);
}

/* r = a mod p, in [0, p): bit 255 is 19 (mod p), twice, then p off if r >= p */
static void fe_canon(ed_fe r, const ed_fe a)
{
    ed_fe w = {0}, t;
    unsigned i;
    memcpy(r, a, sizeof t);
    for (i = 0; i < 2; i++) {
        w[0] = 19u * (r[7] >> 31);
        r[7] &= 0x7FFFFFFFu;
        (void)ed_add8(r, r, w);
    }
    w[0] = 19u;
    (void)ed_add8(t, r, w);
    if (t[7] >> 31) {
        t[7] &= 0x7FFFFFFFu;
        memcpy(r, t, sizeof t);
    }
}

static int fe_iszero(const ed_fe a)
{
    ed_fe r;
    uint32_t any = 0;
    unsigned i;
    fe_canon(r, a);
    for (i = 0; i < 8; i++)
        any |= r[i];
    return any == 0;
}

static int fe_eq(const ed_fe a, const ed_fe b)
{
    ed_fe d;
    fe_sub(d, a, b);
    return fe_iszero(d);
}

/* ---- points ----------------------------------------------------------------- */

/* r = p + q (RFC 8032 5.1.4, complete); r may be p or q */
static void ed_add(ed_pt *r, const ed_pt *p, const ed_pt *q)
{
    ed_fe a, b, c, d, e;
    fe_sub(a, p->y, p->x);
    fe_sub(e, q->y, q->x);
    fe_mul(a, a, e); /* A = (Y1-X1)(Y2-X2) */
    fe_add(b, p->y, p->x);
    fe_add(e, q->y, q->x);
    fe_mul(b, b, e); /* B = (Y1+X1)(Y2+X2) */
    fe_mul(c, p->t, q->t);
    fe_mul(c, c, ed_d);
    fe_add(c, c, c); /* C = T1 2d T2 (d doubled: a constant 2d costs 32 bytes) */
    fe_mul(d, p->z, q->z);
    fe_add(d, d, d); /* D = 2 Z1 Z2 */
    fe_sub(e, b, a); /* E = B - A */
    fe_add(b, b, a); /* H = B + A */
    fe_sub(a, d, c); /* F = D - C */
    fe_add(d, d, c); /* G = D + C */
    fe_mul(r->x, e, a);
    fe_mul(r->y, d, b);
    fe_mul(r->t, e, b);
    fe_mul(r->z, a, d);
}

/* r = 2p (RFC 8032 5.1.4's doubling: 4 squarings, 4 multiplications); r may be p */
static void ed_dbl(ed_pt *r, const ed_pt *p)
{
    ed_fe a, b, c, e, h;
    fe_sq(a, p->x); /* A = X1^2 */
    fe_sq(b, p->y); /* B = Y1^2 */
    fe_sq(c, p->z);
    fe_add(c, c, c); /* C = 2 Z1^2 */
    fe_add(e, p->x, p->y);
    fe_sq(e, e);
    fe_add(h, a, b); /* H = A + B */
    fe_sub(e, h, e); /* E = H - (X1+Y1)^2 */
    fe_sub(a, a, b); /* G = A - B */
    fe_add(c, c, a); /* F = C + G */
    fe_mul(r->x, e, c);
    fe_mul(r->y, a, h);
    fe_mul(r->t, e, h);
    fe_mul(r->z, c, a);
}

/* A point from its encoding (RFC 8032 5.1.3): 1, or 0 when y >= p, when
 * (y^2 - 1)/(d y^2 + 1) has no square root (not on the curve), or when
 * x = 0 and the sign bit is set. */
static int ed_decode(ed_pt *p, const uint8_t s[32])
{
    ed_fe u, v, w, t;
    uint32_t sign = s[31] >> 7;
    ed_load8(p->y, s);
    p->y[7] &= 0x7FFFFFFFu;
    fe_canon(t, p->y);
    if (memcmp(t, p->y, sizeof t) != 0)
        return 0; /* y >= p */
    memset(p->z, 0, sizeof p->z);
    p->z[0] = 1;
    fe_sq(u, p->y);
    fe_mul(v, u, ed_d);
    fe_sub(u, u, p->z); /* u = y^2 - 1 */
    fe_add(v, v, p->z); /* v = d y^2 + 1 */
    fe_sq(w, v);
    fe_mul(w, w, v); /* v^3 */
    fe_sq(t, w);
    fe_mul(t, t, v);
    fe_mul(t, t, u); /* u v^7 */
    fe_pow2523(t, t);
    fe_mul(t, t, w);
    fe_mul(p->x, t, u); /* x = u v^3 (u v^7)^((p-5)/8) */
    fe_sq(w, p->x);
    fe_mul(w, w, v); /* v x^2: u, -u, or no root */
    if (!fe_eq(w, u)) {
        fe_add(w, w, u);
        if (!fe_iszero(w))
            return 0;
        fe_mul(p->x, p->x, ed_sqrtm1);
    }
    fe_canon(p->x, p->x);
    if ((p->x[0] & 1u) != sign) {
        if (fe_iszero(p->x))
            return 0; /* x = 0 has no negative */
        fe_neg(p->x, p->x);
    }
    fe_mul(p->t, p->x, p->y);
    return 1;
}

/* the canonical encoding: y, with the low bit of x in bit 255 */
static ED_NOINLINE void ed_encode(uint8_t s[32], const ed_pt *p)
{
    ed_fe zi, x, y;
    unsigned i;
    fe_inv(zi, p->z);
    fe_mul(x, p->x, zi);
    fe_mul(y, p->y, zi);
    fe_canon(x, x);
    fe_canon(y, y);
    for (i = 0; i < 32; i++)
        s[i] = (uint8_t)(y[i / 4] >> (8 * (i % 4)));
    s[31] |= (uint8_t)((x[0] & 1u) << 7);
}

/* A public key into *a: 1 when it decodes and [8]A is not the identity
 * (x = 0 after three doublings: [8]A = (0, -1) would make A of order 16,
 * which no point of this curve has).  *tmp is scratch. */
static int ed_pubkey(ed_pt *a, const uint8_t pub[32], ed_pt *tmp)
{
    if (!ed_decode(a, pub))
        return 0;
    ed_dbl(tmp, a);
    ed_dbl(tmp, tmp);
    ed_dbl(tmp, tmp);
    return !fe_iszero(tmp->x);
}

/* ---- scalars mod L -------------------------------------------------------------- */

/* r -= L when r >= L; whether it was */
static int sc_sub_l(uint32_t r[8])
{
    uint32_t d[8];
    if (ed_sub8(d, r, ed_l))
        return 0;
    memcpy(r, d, sizeof d);
    return 1;
}

/* r = the 64-byte little-endian h mod L, a bit at a time from the top:
 * r < L before each step, so 2r + 1 < 2L needs one subtraction at most */
static void sc_reduce(uint32_t r[8], const uint8_t h[64])
{
    int i;
    memset(r, 0, 8 * sizeof r[0]);
    for (i = 511; i >= 0; i--) {
        uint32_t in = (h[i >> 3] >> (i & 7)) & 1u;
        unsigned j;
        for (j = 0; j < 8; j++) {
            uint32_t out = r[j] >> 31;
            r[j] = r[j] << 1 | in;
            in = out;
        }
        (void)sc_sub_l(r);
    }
}

static unsigned sc_bit(const uint32_t s[8], unsigned i)
{
    return (s[i >> 5] >> (i & 31u)) & 1u;
}

/* ---- verification -------------------------------------------------------------- */

/* the base point B (y = 4/5, x the even root) in extended coordinates:
 * z = 1, t = xy; a constant, so that no frame holds it */
static const ed_pt ed_b = {{0x8F25D51Au, 0xC9562D60u, 0x9525A7B2u, 0x692CC760u, 0xFDD6DC5Cu,
                            0xC0A4E231u, 0xCD6E53FEu, 0x216936D3u},
                           {0x66666658u, 0x66666666u, 0x66666666u, 0x66666666u, 0x66666666u,
                            0x66666666u, 0x66666666u, 0x66666666u},
                           {1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u},
                           {0xA5B7DDA3u, 0x6DDE8AB3u, 0x775152F5u, 0x20F09F80u, 0x64ABE37Du,
                            0x66EA4E8Eu, 0xD78B7665u, 0x67875F0Fu}};

/* S below L: checked before anything is hashed (sc_sub_l: S >= L) */
static int ed_s_canonical(const uint8_t sig[TP_ED25519_SIG_LEN])
{
    uint32_t s[8];
    ed_load8(s, sig + 32);
    return !sc_sub_l(s);
}

/* k = SHA-512(R || A || M) mod L from the hash that has taken them: 1, or
 * 0 when the hash refused the message.  A frame of its own: the digest and
 * SHA-512's block schedule are gone before the points need the stack. */
static ED_NOINLINE int ed_hash_k(tp_sha512_ctx *h, uint32_t k[8])
{
    uint8_t d[TP_SHA512_LEN];
    if (tp_sha512_final(h, d) != 0)
        return 0;
    sc_reduce(k, d);
    return 1;
}

/* [S]B - [k]A by Straus's method, one bit of each at a time from bit 252
 * (both are below L < 2^253): a doubling per bit and an addition of B, -A
 * or B - A where either bit is set; encoded and compared with R.  1 when
 * S < L, A is a key worth trusting and the encoding is R's bytes. */
static ED_NOINLINE int ed_check(const uint8_t sig[TP_ED25519_SIG_LEN],
                                const uint8_t pub[TP_ED25519_PUB_LEN], const uint32_t k[8])
{
    uint32_t s[8];
    ed_pt tab[2], q; /* -A and B - A (B is ed_b), the sum */
    int i;
    ed_load8(s, sig + 32);
    if (sc_sub_l(s))
        return 0; /* S >= L (the callers checked it first) */
    if (!ed_pubkey(&tab[0], pub, &q))
        return 0;
    fe_neg(tab[0].x, tab[0].x);
    fe_neg(tab[0].t, tab[0].t);      /* -A */
    ed_add(&tab[1], &ed_b, &tab[0]); /* B - A */
    memset(&q, 0, sizeof q);
    q.y[0] = q.z[0] = 1; /* the identity */
    for (i = 252; i >= 0; i--) {
        unsigned idx = sc_bit(s, (unsigned)i) | sc_bit(k, (unsigned)i) << 1;
        ed_dbl(&q, &q);
        if (idx)
            ed_add(&q, &q, idx == 1 ? &ed_b : &tab[idx - 2]);
    }
    {
        uint8_t r[32];
        ed_encode(r, &q);
        return memcmp(r, sig, 32) == 0;
    }
}

void tp_ed25519_verify_init(tp_ed25519_ctx *v, const uint8_t sig[TP_ED25519_SIG_LEN],
                            const uint8_t pub[TP_ED25519_PUB_LEN])
{
    memcpy(v->sig, sig, TP_ED25519_SIG_LEN);
    memcpy(v->pub, pub, TP_ED25519_PUB_LEN);
    tp_sha512_init(&v->h);
    (void)tp_sha512_update(&v->h, v->sig, 32);
    (void)tp_sha512_update(&v->h, v->pub, TP_ED25519_PUB_LEN);
}

void tp_ed25519_verify_update(tp_ed25519_ctx *v, const uint8_t *msg, size_t n)
{
    (void)tp_sha512_update(&v->h, msg, n); /* a refusal makes final fail */
}

int tp_ed25519_verify_final(tp_ed25519_ctx *v)
{
    uint32_t k[8];
    return ed_s_canonical(v->sig) && ed_hash_k(&v->h, k) && ed_check(v->sig, v->pub, k);
}

/* k for a message in one piece, the hash's context in this frame alone */
static ED_NOINLINE int ed_hash_msg(const uint8_t sig[TP_ED25519_SIG_LEN], const uint8_t *msg,
                                   size_t len, const uint8_t pub[TP_ED25519_PUB_LEN], uint32_t k[8])
{
    tp_sha512_ctx h;
    tp_sha512_init(&h);
    if (tp_sha512_update(&h, sig, 32) != 0 || tp_sha512_update(&h, pub, TP_ED25519_PUB_LEN) != 0 ||
        tp_sha512_update(&h, msg, len) != 0)
        return 0;
    return ed_hash_k(&h, k);
}

int tp_ed25519_verify(const uint8_t sig[TP_ED25519_SIG_LEN], const uint8_t *msg, size_t len,
                      const uint8_t pub[TP_ED25519_PUB_LEN])
{
    uint32_t k[8];
    return ed_s_canonical(sig) && ed_hash_msg(sig, msg, len, pub, k) && ed_check(sig, pub, k);
}

int tp_ed25519_pubkey_ok(const uint8_t pub[TP_ED25519_PUB_LEN])
{
    ed_pt a, tmp;
    return ed_pubkey(&a, pub, &tmp);
}
