/* rone_ir.c - the r-one's IR frame, its check, the transmit schedule, the
 * receive state machine and the decoding of a frame heard (rone_ir.h). */
#include "rone_ir.h"

#include <string.h>

#define IR_IDLE 0xFFFFu
/* A receiver takes part in a frame only when lit from tick 2 to tick 6
 * after the detection: the start bit, give or take two ticks of where
 * it began, and not a shorter light that happened to cover its middle. */
#define IR_START_FROM 2u
#define IR_START_TO 6u
/* receiver r is judged in range slot IR_JUDGE_AT + r (after slots 1, 2) */
#define IR_JUDGE_AT 3u

/* Range slots: each power level in two consecutive slots (the r-one's
 * guard against sampling a slot's edge), slot 0 dark.  Slot 20's entry is
 * the table's; the transmitter leaves that slot dark. */
static const uint8_t ir_slot_pwr[TP_RONE_IR_RANGE_SLOTS] = {0,   255, 255, 240, 240, 220, 220,
                                                            200, 200, 180, 180, 160, 160, 140,
                                                            140, 120, 120, 100, 100, 80,  80};
static const uint16_t ir_slot_mm[TP_RONE_IR_RANGE_SLOTS] = {
    2445, 2445, 2445, 2174, 2174, 1904, 1904, 1634, 1634, 1364, 1364,
    1093, 1093, 823,  823,  553,  553,  282,  282,  120,  120};

/* CRC-16/ARC (reflected polynomial 0xA001) four bits at a time: entry n
 * is the register after shifting nibble n out (32 bytes of table instead
 * of the byte table's 512). */
static const uint16_t ir_crc_nib[16] = {0x0000, 0xCC01, 0xD801, 0x1400, 0xF001, 0x3C00,
                                        0x2800, 0xE401, 0xA001, 0x6C00, 0x7800, 0xB401,
                                        0x5000, 0x9C01, 0x8801, 0x4400};

unsigned tp_rone_ir_check_bits(unsigned p)
{
    if (p == 0 || p > TP_RONE_IR_PAYLOAD_BITS_MAX)
        return 0;
    return p < TP_RONE_IR_CRC_FROM ? p : TP_RONE_IR_CRC_BITS;
}

uint16_t tp_rone_ir_check(const uint8_t *payload, unsigned p)
{
    uint16_t crc = 0;
    unsigned i, n;
    if (p == 0 || p > TP_RONE_IR_PAYLOAD_BITS_MAX)
        return 0;
    if (p < TP_RONE_IR_CRC_FROM)
        return (uint16_t)(~(unsigned)payload[0] & ((1u << p) - 1u));
    n = (p + 7u) / 8u;
    for (i = 0; i < n; i++) {
        /* the byte table's step T[crc ^ b] ^ crc >> 8, in two nibbles;
         * the variant's entry 0 is 0x0001 (the standard's is 0) */
        unsigned idx = (crc ^ payload[i]) & 0xFFu;
        crc = (uint16_t)((crc >> 4) ^ ir_crc_nib[(crc ^ payload[i]) & 0xFu]);
        crc = (uint16_t)((crc >> 4) ^ ir_crc_nib[(crc ^ (payload[i] >> 4)) & 0xFu]);
        if (idx == 0)
            crc ^= 0x0001u;
    }
    return crc;
}

unsigned tp_rone_ir_frame_ticks(unsigned p)
{
    unsigned c = tp_rone_ir_check_bits(p);
    if (c == 0)
        return 0;
    return TP_RONE_IR_BIT_TICKS * (10u + p + c) + TP_RONE_IR_RANGE_SLOTS;
}

uint8_t tp_rone_ir_slot_power(unsigned s)
{
    return s < TP_RONE_IR_RANGE_SLOTS - 1u ? ir_slot_pwr[s] : 0;
}

uint16_t tp_rone_ir_slot_range_mm(unsigned s)
{
    return s < TP_RONE_IR_RANGE_SLOTS ? ir_slot_mm[s] : 0;
}

int tp_rone_ir_frame_build(tp_rone_ir_frame *f, const uint8_t *data, unsigned p, uint8_t power)
{
    unsigned n = (p + 7u) / 8u;
    if (tp_rone_ir_check_bits(p) == 0 || power == 0)
        return -1;
    if ((p & 7u) != 0 && (data[n - 1u] >> (p & 7u)) != 0)
        return -1;
    memset(f, 0, sizeof *f);
    memcpy(f->data, data, n);
    f->bits = (uint8_t)p;
    f->power = power;
    f->check = tp_rone_ir_check(f->data, p);
    return 0;
}

tp_rone_ir_emit tp_rone_ir_frame_emit(const tp_rone_ir_frame *f, unsigned t)
{
    tp_rone_ir_emit e = {TP_RONE_IR_ALL, 0};
    unsigned p = f->bits, c = tp_rone_ir_check_bits(p), b, bits = 10u + p + c;
    if (c == 0)
        return e;
    if (t >= TP_RONE_IR_BIT_TICKS * bits) {
        e.power = tp_rone_ir_slot_power(t - TP_RONE_IR_BIT_TICKS * bits);
        return e;
    }
    b = t / TP_RONE_IR_BIT_TICKS;
    if (b == 0) {
        e.power = f->power;
    } else if (b <= TP_RONE_IR_ORIENT_BITS) {
        e.mask = (uint8_t)(1u << (b - 1u));
        e.power = f->power;
    } else if (b < 9u + p) {
        b -= 9u;
        e.power = (f->data[b >> 3] >> (b & 7u)) & 1u ? f->power : 0;
    } else if (b < 9u + p + c) {
        e.power = (f->check >> (b - 9u - p)) & 1u ? f->power : 0;
    } /* else the space bit: dark */
    return e;
}

/* ---- decoding ---------------------------------------------------------------- */
void tp_rone_ir_run(uint8_t bits, unsigned *start, unsigned *len)
{
    unsigned from = 0, i, n = 0, best_n = 0, best_s = 0;
    uint32_t ring = (uint32_t)bits | (uint32_t)bits << 8; /* i + 8 is bit i again */
    if (bits == TP_RONE_IR_ALL) {
        *start = 0;
        *len = 8;
        return;
    }
    /* one pass around the ring, runs met in the order they rank among
     * equals: a run through bit 7 into bit 0 first (then start just after
     * the highest clear bit), else from bit 0 up; the first of the
     * longest wins */
    if ((bits & 0x81u) == 0x81u) {
        from = 7;
        while ((bits >> from) & 1u) /* stops: not every bit is set */
            from--;
        from++;
    }
    for (i = from; i < from + 8u; i++) {
        if ((ring >> i) & 1u) {
            if (++n > best_n) {
                best_n = n;
                best_s = (i + 1u - n) & 7u;
            }
        } else {
            n = 0;
        }
    }
    *start = best_s;
    *len = best_n;
}

int tp_rone_ir_bearing(uint8_t receivers, tp_bearing *b)
{
    unsigned s, n;
    *b = 0;
    if (receivers == 0 || receivers == TP_RONE_IR_ALL)
        return -1;
    tp_rone_ir_run(receivers, &s, &n);
    /* receiver i at 16 + 32 i: a run's centre is 16 + 32 s + 16 (n - 1) */
    *b = (tp_bearing)((16u * (2u * s + n)) & 0xFFu);
    return 0;
}

int tp_rone_ir_orientation(uint8_t emitters, tp_bearing *o)
{
    unsigned s, n;
    *o = 0;
    if (emitters == 0 || emitters == TP_RONE_IR_ALL)
        return -1;
    tp_rone_ir_run(emitters, &s, &n);
    /* emitter k at 32 k */
    *o = (tp_bearing)((16u * (2u * s + n - 1u)) & 0xFFu);
    return 0;
}

uint16_t tp_rone_ir_range_mm(uint32_t range_bits)
{
    unsigned s = TP_RONE_IR_RANGE_SLOTS;
    while (s-- > 0)
        if ((range_bits >> s) & 1u)
            return ir_slot_mm[s];
    return 0;
}

/* ---- the driver ------------------------------------------------------------- */
/* a frame waits for quiet at most four frames' time: a few neighbours'
 * frames, not a stuck receiver */
static uint16_t ir_defer_default(unsigned p)
{
    unsigned t = 4u * tp_rone_ir_frame_ticks(p);
    return (uint16_t)(t < 0xFFFFu ? t : 0xFFFFu);
}

void tp_rone_ir_cfg_default(tp_rone_ir_cfg *cfg, unsigned p)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->payload_bits = (uint8_t)(p <= 0xFFu ? p : 0);
    cfg->power = TP_RONE_IR_POWER_MAX;
    cfg->defer_max_ticks = ir_defer_default(p);
    cfg->seed = 1;
}

int tp_rone_ir_init(tp_rone_ir *ir, const tp_rone_ir_cfg *cfg)
{
    unsigned c = tp_rone_ir_check_bits(cfg->payload_bits);
    memset(ir, 0, sizeof *ir);
    ir->rx.t = IR_IDLE;
    if (c == 0 || cfg->power == 0)
        return -1;
    ir->cfg = *cfg;
    ir->check_bits = (uint8_t)c;
    ir->bytes = (uint8_t)((cfg->payload_bits + 7u) / 8u);
    ir->frame_ticks = (uint16_t)tp_rone_ir_frame_ticks(cfg->payload_bits);
    ir->rng = cfg->seed != 0 ? cfg->seed : 1u;
    if (ir->cfg.defer_max_ticks == 0) /* waits stay bounded */
        ir->cfg.defer_max_ticks = ir_defer_default(cfg->payload_bits);
    return 0;
}

int tp_rone_ir_busy(const tp_rone_ir *ir)
{
    return ir->full != 0 || ir->tx_state != TP_RONE_IR_TX_IDLE;
}

int tp_rone_ir_send(tp_rone_ir *ir, const uint8_t *data, size_t len)
{
    unsigned i, p = ir->cfg.payload_bits;
    if (ir->bytes == 0 || len != ir->bytes ||
        ((p & 7u) != 0 && (data[len - 1u] >> (p & 7u)) != 0)) {
        ir->stats.tx_rejected++;
        return -1;
    }
    /* the tick empties the mailbox only once `full` is set, and sets
     * tx_state only from a full mailbox: both read 0 means nothing of
     * ours is in flight, and the tick will not touch `mail` until we
     * publish it */
    if (tp_rone_ir_busy(ir)) {
        ir->stats.tx_busy++;
        return 0;
    }
    TP_RONE_IR_PREEMPT(ir, 0);
    for (i = 0; i < len; i++) {
        ir->mail[i] = data[i];
        TP_RONE_IR_PREEMPT(ir, 1);
    }
    ir->full = 1;
    TP_RONE_IR_PREEMPT(ir, 2);
    return 1;
}

static uint32_t ir_random(tp_rone_ir *ir)
{
    uint32_t x = ir->rng; /* xorshift32 */
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    ir->rng = x;
    return x;
}

/* The transmitter's part of a tick: what goes out next tick. */
static tp_rone_ir_emit ir_tx(tp_rone_ir *ir)
{
    tp_rone_ir_emit e = {TP_RONE_IR_ALL, 0};
    if (ir->tx_state == TP_RONE_IR_TX_IDLE && ir->full) {
        /* send checked the length and the unused bits */
        tp_rone_ir_frame *f = &ir->frame;
        unsigned i;
        for (i = 0; i < TP_RONE_IR_PAYLOAD_MAX; i++)
            f->data[i] = i < ir->bytes ? ir->mail[i] : 0;
        ir->full = 0;
        f->bits = ir->cfg.payload_bits;
        f->power = ir->cfg.power;
        f->check = tp_rone_ir_check(f->data, f->bits);
        ir->tx_state = TP_RONE_IR_TX_WAIT;
        ir->waited = 0;
        ir->backoff = 0;
    }
    if (ir->tx_state == TP_RONE_IR_TX_WAIT) {
        int go = 1;
        if (ir->cfg.backoff_ticks != 0) {
            if (ir->rx.t != IR_IDLE) {
                /* a frame is being heard: wait for it, then for silence */
                if (ir->backoff == 0 && ir->waited == 0)
                    ir->stats.tx_deferred++;
                ir->backoff = (uint8_t)(1u + ir_random(ir) % ir->cfg.backoff_ticks);
                go = 0;
            } else if (ir->backoff != 0) {
                go = --ir->backoff == 0;
            }
            if (!go && ++ir->waited >= ir->cfg.defer_max_ticks) {
                ir->stats.tx_forced++;
                go = 1;
            }
        }
        if (go) {
            ir->tx_state = TP_RONE_IR_TX_ON;
            ir->tx_t = 0;
            ir->stats.tx_frames++;
        }
    }
    if (ir->tx_state == TP_RONE_IR_TX_ON) {
        e = tp_rone_ir_frame_emit(&ir->frame, ir->tx_t);
        if (++ir->tx_t >= ir->frame_ticks)
            ir->tx_state = TP_RONE_IR_TX_IDLE;
        ir->on_air = 1;
    } else {
        ir->on_air = 0;
    }
    return e;
}

/* Our frame is on the air while this one is heard: keep what we send.
 * Ours can decode here only if it began by the start bit's sample, 4
 * ticks after the detection (later, its bits are read a bit off): so we
 * look at the detection and at that sample. */
static void ir_rx_ours(tp_rone_ir *ir, int on_air)
{
    tp_rone_ir_rx *rx = &ir->rx;
    if (on_air && !rx->echo) {
        rx->echo = 1;
        memcpy(rx->echo_data, ir->frame.data, sizeof rx->echo_data);
    }
}

/* A bit sample: bit b of the frame (0 start, 1..8 orientation, ...). */
static void ir_rx_bit(tp_rone_ir *ir, unsigned b, uint8_t heard, int on_air)
{
    tp_rone_ir_rx *rx = &ir->rx;
    unsigned p = ir->cfg.payload_bits, r;
    if (b == 0) {
        ir_rx_ours(ir, on_air);
        return;
    }
    if (b <= TP_RONE_IR_ORIENT_BITS) {
        rx->orient[b - 1u] = heard;
        return;
    }
    if (b >= 9u + p + ir->check_bits) { /* the space bit */
        rx->space = heard;
        return;
    }
    for (r = 0; heard != 0; r++, heard >>= 1) {
        if (!(heard & 1u))
            continue;
        if (b < 9u + p) {
            unsigned j = b - 9u;
            rx->data[r][j >> 3] |= (uint8_t)(1u << (j & 7u));
        } else {
            rx->check[r] |= (uint16_t)(1u << (b - 9u - p));
        }
    }
}

/* a few bytes compared in line: memcmp's call costs more than 6 bytes */
static int ir_same(const uint8_t *a, const uint8_t *b, unsigned n)
{
    while (n-- > 0)
        if (a[n] != b[n])
            return 0;
    return 1;
}

/* Receiver r's part in the frame, judged in range slot IR_JUDGE_AT + r:
 * one receiver a tick, so no tick checks all 8, and slots 1 and 2 are in
 * by then.  Only a receiver that saw this frame's own light takes part:
 * lit through the start bit, dark in the space bit, lit in range slot 1
 * or 2 (full power, as far as the data bits carry).  Another frame's
 * light seen a whole number of bits early or late passes a CRC with a
 * zero initial value whenever the bits shifted out and in are 0 (as often
 * as not for one bit), and then always fails one of the three.  In
 * receiver order, the first with a good check defines the message, the
 * others with the same check and payload join it. */
static void ir_rx_judge(tp_rone_ir *ir, unsigned r)
{
    tp_rone_ir_rx *rx = &ir->rx;
    uint8_t bit = (uint8_t)(1u << r);
    uint8_t own = (uint8_t)(rx->start & ~rx->space & (rx->range[1] | rx->range[2]));
    if (!(own & bit) || rx->check[r] != tp_rone_ir_check(rx->data[r], ir->cfg.payload_bits))
        return;
    if (rx->set == 0) {
        rx->first = (uint8_t)r;
        rx->set = bit;
    } else if (rx->check[r] == rx->check[rx->first] &&
               ir_same(rx->data[r], rx->data[rx->first], ir->bytes)) {
        rx->set |= bit;
    } else {
        ir->stats.rx_other++;
    }
}

/* The tick after range slot 20: one message, or counted. */
static void ir_rx_process(tp_rone_ir *ir)
{
    tp_rone_ir_rx *rx = &ir->rx;
    tp_rone_ir_msg *m = &ir->msg;
    unsigned k;
    uint8_t set = rx->set;
    if (set == 0) {
        ir->stats.rx_bad++;
        return;
    }
    memset(m, 0, sizeof *m);
    memcpy(m->data, rx->data[rx->first], ir->bytes);
    m->len = ir->bytes;
    m->receivers = set;
    for (k = 0; k < TP_RONE_IR_ORIENT_BITS; k++)
        if (rx->orient[k] & set)
            m->emitters |= (uint8_t)(1u << k);
    for (k = 0; k < TP_RONE_IR_RANGE_SLOTS; k++)
        if (rx->range[k] & set)
            m->range_bits |= (uint32_t)1u << k;
    if (tp_rone_ir_bearing(m->receivers, &m->bearing) != 0) {
        m->flags |= TP_RONE_IR_F_NO_BEARING;
        ir->stats.rx_no_bearing++;
    }
    if (tp_rone_ir_orientation(m->emitters, &m->orientation) != 0)
        m->flags |= TP_RONE_IR_F_NO_ORIENTATION;
    m->range_mm = tp_rone_ir_range_mm(m->range_bits);
    if (rx->echo && ir_same(m->data, rx->echo_data, ir->bytes)) {
        ir->stats.rx_echoes++;
        if (!ir->cfg.echoes)
            return;
        m->flags |= TP_RONE_IR_F_ECHO;
    } else {
        ir->stats.rx_frames++;
    }
    if (ir->cfg.on_msg != 0)
        ir->cfg.on_msg(ir->cfg.ctx, m);
}

/* The receiver's part of a tick, with this tick's sample. */
static void ir_rx(tp_rone_ir *ir, uint8_t heard, int on_air)
{
    tp_rone_ir_rx *rx = &ir->rx;
    unsigned bits_ticks = ir->frame_ticks - TP_RONE_IR_RANGE_SLOTS;
    if (rx->t != IR_IDLE) {
        unsigned t = ++rx->t;
        if (t >= IR_START_FROM && t <= IR_START_TO) {
            rx->start &= heard;
            if (rx->start == 0) { /* no start bit: it was no frame */
                ir->stats.rx_abandoned++;
                rx->t = IR_IDLE;
                return;
            }
        }
        if (t < bits_ticks) {
            if (t % TP_RONE_IR_BIT_TICKS == TP_RONE_IR_SAMPLE_TICK)
                ir_rx_bit(ir, t / TP_RONE_IR_BIT_TICKS, heard, on_air);
            return;
        }
        if (t < bits_ticks + TP_RONE_IR_RANGE_SLOTS) {
            unsigned s = t - bits_ticks;
            rx->range[s] = heard;
            if (s >= IR_JUDGE_AT && s < IR_JUDGE_AT + TP_RONE_IR_RECEIVERS)
                ir_rx_judge(ir, s - IR_JUDGE_AT);
            return;
        }
        ir_rx_process(ir);
        rx->t = IR_IDLE;
        /* this tick's sample may already be the next frame's start */
    }
    if (heard != 0) {
        memset(rx, 0, sizeof *rx); /* t = 0: detection */
        rx->start = TP_RONE_IR_ALL;
        ir_rx_ours(ir, on_air);
    }
}

tp_rone_ir_emit tp_rone_ir_step(tp_rone_ir *ir, uint8_t heard)
{
    /* the light on the air during this tick's sample is what the last
     * tick computed: on_air before the transmitter moves on */
    int on_air = ir->on_air;
    tp_rone_ir_emit e;
    if (ir->bytes == 0) {
        e.mask = TP_RONE_IR_ALL;
        e.power = 0;
        return e;
    }
    e = ir_tx(ir);
    ir_rx(ir, heard, on_air);
    return e;
}
