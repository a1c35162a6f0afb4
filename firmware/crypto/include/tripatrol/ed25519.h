/*
 * tripatrol/ed25519.h - Ed25519 signature verification (RFC 8032 section
 * 5.1.7: pure Ed25519, no context, no prehash), for signed images.
 *
 *   ok = tp_ed25519_verify(sig, msg, len, pub);         1: valid
 *
 * or, for a message in several places (an image in flash and a trailer
 * elsewhere; pages as they arrive), read in place, never copied:
 *
 *   tp_ed25519_ctx v;
 *   tp_ed25519_verify_init(&v, sig, pub);
 *   tp_ed25519_verify_update(&v, part, n);              as many times as needed
 *   ok = tp_ed25519_verify_final(&v);                   1: valid
 *
 * 1 only for a valid signature; 0 for anything else: S not below the group
 * order L (a non-canonical S), a public key that is not the canonical
 * encoding of a curve point (y >= p, x = 0 with the sign bit set, no x for
 * that y), a public key of small order (the identity and the other seven
 * points of order dividing 8: with one of them anyone could sign), an R
 * whose bytes are not exactly those of [S]B - [k]A (so a non-canonical R
 * never verifies), a message longer than SHA-512 counts, a context already
 * finished.  The check is cofactorless, [S]B = R + [k]A, as OpenSSL's
 * (docs/FLASHING.md, "The Ed25519 verifier").
 *
 * Portable C99: no allocation, no globals, a bounded stack (on the
 * Cortex-M3 at most 1,024 bytes for tp_ed25519_verify, 1,000 for
 * tp_ed25519_verify_final with the context elsewhere: the hash's frame and
 * the points' are never on the stack together).  Not constant time: every
 * input of a verification is public.
 */
#ifndef TRIPATROL_ED25519_H
#define TRIPATROL_ED25519_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/sha512.h"

#define TP_ED25519_PUB_LEN 32u /* bytes of a public key (A) */
#define TP_ED25519_SIG_LEN 64u /* bytes of a signature: R, then S little-endian */

typedef struct tp_ed25519_ctx {
    tp_sha512_ctx h;                 /* has taken R || A, then the message so far */
    uint8_t sig[TP_ED25519_SIG_LEN]; /* copies: the caller's may change meanwhile */
    uint8_t pub[TP_ED25519_PUB_LEN];
} tp_ed25519_ctx;

/* sig: 64 bytes, pub: 32 bytes; msg may be NULL when len is 0. */
int tp_ed25519_verify(const uint8_t sig[TP_ED25519_SIG_LEN], const uint8_t *msg, size_t len,
                      const uint8_t pub[TP_ED25519_PUB_LEN]);

void tp_ed25519_verify_init(tp_ed25519_ctx *v, const uint8_t sig[TP_ED25519_SIG_LEN],
                            const uint8_t pub[TP_ED25519_PUB_LEN]);
/* The next n bytes of the message (msg may be NULL when n is 0).  A
 * message too long for SHA-512 makes final give 0. */
void tp_ed25519_verify_update(tp_ed25519_ctx *v, const uint8_t *msg, size_t n);
/* 1 when the signature is valid for the whole message; the context is then
 * finished (a second final gives 0) until tp_ed25519_verify_init. */
int tp_ed25519_verify_final(tp_ed25519_ctx *v);

/* 1 when pub is a public key tp_ed25519_verify can accept: the canonical
 * encoding of a curve point not of small order.  A key list is checked
 * with this before it is trusted. */
int tp_ed25519_pubkey_ok(const uint8_t pub[TP_ED25519_PUB_LEN]);

#endif /* TRIPATROL_ED25519_H */
