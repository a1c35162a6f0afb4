/*
 * tripatrol/sha256.h - SHA-256 (FIPS 180-4) over a caller-owned context.
 *
 *   tp_sha256_ctx c;
 *   tp_sha256_init(&c);
 *   tp_sha256_update(&c, part, n);      as many times as needed
 *   tp_sha256_final(&c, digest);        32 bytes
 *
 * Portable C99: no allocation, no globals, the same digest whatever the
 * machine's byte order.  FIPS 180-4 hashes messages shorter than 2^64
 * bits: an update that would reach that length is refused (-1) and the
 * context is then unusable until tp_sha256_init, so its final also gives
 * -1.  A finished context is unusable too: update and final after final
 * give -1.  Check every result: a failed final writes 32 zero bytes.
 */
#ifndef TRIPATROL_SHA256_H
#define TRIPATROL_SHA256_H

#include <stddef.h>
#include <stdint.h>

#define TP_SHA256_LEN 32u   /* bytes of a digest */
#define TP_SHA256_BLOCK 64u /* bytes of a message block */
/* the longest message, bytes: its length in bits still fits 64 bits */
#define TP_SHA256_MAX_BYTES ((UINT64_C(1) << 61) - 1u)

typedef struct tp_sha256_ctx {
    uint32_t h[8];                /* the intermediate hash value */
    uint64_t bytes;               /* message bytes so far; > TP_SHA256_MAX_BYTES: unusable */
    uint8_t buf[TP_SHA256_BLOCK]; /* the block being filled: bytes % 64 of them */
} tp_sha256_ctx;

void tp_sha256_init(tp_sha256_ctx *c);

/* Hash n more bytes (data may be NULL when n is 0).  0, or -1 when the
 * message would grow past TP_SHA256_MAX_BYTES or the context is unusable. */
int tp_sha256_update(tp_sha256_ctx *c, const uint8_t *data, size_t n);

/* Pad, write the digest (out must not lie inside *c) and wipe the context,
 * which stays unusable until tp_sha256_init.  0, or -1 (out zeroed). */
int tp_sha256_final(tp_sha256_ctx *c, uint8_t out[TP_SHA256_LEN]);

/* The digest of one buffer: 0, or -1 (out zeroed) when n is too long. */
int tp_sha256(const uint8_t *data, size_t n, uint8_t out[TP_SHA256_LEN]);

#endif /* TRIPATROL_SHA256_H */
