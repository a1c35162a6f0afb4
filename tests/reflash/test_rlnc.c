/* test_rlnc.c - GF(2^8) against carry-less multiplication on all pairs,
 * the coefficient generator, and encode/decode round trips of every page
 * size up to TP_RLNC_K_MAX with random losses, redundant packets, the
 * decoder's invariants after every packet, and refused input. */
#include <string.h>

#include "check.h"
#include "tripatrol/rlnc.h"

#define K_MAX TP_RLNC_K_MAX
#define P_MAX TP_RLNC_PAYLOAD_MAX

/* the field without tables: shift and add, reduced by 0x11D */
static uint8_t slow_mul(uint8_t a, uint8_t b)
{
    unsigned x = a, r = 0;
    while (b) {
        if (b & 1u)
            r ^= x;
        b >>= 1;
        x <<= 1;
        if (x & 0x100u)
            x ^= TP_GF_POLY;
    }
    return (uint8_t)r;
}

static uint32_t rng_state = 12345u;
static uint32_t rnd(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

static void test_field_all_pairs(void)
{
    unsigned a, b, c, bad_mul = 0, bad_comm = 0, bad_div = 0, bad_dist = 0, bad_assoc = 0;
    for (a = 0; a < 256; a++)
        for (b = 0; b < 256; b++) {
            uint8_t m = tp_gf_mul((uint8_t)a, (uint8_t)b);
            bad_mul += m != slow_mul((uint8_t)a, (uint8_t)b);
            bad_comm += m != tp_gf_mul((uint8_t)b, (uint8_t)a);
            if (b != 0)
                bad_div += tp_gf_div(m, (uint8_t)b) != a;
            for (c = 1; c < 256; c += 17) {
                bad_dist += tp_gf_mul((uint8_t)a, (uint8_t)(b ^ c)) !=
                            (tp_gf_mul((uint8_t)a, (uint8_t)b) ^ tp_gf_mul((uint8_t)a, (uint8_t)c));
                bad_assoc += tp_gf_mul(m, (uint8_t)c) !=
                             tp_gf_mul((uint8_t)a, tp_gf_mul((uint8_t)b, (uint8_t)c));
            }
        }
    CHECK_EQ(bad_mul, 0);
    CHECK_EQ(bad_comm, 0);
    CHECK_EQ(bad_div, 0);
    CHECK_EQ(bad_dist, 0);
    CHECK_EQ(bad_assoc, 0);
    for (a = 1; a < 256; a++) {
        CHECK_EQ(tp_gf_mul((uint8_t)a, tp_gf_inv((uint8_t)a)), 1);
        CHECK_EQ(tp_gf_mul((uint8_t)a, 1), a);
        CHECK_EQ(tp_gf_div(1, (uint8_t)a), tp_gf_inv((uint8_t)a));
        CHECK_EQ(tp_gf_div((uint8_t)a, 0), 0);
    }
    CHECK_EQ(tp_gf_inv(0), 0);
    CHECK_EQ(tp_gf_div(0, 7), 0);
    /* 2 generates the multiplicative group: 255 distinct powers */
    {
        uint8_t seen[256] = {0}, x = 1;
        unsigned n = 0;
        for (a = 0; a < 255; a++) {
            n += !seen[x];
            seen[x] = 1;
            x = tp_gf_mul(x, 2);
        }
        CHECK_EQ(n, 255);
        CHECK_EQ(x, 1);
    }
}

static void test_row_operations(void)
{
    uint8_t src[300], dst[300], ref[300];
    unsigned c, i;
    for (i = 0; i < sizeof src; i++)
        src[i] = (uint8_t)rnd();
    src[3] = 0;
    for (c = 0; c < 256; c++) {
        for (i = 0; i < sizeof dst; i++)
            dst[i] = ref[i] = (uint8_t)rnd();
        tp_gf_muladd(dst, src, (uint8_t)c, sizeof dst - 1);
        for (i = 0; i < sizeof ref - 1; i++)
            ref[i] ^= slow_mul((uint8_t)c, src[i]);
        CHECK(memcmp(dst, ref, sizeof dst) == 0); /* the last byte untouched */
        tp_gf_scale(dst, (uint8_t)c, sizeof dst - 1);
        for (i = 0; i < sizeof ref - 1; i++)
            ref[i] = slow_mul((uint8_t)c, ref[i]);
        CHECK(memcmp(dst, ref, sizeof dst) == 0);
    }
}

static void test_coefficients(void)
{
    uint8_t a[K_MAX + 1], b[K_MAX];
    unsigned k, s, i, zeros = 0, total = 0;
    for (k = 1; k <= K_MAX; k++)
        for (s = 0; s < k; s++) {
            CHECK_EQ(tp_rlnc_coeffs((uint16_t)s, k, a, sizeof a), k);
            for (i = 0; i < k; i++)
                CHECK_EQ(a[i], i == s);
        }
    /* a seed names the same prefix whatever k; different seeds differ */
    k = K_MAX > 1 ? K_MAX - 1 : 1;
    CHECK_EQ(tp_rlnc_coeffs(1000, K_MAX, a, K_MAX), K_MAX);
    CHECK_EQ(tp_rlnc_coeffs(1000, k, b, K_MAX), k);
    CHECK(memcmp(a, b, k) == 0);
    CHECK_EQ(tp_rlnc_coeffs(1001, K_MAX, b, K_MAX), K_MAX);
    CHECK(memcmp(a, b, K_MAX) != 0);
    for (s = K_MAX; s < 65536; s++) { /* zero about 1 in 256 */
        tp_rlnc_coeffs((uint16_t)s, K_MAX, a, K_MAX);
        for (i = 0; i < K_MAX; i++)
            zeros += a[i] == 0;
        total += K_MAX;
    }
    CHECK(zeros > total / 256 - total / 1024 && zeros < total / 256 + total / 1024);
    /* refused */
    CHECK_EQ(tp_rlnc_coeffs(40, 0, a, sizeof a), 0);
    CHECK_EQ(tp_rlnc_coeffs(40, K_MAX + 1, a, sizeof a), 0);
    CHECK_EQ(tp_rlnc_coeffs(40, 4, a, 3), 0);
    CHECK_EQ(tp_rlnc_coeffs(40, 4, NULL, 4), 0);
}

/* every held row is consistent with the source (data = coef . source) and
 * in reduced echelon form: leading 1 in its column, zeros before it and in
 * the other pivot columns */
static int dec_consistent(const tp_rlnc_dec *d, const uint8_t *src, size_t len)
{
    unsigned r, c, j, rank = 0;
    uint8_t acc[P_MAX];
    for (r = 0; r < d->k; r++) {
        if (!d->pivot[r])
            continue;
        rank++;
        if (d->coef[r][r] != 1)
            return 0;
        for (c = 0; c < d->k; c++)
            if (c != r && d->coef[r][c] != 0 && (c < r || d->pivot[c]))
                return 0;
        memset(acc, 0, sizeof acc);
        for (c = 0; c < d->k; c++)
            for (j = 0; j < d->payload; j++)
                acc[j] ^= slow_mul(d->coef[r][c],
                                   c * d->payload + j < len ? src[c * d->payload + j] : 0xFF);
        if (memcmp(acc, d->data[r], d->payload) != 0)
            return 0;
    }
    return rank == d->rank;
}

static tp_rlnc_dec D;
static uint8_t page[K_MAX * P_MAX];

static void fill(uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        p[i] = (uint8_t)rnd();
}

static int page_matches(const tp_rlnc_dec *d, const uint8_t *src, size_t len)
{
    unsigned i, j;
    for (i = 0; i < d->k; i++) {
        const uint8_t *got = tp_rlnc_dec_packet(d, i);
        if (got == NULL)
            return 0;
        for (j = 0; j < d->payload; j++) {
            size_t at = (size_t)i * d->payload + j;
            if (got[j] != (at < len ? src[at] : 0xFF))
                return 0;
        }
    }
    return tp_rlnc_dec_packet(d, d->k) == NULL;
}

/* one page through a channel losing `loss_pct` %: systematic packets (or
 * none), then coded ones until complete; checks each outcome */
static void round_trip(unsigned k, unsigned payload, unsigned loss_pct, int systematic, size_t len)
{
    uint8_t pkt[P_MAX], coef[K_MAX];
    unsigned seed = systematic ? 0 : k, sent = 0, bad_outcome = 0, bad_state = 0;
    CHECK(tp_rlnc_dec_init(&D, k, payload));
    while (!tp_rlnc_dec_complete(&D) && sent < 20 * k + 50) {
        unsigned before = D.rank;
        tp_rlnc_result r;
        int could_be_new;
        CHECK_EQ(tp_rlnc_encode(page, len, k, payload, (uint16_t)seed, pkt, sizeof pkt), payload);
        sent++;
        if (rnd() % 100 < loss_pct) {
            seed++;
            continue;
        }
        tp_rlnc_coeffs((uint16_t)seed, k, coef, sizeof coef);
        could_be_new = seed >= k || !D.pivot[seed];
        r = tp_rlnc_dec_add(&D, (uint16_t)seed, pkt, payload);
        seed++;
        if (r == TP_RLNC_INNOVATIVE)
            bad_outcome += D.rank != before + 1 || !could_be_new;
        else
            bad_outcome += r != TP_RLNC_REDUNDANT || D.rank != before;
        if (k <= 12 || D.rank == k || sent % 7 == 0)
            bad_state += !dec_consistent(&D, page, len);
    }
    CHECK_EQ(bad_outcome, 0);
    CHECK_EQ(bad_state, 0);
    CHECK(tp_rlnc_dec_complete(&D));
    CHECK_EQ(D.innovative, k);
    CHECK(page_matches(&D, page, len));
}

static void test_round_trips_every_k(void)
{
    static const unsigned payloads[] = {1, 7, P_MAX};
    static const unsigned losses[] = {0, 10, 30, 50, 90};
    unsigned k, pi, li;
    for (k = 1; k <= K_MAX; k++)
        for (pi = 0; pi < 3; pi++)
            for (li = 0; li < 5; li++) {
                fill(page, sizeof page);
                round_trip(k, payloads[pi], losses[li], 1, (size_t)k * payloads[pi]);
                round_trip(k, payloads[pi], losses[li], 0, (size_t)k * payloads[pi]);
            }
}

static void test_short_last_page_pads_with_ff(void)
{
    unsigned k;
    for (k = 1; k <= K_MAX; k++) {
        size_t len = (size_t)(k - 1) * P_MAX + 1 + rnd() % P_MAX;
        fill(page, sizeof page);
        memset(page + len, 0x5A, sizeof page - len); /* never read */
        round_trip(k, P_MAX, 30, 1, len);
    }
}

static void test_systematic_only_is_a_copy(void)
{
    uint8_t pkt[P_MAX];
    unsigned i, k = K_MAX;
    fill(page, sizeof page);
    CHECK(tp_rlnc_dec_init(&D, k, P_MAX));
    for (i = k; i-- > 0;) { /* any order */
        CHECK_EQ(tp_rlnc_encode(page, sizeof page, k, P_MAX, (uint16_t)i, pkt, sizeof pkt), P_MAX);
        CHECK(memcmp(pkt, page + i * P_MAX, P_MAX) == 0);
        CHECK_EQ(tp_rlnc_dec_add(&D, (uint16_t)i, pkt, P_MAX), TP_RLNC_INNOVATIVE);
        CHECK_EQ(tp_rlnc_dec_rank(&D), k - i);
    }
    CHECK(page_matches(&D, page, sizeof page));
    CHECK(memcmp(D.data, page, sizeof page) == 0); /* the rows are the page, in place */
    CHECK_EQ(D.redundant, 0);
}

static void test_duplicates_and_dependent_packets(void)
{
    uint8_t p1[P_MAX], p2[P_MAX], c1[K_MAX], c2[K_MAX], cc[K_MAX], pc[P_MAX];
    unsigned k = K_MAX > 4 ? 5 : K_MAX, i, s;
    fill(page, sizeof page);
    CHECK(tp_rlnc_dec_init(&D, k, P_MAX));
    /* the same systematic packet twice */
    tp_rlnc_encode(page, (size_t)k * P_MAX, k, P_MAX, 0, p1, sizeof p1);
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, p1, P_MAX), TP_RLNC_INNOVATIVE);
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, p1, P_MAX), TP_RLNC_REDUNDANT);
    /* the same coded packet twice */
    tp_rlnc_encode(page, (size_t)k * P_MAX, k, P_MAX, 100, p1, sizeof p1);
    CHECK_EQ(tp_rlnc_dec_add(&D, 100, p1, P_MAX), TP_RLNC_INNOVATIVE);
    CHECK_EQ(tp_rlnc_dec_add(&D, 100, p1, P_MAX), TP_RLNC_REDUNDANT);
    /* a combination of two held packets: 3 * A + 7 * B */
    tp_rlnc_encode(page, (size_t)k * P_MAX, k, P_MAX, 101, p2, sizeof p2);
    CHECK_EQ(tp_rlnc_dec_add(&D, 101, p2, P_MAX), TP_RLNC_INNOVATIVE);
    tp_rlnc_coeffs(100, k, c1, sizeof c1);
    tp_rlnc_coeffs(101, k, c2, sizeof c2);
    for (i = 0; i < k; i++)
        cc[i] = (uint8_t)(tp_gf_mul(3, c1[i]) ^ tp_gf_mul(7, c2[i]));
    for (i = 0; i < P_MAX; i++)
        pc[i] = (uint8_t)(tp_gf_mul(3, p1[i]) ^ tp_gf_mul(7, p2[i]));
    CHECK_EQ(tp_rlnc_dec_add_coef(&D, cc, k, pc, P_MAX), TP_RLNC_REDUNDANT);
    /* ... and with the systematic packet 0 mixed in */
    cc[0] ^= 9;
    for (i = 0; i < P_MAX; i++)
        pc[i] ^= tp_gf_mul(9, page[i]);
    CHECK_EQ(tp_rlnc_dec_add_coef(&D, cc, k, pc, P_MAX), TP_RLNC_REDUNDANT);
    CHECK_EQ(tp_rlnc_dec_rank(&D), 3);
    CHECK_EQ(D.redundant, 4);
    CHECK(dec_consistent(&D, page, (size_t)k * P_MAX));
    /* the all-zero vector */
    memset(cc, 0, sizeof cc);
    memset(pc, 0, sizeof pc);
    CHECK_EQ(tp_rlnc_dec_add_coef(&D, cc, k, pc, P_MAX), TP_RLNC_REDUNDANT);
    /* a coded seed whose single coefficient is 0 (k = 1) is redundant */
    CHECK(tp_rlnc_dec_init(&D, 1, P_MAX));
    for (s = 1; s < 65536; s++) {
        tp_rlnc_coeffs((uint16_t)s, 1, c1, 1);
        if (c1[0] == 0)
            break;
    }
    CHECK(s < 65536);
    tp_rlnc_encode(page, P_MAX, 1, P_MAX, (uint16_t)s, p1, sizeof p1);
    for (i = 0; i < P_MAX; i++)
        CHECK_EQ(p1[i], 0);
    CHECK_EQ(tp_rlnc_dec_add(&D, (uint16_t)s, p1, P_MAX), TP_RLNC_REDUNDANT);
    CHECK_EQ(tp_rlnc_dec_rank(&D), 0);
    /* after completion everything is redundant and the page stays */
    tp_rlnc_encode(page, P_MAX, 1, P_MAX, 0, p1, sizeof p1);
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, p1, P_MAX), TP_RLNC_INNOVATIVE);
    CHECK(tp_rlnc_dec_complete(&D));
    fill(p2, sizeof p2);
    CHECK_EQ(tp_rlnc_dec_add(&D, 77, p2, P_MAX), TP_RLNC_REDUNDANT);
    CHECK(tp_rlnc_dec_add_coef(&D, c1, 1, p2, P_MAX) == TP_RLNC_REDUNDANT);
    CHECK(memcmp(tp_rlnc_dec_packet(&D, 0), page, P_MAX) == 0);
}

static void test_refused_input(void)
{
    uint8_t pkt[P_MAX + 1], coef[K_MAX + 1];
    memset(pkt, 1, sizeof pkt);
    memset(coef, 1, sizeof coef);
    /* init */
    CHECK(!tp_rlnc_dec_init(NULL, 4, 4));
    CHECK(!tp_rlnc_dec_init(&D, 0, 4));
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, pkt, 4), TP_RLNC_BAD); /* a refused init refuses packets */
    CHECK(!tp_rlnc_dec_init(&D, K_MAX + 1, 4));
    CHECK(!tp_rlnc_dec_init(&D, 4, 0));
    CHECK(!tp_rlnc_dec_init(&D, 4, P_MAX + 1));
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, pkt, 4), TP_RLNC_BAD);
    CHECK(!tp_rlnc_dec_complete(&D));
    CHECK(tp_rlnc_dec_packet(&D, 0) == NULL);
    /* packets */
    CHECK(tp_rlnc_dec_init(&D, 4, 4));
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, pkt, 3), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, pkt, 5), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, NULL, 4), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add(NULL, 0, pkt, 4), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add_coef(&D, coef, 3, pkt, 4), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add_coef(&D, coef, 5, pkt, 4), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add_coef(&D, NULL, 4, pkt, 4), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add_coef(&D, coef, 4, pkt, 2), TP_RLNC_BAD);
    CHECK_EQ(tp_rlnc_dec_add_coef(NULL, coef, 4, pkt, 4), TP_RLNC_BAD);
    CHECK_EQ(D.bad, 7);
    CHECK_EQ(tp_rlnc_dec_rank(&D), 0);
    CHECK_EQ(D.innovative + D.redundant, 0);
    CHECK_EQ(tp_rlnc_dec_rank(NULL), 0);
    CHECK(!tp_rlnc_dec_complete(NULL));
    CHECK(tp_rlnc_dec_packet(NULL, 0) == NULL);
    /* a state broken by the caller refuses rather than reads out of bounds */
    D.k = K_MAX + 1;
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, pkt, 4), TP_RLNC_BAD);
    D.k = 4;
    D.rank = 5;
    CHECK_EQ(tp_rlnc_dec_add(&D, 0, pkt, 4), TP_RLNC_BAD);
    /* the encoder */
    fill(page, sizeof page);
    CHECK_EQ(tp_rlnc_encode(page, 16, 4, 4, 9, pkt, 4), 4);
    CHECK_EQ(tp_rlnc_encode(page, 16, 4, 4, 9, pkt, 3), 0);
    CHECK_EQ(tp_rlnc_encode(page, 17, 4, 4, 9, pkt, 4), 0);
    CHECK_EQ(tp_rlnc_encode(page, 0, 4, 4, 9, pkt, 4), 0);
    CHECK_EQ(tp_rlnc_encode(page, 16, 0, 4, 9, pkt, 4), 0);
    CHECK_EQ(tp_rlnc_encode(page, 16, K_MAX + 1, 4, 9, pkt, 4), 0);
    CHECK_EQ(tp_rlnc_encode(page, 16, 4, 0, 9, pkt, 4), 0);
    CHECK_EQ(tp_rlnc_encode(page, 16, 4, P_MAX + 1, 9, pkt, sizeof pkt), 0);
    CHECK_EQ(tp_rlnc_encode(NULL, 16, 4, 4, 9, pkt, 4), 0);
    CHECK_EQ(tp_rlnc_encode(page, 16, 4, 4, 9, NULL, 4), 0);
}

/* coded packets only, many pages: how often a packet is redundant before
 * completion (1 - 256^(r-k) innovative: about 1/255 per page) */
static void test_redundancy_is_rare(void)
{
    uint8_t pkt[P_MAX];
    unsigned pages, redundant = 0, k = K_MAX, seed = 5000;
    for (pages = 0; pages < 300; pages++) {
        fill(page, sizeof page);
        CHECK(tp_rlnc_dec_init(&D, k, P_MAX));
        while (!tp_rlnc_dec_complete(&D)) {
            tp_rlnc_encode(page, sizeof page, k, P_MAX, (uint16_t)seed, pkt, sizeof pkt);
            tp_rlnc_dec_add(&D, (uint16_t)seed, pkt, P_MAX);
            seed = seed + 1 < 65536 ? seed + 1 : k;
        }
        redundant += D.redundant;
        CHECK(page_matches(&D, page, sizeof page));
    }
    CHECK(redundant <= 10); /* expected about 1.2 */
}

int main(void)
{
    RUN(test_field_all_pairs);
    RUN(test_row_operations);
    RUN(test_coefficients);
    RUN(test_round_trips_every_k);
    RUN(test_short_last_page_pads_with_ff);
    RUN(test_systematic_only_is_a_copy);
    RUN(test_duplicates_and_dependent_packets);
    RUN(test_refused_input);
    RUN(test_redundancy_is_rare);
    return check_report("test_rlnc");
}
