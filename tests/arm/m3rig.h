/*
 * m3rig.h - what a bare-metal measuring program for QEMU's lm3s6965evb
 * needs (tests/arm/lm3s.ld: the LM3S8962's memory map): the vector table
 * and reset (copy .data, zero .bss, call main), UART0 output, SysTick as a
 * free-running counter and the semihosting exit QEMU turns into its exit
 * status.  Included once by each program (tests/arm/probe.c,
 * tests/crypto/m3_count.c, tests/reflash/m3_rlnc.c), which defines main and
 * links with the entry point m3_reset.
 */
#ifndef TRIPATROL_M3RIG_H
#define TRIPATROL_M3RIG_H

#include <stdint.h>

#define M3_UART_DR (*(volatile uint32_t *)0x4000C000u)
#define M3_UART_FR (*(volatile uint32_t *)0x4000C018u)
#define M3_SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define M3_SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define M3_SYST_CVR (*(volatile uint32_t *)0xE000E018u)

extern uint32_t _etext, _sdata, _edata, _sbss, _ebss, _stack_top;
void m3_reset(void);
int main(void);

__attribute__((section(".vectors"), used)) static void (*const m3_vectors[2])(void) = {
    (void (*)(void))&_stack_top, m3_reset};

void m3_reset(void)
{
    uint32_t *s = &_etext, *d = &_sdata;
    while (d < &_edata)
        *d++ = *s++;
    for (d = &_sbss; d < &_ebss; d++)
        *d = 0;
    main();
    for (;;)
        ;
}

static inline void m3_puts(const char *s)
{
    while (*s) {
        while (M3_UART_FR & (1u << 5)) /* TXFF */
            ;
        M3_UART_DR = (uint32_t)(unsigned char)*s++;
    }
}

static inline void m3_putu(uint32_t v)
{
    char b[11];
    int i = 10;
    b[i] = 0;
    do {
        b[--i] = (char)('0' + v % 10);
        v /= 10;
    } while (v);
    m3_puts(b + i);
}

/* semihosting SYS_EXIT: ADP_Stopped_ApplicationExit (QEMU exits 0) or
 * RunTimeErrorUnknown (exits 1) */
static inline void m3_exit(int ok)
{
    register uint32_t r0 __asm__("r0") = 0x18;
    register uint32_t r1 __asm__("r1") = ok ? 0x20026u : 0x20023u;
    __asm__ volatile("bkpt 0xAB" : : "r"(r0), "r"(r1) : "memory");
}

/* SysTick counting down from 2^24 - 1 on the core clock, no interrupt */
static inline void m3_tick_start(void)
{
    M3_SYST_CSR = 0;
    M3_SYST_RVR = 0xFFFFFFu;
    M3_SYST_CVR = 0;
    M3_SYST_CSR = 5u;
}

static inline uint32_t m3_now(void)
{
    return M3_SYST_CVR;
}

/* ticks since m3_now() gave t0 (less than 2^24 of them) */
static inline uint32_t m3_since(uint32_t t0)
{
    return (t0 - M3_SYST_CVR) & 0xFFFFFFu;
}

#endif /* TRIPATROL_M3RIG_H */
