/* m3_count.c - SHA-256 and HMAC-SHA256 on a Cortex-M3 under QEMU
 * (-M lm3s6965evb -icount shift=0: one instruction per virtual nanosecond):
 * the digests of known answers, instructions per 64-byte block and per MAC
 * of a short message, and the stack a MAC really uses.  A bare image over
 * tests/arm/lm3s.ld; `make bench-crypto-m3` (mk/crypto.mk) runs it.
 *
 * SysTick counts the processor clock, whose rate QEMU derives from its own
 * model: a loop of a known number of instructions calibrates the count.
 * Output on UART0; exit through semihosting, status 0 when the digests are
 * right. */
#include <stdint.h>
#include <string.h>

#include "m3rig.h"
#include "tripatrol/hmac.h"
#include "tripatrol/sha256.h"

#define M3_BLOCKS 256u
#define M3_MACS 64u
#define M3_CAL 200000u    /* loop turns of two instructions */
#define M3_PAINT 0xA5A5A5A5u
#define M3_PAINT_WORDS 512u

static uint8_t m3_buf[M3_BLOCKS * TP_SHA256_BLOCK];

static uint32_t m3_ticks(void) { return 0xFFFFFFu - M3_SYST_CVR; }

static int m3_is(const uint8_t *d, const uint8_t *want)
{
    return memcmp(d, want, TP_SHA256_LEN) == 0;
}

/* the deepest word below sp a call wrote (the stack was painted) */
__attribute__((noinline)) static uint32_t m3_mac_stack(const uint8_t *key, uint8_t *mac)
{
    uint32_t sp, *w, *low;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    low = (uint32_t *)(sp - 4u * M3_PAINT_WORDS);
    for (w = low; w < (uint32_t *)(sp - 64u); w++)
        *w = M3_PAINT;
    tp_hmac_sha256(key, 131, m3_buf, 1000, mac);
    for (w = low; w < (uint32_t *)sp && *w == M3_PAINT; w++)
        ;
    return sp - (uint32_t)w;
}

int main(void)
{
    static const uint8_t abc[32] = {
        0xba, 0x78, 0x16, 0xbf, 0x8f, 0x01, 0xcf, 0xea, 0x41, 0x41, 0x40, 0xde, 0x5d, 0xae, 0x22, 0x23,
        0xb0, 0x03, 0x61, 0xa3, 0x96, 0x17, 0x7a, 0x9c, 0xb4, 0x10, 0xff, 0x61, 0xf2, 0x00, 0x15, 0xad};
    static const uint8_t tc7[32] = { /* RFC 4231 test case 7 */
        0x9b, 0x09, 0xff, 0xa7, 0x1b, 0x94, 0x2f, 0xcb, 0x27, 0x63, 0x5f, 0xbc, 0xd5, 0xb0, 0xe9, 0x44,
        0xbf, 0xdc, 0x63, 0x64, 0x4f, 0x07, 0x13, 0x93, 0x8a, 0x7f, 0x51, 0x53, 0x5c, 0x3a, 0x35, 0xe2};
    static const char tc7_text[] =
        "This is a test using a larger than block-size key and a larger than block-size "
        "data. The key needs to be hashed before being used by the HMAC algorithm.";
    uint8_t key[131], d[TP_SHA256_LEN];
    uint32_t cal, t, i, n, stack;
    tp_sha256_ctx c;
    int ok = 1;

    memset(key, 0xaa, sizeof key);
    tp_sha256((const uint8_t *)"abc", 3, d);
    ok &= m3_is(d, abc);
    tp_hmac_sha256(key, sizeof key, (const uint8_t *)tc7_text, sizeof tc7_text - 1, d);
    ok &= m3_is(d, tc7);
    m3_puts(ok ? "m3: \"abc\" and RFC 4231 case 7 right\n" : "m3: WRONG DIGESTS\n");

    /* instructions per tick, from subs + bne taken M3_CAL times */
    m3_tick_start();
    n = M3_CAL;
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    cal = m3_ticks();

    for (i = 0; i < sizeof m3_buf; i++)
        m3_buf[i] = (uint8_t)(i * 7u);
    tp_sha256_init(&c);
    m3_tick_start();
    tp_sha256_update(&c, m3_buf, sizeof m3_buf);
    t = m3_ticks();
    m3_puts("m3: SHA-256 ");
    m3_putu((uint32_t)((uint64_t)t * 2u * M3_CAL / cal / M3_BLOCKS));
    m3_puts(" instructions per 64-byte block\n");

    m3_tick_start();
    for (i = 0; i < M3_MACS; i++)
        tp_hmac_sha256(key, 32, m3_buf + i, 64, d);
    t = m3_ticks();
    m3_puts("m3: HMAC-SHA256 of 64 bytes with a 32-byte key: ");
    m3_putu((uint32_t)((uint64_t)t * 2u * M3_CAL / cal / M3_MACS));
    m3_puts(" instructions\n");

    stack = m3_mac_stack(key, d);
    m3_puts("m3: tp_hmac_sha256 (131-byte key) used ");
    m3_putu(stack);
    m3_puts(" bytes of stack\n");
    m3_exit(ok);
    return 0;
}
