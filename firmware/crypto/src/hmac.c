/* hmac.c - HMAC-SHA256, RFC 2104:
 *   H((K0 ^ opad) || H((K0 ^ ipad) || message))
 * with K0 the key padded with zeros to the 64-byte block, or its digest so
 * padded when it is longer than a block.  Both pads are hashed at init, so
 * update is plain SHA-256 and final one more short hash. */
#include "tripatrol/hmac.h"

#include <string.h>

#define HMAC_IPAD 0x36u
#define HMAC_OPAD 0x5Cu

/* Zeros that stay written: a plain memset of a buffer about to die may be
 * dropped by the compiler. */
static void hmac_wipe(uint8_t *p, size_t n)
{
    volatile uint8_t *v = p;
    while (n--)
        *v++ = 0;
}

int tp_hmac_sha256_init(tp_hmac_sha256_ctx *m, const uint8_t *key, size_t key_len)
{
    uint8_t k0[TP_SHA256_BLOCK];
    unsigned i;
    memset(k0, 0, sizeof k0);
    if (key_len > TP_SHA256_BLOCK) {
        /* m->inner is free until the pads: hash the key in it */
        tp_sha256_init(&m->inner);
        (void)tp_sha256_update(&m->inner, key, key_len);
        if (tp_sha256_final(&m->inner, k0) != 0) {
            /* too long to hash: inner is left unusable, and outer with it */
            m->outer = m->inner;
            return -1;
        }
    } else if (key_len) {
        memcpy(k0, key, key_len);
    }
    /* a fresh context always takes one block */
    for (i = 0; i < TP_SHA256_BLOCK; i++)
        k0[i] ^= HMAC_IPAD;
    tp_sha256_init(&m->inner);
    (void)tp_sha256_update(&m->inner, k0, sizeof k0);
    for (i = 0; i < TP_SHA256_BLOCK; i++)
        k0[i] ^= HMAC_IPAD ^ HMAC_OPAD;
    tp_sha256_init(&m->outer);
    (void)tp_sha256_update(&m->outer, k0, sizeof k0);
    hmac_wipe(k0, sizeof k0);
    return 0;
}

int tp_hmac_sha256_update(tp_hmac_sha256_ctx *m, const uint8_t *data, size_t n)
{
    return tp_sha256_update(&m->inner, data, n);
}

int tp_hmac_sha256_final(tp_hmac_sha256_ctx *m, uint8_t mac[TP_SHA256_LEN])
{
    uint8_t d[TP_SHA256_LEN];
    int r = tp_sha256_final(&m->inner, d);
    r |= tp_sha256_update(&m->outer, d, sizeof d);
    r |= tp_sha256_final(&m->outer, mac);
    hmac_wipe(d, sizeof d);
    if (r) {
        memset(mac, 0, TP_SHA256_LEN);
        return -1;
    }
    return 0;
}

int tp_hmac_sha256(const uint8_t *key, size_t key_len, const uint8_t *data, size_t n,
                   uint8_t mac[TP_SHA256_LEN])
{
    tp_hmac_sha256_ctx m;
    /* a refusal leaves m unusable: final says so */
    (void)tp_hmac_sha256_init(&m, key, key_len);
    (void)tp_hmac_sha256_update(&m, data, n);
    return tp_hmac_sha256_final(&m, mac);
}

int tp_ct_equal(const uint8_t *a, const uint8_t *b, size_t n)
{
    uint32_t diff = 0;
    size_t i;
    for (i = 0; i < n; i++)
        diff |= (uint32_t)(a[i] ^ b[i]);
    /* 1 when diff is 0, without a branch on it */
    return (int)((diff - 1u) >> 31);
}
