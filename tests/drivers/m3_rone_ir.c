/* m3_rone_ir.c - the IR tick (tp_rone_ir_hw_isr) on a Cortex-M3 under
 * QEMU (-M lm3s6965evb -icount shift=0: one instruction per virtual
 * nanosecond): instructions of an idle tick, of the ticks of a 40-bit frame
 * heard on 7 receivers from 7 emitters (the tick that decodes it, with
 * the longest runs to find, is the longest), of a frame sent (the ticks that load the shift register),
 * and of a frame sent while all 8 receivers hear it back.  A bare image
 * over tests/arm/lm3s.ld; `make bench-rone-ir-m3` (mk/rone_ir.mk) runs it.
 *
 * The registers are RAM here (QEMU models no PWM): each access is a load
 * or a store, as on the part, plus a compare; the port D read returns the
 * scripted sample.  The budget is the tick itself: 100 us, 5000 clocks at
 * 50 MHz.  Output on UART0; exit status 0 when the frames decoded. */
#include <stdint.h>
#include <string.h>

#include "m3rig.h"

static uint32_t m3_regs[64];
static uint8_t m3_heard; /* the receivers active at this tick */

static inline uint32_t m3_rd(uint32_t a)
{
    return a == 0x400073FCu ? (uint32_t)(uint8_t)~m3_heard : m3_regs[(a >> 2) & 63u];
}

static inline void m3_wr(uint32_t a, uint32_t v)
{
    m3_regs[(a >> 2) & 63u] = v;
}

#define TP_RONE_IR_RD(a) m3_rd((uint32_t)(a))
#define TP_RONE_IR_WR(a, v) m3_wr((uint32_t)(a), (uint32_t)(v))
#include "rone_ir.c"
#include "rone_ir_hw.c"

#define M3_CAL 200000u

static tp_rone_ir_hw m3_ir;
static unsigned m3_got;
static uint8_t m3_last[TP_RONE_IR_PAYLOAD_MAX];

static void m3_msg(void *ctx, const tp_rone_ir_msg *m)
{
    (void)ctx;
    m3_got++;
    memcpy(m3_last, m->data, sizeof m3_last);
}

/* One tick, in instructions.  SysTick is too coarse under QEMU (one
 * count per 80 instructions) to time a tick once: it is run M3_REP times
 * from the same state (the driver, its registers, the callback's count
 * restored each time), less the restores timed alone. */
#define M3_REP 64u
static uint32_t m3_cal; /* SysTick counts for 2 x M3_CAL instructions */

static uint32_t m3_instr(uint32_t ticks)
{
    return (uint32_t)((uint64_t)ticks * 2u * M3_CAL / m3_cal);
}

static uint32_t m3_tick(uint8_t heard)
{
    static tp_rone_ir_hw save;
    static uint32_t regs[64];
    uint32_t t0, run, restore, k;
    unsigned got = m3_got;
    save = m3_ir;
    memcpy(regs, m3_regs, sizeof regs);
    m3_heard = heard;
    t0 = m3_now();
    for (k = 0; k < M3_REP; k++) {
        m3_ir = save;
        memcpy(m3_regs, regs, sizeof regs);
        m3_got = got;
        __asm__ volatile("" ::: "memory");
    }
    restore = m3_since(t0);
    t0 = m3_now(); /* the state the tick left stays */
    for (k = 0; k < M3_REP; k++) {
        m3_ir = save;
        memcpy(m3_regs, regs, sizeof regs);
        m3_got = got;
        tp_rone_ir_hw_isr(&m3_ir);
    }
    run = m3_since(t0);
    return run > restore ? m3_instr(run - restore) / M3_REP : 0;
}

static void m3_line(const char *what, uint32_t max, uint32_t sum, uint32_t n)
{
    m3_puts("m3: ");
    m3_puts(what);
    m3_puts(": longest tick ");
    m3_putu(max);
    m3_puts(" instructions, mean ");
    m3_putu(sum / n);
    m3_puts("\n");
}

int main(void)
{
    static const uint8_t beacon[5] = {0x01, 0x80, 0x01, 0x02, 0x33};
    tp_rone_ir_cfg cfg;
    tp_rone_ir_frame f;
    uint32_t t, max, sum, n, i;
    int ok = 1;

    tp_rone_ir_cfg_default(&cfg, 40);
    cfg.on_msg = m3_msg;
    cfg.backoff_ticks = 128;
    ok &= tp_rone_ir_hw_init(&m3_ir, &cfg, 50000000u) == 0;
    ok &= tp_rone_ir_frame_build(&f, beacon, 40, 255) == 0;
    n = m3_ir.ir.frame_ticks;

    m3_tick_start();
    t = M3_CAL;
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(t) : : "cc");
    m3_cal = m3_since(0xFFFFFFu);

    /* idle */
    for (i = 0, max = 0, sum = 0; i < 50; i++) {
        t = m3_tick(0);
        sum += t;
        max = t > max ? t : max;
    }
    m3_line("idle", max, sum, 50);

    /* a frame heard on 7 receivers from 7 emitters, the longest runs to
     * find (and one more tick: the decoding) */
    for (i = 0, max = 0, sum = 0; i <= n; i++) {
        tp_rone_ir_emit e = tp_rone_ir_frame_emit(&f, i);
        t = m3_tick(e.power != 0 && e.mask != 0x80 ? 0x7F : 0);
        sum += t;
        max = t > max ? t : max;
    }
    ok &= m3_got == 1 && memcmp(m3_last, beacon, 5) == 0;
    m3_line("a 40-bit frame heard on 7 receivers from 7 emitters", max, sum, n + 1);

    /* a frame sent, nothing heard */
    ok &= tp_rone_ir_send(&m3_ir.ir, beacon, 5) == 1;
    for (i = 0, max = 0, sum = 0; i < n + 2; i++) {
        t = m3_tick(0);
        sum += t;
        max = t > max ? t : max;
    }
    ok &= m3_ir.ir.stats.tx_frames == 1 && m3_ir.shifts == 10;
    m3_line("a 40-bit frame sent", max, sum, n + 2);

    /* a frame sent and heard back on every receiver */
    ok &= tp_rone_ir_send(&m3_ir.ir, beacon, 5) == 1;
    for (i = 0, max = 0, sum = 0; i < n + 3; i++) {
        t = m3_tick(m3_ir.next.power != 0 ? 0xFF : 0);
        sum += t;
        max = t > max ? t : max;
    }
    ok &= m3_ir.ir.stats.tx_frames == 2 && m3_ir.ir.stats.rx_echoes == 1;
    m3_line("a 40-bit frame sent and heard back on 8 receivers", max, sum, n + 3);
    m3_puts(ok ? "m3: frames decoded as sent\n" : "m3: WRONG\n");
    m3_exit(ok);
    return 0;
}
