/* test_rone_ir.c - the r-one's IR driver (firmware/drivers/rone_ir).
 *
 * Part 1, the portable half alone: the check (both kinds, against a CRC
 * written here from its definition), the frame layout and the range
 * tables (against the layout written out here from the facts), the run
 * rule for bearings and orientations (every receiver set, against a
 * vector sum), the receive state machine fed frames built by hand, the
 * send mailbox pre-empted at every point, listening before sending.
 *
 * Part 2, the registers (rone_ir_hw.c) on a register model of the
 * LM3S8962 and the emitter board (rone_ir_model.c): the set-up, the
 * frame as it leaves the emitters tick by tick, the carrier.
 *
 * Part 3, several robots through the model's geometric medium: bearings,
 * orientations and ranges over many placements, unsynchronised ticks,
 * overlapping senders, a swarm's round with and without listening, and
 * what a robot running the r-one's own 8-bit payload makes of tripatrol's
 * 40-bit frames and the other way round.
 *
 * Built with TP_RONE_IR_MODEL_HOOKS and rone_ir_model.h included first:
 * the driver's register accesses go to the selected robot's registers. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "rone_ir.h"
#include "rone_ir_hw.h"
#include "rone_ir_model.h"

#define SYSCLK 50000000u
#define TICK_UNITS ((int64_t)5000 * RIM_SUB) /* a 100 us tick in world time */
#define MS(x) ((int64_t)(x) * 10 * TICK_UNITS)
#define DEG (180.0 / 3.14159265358979323846)

static uint32_t g_rng = 12345u;
static uint32_t rnd(void)
{
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 17;
    g_rng ^= g_rng << 5;
    return g_rng;
}
static double rnd01(void) { return (rnd() >> 8) / 16777216.0; }

/* ---- the facts, written out independently of the driver ------------------- */

/* the range slots: power and millimetres (slot 20's power is never emitted) */
static const unsigned F_POWER[21] = {0, 255, 255, 240, 240, 220, 220, 200, 200, 180, 180,
                                     160, 160, 140, 140, 120, 120, 100, 100, 80, 80};
static const unsigned F_MM[21] = {2445, 2445, 2445, 2174, 2174, 1904, 1904, 1634, 1634, 1364, 1364,
                                  1093, 1093, 823, 823, 553, 553, 282, 282, 120, 120};

/* CRC-16/ARC's byte table made bit by bit, with the r-one's entry 0 */
static uint16_t ref_table[256];
static void ref_table_init(void)
{
    unsigned i, k;
    for (i = 0; i < 256; i++) {
        uint16_t c = (uint16_t)i;
        for (k = 0; k < 8; k++)
            c = (uint16_t)((c & 1u) ? (c >> 1) ^ 0xA001u : c >> 1);
        ref_table[i] = c;
    }
    ref_table[0] = 0x0001;
}

static unsigned ref_check_bits(unsigned p) { return p < 9 ? p : 16; }

static uint16_t ref_check(const uint8_t *d, unsigned p)
{
    uint16_t crc = 0;
    unsigned i;
    if (p < 9)
        return (uint16_t)(~d[0] & ((1u << p) - 1u));
    for (i = 0; i < (p + 7) / 8; i++)
        crc = (uint16_t)(ref_table[(crc ^ d[i]) & 0xFFu] ^ (crc >> 8));
    return crc;
}

/* The frame's light tick by tick, from the layout in the facts. */
typedef struct lay {
    uint8_t mask, power;
} lay;

static unsigned ref_layout(const uint8_t *d, unsigned p, unsigned power, lay *out)
{
    unsigned n = 0, i, k, c = ref_check_bits(p);
    uint16_t chk = ref_check(d, p);
#define PUT(m, pw)                                   \
    do {                                             \
        for (k = 0; k < 8; k++) {                    \
            out[n].mask = (uint8_t)(m);              \
            out[n++].power = (uint8_t)(pw);          \
        }                                            \
    } while (0)
    PUT(0xFF, power); /* start */
    for (i = 0; i < 8; i++)
        PUT(1u << i, power); /* orientation: emitter i alone */
    for (i = 0; i < p; i++)
        PUT(0xFF, (d[i / 8] >> (i % 8)) & 1u ? power : 0); /* LSB first */
    for (i = 0; i < c; i++)
        PUT(0xFF, (chk >> i) & 1u ? power : 0);
    PUT(0xFF, 0); /* space */
#undef PUT
    for (i = 0; i < 21; i++) {
        out[n].mask = 0xFF;
        out[n++].power = (uint8_t)(i == 20 ? 0 : F_POWER[i]);
    }
    return n;
}

/* A receiver's view of a frame: lit where the light is on and one of the
 * emitters facing it (`facing`) is enabled, range slots up to `slot_max`
 * (the weakest power still reaching it); `recv` the receivers seeing it. */
static unsigned ref_samples(const lay *l, unsigned n, unsigned bits_ticks, uint8_t recv, uint8_t facing,
                            unsigned slot_max, uint8_t *out)
{
    unsigned t;
    for (t = 0; t < n; t++) {
        int on = l[t].power != 0 && (l[t].mask & facing) != 0;
        if (t >= bits_ticks && t - bits_ticks > slot_max)
            on = 0;
        out[t] = on ? recv : 0;
    }
    return n;
}

/* ---- the portable driver's harness ------------------------------------------- */
#define GOT_MAX 64
typedef struct sink {
    tp_rone_ir_msg m[GOT_MAX];
    unsigned n;
} sink;

static void sink_fn(void *ctx, const tp_rone_ir_msg *m)
{
    sink *s = (sink *)ctx;
    if (s->n < GOT_MAX)
        s->m[s->n] = *m;
    s->n++;
}

static void drv_init(tp_rone_ir *ir, unsigned p, sink *s)
{
    tp_rone_ir_cfg cfg;
    tp_rone_ir_cfg_default(&cfg, p);
    cfg.on_msg = sink_fn;
    cfg.ctx = s;
    memset(s, 0, sizeof *s);
    CHECK_EQ(tp_rone_ir_init(ir, &cfg), 0);
}

static void feed(tp_rone_ir *ir, const uint8_t *samples, unsigned n)
{
    unsigned t;
    for (t = 0; t < n; t++)
        (void)tp_rone_ir_step(ir, samples[t]);
}

static void feed_idle(tp_rone_ir *ir, unsigned n)
{
    while (n--)
        (void)tp_rone_ir_step(ir, 0);
}

static void random_payload(uint8_t *d, unsigned p)
{
    unsigned i;
    for (i = 0; i < TP_RONE_IR_PAYLOAD_MAX; i++)
        d[i] = i < (p + 7) / 8 ? (uint8_t)rnd() : 0;
    if (p % 8)
        d[(p - 1) / 8] &= (uint8_t)((1u << (p % 8)) - 1u);
}

/* ================================ part 1 ======================================= */

static void test_check_short_payloads(void)
{
    unsigned p, v;
    uint8_t d[6] = {0};
    /* the r-one's default: an 8-bit id, its inverse as the check */
    d[0] = 0x2A;
    CHECK_EQ(tp_rone_ir_check(d, 8), 0xD5);
    CHECK_EQ(tp_rone_ir_check_bits(8), 8);
    d[0] = 0x1A;
    CHECK_EQ(tp_rone_ir_check(d, 5), 0x05);
    d[0] = 0x01;
    CHECK_EQ(tp_rone_ir_check(d, 1), 0);
    for (p = 1; p < 9; p++) {
        CHECK_EQ(tp_rone_ir_check_bits(p), p);
        for (v = 0; v < (1u << p); v++) {
            d[0] = (uint8_t)v;
            CHECK_EQ(tp_rone_ir_check(d, p), ref_check(d, p));
            CHECK((tp_rone_ir_check(d, p) >> p) == 0);
        }
    }
    CHECK_EQ(tp_rone_ir_check_bits(0), 0);
    CHECK_EQ(tp_rone_ir_check_bits(49), 0);
    CHECK_EQ(tp_rone_ir_frame_ticks(0), 0);
}

static void test_check_crc_vectors(void)
{
    static const uint8_t beacon[5] = {0x01, 0x80, 0x01, 0x02, 0x33}; /* protocol/messages.json */
    static const uint8_t quirk[5] = {0x01, 0xC1, 0x22, 0x33, 0x44};  /* entry 0 at the 2nd byte */
    uint8_t zero[6] = {0}, d[6];
    unsigned p, i;
    CHECK_EQ(tp_rone_ir_check_bits(9), 16);
    CHECK_EQ(tp_rone_ir_check_bits(40), 16);
    CHECK_EQ(tp_rone_ir_check_bits(48), 16);
    CHECK_EQ(tp_rone_ir_check(beacon, 40), 0xB504);
    /* 0xF5B4 with the standard table: the variant differs where a step
     * indexes entry 0 */
    CHECK_EQ(tp_rone_ir_check(quirk, 40), 0x35E5);
    CHECK_EQ(tp_rone_ir_check(zero, 40), 0xFC01);
    CHECK_EQ(tp_rone_ir_check(zero, 16), 0xC0C1);
    CHECK_EQ(tp_rone_ir_check(zero, 9), 0xC0C1);
    /* a dark frame (data and check all zero) never checks, for any p */
    for (p = 1; p <= 48; p++)
        CHECK(tp_rone_ir_check(zero, p) != 0);
    for (i = 0; i < 20000; i++) {
        p = 9 + rnd() % 40;
        random_payload(d, p);
        if (i % 7 == 0) /* runs of zeros hit entry 0 */
            memset(d, 0, 1 + rnd() % 3);
        CHECK_EQ(tp_rone_ir_check(d, p), ref_check(d, p));
    }
}

static void test_frame_tables(void)
{
    unsigned s;
    CHECK_EQ(tp_rone_ir_frame_ticks(8), 229);  /* 26 bits: 22.9 ms */
    CHECK_EQ(tp_rone_ir_frame_ticks(40), 549); /* tripatrol's beacon: 54.9 ms */
    CHECK_EQ(tp_rone_ir_frame_ticks(9), 301);
    CHECK_EQ(tp_rone_ir_frame_ticks(48), 8 * 74 + 21);
    for (s = 0; s < 21; s++) {
        CHECK_EQ(tp_rone_ir_slot_power(s), s == 20 ? 0 : F_POWER[s]);
        CHECK_EQ(tp_rone_ir_slot_range_mm(s), F_MM[s]);
    }
    CHECK_EQ(tp_rone_ir_slot_power(21), 0);
    CHECK_EQ(tp_rone_ir_range_mm(0), 0);
    CHECK_EQ(tp_rone_ir_range_mm(1u << 19), 120);
    CHECK_EQ(tp_rone_ir_range_mm(0x1FFEu), 1093); /* slots 1..12 */
    CHECK_EQ(tp_rone_ir_range_mm(0x1u), 2445);
    CHECK_EQ(tp_rone_ir_range_mm(0x1FFFFFu), 120);
}

static void test_frame_schedule_matches_the_layout(void)
{
    static lay want[8 * 74 + 21];
    tp_rone_ir_frame f;
    uint8_t d[6];
    unsigned p, i, n, t;
    for (i = 0; i < 60; i++) {
        unsigned power = i < 30 ? 255 : 1 + rnd() % 255;
        p = i < 4 ? (unsigned[]){8, 40, 9, 48}[i] : 1 + rnd() % 48;
        random_payload(d, p);
        CHECK_EQ(tp_rone_ir_frame_build(&f, d, p, (uint8_t)power), 0);
        n = ref_layout(d, p, power, want);
        CHECK_EQ(n, tp_rone_ir_frame_ticks(p));
        for (t = 0; t < n; t++) {
            tp_rone_ir_emit e = tp_rone_ir_frame_emit(&f, t);
            CHECK_EQ(e.mask, want[t].mask);
            CHECK_EQ(e.power, want[t].power);
        }
        CHECK_EQ(tp_rone_ir_frame_emit(&f, n).power, 0);
        CHECK_EQ(tp_rone_ir_frame_emit(&f, n + 100).mask, 0xFF);
    }
    /* unused bits set, power 0, bad lengths */
    d[1] = 0x20;
    CHECK_EQ(tp_rone_ir_frame_build(&f, d, 13, 255), -1);
    d[1] = 0x1F;
    CHECK_EQ(tp_rone_ir_frame_build(&f, d, 13, 255), 0);
    CHECK_EQ(tp_rone_ir_frame_build(&f, d, 13, 0), -1);
    CHECK_EQ(tp_rone_ir_frame_build(&f, d, 0, 255), -1);
    CHECK_EQ(tp_rone_ir_frame_build(&f, d, 49, 255), -1);
}

/* the longest run, by enumeration: among the longest, the one that wraps
 * from bit 7 into bit 0 first, then the lowest start */
static void ref_run(uint8_t bits, unsigned *start, unsigned *len)
{
    unsigned s, n, best_n = 0, best_s = 0;
    int best_wrap = 0;
    if (bits == 0xFF) {
        *start = 0;
        *len = 8;
        return;
    }
    for (s = 0; s < 8; s++)
        for (n = 1; n <= 8; n++) {
            unsigned k, ok = 1;
            int wrap = s + n > 8;
            for (k = 0; k < n; k++)
                ok &= (bits >> ((s + k) % 8)) & 1u;
            /* a maximal run: clear on both sides */
            if (!ok || ((bits >> ((s + 7) % 8)) & 1u) || ((bits >> ((s + n) % 8)) & 1u))
                continue;
            if (n > best_n || (n == best_n && wrap && !best_wrap)) {
                best_n = n;
                best_s = s;
                best_wrap = wrap;
            }
        }
    *start = best_s;
    *len = best_n;
}

/* the r-one's way: a vector sum of the run's directions, as a binary angle */
static int ref_angle(unsigned start, unsigned len, double first_deg)
{
    double x = 0, y = 0, a;
    unsigned k;
    for (k = 0; k < len; k++) {
        a = (first_deg + 45.0 * ((start + k) % 8)) / DEG;
        x += cos(a);
        y += sin(a);
    }
    a = atan2(y, x) * DEG;
    if (a < 0)
        a += 360.0;
    return (int)lround(a * 256.0 / 360.0) & 0xFF;
}

static void test_bearing_and_orientation_every_set(void)
{
    unsigned v, s, n, rs, rn;
    tp_bearing b;
    for (v = 0; v < 256; v++) {
        tp_rone_ir_run((uint8_t)v, &s, &n);
        ref_run((uint8_t)v, &rs, &rn);
        CHECK_EQ(n, rn);
        if (n == rn && n > 0 && n < 8)
            CHECK_EQ(s, rs);
        if (v == 0 || v == 0xFF) {
            CHECK_EQ(tp_rone_ir_bearing((uint8_t)v, &b), -1);
            CHECK_EQ(b, 0);
            CHECK_EQ(tp_rone_ir_orientation((uint8_t)v, &b), -1);
            CHECK_EQ(b, 0);
            continue;
        }
        CHECK_EQ(tp_rone_ir_bearing((uint8_t)v, &b), 0);
        CHECK_EQ(b, ref_angle(rs, rn, 22.5));
        CHECK_EQ(tp_rone_ir_orientation((uint8_t)v, &b), 0);
        CHECK_EQ(b, ref_angle(rs, rn, 0.0));
    }
    /* a few by hand: receiver 0 is at 22.5 degrees, 16 units */
    (void)tp_rone_ir_bearing(0x01, &b);
    CHECK_EQ(b, 16);
    (void)tp_rone_ir_bearing(0x03, &b);
    CHECK_EQ(b, 32);
    (void)tp_rone_ir_bearing(0x81, &b);
    CHECK_EQ(b, 0);
    (void)tp_rone_ir_bearing(0xC1, &b); /* receivers 6, 7, 0: 337.5 degrees */
    CHECK_EQ(b, 240);
    (void)tp_rone_ir_bearing(0x11, &b); /* two single receivers: the lower */
    CHECK_EQ(b, 16);
    (void)tp_rone_ir_bearing(0x89, &b); /* {7,0} wraps and beats {3} */
    CHECK_EQ(b, 0);
    (void)tp_rone_ir_bearing(0x7F, &b); /* 7 of 8: centred on receiver 3 */
    CHECK_EQ(b, 112);
    (void)tp_rone_ir_orientation(0x81, &b); /* emitters 7 and 0: 337.5 degrees */
    CHECK_EQ(b, 240);
    (void)tp_rone_ir_orientation(0x04, &b); /* emitter 2: left */
    CHECK_EQ(b, 64);
}

/* the bit-time ticks of a frame of p bits (before the range slots) */
static unsigned bits_ticks(unsigned p) { return 8 * (10 + p + ref_check_bits(p)); }

static void test_rx_frames_built_by_hand(void)
{
    static lay l[8 * 74 + 21];
    static uint8_t smp[1200];
    tp_rone_ir ir;
    sink s;
    uint8_t d[6];
    unsigned n, lead;
    /* the r-one's own default frame: id 0x2A, on receivers 2 and 3, from
     * emitters 5 and 6, range slots 1..12 (1093 mm) */
    d[0] = 0x2A;
    n = ref_layout(d, 8, 255, l);
    for (lead = 0; lead < 3; lead++) {
        drv_init(&ir, 8, &s);
        feed_idle(&ir, 17 * lead);
        ref_samples(l, n, bits_ticks(8), 0x0C, 0x60, 12, smp);
        feed(&ir, smp, n);
        feed_idle(&ir, 3);
        CHECK_EQ(s.n, 1);
        CHECK_EQ(s.m[0].len, 1);
        CHECK_EQ(s.m[0].data[0], 0x2A);
        CHECK_EQ(s.m[0].receivers, 0x0C);
        CHECK_EQ(s.m[0].emitters, 0x60);
        CHECK_EQ(s.m[0].range_bits, 0x1FFE);
        CHECK_EQ(s.m[0].bearing, 96);      /* 135 degrees: between receivers 2 and 3 */
        CHECK_EQ(s.m[0].orientation, 176); /* 247.5 degrees: between emitters 5 and 6 */
        CHECK_EQ(s.m[0].range_mm, 1093);
        CHECK_EQ(s.m[0].flags, 0);
        CHECK_EQ(ir.stats.rx_frames, 1);
        CHECK_EQ(ir.stats.rx_bad + ir.stats.rx_abandoned + ir.stats.rx_other, 0);
    }
    /* tripatrol's beacon, 40 bits, on receiver 7 only, emitter 0, every slot */
    memcpy(d, (const uint8_t[]){0x01, 0x80, 0x01, 0x02, 0x33}, 5);
    n = ref_layout(d, 40, 255, l);
    drv_init(&ir, 40, &s);
    ref_samples(l, n, bits_ticks(40), 0x80, 0x01, 19, smp);
    feed(&ir, smp, n);
    feed_idle(&ir, 2);
    CHECK_EQ(s.n, 1);
    CHECK_EQ(s.m[0].len, 5);
    CHECK(memcmp(s.m[0].data, d, 5) == 0);
    CHECK_EQ(s.m[0].receivers, 0x80);
    CHECK_EQ(s.m[0].bearing, 240);
    CHECK_EQ(s.m[0].emitters, 0x01);
    CHECK_EQ(s.m[0].orientation, 0);
    CHECK_EQ(s.m[0].range_bits, 0xFFFFEu); /* slots 1..19: slot 0 and 20 are dark */
    CHECK_EQ(s.m[0].range_mm, 120);
    /* the same frame one bit damaged on every receiver: counted, not delivered */
    smp[8 * 12 + 4] ^= 0x80;
    drv_init(&ir, 40, &s);
    feed(&ir, smp, n);
    feed_idle(&ir, 2);
    CHECK_EQ(s.n, 0);
    CHECK_EQ(ir.stats.rx_bad, 1);
    /* a sample a tick off mid-bit changes nothing: only tick 4 counts */
    ref_samples(l, n, bits_ticks(40), 0x80, 0x01, 19, smp);
    smp[8 * 12 + 3] ^= 0x80;
    smp[8 * 20 + 5] ^= 0x80;
    drv_init(&ir, 40, &s);
    feed(&ir, smp, n);
    feed_idle(&ir, 2);
    CHECK_EQ(s.n, 1);
    /* a frame of every length */
    {
        unsigned p;
        for (p = 1; p <= 48; p++) {
            random_payload(d, p);
            n = ref_layout(d, p, 255, l);
            ref_samples(l, n, bits_ticks(p), 0x30, 0x18, 6, smp);
            drv_init(&ir, p, &s);
            feed(&ir, smp, n);
            feed_idle(&ir, 1);
            CHECK_EQ(s.n, 1);
            CHECK(memcmp(s.m[0].data, d, (p + 7) / 8) == 0);
            CHECK_EQ(s.m[0].bearing, 16 * (2 * 4 + 2));
            CHECK_EQ(s.m[0].orientation, 16 * (2 * 3 + 1));
            CHECK_EQ(s.m[0].range_mm, 1904);
        }
    }
}

static void test_rx_dark_frames_fail(void)
{
    static uint8_t smp[700];
    tp_rone_ir ir;
    sink s;
    unsigned p, n;
    /* a start bit and orientation bits, then nothing: all-zero data and
     * check, which no check accepts */
    for (p = 1; p <= 48; p++) {
        n = 8 * (10 + p + ref_check_bits(p)) + 21;
        memset(smp, 0, sizeof smp);
        memset(smp, 0x01, 8 * 9);
        drv_init(&ir, p, &s);
        feed(&ir, smp, n + 1);
        CHECK_EQ(s.n, 0);
        CHECK_EQ(ir.stats.rx_bad, 1);
    }
}

static void test_rx_one_message_however_many_receivers(void)
{
    static lay l[600];
    static uint8_t smp[600];
    tp_rone_ir ir;
    sink s;
    uint8_t d[6] = {0x5C, 0x10, 0x00, 0xFF, 0x7E};
    unsigned n = ref_layout(d, 40, 255, l), t;
    drv_init(&ir, 40, &s);
    ref_samples(l, n, bits_ticks(40), 0x1F, 0xFF, 19, smp);
    /* receiver 4 misses the orientation bits of emitters 0..3 and the
     * range slots past 8: the message ORs what the receivers heard */
    for (t = 8; t < 8 * 5; t++)
        smp[t] &= (uint8_t)~0x10;
    for (t = bits_ticks(40) + 9; t < n; t++)
        smp[t] &= (uint8_t)~0x10;
    feed(&ir, smp, n);
    feed_idle(&ir, 1);
    CHECK_EQ(s.n, 1); /* the r-one would push 5 */
    CHECK_EQ(s.m[0].receivers, 0x1F);
    CHECK_EQ(s.m[0].emitters, 0xFF);
    CHECK_EQ(s.m[0].flags, TP_RONE_IR_F_NO_ORIENTATION);
    CHECK_EQ(s.m[0].bearing, 16 * (0 + 5));
    CHECK_EQ(s.m[0].range_mm, 120);
    /* all 8 receivers: no bearing */
    ref_samples(l, n, bits_ticks(40), 0xFF, 0x02, 3, smp);
    drv_init(&ir, 40, &s);
    feed(&ir, smp, n);
    feed_idle(&ir, 1);
    CHECK_EQ(s.n, 1);
    CHECK_EQ(s.m[0].flags, TP_RONE_IR_F_NO_BEARING);
    CHECK_EQ(s.m[0].bearing, 0);
    CHECK_EQ(s.m[0].orientation, 32);
    CHECK_EQ(s.m[0].range_mm, 2174);
    CHECK_EQ(ir.stats.rx_no_bearing, 1);
}

static void test_rx_two_payloads_aligned(void)
{
    static lay a[600], b[600];
    static uint8_t sa[600], sb[600];
    tp_rone_ir ir;
    sink s;
    uint8_t da[6] = {1, 2, 3, 4, 5}, db[6] = {9, 8, 7, 6, 5};
    unsigned n = ref_layout(da, 40, 255, a), t;
    (void)ref_layout(db, 40, 255, b);
    ref_samples(a, n, bits_ticks(40), 0x30, 0x01, 19, sa); /* receivers 4, 5 */
    ref_samples(b, n, bits_ticks(40), 0x03, 0x01, 19, sb); /* receivers 0, 1 */
    for (t = 0; t < n; t++)
        sa[t] |= sb[t];
    drv_init(&ir, 40, &s);
    feed(&ir, sa, n);
    feed_idle(&ir, 1);
    /* the first receiver with a good check defines the message */
    CHECK_EQ(s.n, 1);
    CHECK(memcmp(s.m[0].data, db, 5) == 0);
    CHECK_EQ(s.m[0].receivers, 0x03);
    CHECK_EQ(ir.stats.rx_other, 2);
}

static void test_rx_glitch_abandoned_then_frame(void)
{
    static lay l[600];
    static uint8_t smp[700];
    tp_rone_ir ir;
    sink s;
    uint8_t d[6] = {0x42, 0, 0, 0, 0x11};
    unsigned n = ref_layout(d, 40, 255, l);
    memset(smp, 0, sizeof smp);
    smp[0] = 0x04; /* a one-tick glitch */
    ref_samples(l, n, bits_ticks(40), 0x04, 0x04, 19, smp + 6);
    drv_init(&ir, 40, &s);
    feed(&ir, smp, n + 7);
    CHECK_EQ(ir.stats.rx_abandoned, 1);
    CHECK_EQ(s.n, 1);
    CHECK(memcmp(s.m[0].data, d, 5) == 0);
}

static void test_rx_back_to_back(void)
{
    static lay l[600];
    static uint8_t smp[1200];
    tp_rone_ir ir;
    sink s;
    uint8_t d1[6] = {0x01, 0x00, 0x07, 0x00, 0x01}, d2[6] = {0x01, 0x80, 0x09, 0x00, 0x02};
    unsigned n = ref_layout(d1, 40, 255, l);
    ref_samples(l, n, bits_ticks(40), 0x40, 0x10, 10, smp);
    (void)ref_layout(d2, 40, 255, l);
    ref_samples(l, n, bits_ticks(40), 0x40, 0x10, 10, smp + n); /* the second starts at once */
    drv_init(&ir, 40, &s);
    feed(&ir, smp, 2 * n);
    feed_idle(&ir, 1);
    CHECK_EQ(s.n, 2);
    CHECK(memcmp(s.m[0].data, d1, 5) == 0);
    CHECK(memcmp(s.m[1].data, d2, 5) == 0);
}

/* A receiver takes part only where the frame's own light shows: lit through
 * the start bit, dark in the space bit, lit in range slot 1 or 2. */
static void test_rx_own_light_rules(void)
{
    static lay l[600];
    static uint8_t smp[700];
    tp_rone_ir ir;
    sink s;
    uint8_t d[6] = {0x01, 0x00, 0x00, 0x21, 0x09};
    unsigned n = ref_layout(d, 40, 255, l), b = bits_ticks(40), k;
    for (k = 0; k < 4; k++) {
        ref_samples(l, n, b, 0x04, 0x04, 19, smp);
        if (k == 1)
            smp[8 * 65 + 4] = 0x04; /* the space bit lit */
        if (k == 2)
            smp[b + 1] = smp[b + 2] = 0; /* slots 1 and 2 dark (3.. lit) */
        if (k == 3)
            smp[5] = 0; /* a start bit that breaks off */
        drv_init(&ir, 40, &s);
        feed(&ir, smp, n);
        feed_idle(&ir, 2);
        CHECK_EQ(s.n, k == 0 ? 1u : 0u);
        CHECK_EQ(ir.stats.rx_bad, k == 1 || k == 2 ? 1u : 0u);
        /* (the rest of a broken start bit is detected again, and dropped) */
        CHECK(k == 3 ? ir.stats.rx_abandoned >= 1 : ir.stats.rx_abandoned == 0);
    }
}

/* Another frame seen a whole number of bits late by a receiver that the
 * first frame did not reach, after some other light that looked like a
 * start bit (the tail of a frame missed): its window holds the other
 * frame shifted, which passes a zero-initialised CRC whenever the bits
 * shifted out and in are 0 (found here by trying payloads).  It must not
 * be delivered. */
static void test_rx_shifted_frames_rejected(void)
{
    static lay lx[600], ly[600];
    static uint8_t sx[800], sy[800];
    tp_rone_ir ir;
    sink s;
    uint8_t dx[6] = {0x01, 0x00, 0x00, 0x0A, 0x11}, dy[6], w[6];
    unsigned n = ref_layout(dx, 40, 255, lx), b = bits_ticks(40), k, t, tries, found = 0;
    ref_samples(lx, n, b, 0x01, 0x01, 19, sx); /* X on receiver 0 */
    for (k = 1; k <= 2; k++)
        for (tries = 0; tries < 5000; tries++) {
            unsigned bit;
            uint16_t chk = 0;
            random_payload(dy, 40);
            (void)ref_layout(dy, 40, 255, ly);
            memset(sy, 0, sizeof sy);
            ref_samples(ly, n, b, 0x10, 0x01, 19, sy + 8 * k); /* Y on receiver 4, k bits late */
            /* what receiver 4 holds, sampled on X's clock */
            memset(w, 0, sizeof w);
            for (bit = 0; bit < 56; bit++)
                if (sy[4 + 8 * (9 + bit)] & 0x10) {
                    if (bit < 40)
                        w[bit / 8] |= (uint8_t)(1u << (bit % 8));
                    else
                        chk |= (uint16_t)(1u << (bit - 40));
                }
            if (ref_check(w, 40) != chk || memcmp(w, dy, 5) == 0)
                continue;
            found++;
            for (t = 0; t < n + 8 * k; t++)
                sy[t] |= t < n ? sx[t] : 0;
            for (t = 0; t < 8; t++)
                sy[t] |= 0x10;
            drv_init(&ir, 40, &s);
            feed(&ir, sy, n + 8 * k);
            feed_idle(&ir, 600);
            /* X, from receiver 0 alone; receiver 4's window counts for nothing */
            CHECK(s.n >= 1);
            CHECK(memcmp(s.m[0].data, dx, 5) == 0);
            CHECK_EQ(s.m[0].receivers, 0x01);
            CHECK_EQ(ir.stats.rx_other, 0);
            for (t = 0; t < s.n && t < GOT_MAX; t++)
                CHECK(memcmp(s.m[t].data, w, 5) != 0);
            break;
        }
    CHECK_EQ(found, 2); /* both shifts had a payload that passes the CRC */
}

/* own frames: the emission fed back to the receivers, as reflections */
static void test_echoes(void)
{
    tp_rone_ir ir;
    sink s;
    uint8_t d[6] = {0x01, 0x00, 0x2A, 0x00, 0x05};
    unsigned t, k;
    tp_rone_ir_emit e = {0xFF, 0};
    for (k = 0; k < 2; k++) {
        drv_init(&ir, 40, &s);
        ir.cfg.echoes = (uint8_t)k;
        CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 1);
        for (t = 0; t < 700; t++)
            e = tp_rone_ir_step(&ir, e.power != 0 ? e.mask : 0);
        CHECK_EQ(ir.stats.tx_frames, 1);
        CHECK_EQ(ir.stats.rx_echoes, 1);
        CHECK_EQ(ir.stats.rx_frames, 0);
        CHECK_EQ(s.n, k);
        if (k == 1) {
            CHECK(s.m[0].flags & TP_RONE_IR_F_ECHO);
            CHECK(memcmp(s.m[0].data, d, 5) == 0);
        }
    }
    /* the same bytes from another robot, while we are quiet: a frame */
    {
        static lay l[600];
        static uint8_t smp[600];
        unsigned n = ref_layout(d, 40, 255, l);
        ref_samples(l, n, bits_ticks(40), 0x01, 0x01, 19, smp);
        drv_init(&ir, 40, &s);
        feed(&ir, smp, n);
        feed_idle(&ir, 1);
        CHECK_EQ(ir.stats.rx_echoes, 0);
        CHECK_EQ(s.n, 1);
        CHECK_EQ(s.m[0].flags & TP_RONE_IR_F_ECHO, 0);
    }
}

static void test_send_api(void)
{
    tp_rone_ir ir;
    tp_rone_ir_cfg cfg;
    sink s;
    uint8_t d[6] = {1, 2, 3, 4, 5, 6};
    unsigned t;
    drv_init(&ir, 40, &s);
    CHECK_EQ(tp_rone_ir_busy(&ir), 0);
    CHECK_EQ(tp_rone_ir_send(&ir, d, 4), -1);
    CHECK_EQ(tp_rone_ir_send(&ir, d, 6), -1);
    CHECK_EQ(ir.stats.tx_rejected, 2);
    CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 1);
    CHECK_EQ(tp_rone_ir_busy(&ir), 1);
    CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 0); /* still in the mailbox */
    feed_idle(&ir, 100);
    CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 0); /* on the air */
    CHECK_EQ(ir.stats.tx_busy, 2);
    feed_idle(&ir, 449);
    CHECK_EQ(tp_rone_ir_busy(&ir), 0); /* 549 ticks, one for the mailbox */
    CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 1);
    /* 13 bits: the top 3 bits of byte 1 must be zero */
    drv_init(&ir, 13, &s);
    d[1] = 0x20;
    CHECK_EQ(tp_rone_ir_send(&ir, d, 2), -1);
    d[1] = 0x1F;
    CHECK_EQ(tp_rone_ir_send(&ir, d, 2), 1);
    /* a bad configuration */
    tp_rone_ir_cfg_default(&cfg, 0);
    CHECK_EQ(tp_rone_ir_init(&ir, &cfg), -1);
    CHECK_EQ(tp_rone_ir_send(&ir, d, 0), -1);
    CHECK_EQ(tp_rone_ir_step(&ir, 0xFF).power, 0);
    tp_rone_ir_cfg_default(&cfg, 49);
    CHECK_EQ(tp_rone_ir_init(&ir, &cfg), -1);
    tp_rone_ir_cfg_default(&cfg, 8);
    cfg.power = 0;
    CHECK_EQ(tp_rone_ir_init(&ir, &cfg), -1);
    for (t = 0; t < 10; t++)
        CHECK_EQ(tp_rone_ir_step(&ir, 0xFF).power, 0);
}

/* ---- the mailbox, with the tick run at every point send can be pre-empted */
static tp_rone_ir g_pre;
static int g_pre_at, g_pre_calls;
static lay g_trace[1200];
static unsigned g_trace_n;

static void pre_tick(void)
{
    tp_rone_ir_emit e = tp_rone_ir_step(&g_pre, 0);
    if (g_trace_n < 1200) {
        g_trace[g_trace_n].mask = e.mask;
        g_trace[g_trace_n++].power = e.power;
    }
}

/* send's points, in order: before the copy (0), after each byte (1),
 * after publishing (2): the tick runs twice at the g_pre_at-th */
static void pre_hook(struct tp_rone_ir *ir, int where)
{
    (void)where;
    if (ir == &g_pre && g_pre_calls++ == g_pre_at) {
        pre_tick();
        pre_tick();
    }
}

static void test_send_preempted_everywhere(void)
{
    static lay want[600];
    uint8_t d[6] = {0xA5, 0x5A, 0x0F, 0xF0, 0x81};
    unsigned n = ref_layout(d, 40, 255, want), t, first;
    sink s;
    rim_preempt = pre_hook;
    for (g_pre_at = 0; g_pre_at < 7; g_pre_at++) {
        drv_init(&g_pre, 40, &s);
        g_trace_n = 0;
        g_pre_calls = 0;
        CHECK_EQ(tp_rone_ir_send(&g_pre, d, 5), 1);
        CHECK_EQ(g_pre_calls, 7);
        CHECK_EQ(g_trace_n, 2);
        for (t = 0; t < 700; t++)
            pre_tick();
        /* exactly one frame went out, and it is the bytes handed over */
        for (first = 0; first < g_trace_n && g_trace[first].power == 0; first++)
            ;
        CHECK(first + n <= g_trace_n);
        for (t = 0; t < n && first + t < g_trace_n; t++) {
            CHECK_EQ(g_trace[first + t].mask, want[t].mask);
            CHECK_EQ(g_trace[first + t].power, want[t].power);
        }
        for (t = first + n; t < g_trace_n; t++)
            CHECK_EQ(g_trace[t].power, 0);
        CHECK_EQ(g_pre.stats.tx_frames, 1);
        /* a tick inside the copy finds nothing; once published, the first
         * tick takes it */
        CHECK_EQ(first, g_pre_at < 6 ? 2u : 0u);
    }
    rim_preempt = 0;
}

/* ---- listening before sending ------------------------------------------------ */
static void test_backoff_waits_for_quiet(void)
{
    static lay l[600];
    static uint8_t smp[600];
    tp_rone_ir ir;
    sink s;
    uint8_t d[6] = {0x01, 0x00, 0x03, 0x00, 0x04}, other[6] = {0x01, 0x00, 0x09, 0x00, 0x07};
    unsigned n = ref_layout(other, 40, 255, l), t, start, trial, lo = 1000, hi = 0;
    ref_samples(l, n, bits_ticks(40), 0x22, 0x01, 19, smp);
    for (trial = 0; trial < 40; trial++) {
        tp_rone_ir_emit e;
        drv_init(&ir, 40, &s);
        ir.cfg.backoff_ticks = 32;
        ir.rng = 1u + trial * 7919u;
        /* another robot's frame begins; ours is handed over 50 ticks in */
        start = 0;
        for (t = 0; t < n + 200; t++) {
            if (t == 50)
                CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 1);
            e = tp_rone_ir_step(&ir, t < n ? smp[t] : 0);
            if (!start && e.power != 0 && t >= 50)
                start = t;
        }
        /* the other frame is processed at tick n; ours starts 1..32 quiet
         * ticks later (its first light is computed the tick before) */
        CHECK(start >= n && start <= n + 32);
        if (start < lo)
            lo = start;
        if (start > hi)
            hi = start;
        CHECK_EQ(ir.stats.tx_deferred, 1);
        CHECK_EQ(ir.stats.tx_forced, 0);
        CHECK_EQ(s.n, 1); /* and the other frame was heard whole */
    }
    CHECK(hi - lo >= 16); /* the backoffs are spread */
    /* a receiver stuck lit: the frame goes after defer_max_ticks anyway
     * (handed over at tick 10; it waits from tick 10 to tick 309) */
    drv_init(&ir, 40, &s);
    ir.cfg.backoff_ticks = 8;
    ir.cfg.defer_max_ticks = 300;
    start = 0;
    for (t = 0; t < 1000; t++) {
        tp_rone_ir_emit e;
        if (t == 10)
            CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 1);
        e = tp_rone_ir_step(&ir, 0x01);
        if (!start && e.power != 0)
            start = t;
    }
    CHECK_EQ(ir.stats.tx_forced, 1);
    CHECK_EQ(ir.stats.tx_deferred, 1);
    CHECK_EQ(start, 10 + 299);
    /* with no listening (the r-one's way) it starts at once */
    drv_init(&ir, 40, &s);
    CHECK_EQ(tp_rone_ir_send(&ir, d, 5), 1);
    CHECK_EQ(tp_rone_ir_step(&ir, 0x01).power, 255);
    CHECK_EQ(ir.stats.tx_deferred, 0);
}

/* ================================ part 2 ======================================= */

static rim_robot g_bots[8];
static rim_world g_w;
static tp_rone_ir_hw g_hw[8];
static sink g_sink[8];

static void hw_cfg(tp_rone_ir_cfg *cfg, unsigned p, unsigned i, int listen)
{
    tp_rone_ir_cfg_default(cfg, p);
    cfg->on_msg = sink_fn;
    cfg->ctx = &g_sink[i];
    cfg->seed = 0x9E3779B9u * (i + 1);
    if (listen)
        cfg->backoff_ticks = 128;
    memset(&g_sink[i], 0, sizeof g_sink[i]);
}

/* the width the facts give power p: 1315 x (p + 1) / 512 at 50 MHz */
static uint32_t facts_width(unsigned p) { return p ? (1315u * (p + 1)) >> 9 : 0; }

static void test_hw_init(void)
{
    tp_rone_ir_cfg cfg;
    rim_regs *m = &g_bots[0].regs;
    rim_world_init(&g_w, g_bots, 1);
    /* other drivers' bits already set: Timer1B running, PB2 / PB6 outputs,
     * the motors' PWM outputs, the CAN pins left on PD0/PD1 */
    m->rcgc0 = 1u << 24;
    m->rcgc1 = 1u << 17;
    m->rcgc2 = 1u << 0;
    m->t_cfg = 4;
    m->t_tbmr = 1;
    m->t_tbilr = 777;
    m->t_ctl = 0x100;
    m->t_imr = 0x100;
    m->gpio[0].dir = 0x44;
    m->gpio[0].den = 0x44;
    m->gpio[0].data = 0x40;
    m->gpio[1].afsel = 0x03;
    m->gpio[1].den = 0x03;
    m->gpio[2].den = 0x02;
    m->gpio[2].dir = 0x02;
    hw_cfg(&cfg, 40, 0, 0);
    CHECK_EQ(rim_start(&g_w, 0, 0, &g_hw[0], &cfg, SYSCLK), 0);
    /* clocks on, others' kept */
    CHECK_EQ(m->rcgc0, (1u << 24) | (1u << 20));
    CHECK_EQ(m->rcgc1, 1u << 17);
    CHECK_EQ(m->rcgc2, 0x1Bu);
    /* pins */
    CHECK_EQ(m->gpio[1].dir & 0xFF, 0);
    CHECK_EQ(m->gpio[1].afsel, 0);
    CHECK_EQ(m->gpio[1].den, 0xFF);
    CHECK_EQ(m->gpio[0].dir, 0x5C);
    CHECK_EQ(m->gpio[0].den, 0x5C);
    CHECK_EQ(m->gpio[0].afsel, 0);
    CHECK_EQ(m->gpio[0].data & 0x58, 0x40); /* PB6 untouched, PB3/PB4 low */
    CHECK_EQ(m->gpio[2].afsel, 0x01);
    CHECK_EQ(m->gpio[2].den, 0x03);
    CHECK_EQ(m->gpio[2].dir, 0x02);
    /* the carrier: 38 kHz up/down from 50 MHz, inverted, dark */
    CHECK_EQ(m->g2_load, 657);
    CHECK_EQ(m->g2_gena, 0xB0);
    CHECK_EQ(m->g2_ctl, 0x03);
    CHECK_EQ(m->g2_cmpa, 657);
    CHECK_EQ(m->pwm_invert, 0x10);
    CHECK_EQ(m->pwm_enable, 0x10);
    CHECK_EQ(g_hw[0].period, 1315);
    /* every emitter enabled, none lit */
    CHECK_EQ(m->latch, 0x00);
    {
        uint32_t lit, per;
        CHECK_EQ(rim_lit(m, &lit, &per), 0xFF);
        CHECK_EQ(lit, 0);
        CHECK_EQ(per, 1314);
    }
    /* the tick: exactly 100 us; Timer1B as it was */
    CHECK_EQ(rim_tick_clocks(m), 5000);
    CHECK_EQ(m->t_tamr, 2);
    CHECK_EQ(m->t_tbmr, 1);
    CHECK_EQ(m->t_tbilr, 777);
    CHECK_EQ(m->t_ctl, 0x101);
    CHECK_EQ(m->t_imr, 0x101);
    CHECK_EQ(rim_misuse_total(m), 0);
    /* and it ticks */
    rim_run_until(&g_w, MS(10) + 1);
    CHECK_EQ(g_bots[0].ticks, 100);
    CHECK_EQ(g_hw[0].ticks, 100);
    CHECK_EQ(rim_misuse_total(m), 0);
}

static void test_hw_clocks(void)
{
    tp_rone_ir_cfg cfg;
    rim_regs *m = &g_bots[0].regs;
    CHECK_EQ(tp_rone_ir_hw_cmp(657, 1315, 255), 329);
    CHECK_EQ(tp_rone_ir_hw_cmp(657, 1315, 0), 657);
    CHECK_EQ(tp_rone_ir_hw_cmp(657, 1315, 80), 657 - 104);
    /* the PWM clock divided by 2 in RCC: the carrier's period follows */
    rim_world_init(&g_w, g_bots, 1);
    m->rcc = (m->rcc & ~(7u << 17)) | (1u << 20); /* USEPWMDIV, PWMDIV 0: / 2 */
    hw_cfg(&cfg, 40, 0, 0);
    CHECK_EQ(rim_start(&g_w, 0, 0, &g_hw[0], &cfg, SYSCLK), 0);
    CHECK_EQ(g_hw[0].period, 657);
    CHECK_EQ(m->g2_load, 328);
    /* the crystal's 8 MHz (no PLL): still 100 us, still 38 kHz */
    rim_world_init(&g_w, g_bots, 1);
    CHECK_EQ(rim_start(&g_w, 0, 0, &g_hw[0], &cfg, 8000000u), 0);
    CHECK_EQ(rim_tick_clocks(m), 800);
    CHECK_EQ(g_hw[0].period, 210);
    CHECK_EQ(rim_misuse_total(m), 0);
    /* clocks nothing can be made from: refused, nothing touched */
    rim_world_init(&g_w, g_bots, 1);
    CHECK_EQ(rim_start(&g_w, 0, 0, &g_hw[0], &cfg, 100000u), -1);
    CHECK_EQ(rim_start(&g_w, 0, 0, &g_hw[0], &cfg, 900000000u), -1);
    CHECK_EQ(m->rcgc0 | m->rcgc1 | m->rcgc2, 0);
    cfg.payload_bits = 0;
    CHECK_EQ(rim_start(&g_w, 0, 0, &g_hw[0], &cfg, SYSCLK), -1);
    CHECK_EQ(m->rcgc0 | m->rcgc1 | m->rcgc2, 0);
}

/* robot 0's emitters after each of its ticks */
typedef struct trace {
    uint8_t lit[1400];
    uint32_t clocks[1400];
    unsigned n;
} trace;
static trace g_tr;

static void trace_tick(void *ctx, rim_world *w, unsigned i)
{
    trace *tr = (trace *)ctx;
    uint32_t lit, per;
    uint8_t mask = rim_lit(&w->robot[i].regs, &lit, &per);
    if (i != 0 || tr->n >= 1400)
        return;
    tr->lit[tr->n] = lit ? mask : 0;
    tr->clocks[tr->n++] = lit;
}

static void test_hw_frame_leaves_as_laid_out(void)
{
    static lay want[8 * 74 + 21];
    tp_rone_ir_cfg cfg;
    rim_regs *m = &g_bots[0].regs;
    uint8_t d[6];
    unsigned k, t, n, first, p;
    for (k = 0; k < 6; k++) {
        unsigned power = k < 3 ? 255 : 60 + 40 * k;
        p = (unsigned[]){40, 8, 48, 40, 21, 33}[k];
        random_payload(d, p);
        rim_world_init(&g_w, g_bots, 1);
        g_bots[0].self_echo = 0;
        memset(&g_tr, 0, sizeof g_tr);
        g_w.after_tick = trace_tick;
        g_w.ctx = &g_tr;
        hw_cfg(&cfg, p, 0, 0);
        cfg.power = (uint8_t)power;
        CHECK_EQ(rim_start(&g_w, 0, 1234, &g_hw[0], &cfg, SYSCLK), 0);
        rim_run_until(&g_w, MS(1));
        CHECK_EQ(g_hw[0].shifts, 1);
        CHECK_EQ(g_tr.n, 9);
        CHECK_EQ(tp_rone_ir_send(&g_hw[0].ir, d, (p + 7) / 8), 1);
        rim_run_until(&g_w, MS(120));
        n = ref_layout(d, p, power, want);
        for (first = 0; first < g_tr.n && g_tr.lit[first] == 0; first++)
            ;
        CHECK_EQ(first, 10); /* taken by the 10th tick, out from the 11th */
        for (t = 0; t < n; t++) {
            unsigned at = first + t;
            uint8_t lit_want = want[t].power ? want[t].mask : 0;
            /* lit for the width the facts give that power (the
             * comparator's half-width rounding: at most one clock short) */
            uint32_t w_want = facts_width(want[t].power);
            CHECK_EQ(g_tr.lit[at], lit_want);
            CHECK(g_tr.clocks[at] <= w_want && g_tr.clocks[at] + 1 >= w_want);
        }
        for (t = first + n; t < g_tr.n; t++)
            CHECK_EQ(g_tr.lit[t], 0);
        /* 9 loads: 0x01, 0x02, ..., 0x80 for the orientation bits, then all
         * again; one clock each of 8 bits and one more */
        CHECK_EQ(g_hw[0].shifts, 10);
        CHECK_EQ(m->clocks, 90);
        CHECK_EQ(m->misuse[RIM_MIS_SHIFT_LIT], 0);
        CHECK_EQ(rim_misuse_total(m), 0);
        CHECK_EQ(g_hw[0].ir.stats.tx_frames, 1);
    }
    /* the power's duty as the facts' table has it: 50.0 % at 255, 15.8 % at 80 */
    CHECK(fabs(facts_width(255) / 1315.0 - 0.500) < 0.001);
    CHECK(fabs(facts_width(80) / 1315.0 - 0.158) < 0.001);
}

/* ================================ part 3 ======================================= */

static double wrap180(double a)
{
    a = fmod(a, 360.0);
    if (a > 180.0)
        a -= 360.0;
    if (a <= -180.0)
        a += 360.0;
    return a;
}

static double bdeg(tp_bearing b) { return b * 360.0 / 256.0; }

/* the geometry's answer for receiver robot j hearing robot i */
typedef struct expect {
    double d, phi, psi;   /* mm; i seen from j; j seen from i (degrees) */
    uint8_t receivers, emitters;
    unsigned range_mm;
    int near_edge;        /* too close to a cone's or a range's edge to judge */
} expect;

static const unsigned RANGES[10] = {2445, 2174, 1904, 1634, 1364, 1093, 823, 553, 282, 120};

static expect geometry(const rim_world *w, unsigned i, unsigned j)
{
    const rim_robot *a = &w->robot[i], *b = &w->robot[j];
    expect e;
    unsigned r, k;
    double dx = a->x - b->x, dy = a->y - b->y;
    memset(&e, 0, sizeof e);
    e.d = sqrt(dx * dx + dy * dy);
    e.phi = wrap180(atan2(dy, dx) * DEG - b->heading * DEG);
    e.psi = wrap180(atan2(-dy, -dx) * DEG - a->heading * DEG);
    for (r = 0; r < 8; r++) {
        double off = fabs(wrap180(e.phi - (22.5 + 45.0 * r)));
        if (off <= w->rx_half)
            e.receivers |= (uint8_t)(1u << r);
        if (fabs(off - w->rx_half) < 0.3)
            e.near_edge = 1;
    }
    for (k = 0; k < 8; k++) {
        double off = fabs(wrap180(e.psi - 45.0 * k));
        if (off <= w->tx_half)
            e.emitters |= (uint8_t)(1u << k);
        if (fabs(off - w->tx_half) < 0.3)
            e.near_edge = 1;
    }
    e.range_mm = 0;
    for (k = 0; k < 10; k++) {
        if (fabs(e.d - RANGES[k]) < 20.0)
            e.near_edge = 1;
        if (RANGES[k] >= e.d)
            e.range_mm = RANGES[k];
    }
    return e;
}

static void place(rim_world *w, unsigned n)
{
    unsigned i, j, tries;
    for (i = 0; i < n; i++)
        for (tries = 0; tries < 1000; tries++) {
            int ok = 1;
            w->robot[i].x = (rnd01() - 0.5) * 3000.0;
            w->robot[i].y = (rnd01() - 0.5) * 3000.0;
            w->robot[i].heading = rnd01() * 6.283185307179586;
            for (j = 0; j < i; j++) {
                double dx = w->robot[i].x - w->robot[j].x, dy = w->robot[i].y - w->robot[j].y;
                if (dx * dx + dy * dy < 140.0 * 140.0)
                    ok = 0;
            }
            if (ok)
                break;
        }
}

/* start n robots' drivers at random phases, with crystal errors of up to
 * +-50 ppm unless g_no_drift */
static int g_no_drift;
static void start_all(rim_world *w, unsigned n, unsigned p, int listen)
{
    unsigned i;
    tp_rone_ir_cfg cfg;
    for (i = 0; i < n; i++) {
        w->robot[i].drift = g_no_drift ? 0 : (int32_t)(rnd() % 33) - 16;
        hw_cfg(&cfg, p, i, listen);
        CHECK_EQ(rim_start(w, i, w->now + (int64_t)(rnd() % (uint32_t)TICK_UNITS), &g_hw[i], &cfg, SYSCLK), 0);
    }
}

static uint8_t beacon_of(unsigned i, uint8_t *d)
{
    d[0] = 0x01;
    d[1] = (uint8_t)((i & 1) << 7);
    d[2] = 0;
    d[3] = (uint8_t)(10 + i);
    d[4] = (uint8_t)rnd();
    return 5;
}

/* the range slots lit (1..n) when the weakest reaching power is that of mm */
static unsigned slots_for(unsigned mm)
{
    unsigned s = 19; /* slot 20 is never lit */
    while (s > 1 && F_MM[s] != mm)
        s--;
    return s;
}

static void test_geometry_many_placements(void)
{
    unsigned placement, heard = 0, out_of_range = 0, judged = 0, cones, slipped = 0;
    /* pass 0: no crystal errors; pass 1 (and 3): +-50 ppm; passes 2, 3:
     * receivers' cones of 56.25 degrees (2 or 3 receivers see a sender) */
    for (cones = 0; cones < 4; cones++) {
        double half = cones < 2 ? 33.75 : 56.25;
        g_no_drift = cones == 0 || cones == 2;
        for (placement = 0; placement < 90; placement++) {
            unsigned n = 2 + placement % 3, i, j;
            rim_world_init(&g_w, g_bots, n);
            g_w.rx_half = g_w.tx_half = half;
            g_w.quiet = 0;
            place(&g_w, n);
            start_all(&g_w, n, 40, placement % 2);
            rim_run_until(&g_w, g_w.now + MS(2));
            for (i = 0; i < n; i++) {
                uint8_t d[6];
                unsigned before[8];
                for (j = 0; j < n; j++)
                    before[j] = g_sink[j].n;
                beacon_of(i, d);
                rim_select(&g_w, i);
                CHECK_EQ(tp_rone_ir_send(&g_hw[i].ir, d, 5), 1);
                rim_run_until(&g_w, g_w.now + MS(62));
                for (j = 0; j < n; j++) {
                    expect e;
                    const tp_rone_ir_msg *m;
                    if (j == i) {
                        CHECK_EQ(g_sink[j].n, before[j]); /* its echo is not delivered */
                        continue;
                    }
                    e = geometry(&g_w, i, j);
                    if (e.d > 2445.0 + 20.0) {
                        CHECK_EQ(g_sink[j].n, before[j]);
                        out_of_range++;
                        continue;
                    }
                    if (e.near_edge)
                        continue;
                    judged++;
                    CHECK_EQ(g_sink[j].n, before[j] + 1);
                    if (g_sink[j].n != before[j] + 1)
                        continue;
                    heard++;
                    m = &g_sink[j].m[before[j]];
                    CHECK(memcmp(m->data, d, 5) == 0);
                    CHECK_EQ(m->receivers, e.receivers);
                    CHECK_EQ(m->emitters, e.emitters);
                    if (g_no_drift) {
                        CHECK_EQ(m->range_mm, e.range_mm);
                        CHECK_EQ(m->range_bits >> 1, (1u << slots_for(e.range_mm)) - 1u);
                    } else if (m->range_mm != e.range_mm) {
                        /* the clocks drifted a tick apart within the frame:
                         * each slot read one early, the next pair's first
                         * slot seen, one bucket short */
                        CHECK_EQ(m->range_bits >> 2, (1u << slots_for(e.range_mm)) - 1u);
                        slipped++;
                    }
                    CHECK_EQ(m->flags, 0);
                    {
                        /* the run's centre, and within half a sixteenth of
                         * the true direction: 16 sectors */
                        unsigned s, len;
                        tp_rone_ir_run(e.receivers, &s, &len);
                        CHECK_EQ(m->bearing, ref_angle(s, len, 22.5));
                        tp_rone_ir_run(e.emitters, &s, &len);
                        CHECK_EQ(m->orientation, ref_angle(s, len, 0.0));
                        CHECK(fabs(wrap180(bdeg(m->bearing) - e.phi)) <= 11.25 + 1e-9);
                        CHECK(fabs(wrap180(bdeg(m->orientation) - e.psi)) <= 11.25 + 1e-9);
                    }
                }
            }
            for (j = 0; j < n; j++) {
                CHECK_EQ(g_hw[j].ir.stats.rx_bad, 0);
                CHECK_EQ(g_hw[j].ir.stats.rx_echoes, 1);
                CHECK_EQ(g_hw[j].ir.stats.tx_frames, 1);
                CHECK_EQ(rim_misuse_total(&g_bots[j].regs), 0);
            }
        }
    }
    g_no_drift = 0;
    printf("  geometry: %u frames checked against the placement (%u heard whole), %u out of range; "
           "with +-50 ppm clocks %u ranges a bucket short\n", judged, heard, out_of_range, slipped);
    CHECK(heard > 400);
    CHECK(out_of_range > 40);
    CHECK(slipped * 20 < judged);
}

/* Two senders in the same receivers' view, their frames overlapping. */
static void overlap(unsigned off, int listen, unsigned *delivered, unsigned *wrong, unsigned *bad)
{
    const uint8_t da[6] = {0x01, 0x00, 0x00, 0x0A, 0x11}, dc[6] = {0x01, 0x80, 0x00, 0x0C, 0x22};
    unsigned k;
    rim_world_init(&g_w, g_bots, 3);
    /* B (robot 1) at the origin facing +x; A (0) and C (2) 1 m ahead of
     * it, 90 mm apart, facing it: both in B's receivers 7 and 0 */
    g_bots[0].x = 1000.0;
    g_bots[0].y = 40.0;
    g_bots[0].heading = 3.14159265;
    g_bots[2].x = 1000.0;
    g_bots[2].y = 130.0;
    g_bots[2].heading = 3.14159265;
    start_all(&g_w, 3, 40, listen);
    rim_run_until(&g_w, g_w.now + MS(1));
    rim_select(&g_w, 0);
    CHECK_EQ(tp_rone_ir_send(&g_hw[0].ir, da, 5), 1);
    rim_run_until(&g_w, g_w.now + off * TICK_UNITS);
    rim_select(&g_w, 2);
    CHECK_EQ(tp_rone_ir_send(&g_hw[2].ir, dc, 5), 1);
    rim_run_until(&g_w, g_w.now + MS(150));
    for (k = 0; k < g_sink[1].n; k++) {
        if (memcmp(g_sink[1].m[k].data, da, 5) == 0 || memcmp(g_sink[1].m[k].data, dc, 5) == 0)
            (*delivered)++;
        else
            (*wrong)++;
    }
    *bad += g_hw[1].ir.stats.rx_bad;
}

static void test_overlapping_senders_garble(void)
{
    /* offsets of the second send, in ticks: within a tick, a bit, the
     * orientation bits, the payload; then one at the first frame's range
     * slots */
    static const unsigned offs[] = {0, 1, 4, 8, 13, 24, 80, 200, 500};
    unsigned k;
    for (k = 0; k < sizeof offs / sizeof offs[0]; k++) {
        unsigned delivered = 0, wrong = 0, bad = 0;
        overlap(offs[k], 0, &delivered, &wrong, &bad);
        CHECK_EQ(wrong, 0); /* nothing half-right is ever delivered */
        CHECK(bad >= 1);    /* the garbled frame is counted */
        if (offs[k] <= 200)
            CHECK_EQ(delivered, 0);
        /* listening first, C hears A beside it and waits: B hears both
         * (unless both start within a tick or two: too soon to hear) */
        delivered = wrong = bad = 0;
        overlap(offs[k], 1, &delivered, &wrong, &bad);
        CHECK_EQ(wrong, 0);
        if (offs[k] >= 4) {
            CHECK_EQ(bad, 0);
            CHECK_EQ(delivered, 2);
            CHECK_EQ(g_hw[2].ir.stats.tx_deferred, 1);
        }
    }
}

/* A swarm's round: everyone in range of everyone, each sends once at a
 * random millisecond of a window, with and without listening first. */
static unsigned swarm_round(unsigned n, int listen, unsigned window_ms, unsigned *wrong)
{
    unsigned i, j, k, delivered = 0;
    int64_t at[8];
    uint8_t d[8][6];
    rim_world_init(&g_w, g_bots, n);
    for (i = 0; i < n; i++) {
        double a = 6.283185307179586 * i / n;
        g_bots[i].x = 500.0 * cos(a);
        g_bots[i].y = 500.0 * sin(a);
        g_bots[i].heading = a + 3.14159 + 0.3 * (rnd01() - 0.5); /* facing the middle */
    }
    g_w.rx_half = g_w.tx_half = 90.0; /* wide cones: everyone sees everyone */
    start_all(&g_w, n, 40, listen);
    for (i = 0; i < n; i++) {
        at[i] = g_w.now + MS(1) + (int64_t)(rnd() % window_ms) * MS(1) + (int64_t)(rnd() % 10) * TICK_UNITS;
        beacon_of(i, d[i]);
    }
    for (k = 0; k < n; k++) {
        unsigned next = n;
        for (i = 0; i < n; i++)
            if (at[i] >= 0 && (next == n || at[i] < at[next]))
                next = i;
        rim_run_until(&g_w, at[next]);
        rim_select(&g_w, next);
        CHECK_EQ(tp_rone_ir_send(&g_hw[next].ir, d[next], 5), 1);
        at[next] = -1;
    }
    rim_run_until(&g_w, g_w.now + MS(400));
    for (j = 0; j < n; j++)
        for (k = 0; k < g_sink[j].n && k < GOT_MAX; k++) {
            const tp_rone_ir_msg *m = &g_sink[j].m[k];
            unsigned from = m->data[3] - 10u;
            if (from >= n || from == j || memcmp(m->data, d[from], 5) != 0) {
                printf("wrong at %u: %02x %02x %02x %02x %02x flags %x rx %02x\n", j, m->data[0], m->data[1], m->data[2], m->data[3], m->data[4], m->flags, m->receivers);
                (*wrong)++;
                continue;
            }
            delivered++;
        }
    for (i = 0; i < n; i++)
        CHECK_EQ(g_hw[i].ir.stats.tx_frames, 1);
    return delivered;
}

static void test_swarm_round_listening(void)
{
    unsigned trial, with = 0, without = 0, wrong = 0, n = 6, total = 0;
    uint32_t seed = g_rng;
    for (trial = 0; trial < 12; trial++)
        with += swarm_round(n, 1, 300, &wrong);
    g_rng = seed;
    for (trial = 0; trial < 12; trial++)
        without += swarm_round(n, 0, 300, &wrong);
    total = 12 * n * (n - 1);
    printf("  6 robots in one another's range, each sending once in 300 ms: %u of %u frames heard "
           "listening first, %u without\n", with, total, without);
    CHECK_EQ(wrong, 0);
    CHECK(with * 10 >= total * 9);
    CHECK(with > without);
}

/* The r-one's own receiver (roneos), written from its description in
 * rone_ir.h's terms: the same sampling, but no look at the start bit, at
 * the space bit or at range slots 1 and 2, one message pushed for every
 * receiver that matches, and the next look a tick after processing.
 * Returns the messages pushed; the first one's byte 0 in *id. */
static unsigned roneos_rx(const uint8_t *smp, unsigned n, unsigned p, uint8_t *id)
{
    unsigned tick, t = 0, busy = 0, c = ref_check_bits(p), bt = bits_ticks(p), pushed = 0, r;
    uint8_t data[8][6];
    uint16_t chk[8];
    for (tick = 0; tick < n; tick++) {
        uint8_t h = smp[tick];
        if (!busy) {
            if (h == 0)
                continue;
            busy = 1;
            t = 0;
            memset(data, 0, sizeof data);
            memset(chk, 0, sizeof chk);
            continue;
        }
        t++;
        if (t < bt) {
            unsigned b = t / 8;
            if (t % 8 != 4 || b < 9 || b >= 9 + p + c)
                continue;
            for (r = 0; r < 8; r++)
                if ((h >> r) & 1u) {
                    if (b < 9 + p)
                        data[r][(b - 9) / 8] |= (uint8_t)(1u << ((b - 9) % 8));
                    else
                        chk[r] |= (uint16_t)(1u << (b - 9 - p));
                }
        } else if (t == bt + 21) {
            int first = -1;
            for (r = 0; r < 8; r++) {
                if (chk[r] != ref_check(data[r], p))
                    continue;
                if (first < 0) {
                    first = (int)r;
                    if (pushed == 0)
                        *id = data[r][0];
                } else if (chk[r] != chk[first] || memcmp(data[r], data[first], (p + 7) / 8) != 0) {
                    continue;
                }
                pushed++;
            }
            busy = 0; /* looks again from the next tick */
        }
    }
    return pushed;
}

/* What a robot with another payload length makes of a frame: the r-one's
 * default 8-bit id payload against tripatrol's 40-bit beacon. */
static void test_other_payload_lengths(void)
{
    static lay l[600];
    static uint8_t smp[1300];
    tp_rone_ir ir;
    sink s;
    uint8_t d[6];
    unsigned id, n, false8 = 0, false_r1 = 0, frames8 = 0, role, v;
    /* a tripatrol robot hears every roneos id: nothing passes its CRC */
    for (id = 0; id < 256; id++) {
        d[0] = (uint8_t)id;
        n = ref_layout(d, 8, 255, l);
        ref_samples(l, n, bits_ticks(8), 0x01, 0x01, 19, smp);
        drv_init(&ir, 40, &s);
        feed(&ir, smp, n);
        feed_idle(&ir, 600);
        CHECK_EQ(s.n, 0);
        CHECK_EQ(ir.stats.rx_bad, 1);
    }
    /* the same through the r-one's own receiver: its one look at an 8-bit
     * frame fails the CRC, for every id */
    for (id = 0; id < 256; id++) {
        uint8_t got;
        d[0] = (uint8_t)id;
        n = ref_layout(d, 8, 255, l);
        ref_samples(l, n, bits_ticks(8), 0x01, 0x01, 19, smp);
        memset(smp + n, 0, 600);
        CHECK_EQ(roneos_rx(smp, n + 600, 40, &got), 0);
        /* and it hears its own kind, of course */
        CHECK_EQ(roneos_rx(smp, n + 10, 8, &got), 1);
        CHECK_EQ(got, id);
    }
    /* a roneos robot (8 bits) hears tripatrol beacons: its first look
     * fails (byte 1 is not the inverse of byte 0: 0x00 or 0x80 against
     * 0xFE); it looks again inside the frame, where 8 bits and the next 8
     * can happen to pass: a phantom id.  This driver at 8 bits, with its
     * look at the frame's own light, takes fewer. */
    for (v = 0; v < 16; v++)
        for (role = 0; role < 2; role++)
            for (id = 0; id < 256; id++) {
                uint8_t got = 0;
                d[0] = 0x01;
                d[1] = (uint8_t)(role << 7);
                d[2] = 0;
                d[3] = (uint8_t)id;
                d[4] = (uint8_t)(v * 17 + role);
                n = ref_layout(d, 40, 255, l);
                ref_samples(l, n, bits_ticks(40), 0x01, 0x01, 19, smp);
                memset(smp + n, 0, 300);
                frames8++;
                if (roneos_rx(smp, n + 300, 8, &got) != 0)
                    false_r1++;
                drv_init(&ir, 8, &s);
                feed(&ir, smp, n + 300);
                false8 += s.n != 0;
            }
    printf("  of %u tripatrol beacons (ids 0..255) the r-one's own 8-bit receiver took a phantom id "
           "from %u, this driver at 8 bits from %u\n", frames8, false_r1, false8);
    CHECK(false8 <= false_r1);
    CHECK(false_r1 * 10 < frames8); /* rare, not impossible: docs/FIRMWARE.md */
}

int main(void)
{
    ref_table_init();
    RUN(test_check_short_payloads);
    RUN(test_check_crc_vectors);
    RUN(test_frame_tables);
    RUN(test_frame_schedule_matches_the_layout);
    RUN(test_bearing_and_orientation_every_set);
    RUN(test_rx_frames_built_by_hand);
    RUN(test_rx_dark_frames_fail);
    RUN(test_rx_one_message_however_many_receivers);
    RUN(test_rx_two_payloads_aligned);
    RUN(test_rx_glitch_abandoned_then_frame);
    RUN(test_rx_back_to_back);
    RUN(test_rx_own_light_rules);
    RUN(test_rx_shifted_frames_rejected);
    RUN(test_echoes);
    RUN(test_send_api);
    RUN(test_send_preempted_everywhere);
    RUN(test_backoff_waits_for_quiet);
    RUN(test_hw_init);
    RUN(test_hw_clocks);
    RUN(test_hw_frame_leaves_as_laid_out);
    RUN(test_geometry_many_placements);
    RUN(test_overlapping_senders_garble);
    RUN(test_swarm_round_listening);
    RUN(test_other_payload_lengths);
    printf("sizeof(tp_rone_ir) = %u, sizeof(tp_rone_ir_hw) = %u bytes\n", (unsigned)sizeof(tp_rone_ir),
           (unsigned)sizeof(tp_rone_ir_hw));
    return check_report("test_rone_ir");
}
