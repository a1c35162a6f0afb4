/* fuzz_rlnc.c - libFuzzer target: the re-flash decoder (tripatrol/rlnc.h).
 *
 * Input: k (1..TP_RLNC_K_MAX, byte 0), payload (1..TP_RLNC_PAYLOAD_MAX,
 * byte 1), a mode (byte 2), then
 *   mode even, arbitrary packets: records `ctl len bytes`: ctl bit 0 picks
 *     tp_rlnc_dec_add (a seed from the next 2 bytes) or tp_rlnc_dec_add_coef
 *     (k coefficients from the record), the length comes from the input and
 *     may be wrong;
 *   mode odd, encoder output: a page length (2 bytes), the page, then
 *     seeds (2 bytes each; a seed with the top bit set is sent twice) whose
 *     packets tp_rlnc_encode makes and the decoder takes.
 * Whatever the input: no crash or out-of-bounds access (ASan, UBSan); the
 * rank never exceeds k and grows by one exactly on INNOVATIVE; BAD exactly
 * for a wrong length; the counters add up; the held rows stay in reduced
 * echelon form; and in mode odd every held row is the combination of the
 * page its coefficients say, so a completed page is the encoded one.
 *
 *   build/fuzz/fuzz_rlnc -max_len=2048 build/fuzz/work-rlnc
 */
#include <stdlib.h>
#include <string.h>

#include "tripatrol/rlnc.h"

#define FZ_CHECK __attribute__((no_sanitize("coverage")))
#define FZ_ASSERT(c) do { if (!(c)) abort(); } while (0)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static tp_rlnc_dec D;
static uint8_t page[TP_RLNC_K_MAX * TP_RLNC_PAYLOAD_MAX];

FZ_CHECK static void fz_echelon(const tp_rlnc_dec *d)
{
    unsigned r, c, rank = 0;
    for (r = 0; r < d->k; r++) {
        if (!d->pivot[r])
            continue;
        rank++;
        FZ_ASSERT(d->coef[r][r] == 1);
        for (c = 0; c < d->k; c++)
            if (c != r && (c < r || d->pivot[c]))
                FZ_ASSERT(d->coef[r][c] == 0);
    }
    FZ_ASSERT(rank == d->rank && d->rank <= d->k);
}

/* every held row is its coefficients applied to the (padded) page */
FZ_CHECK static void fz_rows_match(const tp_rlnc_dec *d, size_t len)
{
    uint8_t acc[TP_RLNC_PAYLOAD_MAX];
    unsigned r, c, j;
    for (r = 0; r < d->k; r++) {
        if (!d->pivot[r])
            continue;
        memset(acc, 0, sizeof acc);
        for (c = 0; c < d->k; c++) {
            size_t at = (size_t)c * d->payload;
            for (j = 0; j < d->payload; j++)
                acc[j] ^= tp_gf_mul(d->coef[r][c], at + j < len ? page[at + j] : 0xFF);
        }
        FZ_ASSERT(memcmp(acc, d->data[r], d->payload) == 0);
    }
}

FZ_CHECK static void fz_outcome(tp_rlnc_result r, unsigned before, int len_ok)
{
    FZ_ASSERT(r == TP_RLNC_BAD || r == TP_RLNC_REDUNDANT || r == TP_RLNC_INNOVATIVE);
    FZ_ASSERT((r == TP_RLNC_BAD) == !len_ok);
    FZ_ASSERT(D.rank == before + (r == TP_RLNC_INNOVATIVE));
    FZ_ASSERT(D.rank <= D.k);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    unsigned k, payload, calls = 0;
    size_t at = 3;
    if (size < 3)
        return 0;
    k = 1u + data[0] % TP_RLNC_K_MAX;
    payload = 1u + data[1] % TP_RLNC_PAYLOAD_MAX;
    FZ_ASSERT(tp_rlnc_dec_init(&D, k, payload));
    if ((data[2] & 1u) == 0) {
        while (at + 2 <= size) {
            uint8_t ctl = data[at], len = data[at + 1];
            unsigned before = D.rank;
            tp_rlnc_result r;
            at += 2;
            if (ctl & 1u) {
                size_t need = k + (size_t)len;
                if (at + need > size)
                    break;
                r = tp_rlnc_dec_add_coef(&D, data + at, k, data + at + k, len);
                at += need;
            } else {
                uint16_t seed;
                if (at + 2 + (size_t)len > size)
                    break;
                seed = (uint16_t)(data[at] | data[at + 1] << 8);
                r = tp_rlnc_dec_add(&D, seed, data + at + 2, len);
                at += 2 + (size_t)len;
            }
            calls++;
            fz_outcome(r, before, len == payload);
            fz_echelon(&D);
        }
    } else {
        uint8_t pkt[TP_RLNC_PAYLOAD_MAX];
        size_t len, room = (size_t)k * payload;
        if (size < 5)
            return 0;
        len = 1 + (size_t)(data[3] | data[4] << 8) % room;
        at = 5;
        memset(page, 0, sizeof page);
        if (size - at < len)
            len = size - at ? size - at : 1;
        memcpy(page, data + at, len < size - at ? len : size - at);
        at += len < size - at ? len : size - at;
        while (at + 2 <= size) {
            uint16_t raw = (uint16_t)(data[at] | data[at + 1] << 8), seed = raw & 0x7FFFu;
            int times = raw & 0x8000u ? 2 : 1;
            at += 2;
            FZ_ASSERT(tp_rlnc_encode(page, len, k, payload, seed, pkt, sizeof pkt) == payload);
            while (times-- > 0) {
                unsigned before = D.rank;
                tp_rlnc_result r = tp_rlnc_dec_add(&D, seed, pkt, payload);
                calls++;
                fz_outcome(r, before, 1);
                if (times == 0 && raw & 0x8000u)
                    FZ_ASSERT(r == TP_RLNC_REDUNDANT); /* the repeat */
            }
            fz_echelon(&D);
        }
        fz_rows_match(&D, len);
        if (tp_rlnc_dec_complete(&D)) {
            unsigned i, j;
            for (i = 0; i < k; i++) {
                const uint8_t *got = tp_rlnc_dec_packet(&D, i);
                FZ_ASSERT(got != NULL);
                for (j = 0; j < payload; j++) {
                    size_t b = (size_t)i * payload + j;
                    FZ_ASSERT(got[j] == (b < len ? page[b] : 0xFF));
                }
            }
        }
    }
    FZ_ASSERT(D.innovative + D.redundant + D.bad == calls);
    FZ_ASSERT(D.innovative == D.rank);
    return 0;
}
