/* m3_ed25519.c - Ed25519 verification on a Cortex-M3 under QEMU
 * (-M lm3s6965evb -icount shift=0: one instruction per virtual nanosecond).
 * A bare image over tests/arm/lm3s.ld; `make qemu-ed25519` (mk/crypto.mk)
 * runs it in `make test`.
 *
 * It verifies fixed signatures and prints each verdict (1/0) with the
 * instructions it took: RFC 8032's TEST SHA(abc) (a 64-byte message, made
 * here with tp_sha512), a 32 KB message (a pattern built here, signed on
 * the host with `cryptography` under a key from a fixed seed, see
 * mk/crypto.mk), the same with one bit of the message and of S changed
 * (both must give 0), and SHA-512 alone over the 32 KB; then the stack a
 * verification really used (the stack below is painted first).
 *
 * SysTick counts the processor clock; a loop of a known number of
 * instructions calibrates ticks into instructions (exact to the 20
 * instructions of a 50 MHz tick).  Exit through semihosting: status 0 when
 * every verdict is the expected one. */
#include <stdint.h>
#include <string.h>

#include "m3rig.h"
#include "tripatrol/ed25519.h"
#include "tripatrol/sha512.h"

#define M3_CAL 200000u    /* loop turns of two instructions */
#define M3_PAINT 0xA5A5A5A5u
#define M3_PAINT_WORDS 1024u
#define M3_BIG 32768u

static uint8_t m3_msg[M3_BIG];
static uint32_t m3_cal;

/* RFC 8032 7.1, TEST SHA(abc) */
static const uint8_t m3_abc_pub[32] = {
    0xec, 0x17, 0x2b, 0x93, 0xad, 0x5e, 0x56, 0x3b, 0xf4, 0x93, 0x2c, 0x70, 0xe1, 0x24, 0x50, 0x34,
    0xc3, 0x54, 0x67, 0xef, 0x2e, 0xfd, 0x4d, 0x64, 0xeb, 0xf8, 0x19, 0x68, 0x34, 0x67, 0xe2, 0xbf};
static const uint8_t m3_abc_sig[64] = {
    0xdc, 0x2a, 0x44, 0x59, 0xe7, 0x36, 0x96, 0x33, 0xa5, 0x2b, 0x1b, 0xf2, 0x77, 0x83, 0x9a, 0x00,
    0x20, 0x10, 0x09, 0xa3, 0xef, 0xbf, 0x3e, 0xcb, 0x69, 0xbe, 0xa2, 0x18, 0x6c, 0x26, 0xb5, 0x89,
    0x09, 0x35, 0x1f, 0xc9, 0xac, 0x90, 0xb3, 0xec, 0xfd, 0xfb, 0xc7, 0xc6, 0x64, 0x31, 0xe0, 0x30,
    0x3d, 0xca, 0x17, 0x9c, 0x13, 0x8a, 0xc1, 0x7a, 0xd9, 0xbe, 0xf1, 0x17, 0x73, 0x31, 0xa7, 0x04};

/* the 32 KB pattern m3_msg[i] = 7i + i/256, signed under the key whose
 * seed is SHA-256("tripatrol: the Cortex-M3 Ed25519 measurement") */
static const uint8_t m3_big_pub[32] = {
    0x0c, 0x22, 0x9e, 0x77, 0xb7, 0xe8, 0x98, 0x73, 0xf8, 0x9c, 0xa2, 0x43, 0xfd, 0x17, 0xb8, 0x66,
    0xef, 0xd8, 0x53, 0xbe, 0x1b, 0x0d, 0x17, 0x73, 0xc1, 0xc2, 0xa9, 0x14, 0x3e, 0x0e, 0xd2, 0x9b};
static const uint8_t m3_big_sig[64] = {
    0x6d, 0x07, 0x91, 0xb6, 0xb5, 0x9f, 0xfd, 0xbc, 0xd2, 0xaf, 0x68, 0x32, 0x46, 0xf2, 0xd4, 0xec,
    0xae, 0xd8, 0xc3, 0xba, 0x14, 0x4f, 0xa7, 0xda, 0x2b, 0x04, 0xdd, 0xec, 0xb8, 0x34, 0x09, 0xdd,
    0x5a, 0x50, 0x45, 0x74, 0x00, 0x40, 0x3e, 0xb1, 0x43, 0xdd, 0x62, 0xf4, 0xdd, 0x21, 0x75, 0xbe,
    0xb9, 0x33, 0x29, 0x41, 0x79, 0x25, 0x1b, 0xe7, 0x5c, 0xe2, 0x08, 0x67, 0x9f, 0x6e, 0x15, 0x0a};

static uint32_t m3_instructions(uint32_t ticks)
{
    return (uint32_t)((uint64_t)ticks * 2u * M3_CAL / m3_cal);
}

/* one verification, timed; its verdict and instruction count printed */
static int m3_verify(const char *what, const uint8_t *sig, const uint8_t *msg, size_t n,
                     const uint8_t *pub, int want)
{
    uint32_t t0 = m3_now(), ticks;
    int got = tp_ed25519_verify(sig, msg, n, pub);
    ticks = m3_since(t0);
    m3_puts("m3-ed25519: ");
    m3_puts(what);
    m3_puts(": ");
    m3_putu((uint32_t)got);
    m3_puts(got == want ? "" : " (WRONG)");
    m3_puts(", ");
    m3_putu(m3_instructions(ticks));
    m3_puts(" instructions\n");
    return got == want;
}

/* the deepest word below sp a verification wrote (the stack was painted) */
__attribute__((noinline)) static uint32_t m3_verify_stack(void)
{
    uint32_t sp, *w, *low;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    low = (uint32_t *)(sp - 4u * M3_PAINT_WORDS);
    for (w = low; w < (uint32_t *)(sp - 64u); w++)
        *w = M3_PAINT;
    (void)tp_ed25519_verify(m3_big_sig, m3_msg, 1000, m3_big_pub);
    for (w = low; w < (uint32_t *)sp && *w == M3_PAINT; w++)
        ;
    return sp - (uint32_t)w;
}

int main(void)
{
    uint8_t abc[TP_SHA512_LEN], sig[64];
    uint32_t i, n, t0, ticks;
    int ok = 1;

    /* instructions per tick, from subs + bne taken M3_CAL times */
    m3_tick_start();
    n = M3_CAL;
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n) : : "cc");
    m3_cal = 0xFFFFFFu - m3_now();

    for (i = 0; i < M3_BIG; i++)
        m3_msg[i] = (uint8_t)(i * 7u + (i >> 8));
    ok &= tp_sha512((const uint8_t *)"abc", 3, abc) == 0;

    m3_tick_start();
    ok &= m3_verify("RFC 8032 TEST SHA(abc), 64 bytes", m3_abc_sig, abc, sizeof abc, m3_abc_pub, 1);
    ok &= m3_verify("32 KB message", m3_big_sig, m3_msg, M3_BIG, m3_big_pub, 1);
    m3_msg[12345] ^= 0x04u;
    ok &= m3_verify("32 KB, one message bit changed", m3_big_sig, m3_msg, M3_BIG, m3_big_pub, 0);
    m3_msg[12345] ^= 0x04u;
    memcpy(sig, m3_big_sig, sizeof sig);
    sig[40] ^= 0x01u;
    ok &= m3_verify("32 KB, one bit of S changed", sig, m3_msg, M3_BIG, m3_big_pub, 0);

    t0 = m3_now();
    ok &= tp_sha512(m3_msg, M3_BIG, abc) == 0;
    ticks = m3_since(t0);
    m3_puts("m3-ed25519: SHA-512 of 32 KB: ");
    m3_putu(m3_instructions(ticks));
    m3_puts(" instructions, ");
    m3_putu(m3_instructions(ticks) / (M3_BIG / TP_SHA512_BLOCK));
    m3_puts(" per 128-byte block\n");

    m3_puts("m3-ed25519: tp_ed25519_verify used ");
    m3_putu(m3_verify_stack());
    m3_puts(" bytes of stack\n");
    m3_puts(ok ? "m3-ed25519: all verdicts right\n" : "m3-ed25519: WRONG VERDICTS\n");
    m3_exit(ok);
    return 0;
}
