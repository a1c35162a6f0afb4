/* rlnc.c - the coefficient generator, the encoder and the progressive
 * Gauss-Jordan decoder of tripatrol/rlnc.h. */
#include <string.h>

#include "tripatrol/rlnc.h"

/* Coefficient i of a coded seed (rlnc.h).  A hash, not a xorshift
 * stream: the outputs of any generator linear over GF(2) (xorshift, LFSR)
 * span a space of the state's size, and 32 of them sum to zero (are
 * dependent over GF(2^8) too) far more often than 1 in 256; the products
 * of the mixer are not linear. */
static uint8_t rlnc_coef(uint16_t seed, unsigned i)
{
    uint32_t h = ((uint32_t)seed << 16) + i;
    h ^= h >> 16;
    h *= 0x85EBCA6Bu;
    h ^= h >> 13;
    h *= 0xC2B2AE35u;
    h ^= h >> 16;
    return (uint8_t)(h >> 24);
}

size_t tp_rlnc_coeffs(uint16_t seed, unsigned k, uint8_t *out, size_t cap)
{
    unsigned i;
    if (out == NULL || k < 1 || k > TP_RLNC_K_MAX || cap < k)
        return 0;
    if (seed < k) {
        memset(out, 0, k);
        out[seed] = 1;
        return k;
    }
    for (i = 0; i < k; i++)
        out[i] = rlnc_coef(seed, i);
    return k;
}

/* out ^= c * (packet i of the page), its bytes past page_len read as 0xFF */
static void rlnc_add_packet(uint8_t *out, const uint8_t *page, size_t page_len, size_t at,
                            size_t payload, uint8_t c)
{
    size_t have = page_len > at ? page_len - at : 0, j;
    if (have >= payload) {
        tp_gf_muladd(out, page + at, c, payload);
        return;
    }
    if (have > 0) /* (no pointer past the page) */
        tp_gf_muladd(out, page + at, c, have);
    for (j = have; j < payload; j++)
        out[j] ^= tp_gf_mul(c, 0xFF);
}

size_t tp_rlnc_encode(const uint8_t *page, size_t page_len, unsigned k, size_t payload,
                      uint16_t seed, uint8_t *out, size_t cap)
{
    unsigned i;
    if (page == NULL || out == NULL || k < 1 || k > TP_RLNC_K_MAX || payload < 1 ||
        payload > TP_RLNC_PAYLOAD_MAX || page_len < 1 || page_len > (size_t)k * payload ||
        cap < payload)
        return 0;
    memset(out, 0, payload);
    if (seed < k) {
        rlnc_add_packet(out, page, page_len, (size_t)seed * payload, payload, 1);
        return payload;
    }
    for (i = 0; i < k; i++)
        rlnc_add_packet(out, page, page_len, (size_t)i * payload, payload, rlnc_coef(seed, i));
    return payload;
}

int tp_rlnc_dec_init(tp_rlnc_dec *d, unsigned k, unsigned payload)
{
    if (d == NULL)
        return 0;
    d->k = 0; /* refuses every packet until set */
    d->payload = 0;
    d->rank = 0;
    d->innovative = d->redundant = d->bad = 0;
    memset(d->pivot, 0, sizeof d->pivot);
    if (k < 1 || k > TP_RLNC_K_MAX || payload < 1 || payload > TP_RLNC_PAYLOAD_MAX)
        return 0;
    d->k = (uint16_t)k;
    d->payload = (uint16_t)payload;
    return 1;
}

static int rlnc_state_ok(const tp_rlnc_dec *d)
{
    return d->k >= 1 && d->k <= TP_RLNC_K_MAX && d->payload >= 1 &&
           d->payload <= TP_RLNC_PAYLOAD_MAX && d->rank <= d->k;
}

/* Eliminate in_coef/in_data against the rows held; store it if anything
 * is left.  Rows keep their leading 1 in their own column, zeros before it
 * and in the other pivot columns, so one pass over the columns suffices
 * and a row operation on coefficients starts at the row's column. */
static tp_rlnc_result rlnc_absorb(tp_rlnc_dec *d)
{
    unsigned k = d->k, n = d->payload, c, lead, r;
    uint8_t *v = d->in_coef, *p = d->in_data;
    for (c = 0; c < k; c++) {
        uint8_t f = v[c];
        if (f != 0 && d->pivot[c]) {
            tp_gf_muladd(v + c, d->coef[c] + c, f, k - c);
            tp_gf_muladd(p, d->data[c], f, n);
        }
    }
    for (lead = 0; lead < k && v[lead] == 0; lead++)
        ;
    if (lead == k) {
        d->redundant++;
        return TP_RLNC_REDUNDANT;
    }
    if (v[lead] != 1) {
        uint8_t inv = tp_gf_inv(v[lead]);
        tp_gf_scale(v + lead, inv, k - lead);
        tp_gf_scale(p, inv, n);
    }
    /* rows above with a non-zero in the new pivot column lose it */
    for (r = 0; r < lead; r++) {
        uint8_t f = d->pivot[r] ? d->coef[r][lead] : 0;
        if (f != 0) {
            tp_gf_muladd(d->coef[r] + lead, v + lead, f, k - lead);
            tp_gf_muladd(d->data[r], p, f, n);
        }
    }
    memcpy(d->coef[lead], v, k);
    memcpy(d->data[lead], p, n);
    d->pivot[lead] = 1;
    d->rank++;
    d->innovative++;
    return TP_RLNC_INNOVATIVE;
}

tp_rlnc_result tp_rlnc_dec_add(tp_rlnc_dec *d, uint16_t seed, const uint8_t *data, size_t len)
{
    if (d == NULL)
        return TP_RLNC_BAD;
    if (!rlnc_state_ok(d) || data == NULL || len != d->payload) {
        d->bad++;
        return TP_RLNC_BAD;
    }
    if (d->rank == d->k || (seed < d->k && d->pivot[seed])) {
        d->redundant++;
        return TP_RLNC_REDUNDANT;
    }
    tp_rlnc_coeffs(seed, d->k, d->in_coef, sizeof d->in_coef);
    memcpy(d->in_data, data, len);
    return rlnc_absorb(d);
}

tp_rlnc_result tp_rlnc_dec_add_coef(tp_rlnc_dec *d, const uint8_t *coef, size_t ncoef,
                                    const uint8_t *data, size_t len)
{
    if (d == NULL)
        return TP_RLNC_BAD;
    if (!rlnc_state_ok(d) || coef == NULL || data == NULL || ncoef != d->k || len != d->payload) {
        d->bad++;
        return TP_RLNC_BAD;
    }
    if (d->rank == d->k) {
        d->redundant++;
        return TP_RLNC_REDUNDANT;
    }
    memmove(d->in_coef, coef, ncoef);
    memmove(d->in_data, data, len);
    return rlnc_absorb(d);
}

unsigned tp_rlnc_dec_rank(const tp_rlnc_dec *d)
{
    return d ? d->rank : 0;
}

int tp_rlnc_dec_complete(const tp_rlnc_dec *d)
{
    return d != NULL && rlnc_state_ok(d) && d->rank == d->k;
}

const uint8_t *tp_rlnc_dec_packet(const tp_rlnc_dec *d, unsigned i)
{
    if (!tp_rlnc_dec_complete(d) || i >= d->k)
        return NULL;
    return d->data[i];
}
