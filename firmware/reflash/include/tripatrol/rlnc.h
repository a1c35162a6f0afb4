/*
 * tripatrol/rlnc.h - random linear network coding over GF(2^8) for
 * re-flashing a swarm over the radio (one page of k packets at a time).
 *
 * A page is k source packets of `payload` bytes each.  A coded packet is
 * sum_i c_i * packet_i over GF(2^8) (field polynomial x^8+x^4+x^3+x^2+1,
 * 0x11D; generator 2), its coefficients c_0..c_{k-1} named by a 16-bit
 * seed so that a packet on the air carries the seed, not k coefficients:
 *
 *   seed < k     the unit vector e_seed: packet `seed` itself, uncoded
 *                (systematic; decoding it is a copy)
 *   seed >= k    c_i = fmix32(seed * 65536 + i) >> 24, where fmix32 is
 *                MurmurHash3's finaliser (mod 2^32):
 *                  h ^= h >> 16; h *= 0x85EBCA6B; h ^= h >> 13;
 *                  h *= 0xC2B2AE35; h ^= h >> 16;
 *                (about uniform over GF(256), zero included; an all-zero
 *                vector, 1 in 256^k, is merely redundant.  Not a xorshift
 *                or LFSR stream: their outputs are linear over GF(2) in a
 *                32-bit state, and k = 32 of them are dependent far more
 *                often than the 1 in 256 of random coefficients.)
 *
 * The gateway and the robots derive the same coefficients from the seed
 * (tests/reflash/gf256_ref.py is an independent reference of all this).
 * A robot feeds every packet of the page to its decoder, which keeps the
 * received rows in reduced row echelon form (progressive Gauss-Jordan):
 * any k linearly independent packets complete the page, which then lies
 * decoded in the decoder's own rows.
 *
 * Portable C99 over bytes; no allocation, no globals (the field's log/exp
 * tables are const, in flash: 768 bytes); caller-owned state; every length
 * checked.  With the defaults (k <= 32, 26-byte payloads: the choice of
 * tools/reflash_study.py) a decoder is 1968 bytes, tp_rlnc_dec_add needs
 * 116 bytes of stack on the Cortex-M3 and at most about 25,000
 * instructions a packet (`make arm-reflash`, `make bench-reflash`).
 *
 * On the air (a proposal for the protocol; radio messages are at most 30
 * bytes): type 1, page index 1, seed 2 (little-endian), payload 26.
 */
#ifndef TRIPATROL_RLNC_H
#define TRIPATROL_RLNC_H

#include <stddef.h>
#include <stdint.h>

#define TP_GF_POLY 0x11Du

/* The largest page (packets) and packet payload (bytes) a decoder holds;
 * its state is about K_MAX * (K_MAX + PAYLOAD_MAX) bytes. */
#ifndef TP_RLNC_K_MAX
#define TP_RLNC_K_MAX 44
#endif
#ifndef TP_RLNC_PAYLOAD_MAX
#define TP_RLNC_PAYLOAD_MAX 26
#endif
#if TP_RLNC_K_MAX < 1 || TP_RLNC_K_MAX > 255
#error "TP_RLNC_K_MAX must be 1..255"
#endif
#if TP_RLNC_PAYLOAD_MAX < 1 || TP_RLNC_PAYLOAD_MAX > 255
#error "TP_RLNC_PAYLOAD_MAX must be 1..255"
#endif

/* ---- GF(2^8) ------------------------------------------------------------ */
uint8_t tp_gf_mul(uint8_t a, uint8_t b);
/* a / b; b == 0 gives 0 (there is no such quotient) */
uint8_t tp_gf_div(uint8_t a, uint8_t b);
/* 1 / a; a == 0 gives 0 */
uint8_t tp_gf_inv(uint8_t a);
/* dst[i] ^= c * src[i] for i < n (the row operation) */
void tp_gf_muladd(uint8_t *dst, const uint8_t *src, uint8_t c, size_t n);
/* dst[i] = c * dst[i] for i < n */
void tp_gf_scale(uint8_t *dst, uint8_t c, size_t n);

/* ---- coefficients and the encoder (the gateway) --------------------------- */
/* The k coefficients of `seed` into out[0..k-1]: k, or 0 when k is not
 * 1..TP_RLNC_K_MAX or cap < k. */
size_t tp_rlnc_coeffs(uint16_t seed, unsigned k, uint8_t *out, size_t cap);

/* One packet of a page: packet i is page[i * payload ..], and bytes at or
 * past page_len (a short last page of the image) read as 0xFF, the erased
 * flash value, so the gateway encodes straight from its staged image.
 * Writes `payload` bytes to out and returns payload, or 0 when k is not
 * 1..TP_RLNC_K_MAX, payload not 1..TP_RLNC_PAYLOAD_MAX, page_len not
 * 1..k * payload, or cap < payload. */
size_t tp_rlnc_encode(const uint8_t *page, size_t page_len, unsigned k, size_t payload,
                      uint16_t seed, uint8_t *out, size_t cap);

/* ---- the decoder (a robot) ---------------------------------------------- */
typedef enum tp_rlnc_result {
    TP_RLNC_BAD = -1,      /* refused: wrong length, NULL, state not initialised */
    TP_RLNC_REDUNDANT = 0, /* nothing new: a duplicate, a combination of rows
                               already held, or the page is complete */
    TP_RLNC_INNOVATIVE = 1 /* the rank grew by one */
} tp_rlnc_result;

/* Row c, when pivot[c], has its leading 1 in column c and zeros in every
 * other pivot column; at rank k the coefficients are the identity and
 * data[i] is source packet i. */
typedef struct tp_rlnc_dec {
    uint16_t k;       /* packets in the page */
    uint16_t payload; /* bytes per packet */
    uint8_t rank;
    uint8_t pivot[TP_RLNC_K_MAX];
    uint32_t innovative; /* packets counted by outcome */
    uint32_t redundant;
    uint32_t bad;
    uint8_t coef[TP_RLNC_K_MAX][TP_RLNC_K_MAX];
    uint8_t data[TP_RLNC_K_MAX][TP_RLNC_PAYLOAD_MAX];
    uint8_t in_coef[TP_RLNC_K_MAX]; /* the packet being eliminated */
    uint8_t in_data[TP_RLNC_PAYLOAD_MAX];
} tp_rlnc_dec;

/* Start a page: 1, or 0 (and a state that refuses every packet) when k is
 * not 1..TP_RLNC_K_MAX or payload not 1..TP_RLNC_PAYLOAD_MAX. */
int tp_rlnc_dec_init(tp_rlnc_dec *d, unsigned k, unsigned payload);

/* A packet as on the air: its seed and its payload (len == payload). */
tp_rlnc_result tp_rlnc_dec_add(tp_rlnc_dec *d, uint16_t seed, const uint8_t *data, size_t len);

/* A packet with explicit coefficients (ncoef == k). */
tp_rlnc_result tp_rlnc_dec_add_coef(tp_rlnc_dec *d, const uint8_t *coef, size_t ncoef,
                                    const uint8_t *data, size_t len);

unsigned tp_rlnc_dec_rank(const tp_rlnc_dec *d);
int tp_rlnc_dec_complete(const tp_rlnc_dec *d);
/* Source packet i of a complete page (payload bytes), else NULL. */
const uint8_t *tp_rlnc_dec_packet(const tp_rlnc_dec *d, unsigned i);

#endif /* TRIPATROL_RLNC_H */
