/* startup.c - vector table, reset handler and fault capture of the LM3S
 * boards (lm3s.h). */
#include "lm3s.h"
#include "lm3s_regs.h"

extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[];

void tp_lm3s_reset_handler(void) __attribute__((noreturn));
void tp_lm3s_fault_entry(void) __attribute__((naked));
void tp_lm3s_fault_c(uint32_t frame_ok, uint32_t sp) __attribute__((noreturn, used));

void (*volatile tp_lm3s_fault_hook)(const tp_lm3s_fault *f);

/* The stacked frame, copied here before the fault handler moves the stack
 * pointer (so an overflowed stack is still reported). */
uint32_t tp_lm3s_fault_frame[8] __attribute__((used));

/* Every vector a board may claim: weak, falling back to the fault path. */
#define TP_WEAK_ISR(name) void name(void) __attribute__((weak, alias("tp_lm3s_fault_entry")))
TP_WEAK_ISR(tp_lm3s_isr_nmi);
TP_WEAK_ISR(tp_lm3s_isr_svc);
TP_WEAK_ISR(tp_lm3s_isr_debugmon);
TP_WEAK_ISR(tp_lm3s_isr_pendsv);
TP_WEAK_ISR(tp_lm3s_isr_systick);
TP_WEAK_ISR(tp_lm3s_isr_gpioa);
TP_WEAK_ISR(tp_lm3s_isr_gpiob);
TP_WEAK_ISR(tp_lm3s_isr_gpioc);
TP_WEAK_ISR(tp_lm3s_isr_gpiod);
TP_WEAK_ISR(tp_lm3s_isr_gpioe);
TP_WEAK_ISR(tp_lm3s_isr_uart0);
TP_WEAK_ISR(tp_lm3s_isr_uart1);
TP_WEAK_ISR(tp_lm3s_isr_ssi0);
TP_WEAK_ISR(tp_lm3s_isr_i2c0);
TP_WEAK_ISR(tp_lm3s_isr_adc0);
TP_WEAK_ISR(tp_lm3s_isr_adc1);
TP_WEAK_ISR(tp_lm3s_isr_adc2);
TP_WEAK_ISR(tp_lm3s_isr_adc3);
TP_WEAK_ISR(tp_lm3s_isr_wdt);
TP_WEAK_ISR(tp_lm3s_isr_timer0a);
TP_WEAK_ISR(tp_lm3s_isr_timer0b);
TP_WEAK_ISR(tp_lm3s_isr_timer1a);
TP_WEAK_ISR(tp_lm3s_isr_timer1b);
TP_WEAK_ISR(tp_lm3s_isr_timer2a);
TP_WEAK_ISR(tp_lm3s_isr_timer2b);
TP_WEAK_ISR(tp_lm3s_isr_sysctl);
TP_WEAK_ISR(tp_lm3s_isr_flash);
TP_WEAK_ISR(tp_lm3s_isr_gpiof);
TP_WEAK_ISR(tp_lm3s_isr_gpiog);
TP_WEAK_ISR(tp_lm3s_isr_uart2);
TP_WEAK_ISR(tp_lm3s_isr_timer3a);
TP_WEAK_ISR(tp_lm3s_isr_timer3b);
TP_WEAK_ISR(tp_lm3s_isr_i2c1);
TP_WEAK_ISR(tp_lm3s_isr_can0);
TP_WEAK_ISR(tp_lm3s_isr_eth);
TP_WEAK_ISR(tp_lm3s_isr_hib);

typedef void (*tp_vector)(void);
#define F tp_lm3s_fault_entry /* faults, and vectors the part does not implement */

__attribute__((section(".vectors"), used))
const tp_vector tp_lm3s_vectors[16 + TP_LM3S_IRQ_COUNT] = {
    (tp_vector)(uintptr_t)__stack_top,
    tp_lm3s_reset_handler,
    tp_lm3s_isr_nmi,
    F /* HardFault */,
    F /* MemManage */,
    F /* BusFault */,
    F /* UsageFault */,
    0,
    0,
    0,
    0,
    tp_lm3s_isr_svc,
    tp_lm3s_isr_debugmon,
    0,
    tp_lm3s_isr_pendsv,
    tp_lm3s_isr_systick,
    /* 0 */ tp_lm3s_isr_gpioa,
    tp_lm3s_isr_gpiob,
    tp_lm3s_isr_gpioc,
    tp_lm3s_isr_gpiod,
    /* 4 */ tp_lm3s_isr_gpioe,
    tp_lm3s_isr_uart0,
    tp_lm3s_isr_uart1,
    tp_lm3s_isr_ssi0,
    /* 8 */ tp_lm3s_isr_i2c0,
    F,
    F,
    F,
    F,
    F /* PWM, QEI */,
    /* 14 */ tp_lm3s_isr_adc0,
    tp_lm3s_isr_adc1,
    tp_lm3s_isr_adc2,
    tp_lm3s_isr_adc3,
    /* 18 */ tp_lm3s_isr_wdt,
    tp_lm3s_isr_timer0a,
    tp_lm3s_isr_timer0b,
    tp_lm3s_isr_timer1a,
    /* 22 */ tp_lm3s_isr_timer1b,
    tp_lm3s_isr_timer2a,
    tp_lm3s_isr_timer2b,
    F,
    F,
    F,
    /* 28 */ tp_lm3s_isr_sysctl,
    tp_lm3s_isr_flash,
    tp_lm3s_isr_gpiof,
    tp_lm3s_isr_gpiog,
    /* 32 */ F,
    tp_lm3s_isr_uart2,
    F,
    tp_lm3s_isr_timer3a,
    tp_lm3s_isr_timer3b,
    /* 37 */ tp_lm3s_isr_i2c1,
    F,
    tp_lm3s_isr_can0,
    F,
    F,
    tp_lm3s_isr_eth,
    tp_lm3s_isr_hib,
};
#undef F

void tp_lm3s_reset_handler(void)
{
    uint32_t *s = _sidata, *d = _sdata;
    volatile uint32_t *p;
    uint32_t sp;
    while (d < _edata)
        *d++ = *s++;
    for (d = _sbss; d < _ebss; d++)
        *d = 0;
    /* paint the stack reserve below what this function uses */
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (p = (volatile uint32_t *)__stack_bottom; (uintptr_t)p < sp - 64u; p++)
        *p = TP_LM3S_STACK_PAINT;
    SCB_VTOR = (uint32_t)(uintptr_t)tp_lm3s_vectors;
    SCB_CCR |= CCR_DIV_0_TRP;
    SCB_SHCSR |= SHCSR_MEMFAULTENA | SHCSR_BUSFAULTENA | SHCSR_USGFAULTENA;
    (void)main();
    tp_lm3s_reset();
}

uint32_t tp_lm3s_stack_unused(void)
{
    const uint32_t *p = __stack_bottom;
    while (p < __stack_top && *p == TP_LM3S_STACK_PAINT)
        p++;
    return (uint32_t)((uintptr_t)p - (uintptr_t)__stack_bottom);
}

void tp_lm3s_reset(void)
{
    __asm__ volatile("dsb" ::: "memory");
    SCB_AIRCR = AIRCR_VECTKEY | AIRCR_SYSRESETREQ;
    __asm__ volatile("dsb" ::: "memory");
    for (;;)
        ;
}

/* The entry of every fault (and unclaimed interrupt): mask interrupts,
 * find the stacked frame (MSP or PSP, EXC_RETURN bit 2), copy its 8 words
 * when they lie inside RAM, move the stack pointer to the top of the
 * reserve and go on in C.  It never returns, so the registers it uses are
 * free. */
void tp_lm3s_fault_entry(void)
{
    __asm__ volatile("cpsid i\n\t"
                     "tst lr, #4\n\t"
                     "ite eq\n\t"
                     "mrseq r1, msp\n\t"
                     "mrsne r1, psp\n\t"
                     "movs r0, #0\n\t"
                     "ldr r2, =0x20000000\n\t"
                     "cmp r1, r2\n\t"
                     "blo 1f\n\t"
                     "ldr r2, =__stack_top - 32\n\t"
                     "cmp r1, r2\n\t"
                     "bhi 1f\n\t"
                     "tst r1, #3\n\t"
                     "bne 1f\n\t"
                     "ldm r1, {r3, r4, r5, r6, r7, r8, r9, r10}\n\t"
                     "ldr r2, =tp_lm3s_fault_frame\n\t"
                     "stm r2, {r3, r4, r5, r6, r7, r8, r9, r10}\n\t"
                     "movs r0, #1\n"
                     "1:\n\t"
                     "ldr r2, =__stack_top\n\t"
                     "mov sp, r2\n\t"
                     "b tp_lm3s_fault_c\n\t"
                     ".ltorg\n");
}

void tp_lm3s_fault_c(uint32_t frame_ok, uint32_t sp)
{
    tp_lm3s_fault f;
    uint32_t ipsr;
    void (*hook)(const tp_lm3s_fault *);
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    f.exc = ipsr & 0x1FFu;
    f.frame_ok = frame_ok;
    f.sp = sp;
    f.r0 = frame_ok ? tp_lm3s_fault_frame[0] : 0;
    f.r1 = frame_ok ? tp_lm3s_fault_frame[1] : 0;
    f.r2 = frame_ok ? tp_lm3s_fault_frame[2] : 0;
    f.r3 = frame_ok ? tp_lm3s_fault_frame[3] : 0;
    f.r12 = frame_ok ? tp_lm3s_fault_frame[4] : 0;
    f.lr = frame_ok ? tp_lm3s_fault_frame[5] : 0;
    f.pc = frame_ok ? tp_lm3s_fault_frame[6] : 0;
    f.psr = frame_ok ? tp_lm3s_fault_frame[7] : 0;
    f.cfsr = SCB_CFSR;
    f.hfsr = SCB_HFSR;
    f.mmfar = SCB_MMFAR;
    f.bfar = SCB_BFAR;
    hook = tp_lm3s_fault_hook;
    if (hook != 0)
        hook(&f);
    tp_lm3s_reset();
}
