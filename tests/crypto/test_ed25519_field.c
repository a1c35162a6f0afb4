/* test_ed25519_field.c - the inside of ed25519.c (included here, so its
 * static functions are in reach): the field's word arithmetic at the edges
 * random inputs never reach (values in [p, 2^256), carries and borrows that
 * run through every word, the reduction to [0, p)), inverses and square
 * roots, the scalar reduction mod L, and the point formulas against each
 * other.  Linked with sha512.c only (mk/crypto.mk). */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "../../firmware/crypto/src/ed25519.c"

/* p = 2^255 - 19 plus a small signed offset, as words */
static void p_plus(ed_fe r, int off)
{
    ed_fe w = {0};
    unsigned i;
    for (i = 0; i < 8; i++)
        r[i] = 0xFFFFFFFFu;
    r[7] = 0x7FFFFFFFu;
    r[0] = 0xFFFFFFEDu; /* p */
    if (off >= 0) {
        w[0] = (uint32_t)off;
        (void)ed_add8(r, r, w);
    } else {
        w[0] = (uint32_t)-off;
        (void)ed_sub8(r, r, w);
    }
}

static void small(ed_fe r, uint32_t v)
{
    memset(r, 0, sizeof(ed_fe));
    r[0] = v;
}

static void ones(ed_fe r)
{
    memset(r, 0xFF, sizeof(ed_fe));
}

/* canon(a) == v, v < 2^32 */
static int canon_is(const ed_fe a, uint32_t v)
{
    ed_fe r, w;
    fe_canon(r, a);
    small(w, v);
    return memcmp(r, w, sizeof r) == 0;
}

static int canon_is_p_plus(const ed_fe a, int off)
{
    ed_fe r, w;
    fe_canon(r, a);
    p_plus(w, off);
    return memcmp(r, w, sizeof r) == 0;
}

static void test_reduction_at_the_edges(void)
{
    ed_fe a;
    p_plus(a, 0);
    CHECK(canon_is(a, 0));
    p_plus(a, -1);
    CHECK(canon_is_p_plus(a, -1)); /* p - 1 stays */
    p_plus(a, 18);
    CHECK(canon_is(a, 18));        /* 2^255 - 1 */
    p_plus(a, 19);
    CHECK(canon_is(a, 19));        /* 2^255 */
    ones(a);
    CHECK(canon_is(a, 37));        /* 2^256 - 1 = 2^256 - 38 + 37 = 2p + 37 */
    ones(a);
    a[0] = 0xFFFFFFDAu;            /* 2^256 - 38 = 2p */
    CHECK(canon_is(a, 0));
    a[0] = 0xFFFFFFD9u;            /* 2p - 1 */
    CHECK(canon_is_p_plus(a, -1));
    small(a, 0);
    CHECK(canon_is(a, 0) && fe_iszero(a));
    p_plus(a, 0);
    CHECK(fe_iszero(a));
    ones(a);
    CHECK(!fe_iszero(a));
}

static void test_carries_and_borrows_through_every_word(void)
{
    ed_fe a, b, r;
    ones(a);
    ones(b);
    fe_add(r, a, b);               /* 2 (2^256 - 1) = 74 */
    CHECK(canon_is(r, 74));
    small(a, 0);
    fe_sub(r, a, b);               /* -37 */
    CHECK(canon_is_p_plus(r, -37));
    small(b, 1);
    fe_sub(r, a, b);
    CHECK(canon_is_p_plus(r, -1));
    small(a, 1);
    ones(b);
    fe_sub(r, a, b);               /* 1 - 37: the borrow, then 38 more */
    CHECK(canon_is_p_plus(r, -36));
    small(a, 10);                  /* 10 - (2^256 - 1): the wrapped result 11 is below 38 */
    fe_sub(r, a, b);
    CHECK(canon_is_p_plus(r, -27));
    ones(a);
    ones(b);
    fe_mul(r, a, b);               /* 37^2 */
    CHECK(canon_is(r, 1369));
    p_plus(a, -1);
    fe_mul(r, a, a);               /* (-1)^2 */
    CHECK(canon_is(r, 1));
    p_plus(b, 0);
    fe_mul(r, a, b);               /* anything times p */
    CHECK(canon_is(r, 0));
    small(a, 0);
    fe_neg(r, a);
    CHECK(canon_is(r, 0));
}

/* z * (1/z) = 1 and the square roots of the decoding, over a spread of
 * values (a xorshift walk, and the edges) */
static void test_inverses(void)
{
    ed_fe z, zi, r;
    uint32_t x = 88172645u;
    int k, bad = 0;
    for (k = 0; k < 60; k++) {
        unsigned i;
        for (i = 0; i < 8; i++) {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            z[i] = x;
        }
        if (k == 0)
            small(z, 1);
        if (k == 1)
            p_plus(z, -1);
        if (k == 2)
            ones(z);
        if (k == 3)
            small(z, 2);
        if (fe_iszero(z))
            continue;
        fe_inv(zi, z);
        fe_mul(r, z, zi);
        bad += !canon_is(r, 1);
    }
    CHECK_EQ(bad, 0);
    /* sqrt(-1)^2 = -1 */
    fe_sq(r, ed_sqrtm1);
    CHECK(canon_is_p_plus(r, -1));
}

/* B decodes to the x the constants hold; its encoding comes back */
static void test_the_base_point(void)
{
    static const uint8_t b_enc[32] = {
        0x58, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66,
        0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66, 0x66};
    ed_pt b, t, q;
    uint8_t s[32];
    CHECK_EQ(ed_decode(&b, b_enc), 1);
    CHECK(fe_eq(b.x, ed_b.x)); /* (as an element: it may be x + p) */
    ed_encode(s, &b);
    CHECK(memcmp(s, b_enc, 32) == 0);
    /* the formulas agree: 2B by doubling and by addition; B + (-B) = 0 */
    ed_dbl(&t, &b);
    ed_add(&q, &b, &b);
    ed_encode(s, &t);
    {
        uint8_t s2[32];
        ed_encode(s2, &q);
        CHECK(memcmp(s, s2, 32) == 0);
    }
    q = b;
    fe_neg(q.x, q.x);
    fe_neg(q.t, q.t);
    ed_add(&t, &b, &q);
    CHECK(fe_iszero(t.x) && fe_eq(t.y, t.z));
    /* [8]B is not the identity: B is a good key */
    CHECK_EQ(ed_pubkey(&q, b_enc, &t), 1);
}

/* ed_decode's own rules (RFC 8032 5.1.3), apart from the small-order one
 * ed_pubkey adds, which would hide some of them: x = 0 comes only with
 * the identity and the point of order 2. */
static void test_decoding_rules(void)
{
    uint8_t s[32];
    ed_pt q, tmp;
    memset(s, 0, sizeof s);
    s[0] = 1;                       /* (0, 1) */
    CHECK_EQ(ed_decode(&q, s), 1);
    CHECK(fe_iszero(q.x));
    s[31] = 0x80;                   /* x = 0 with the sign bit */
    CHECK_EQ(ed_decode(&q, s), 0);
    memset(s, 0xFF, sizeof s);
    s[0] = 0xEC;
    s[31] = 0x7F;                   /* (0, -1) */
    CHECK_EQ(ed_decode(&q, s), 1);
    s[31] = 0xFF;
    CHECK_EQ(ed_decode(&q, s), 0);
    s[0] = 0xEE;
    s[31] = 0x7F;                   /* y = p + 1: the identity, not canonical */
    CHECK_EQ(ed_decode(&q, s), 0);
    s[0] = 0xF0;                    /* y = p + 3 (y = 3 is on the curve) */
    CHECK_EQ(ed_decode(&q, s), 0);
    memset(s, 0, sizeof s);
    s[0] = 3;
    CHECK_EQ(ed_decode(&q, s), 1);
    s[31] = 0x80;
    CHECK_EQ(ed_decode(&q, s), 1);
    CHECK_EQ(ed_pubkey(&q, s, &tmp), 1); /* and not of small order */
    s[0] = 2;                       /* y = 2: not on the curve */
    CHECK_EQ(ed_decode(&q, s), 0);
}

static void le32(uint8_t *out, const char *hex)
{
    unsigned i;
    for (i = 0; i < 32; i++) {
        unsigned v;
        sscanf(hex + 2 * i, "%2x", &v);
        out[i] = (uint8_t)v;
    }
}

/* h mod L for 64-byte h, against Python's integers */
static void test_scalar_reduction(void)
{
    uint8_t h[64], want[32], got[32];
    uint32_t r[8];
    unsigned i;
    memset(h, 0xFF, sizeof h); /* 2^512 - 1 */
    sc_reduce(r, h);
    for (i = 0; i < 32; i++)
        got[i] = (uint8_t)(r[i / 4] >> (8 * (i % 4)));
    le32(want, "000f9c44e31106a447938568a71b0ed065bef517d273ecce3d9a307c1b419903");
    CHECK(memcmp(got, want, 32) == 0);
    memset(h, 0, sizeof h); /* 2^256 */
    h[32] = 1;
    sc_reduce(r, h);
    for (i = 0; i < 32; i++)
        got[i] = (uint8_t)(r[i / 4] >> (8 * (i % 4)));
    le32(want, "1d95988d7431ecd670cf7d73f45befc6feffffffffffffffffffffffffffff0f");
    CHECK(memcmp(got, want, 32) == 0);
    memset(h, 0, sizeof h); /* L itself, and L - 1 */
    le32(h, "edd3f55c1a631258d69cf7a2def9de1400000000000000000000000000000010");
    sc_reduce(r, h);
    for (i = 0; i < 8; i++)
        CHECK_EQ(r[i], 0);
    h[0]--;
    sc_reduce(r, h);
    CHECK_EQ(r[0], 0x5CF5D3ECu);
    CHECK_EQ(r[7], 0x10000000u);
    /* S < L: L - 1 passes, L does not */
    CHECK_EQ(sc_sub_l(r), 0);
    r[0]++;
    CHECK_EQ(sc_sub_l(r), 1);
    for (i = 0; i < 8; i++)
        CHECK_EQ(r[i], 0);
}

int main(void)
{
    RUN(test_reduction_at_the_edges);
    RUN(test_carries_and_borrows_through_every_word);
    RUN(test_inverses);
    RUN(test_the_base_point);
    RUN(test_decoding_rules);
    RUN(test_scalar_reduction);
    return check_report("test_ed25519_field");
}
