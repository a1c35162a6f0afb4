/* m3_rlnc.c - the decoder's cost on the Cortex-M3: a bare-metal program
 * for QEMU's lm3s6965evb (the LM3S8962's memory map, tests/arm/lm3s.ld),
 * run by `make bench-reflash` with -icount shift=0 (one instruction per
 * nanosecond of virtual time) and SysTick on the core clock counting that
 * time.  It decodes pages of k = 32 packets of 26 bytes: every packet
 * uncoded (no loss), 30 % of the uncoded packets lost and made up by coded
 * ones, and every packet coded; and it times the encoder (the gateway).
 * It prints instructions per packet over UART0 and exits through
 * semihosting, with status 0 when every page decoded right.  The decoder's
 * state is the static m3_dec, its size read from the symbol table.
 *
 * Instructions, not cycles: on the Cortex-M3 a load takes 2 cycles and a
 * taken branch 2-3, so cycles are some 1.3-1.7 x the count (the row
 * operation's loop at -Os: 10 instructions, about 16 cycles, a byte).
 */
#include <stdint.h>
#include <string.h>

#include "m3rig.h"
#include "tripatrol/rlnc.h"

#define M3_K 32
#define M3_P 26
#define M3_PAGES 4

tp_rlnc_dec m3_dec;
static uint8_t m3_page[M3_K * M3_P];

/* ticks per 1,000,000 instructions: a loop of known length */
static uint32_t m3_calibrate(void)
{
    uint32_t t0 = m3_now(), n = 250000;
    /* 4 instructions an iteration: nop, nop, subs, bne */
    __asm__ volatile("1: nop\n nop\n subs %0, %0, #1\n bne 1b\n" : "+r"(n) : : "cc");
    return m3_since(t0);
}

static uint32_t m3_rng = 99u;
static uint32_t m3_rand(void)
{
    m3_rng = m3_rng * 1664525u + 1013904223u;
    return m3_rng >> 8;
}

static uint32_t m3_ticks, m3_packets, m3_worst;

static int m3_page_once(unsigned loss_pct, int systematic)
{
    uint8_t pkt[M3_P];
    unsigned seed = systematic ? 0 : M3_K, i;
    tp_rlnc_dec_init(&m3_dec, M3_K, M3_P);
    while (!tp_rlnc_dec_complete(&m3_dec)) {
        uint32_t t0, dt;
        tp_rlnc_encode(m3_page, sizeof m3_page, M3_K, M3_P, (uint16_t)seed, pkt, sizeof pkt);
        if (seed < M3_K && m3_rand() % 100 < loss_pct) {
            seed++;
            continue;
        }
        t0 = m3_now();
        tp_rlnc_dec_add(&m3_dec, (uint16_t)seed, pkt, sizeof pkt);
        dt = m3_since(t0);
        m3_ticks += dt;
        m3_packets++;
        if (dt > m3_worst)
            m3_worst = dt;
        seed++;
    }
    for (i = 0; i < M3_K; i++)
        if (memcmp(tp_rlnc_dec_packet(&m3_dec, i), m3_page + i * M3_P, M3_P) != 0)
            return 0;
    return 1;
}

static void m3_report(const char *what, uint32_t per_mi)
{
    /* instructions = ticks * 1e6 / per_mi */
    m3_puts(what);
    m3_puts(": ");
    m3_putu((uint32_t)((uint64_t)m3_ticks * 1000000u / per_mi / m3_packets));
    if (m3_worst == 0) {
        m3_puts(" instructions\r\n");
        return;
    }
    m3_puts(" instructions per packet received (worst ");
    m3_putu((uint32_t)((uint64_t)m3_worst * 1000000u / per_mi));
    m3_puts(")\r\n");
}

int main(void)
{
    static const struct { const char *what; unsigned loss; int sys; } runs[] = {
        {"decode, uncoded, no loss", 0, 1},
        {"decode, 30 % of the uncoded lost, coded repairs", 30, 1},
        {"decode, every packet coded", 0, 0},
    };
    uint32_t per_mi, i, r, t0;
    int ok = 1;
    uint8_t pkt[M3_P];
    m3_tick_start();
    per_mi = m3_calibrate();
    if (per_mi == 0) {
        m3_puts("m3_rlnc: SysTick does not count\r\n");
        m3_exit(0);
    }
    for (i = 0; i < sizeof m3_page; i++)
        m3_page[i] = (uint8_t)m3_rand();
    m3_puts("re-flash codec on the Cortex-M3 (QEMU -icount), k = 32, payload 26, state ");
    m3_putu(sizeof m3_dec);
    m3_puts(" bytes\r\n");
    for (r = 0; r < sizeof runs / sizeof runs[0]; r++) {
        m3_ticks = m3_packets = m3_worst = 0;
        for (i = 0; i < M3_PAGES; i++)
            ok &= m3_page_once(runs[r].loss, runs[r].sys);
        m3_report(runs[r].what, per_mi);
    }
    m3_ticks = m3_worst = 0;
    m3_packets = 64;
    t0 = m3_now();
    for (i = 0; i < 64; i++)
        tp_rlnc_encode(m3_page, sizeof m3_page, M3_K, M3_P, (uint16_t)(M3_K + i), pkt, sizeof pkt);
    m3_ticks = m3_since(t0);
    m3_report("encode one coded packet (gateway)", per_mi);
    m3_puts(ok ? "m3_rlnc: every page decoded right\r\n" : "m3_rlnc: a page decoded WRONG\r\n");
    m3_exit(ok);
    return 0;
}
