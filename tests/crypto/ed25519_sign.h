/* ed25519_sign.h - Ed25519 signing (RFC 8032 5.1.5 and 5.1.6, pure
 * Ed25519) for the host tests, which make signed images and announcements
 * the way `tripatrol image sign` does (with `cryptography`).  Only tests
 * sign: no robot ever holds a private key, and firmware/crypto verifies
 * only.  Slow, simple, not constant time: test keys are no secret.
 *
 *   tpt_ed25519_public(pub, seed);              the public key of a 32-byte seed
 *   tpt_ed25519_sign(sig, msg, len, seed);      64 bytes, deterministic
 *
 * Checked against RFC 8032's vectors byte for byte (tests/crypto/
 * test_ed25519_sign.c). */
#ifndef TRIPATROL_TEST_ED25519_SIGN_H
#define TRIPATROL_TEST_ED25519_SIGN_H

#include <stddef.h>
#include <stdint.h>

void tpt_ed25519_public(uint8_t pub[32], const uint8_t seed[32]);
void tpt_ed25519_sign(uint8_t sig[64], const uint8_t *msg, size_t len, const uint8_t seed[32]);

#endif
