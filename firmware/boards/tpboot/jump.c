/* jump.c - run an image (board.h): what a reset would do, from its vector
 * table at `base`.  The image's own start-up sets VTOR again, re-runs the
 * clock and the UART, and unmasks interrupts when it is ready. */
#include "board.h"
#include "lm3s_regs.h"

void tpb_jump(uint32_t base)
{
    const volatile uint32_t *v = (const volatile uint32_t *)(uintptr_t)base;
    const uint32_t sp = v[0], pc = v[1];
    __asm__ volatile("cpsid i" ::: "memory");
    SYST_CSR = 0;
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
