/*
 * tripatrol/hmac.h - HMAC-SHA256 (RFC 2104 over FIPS 180-4 SHA-256) and a
 * constant-time comparison for checking a MAC.
 *
 *   tp_hmac_sha256_ctx m;
 *   tp_hmac_sha256_init(&m, key, key_len);   any length; over 64 bytes it is hashed first
 *   tp_hmac_sha256_update(&m, part, n);      as many times as needed
 *   tp_hmac_sha256_final(&m, mac);           32 bytes
 *   ok = tp_ct_equal(mac, expected, TP_SHA256_LEN);
 *
 * The context is the caller's (208 bytes) and holds key-derived state:
 * final wipes it.  Results as in sha256.h: 0, or -1 when a length is past
 * what SHA-256 hashes or the context is unusable (a failed final writes
 * zeros, which a forged MAC could equal: check every result).
 */
#ifndef TRIPATROL_HMAC_H
#define TRIPATROL_HMAC_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/sha256.h"

typedef struct tp_hmac_sha256_ctx {
    tp_sha256_ctx inner; /* has taken (K0 xor ipad), then the message */
    tp_sha256_ctx outer; /* has taken (K0 xor opad) */
} tp_hmac_sha256_ctx;

/* key may be NULL when key_len is 0. */
int tp_hmac_sha256_init(tp_hmac_sha256_ctx *m, const uint8_t *key, size_t key_len);
int tp_hmac_sha256_update(tp_hmac_sha256_ctx *m, const uint8_t *data, size_t n);
/* mac must not lie inside *m. */
int tp_hmac_sha256_final(tp_hmac_sha256_ctx *m, uint8_t mac[TP_SHA256_LEN]);

int tp_hmac_sha256(const uint8_t *key, size_t key_len, const uint8_t *data, size_t n,
                   uint8_t mac[TP_SHA256_LEN]);

/* 1 when the n bytes of a and b are equal, else 0, in a time that depends
 * on n only (never on where they differ): compare a MAC with this. */
int tp_ct_equal(const uint8_t *a, const uint8_t *b, size_t n);

#endif /* TRIPATROL_HMAC_H */
