/* fuzz_ed25519.c - libFuzzer target: Ed25519 verification and SHA-512
 * (firmware/crypto).
 *
 * Input: byte 0 = mode (low 2 bits) and a count c of message pieces (high
 * 4 bits), c piece lengths (a byte each), then by mode:
 *
 *   0, 3  raw: a 64-byte signature, a 32-byte key, the message (the rest;
 *         a short input gives shorter fields, zero-padded)
 *   1     RFC 8032's TEST SHA(abc), one bit of signature || key || message
 *         changed at the big-endian 16-bit index that follows (an index
 *         past those 1,280 bits changes nothing)
 *   2     the same vector with S + m L (m = 1..15 from the next byte)
 *
 * Checked, with the message hashed one-shot and in pieces of the chosen
 * lengths (cycled; each piece copied into a buffer of its exact size, so
 * ASan sees a read past it):
 *
 *   - one-shot and incremental verification give the same verdict, 0 or 1,
 *     and so does SHA-512 of the message one-shot and in the same pieces;
 *   - a key tp_ed25519_pubkey_ok refuses never verifies;
 *   - mode 1 verifies exactly when nothing was changed, mode 2 never;
 *   - a finished context gives 0 again.
 *
 *   make build/fuzz/fuzz_ed25519    (mk/crypto.mk)
 *   build/fuzz/fuzz_ed25519 -max_len=600 -runs=100000 build/fuzz/work-ed25519
 */
#include <stdlib.h>
#include <string.h>

#include "tripatrol/ed25519.h"
#include "tripatrol/sha512.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_CHECK __attribute__((no_sanitize("coverage")))

static const uint8_t fz_pub[32] = {
    0xec, 0x17, 0x2b, 0x93, 0xad, 0x5e, 0x56, 0x3b, 0xf4, 0x93, 0x2c, 0x70, 0xe1, 0x24, 0x50, 0x34,
    0xc3, 0x54, 0x67, 0xef, 0x2e, 0xfd, 0x4d, 0x64, 0xeb, 0xf8, 0x19, 0x68, 0x34, 0x67, 0xe2, 0xbf};
static const uint8_t fz_sig[64] = {
    0xdc, 0x2a, 0x44, 0x59, 0xe7, 0x36, 0x96, 0x33, 0xa5, 0x2b, 0x1b, 0xf2, 0x77, 0x83, 0x9a, 0x00,
    0x20, 0x10, 0x09, 0xa3, 0xef, 0xbf, 0x3e, 0xcb, 0x69, 0xbe, 0xa2, 0x18, 0x6c, 0x26, 0xb5, 0x89,
    0x09, 0x35, 0x1f, 0xc9, 0xac, 0x90, 0xb3, 0xec, 0xfd, 0xfb, 0xc7, 0xc6, 0x64, 0x31, 0xe0, 0x30,
    0x3d, 0xca, 0x17, 0x9c, 0x13, 0x8a, 0xc1, 0x7a, 0xd9, 0xbe, 0xf1, 0x17, 0x73, 0x31, 0xa7, 0x04};
/* L, little-endian */
static const uint8_t fz_l[32] = {
    0xed, 0xd3, 0xf5, 0x5c, 0x1a, 0x63, 0x12, 0x58, 0xd6, 0x9c, 0xf7, 0xa2, 0xde, 0xf9, 0xde, 0x14,
    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0x10};

FZ_CHECK static uint8_t *fz_piece(const uint8_t *p, size_t n)
{
    uint8_t *b;
    if (n == 0)
        return NULL;
    b = malloc(n);
    if (!b)
        abort();
    memcpy(b, p, n);
    return b;
}

/* the next field of the input, zero-padded when the input ends first */
FZ_CHECK static void fz_take(uint8_t *out, size_t n, const uint8_t *data, size_t size, size_t *at)
{
    size_t have = *at < size ? size - *at : 0;
    if (have > n)
        have = n;
    memset(out, 0, n);
    memcpy(out, data + *at, have);
    *at += have;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t cuts[15], sig[64], pub[32], abc[TP_SHA512_LEN], d1[TP_SHA512_LEN], d2[TP_SHA512_LEN];
    const uint8_t *msg;
    size_t ncuts = 0, at = 0, mlen, done, k;
    unsigned mode = 0;
    int want = -1, one, inc;
    tp_ed25519_ctx v;
    tp_sha512_ctx h;

    if (size > 0) {
        mode = data[0] & 3u;
        ncuts = data[0] >> 4;
        at = 1;
    }
    for (k = 0; k < ncuts; k++)
        cuts[k] = at < size ? data[at++] : 0;
    if (mode == 1 || mode == 2) {
        if (tp_sha512((const uint8_t *)"abc", 3, abc) != 0)
            abort();
        memcpy(sig, fz_sig, 64);
        memcpy(pub, fz_pub, 32);
        msg = abc;
        mlen = sizeof abc;
        if (mode == 1) {
            unsigned bit = (at + 1 < size) ? (unsigned)data[at] << 8 | data[at + 1] : 0xFFFFu;
            want = 1;
            if (bit < 8u * 160u) {
                uint8_t *p = bit < 512 ? sig + bit / 8 : bit < 768 ? pub + (bit - 512) / 8 : abc + (bit - 768) / 8;
                *p ^= (uint8_t)(1u << (bit % 8));
                want = 0;
            }
        } else {
            unsigned m = 1u + (at < size ? data[at] : 0u) % 15u, i, j, c;
            for (j = 0; j < m; j++) /* S += L, m times (15 L < 2^256) */
                for (i = 0, c = 0; i < 32; i++) {
                    c += (unsigned)sig[32 + i] + fz_l[i];
                    sig[32 + i] = (uint8_t)c;
                    c >>= 8;
                }
            want = 0;
        }
    } else {
        fz_take(sig, sizeof sig, data, size, &at);
        fz_take(pub, sizeof pub, data, size, &at);
        msg = data + (at < size ? at : size);
        mlen = at < size ? size - at : 0;
    }

    one = tp_ed25519_verify(sig, mlen ? msg : NULL, mlen, pub);
    if (tp_sha512(msg, mlen, d1) != 0)
        abort();
    tp_ed25519_verify_init(&v, sig, pub);
    tp_sha512_init(&h);
    for (done = 0, k = 0; done < mlen || k == 0; k++) {
        size_t n = ncuts ? cuts[k % ncuts] : mlen;
        uint8_t *p;
        if (n > mlen - done)
            n = mlen - done;
        p = fz_piece(msg + done, n);
        tp_ed25519_verify_update(&v, p, n);
        if (tp_sha512_update(&h, p, n) != 0)
            abort();
        free(p);
        done += n;
        if (k > mlen + 1) /* pieces of length 0 only: the rest at once */
            ncuts = 0;
    }
    inc = tp_ed25519_verify_final(&v);
    if (tp_sha512_final(&h, d2) != 0 || memcmp(d1, d2, sizeof d1) != 0)
        abort();
    if ((one != 0 && one != 1) || inc != one)
        abort();
    if (one && !tp_ed25519_pubkey_ok(pub))
        abort();
    if (want >= 0 && one != want)
        abort();
    if (tp_ed25519_verify_final(&v) != 0)
        abort();
    return 0;
}
