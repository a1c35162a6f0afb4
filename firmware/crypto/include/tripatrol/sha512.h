/*
 * tripatrol/sha512.h - SHA-512 (FIPS 180-4) over a caller-owned context,
 * the hash inside Ed25519 (tripatrol/ed25519.h).
 *
 *   tp_sha512_ctx c;
 *   tp_sha512_init(&c);
 *   tp_sha512_update(&c, part, n);      as many times as needed
 *   tp_sha512_final(&c, digest);        64 bytes
 *
 * The same contract as tripatrol/sha256.h: portable C99, no allocation, no
 * globals, the same digest on any byte order; results 0, or -1 when the
 * message would grow past TP_SHA512_MAX_BYTES or the context is unusable
 * (finished, or grown past the limit) until tp_sha512_init.  A failed
 * final writes 64 zero bytes.  Unlike SHA-256's, a finished context is not
 * wiped: only public data (images, keys, signatures) goes through it here.
 */
#ifndef TRIPATROL_SHA512_H
#define TRIPATROL_SHA512_H

#include <stddef.h>
#include <stdint.h>

#define TP_SHA512_LEN 64u    /* bytes of a digest */
#define TP_SHA512_BLOCK 128u /* bytes of a message block */
/* the longest message, bytes: the count is 64 bits wide (FIPS 180-4 allows
 * 2^128 bits; no memory holds 2^64 bytes) and its top value marks an
 * unusable context */
#define TP_SHA512_MAX_BYTES (UINT64_MAX - 1u)

typedef struct tp_sha512_ctx {
    uint64_t h[8];                /* the intermediate hash value */
    uint64_t bytes;               /* message bytes so far; > TP_SHA512_MAX_BYTES: unusable */
    uint8_t buf[TP_SHA512_BLOCK]; /* the block being filled: bytes % 128 of them */
} tp_sha512_ctx;

void tp_sha512_init(tp_sha512_ctx *c);

/* Hash n more bytes, read in place (data may be NULL when n is 0). */
int tp_sha512_update(tp_sha512_ctx *c, const uint8_t *data, size_t n);

/* Pad and write the digest (out must not lie inside *c); the context is
 * then unusable until tp_sha512_init.  0, or -1 (out zeroed). */
int tp_sha512_final(tp_sha512_ctx *c, uint8_t out[TP_SHA512_LEN]);

/* The digest of one buffer: 0, or -1 (out zeroed). */
int tp_sha512(const uint8_t *data, size_t n, uint8_t out[TP_SHA512_LEN]);

#endif /* TRIPATROL_SHA512_H */
