/* jump.c - start another program from its vector table (lm3s.h): what a
 * reset would do, without one.  Used by tripatrol's boot loader to run an
 * image and by an image to hand over to the r-one's own boot loader. */
#include "lm3s.h"
#include "lm3s_regs.h"

void tp_lm3s_jump(uint32_t base)
{
    const volatile uint32_t *v = (const volatile uint32_t *)(uintptr_t)base;
    const uint32_t sp = v[0], pc = v[1];
    unsigned i;
    __asm__ volatile("cpsid i" ::: "memory");
    SYST_CSR = 0;
    /* nothing of ours may fire or be pending when the other program
     * unmasks interrupts (it may never: the r-one's loader polls) */
    for (i = 0; i < 2; i++) {
        NVIC_ICER(i) = 0xFFFFFFFFu;
        NVIC_ICPR(i) = 0xFFFFFFFFu;
    }
    SCB_VTOR = base;
    __asm__ volatile("dsb\n\tisb\n\t"
                     "msr msp, %0\n\t"
                     "bx %1\n\t"
                     :
                     : "r"(sp), "r"(pc)
                     : "memory");
    for (;;)
        ;
}
