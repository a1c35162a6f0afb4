/* ed25519_sign.c - Ed25519 signing for the host tests (ed25519_sign.h).
 *
 * It stands on the verifier's own field and point code (white-box, as
 * test_ed25519_field.c does: ed25519.c is included, its public functions
 * renamed so that they do not clash with the real ones the tests link)
 * and adds what signing needs: [s]B by double-and-add and S = r + k a mod
 * L.  Its output is compared with RFC 8032's signatures byte for byte, so
 * a flaw it shared with the verifier would not go unseen. */
#define tp_ed25519_verify tpt_ed25519_verify_copy
#define tp_ed25519_verify_init tpt_ed25519_verify_init_copy
#define tp_ed25519_verify_update tpt_ed25519_verify_update_copy
#define tp_ed25519_verify_final tpt_ed25519_verify_final_copy
#define tp_ed25519_pubkey_ok tpt_ed25519_pubkey_ok_copy
#include "../../firmware/crypto/src/ed25519.c"
#undef tp_ed25519_verify
#undef tp_ed25519_verify_init
#undef tp_ed25519_verify_update
#undef tp_ed25519_verify_final
#undef tp_ed25519_pubkey_ok

#include "ed25519_sign.h"

/* [s]B for a 256-bit little-endian s, from the top bit down */
static void tpt_base_mul(ed_pt *r, const uint8_t s[32])
{
    int i;
    memset(r, 0, sizeof *r);
    r->y[0] = r->z[0] = 1;
    for (i = 255; i >= 0; i--) {
        ed_dbl(r, r);
        if ((s[i >> 3] >> (i & 7)) & 1)
            ed_add(r, r, &ed_b);
    }
}

/* a = the clamped low half of SHA-512(seed); prefix its high half */
static void tpt_expand(const uint8_t seed[32], uint8_t a[32], uint8_t prefix[32])
{
    uint8_t h[64];
    tp_sha512(seed, 32, h);
    memcpy(a, h, 32);
    a[0] &= 248;
    a[31] &= 127;
    a[31] |= 64;
    memcpy(prefix, h + 32, 32);
}

void tpt_ed25519_public(uint8_t pub[32], const uint8_t seed[32])
{
    uint8_t a[32], prefix[32];
    ed_pt p;
    tpt_expand(seed, a, prefix);
    tpt_base_mul(&p, a);
    ed_encode(pub, &p);
}

/* 32-byte little-endian x as eight words */
static void tpt_words(uint32_t w[8], const uint8_t x[32])
{
    ed_load8(w, x);
}

void tpt_ed25519_sign(uint8_t sig[64], const uint8_t *msg, size_t len, const uint8_t seed[32])
{
    uint8_t a[32], prefix[32], pub[32], h[64], prod[64];
    uint32_t r[8], k[8], aw[8], t[16];
    tp_sha512_ctx c;
    ed_pt p;
    unsigned i, j;
    tpt_expand(seed, a, prefix);
    tpt_base_mul(&p, a);
    ed_encode(pub, &p);
    /* r = SHA-512(prefix || M) mod L; R = [r]B */
    tp_sha512_init(&c);
    tp_sha512_update(&c, prefix, 32);
    tp_sha512_update(&c, msg, len);
    tp_sha512_final(&c, h);
    sc_reduce(r, h);
    for (i = 0; i < 32; i++)
        prefix[i] = (uint8_t)(r[i / 4] >> (8 * (i % 4)));
    tpt_base_mul(&p, prefix);
    ed_encode(sig, &p);
    /* k = SHA-512(R || A || M) mod L */
    tp_sha512_init(&c);
    tp_sha512_update(&c, sig, 32);
    tp_sha512_update(&c, pub, 32);
    tp_sha512_update(&c, msg, len);
    tp_sha512_final(&c, h);
    sc_reduce(k, h);
    /* S = (r + k a) mod L: the 512-bit k a + r, then reduced */
    tpt_words(aw, a);
    memset(t, 0, sizeof t);
    for (i = 0; i < 8; i++) {
        uint64_t carry = 0;
        for (j = 0; j < 8; j++) {
            carry += (uint64_t)k[i] * aw[j] + t[i + j];
            t[i + j] = (uint32_t)carry;
            carry >>= 32;
        }
        t[i + 8] = (uint32_t)carry;
    }
    {
        uint64_t carry = 0;
        for (i = 0; i < 16; i++) {
            carry += (uint64_t)t[i] + (i < 8 ? r[i] : 0u);
            t[i] = (uint32_t)carry;
            carry >>= 32;
        }
    }
    for (i = 0; i < 64; i++)
        prod[i] = (uint8_t)(t[i / 4] >> (8 * (i % 4)));
    sc_reduce(r, prod);
    for (i = 0; i < 32; i++)
        sig[32 + i] = (uint8_t)(r[i / 4] >> (8 * (i % 4)));
}
