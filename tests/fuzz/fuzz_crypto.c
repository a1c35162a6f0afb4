/* fuzz_crypto.c - libFuzzer target: SHA-256 and HMAC-SHA256 (firmware/crypto).
 *
 * Input: a count c (low 4 bits of byte 0), c piece lengths (a byte each),
 * a key length byte, that many key bytes, then the message (all of it that
 * is left; a short input just gives shorter fields).  The message is hashed
 * and MACed one-shot and again in pieces of the chosen lengths, cycled until
 * it is used up, each piece copied into a buffer of its exact size (ASan
 * sees a read past it).  Checked:
 *
 *   - the pieces give the one-shot digest and MAC, every call succeeding;
 *   - a copy of a context taken between two pieces finishes to the same
 *     digest (the context is plain data the caller owns);
 *   - a key over 64 bytes gives the MAC of its digest used as the key, and
 *     one given with zero bytes appended up to 64 gives the same MAC (the
 *     key block of RFC 2104);
 *   - tp_ct_equal says equal for equal MACs and not for one bit changed;
 *   - a finished context refuses update and final, and final writes zeros.
 *
 *   make build/fuzz/fuzz_crypto    (mk/crypto.mk)
 *   build/fuzz/fuzz_crypto -max_len=600 -runs=5000000 build/fuzz/work-crypto
 */
#include <stdlib.h>
#include <string.h>

#include "tripatrol/hmac.h"
#include "tripatrol/sha256.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Checks only: no coverage feedback from them. */
#define FZ_CHECK __attribute__((no_sanitize("coverage")))

FZ_CHECK static void fz_same(const uint8_t *a, const uint8_t *b)
{
    if (memcmp(a, b, TP_SHA256_LEN) != 0)
        abort();
}

FZ_CHECK static void fz_ok(int r)
{
    if (r != 0)
        abort();
}

/* the piece's bytes in a buffer of exactly its size (NULL when empty) */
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

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    uint8_t cuts[15];
    size_t ncuts = 0, klen = 0, at = 0, mlen, done, k;
    const uint8_t *key, *msg;
    uint8_t d1[TP_SHA256_LEN], d2[TP_SHA256_LEN], d3[TP_SHA256_LEN];
    uint8_t m1[TP_SHA256_LEN], m2[TP_SHA256_LEN], kd[TP_SHA256_LEN], kpad[TP_SHA256_BLOCK];
    tp_sha256_ctx c, copy;
    tp_hmac_sha256_ctx h;
    int copied = 0;

    if (size > 0)
        ncuts = data[at++] & 15u;
    for (k = 0; k < ncuts; k++)
        cuts[k] = at < size ? data[at++] : 0;
    if (at < size)
        klen = data[at++];
    if (klen > size - at)
        klen = size - at;
    key = data + at;
    at += klen;
    msg = data + at;
    mlen = size - at;

    fz_ok(tp_sha256(msg, mlen, d1));
    fz_ok(tp_hmac_sha256(key, klen, msg, mlen, m1));

    tp_sha256_init(&c);
    fz_ok(tp_hmac_sha256_init(&h, key, klen));
    for (done = 0, k = 0; done < mlen || k == 0; k++) {
        size_t n = ncuts ? cuts[k % ncuts] : mlen;
        uint8_t *p;
        if (n > mlen - done)
            n = mlen - done;
        p = fz_piece(msg + done, n);
        fz_ok(tp_sha256_update(&c, p, n));
        fz_ok(tp_hmac_sha256_update(&h, p, n));
        free(p);
        done += n;
        if (!copied && done >= mlen / 2) {
            copy = c;
            copied = 1;
            fz_ok(tp_sha256_update(&copy, msg + done, mlen - done));
        }
        if (k > mlen + 1) /* pieces of length 0 only: the rest at once */
            ncuts = 0;
    }
    fz_ok(tp_sha256_final(&c, d2));
    fz_same(d1, d2);
    fz_ok(tp_hmac_sha256_final(&h, m2));
    fz_same(m1, m2);
    fz_ok(tp_sha256_final(&copy, d3));
    fz_same(d1, d3);

    if (!tp_ct_equal(m1, m2, TP_SHA256_LEN))
        abort();
    m2[mlen % TP_SHA256_LEN] ^= (uint8_t)(1u << (klen % 8));
    if (tp_ct_equal(m1, m2, TP_SHA256_LEN))
        abort();

    if (klen > TP_SHA256_BLOCK) {
        fz_ok(tp_sha256(key, klen, kd));
        fz_ok(tp_hmac_sha256(kd, sizeof kd, msg, mlen, m2));
        fz_same(m1, m2);
    } else {
        memset(kpad, 0, sizeof kpad);
        memcpy(kpad, key, klen);
        fz_ok(tp_hmac_sha256(kpad, sizeof kpad, msg, mlen, m2));
        fz_same(m1, m2);
    }

    /* finished: refused, and final writes zeros */
    memset(d2, 0xA5, sizeof d2);
    if (tp_sha256_update(&c, msg, mlen) != -1 || tp_sha256_final(&c, d2) != -1 ||
        tp_hmac_sha256_update(&h, msg, mlen) != -1 || tp_hmac_sha256_final(&h, m2) != -1)
        abort();
    for (k = 0; k < TP_SHA256_LEN; k++)
        if (d2[k] || m2[k])
            abort();
    return 0;
}
