/* fuzz_rone_ir.c - libFuzzer target: the r-one IR driver's receive state
 * machine and transmitter (firmware/drivers/rone_ir/rone_ir.c), one tick
 * at a time.
 *
 * Input: byte 0 the payload length (1 + b % 48 bits), byte 1 options (bit
 * 0 echoes delivered, bit 1 listening first with a backoff of 1 + (b >> 2)
 * ticks), then operations of two bytes `op arg` (and more for some):
 *
 *   op >> 5 = 0..3  the 8 receivers read `arg` for (op & 31) + 1 ticks
 *   4               a whole frame of another robot, its payload the next
 *                   ceil(P / 8) bytes (bits above P cleared), seen by the
 *                   receivers `arg`, from the emitters of the byte after,
 *                   range slots up to slot op & 31 reaching: the light
 *                   comes from tp_rone_ir_frame_emit, the driver's own
 *                   schedule
 *   5               tp_rone_ir_send of the next ceil(P / 8) bytes as they
 *                   are (a bad one is rejected)
 *   6               like 0..3, with the robot's own emission ORed in (its
 *                   reflections) for (op & 31) + 1 ticks
 *   7               (arg + 1) x 8 dark ticks
 *
 * Checked, besides ASan and UBSan:
 *   - every message: ceil(P / 8) bytes, nothing above bit P, at least one
 *     receiver, bearing, orientation, flags and range_mm as the decoding
 *     functions give them for its receivers, emitters and range bits, no
 *     range bit past slot 20, the echo flag only with echoes delivered;
 *   - at most one outcome a tick (frame, echo, bad, abandoned), counters
 *     never fall, one callback per frame (and per echo when delivered);
 *   - the emitters: idle {0xFF, 0} unless a frame is on the air, a frame
 *     at most every frame_ticks ticks;
 *   - a frame of op 4 fed to an idle receiver with nothing else on the air
 *     and every field of its own light visible (a receiver, an emitter,
 *     range slot 1) comes out exactly: payload, receivers, emitters, range.
 *
 *   build/fuzz/fuzz_rone_ir -runs=10000000 build/fuzz/work-rone_ir tests/fuzz/corpus/rone_ir
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "rone_ir.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_CHECK __attribute__((no_sanitize("coverage")))

typedef struct fz {
    tp_rone_ir ir;
    unsigned calls, echoes_seen;
    tp_rone_ir_msg last;
    tp_rone_ir_emit out;    /* what the emitters do this tick */
    unsigned since_frame;   /* ticks since the last frame started */
    uint32_t outcomes;
} fz;

FZ_CHECK static void fz_msg(void *ctx, const tp_rone_ir_msg *m)
{
    fz *f = (fz *)ctx;
    unsigned p = f->ir.cfg.payload_bits, i;
    tp_bearing b;
    if (m->len != (p + 7u) / 8u || m->receivers == 0 || (m->range_bits >> TP_RONE_IR_RANGE_SLOTS) != 0)
        abort();
    for (i = m->len; i < TP_RONE_IR_PAYLOAD_MAX; i++)
        if (m->data[i] != 0)
            abort();
    if ((p & 7u) && (m->data[m->len - 1u] >> (p & 7u)) != 0)
        abort();
    if ((tp_rone_ir_bearing(m->receivers, &b) != 0) != ((m->flags & TP_RONE_IR_F_NO_BEARING) != 0) ||
        b != m->bearing)
        abort();
    if ((tp_rone_ir_orientation(m->emitters, &b) != 0) != ((m->flags & TP_RONE_IR_F_NO_ORIENTATION) != 0) ||
        b != m->orientation)
        abort();
    if (m->range_mm != tp_rone_ir_range_mm(m->range_bits))
        abort();
    if ((m->flags & TP_RONE_IR_F_ECHO) && !f->ir.cfg.echoes)
        abort();
    if (m->flags & TP_RONE_IR_F_ECHO)
        f->echoes_seen++;
    f->calls++;
    f->last = *m;
}

FZ_CHECK static uint32_t fz_outcomes(const tp_rone_ir_stats *s)
{
    return s->rx_frames + s->rx_echoes + s->rx_bad + s->rx_abandoned;
}

FZ_CHECK static void fz_stats_grew(const tp_rone_ir_stats *a, const tp_rone_ir_stats *b)
{
    const uint32_t *x = (const uint32_t *)a, *y = (const uint32_t *)b;
    size_t i;
    for (i = 0; i < sizeof *a / sizeof(uint32_t); i++)
        if (y[i] < x[i])
            abort();
}

/* one tick with this sample */
static void fz_tick(fz *f, uint8_t heard)
{
    tp_rone_ir_stats before = f->ir.stats;
    unsigned calls = f->calls;
    uint32_t out;
    f->out = tp_rone_ir_step(&f->ir, heard);
    fz_stats_grew(&before, &f->ir.stats);
    out = fz_outcomes(&f->ir.stats);
    if (out > f->outcomes + 1u)
        abort();
    f->outcomes = out;
    if (f->calls - calls != (f->ir.stats.rx_frames - before.rx_frames) +
                                (f->ir.cfg.echoes ? f->ir.stats.rx_echoes - before.rx_echoes : 0u))
        abort();
    if (f->since_frame < 0xFFFFu)
        f->since_frame++;
    if (f->ir.stats.tx_frames != before.tx_frames) {
        if (f->since_frame < f->ir.frame_ticks)
            abort();
        f->since_frame = 0;
    }
    if (!f->ir.on_air && (f->out.mask != TP_RONE_IR_ALL || f->out.power != 0))
        abort();
}

FZ_CHECK static void fz_expect(const fz *f, unsigned calls, const uint8_t *d, uint8_t recv, uint8_t facing,
                               unsigned slot_max)
{
    unsigned s;
    uint32_t bits = 0;
    if (f->calls != calls + 1u || memcmp(f->last.data, d, f->last.len) != 0 || f->last.receivers != recv ||
        f->last.emitters != facing)
        abort();
    for (s = 1; s <= slot_max && s < TP_RONE_IR_RANGE_SLOTS - 1u; s++)
        bits |= (uint32_t)1u << s;
    if (f->last.range_bits != bits)
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static fz f;
    tp_rone_ir_cfg cfg;
    size_t at = 2;
    unsigned p, n, k;
    if (size < 2)
        return 0;
    memset(&f, 0, sizeof f);
    p = 1u + data[0] % TP_RONE_IR_PAYLOAD_BITS_MAX;
    tp_rone_ir_cfg_default(&cfg, p);
    cfg.echoes = data[1] & 1u;
    cfg.backoff_ticks = (data[1] & 2u) ? (uint8_t)(1u + (data[1] >> 2)) : 0;
    cfg.on_msg = fz_msg;
    cfg.ctx = &f;
    if (tp_rone_ir_init(&f.ir, &cfg) != 0)
        abort();
    f.since_frame = 0xFFFFu;
    n = (p + 7u) / 8u;
    while (at + 2 <= size) {
        uint8_t op = data[at], arg = data[at + 1];
        at += 2;
        switch (op >> 5) {
        case 4: {
            uint8_t d[TP_RONE_IR_PAYLOAD_MAX] = {0}, facing;
            tp_rone_ir_frame fr;
            unsigned t, ticks = f.ir.frame_ticks, bits_ticks = ticks - TP_RONE_IR_RANGE_SLOTS;
            unsigned slot_max = op & 31u, calls = f.calls;
            int clean;
            if (at + n + 1 > size)
                return 0;
            memcpy(d, data + at, n);
            facing = data[at + n];
            at += n + 1;
            if (p & 7u)
                d[n - 1u] &= (uint8_t)((1u << (p & 7u)) - 1u);
            if (tp_rone_ir_frame_build(&fr, d, p, 255) != 0)
                abort();
            clean = f.ir.rx.t == 0xFFFFu && !tp_rone_ir_busy(&f.ir) && !f.ir.on_air && arg != 0 &&
                    facing != 0 && slot_max >= 1;
            for (t = 0; t < ticks; t++) {
                tp_rone_ir_emit e = tp_rone_ir_frame_emit(&fr, t);
                int lit = e.power != 0 && (e.mask & facing) != 0;
                if (t >= bits_ticks && t - bits_ticks > slot_max)
                    lit = 0;
                fz_tick(&f, lit ? arg : 0);
                clean &= !f.ir.on_air;
            }
            fz_tick(&f, 0);
            if (clean)
                fz_expect(&f, calls, d, arg, facing, slot_max);
            break;
        }
        case 5:
            if (at + n > size)
                return 0;
            (void)tp_rone_ir_send(&f.ir, data + at, n);
            at += n;
            break;
        case 6:
            for (k = 0; k <= (op & 31u); k++)
                fz_tick(&f, (uint8_t)(arg | (f.out.power != 0 ? f.out.mask : 0)));
            break;
        case 7:
            for (k = 0; k < 8u * (arg + 1u); k++)
                fz_tick(&f, 0);
            break;
        default:
            for (k = 0; k <= (op & 31u); k++)
                fz_tick(&f, arg);
            break;
        }
    }
    return 0;
}
